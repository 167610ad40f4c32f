// SH conventions of docs/conventions.md ("Spherical harmonics and wavelets"): real basis,
// orthonormal on the sphere, index l * l + l + m, Condon-Shortley phase.
#include "slf/generate/spherical_harmonics.h"

#include "test_util.h"

#include <cmath>
#include <random>

using namespace slf;

namespace {
constexpr double kClosedFormTolerance = 1e-12;
constexpr double kOrthonormalTolerance = 2e-3;  // Fibonacci quadrature with kSpherePoints points
constexpr int kSpherePoints = 40000;

std::vector<Vec3d> fibonacci_sphere(int n) {
    std::vector<Vec3d> p(static_cast<std::size_t>(n));
    const double ga = kPiD * (3 - std::sqrt(5.0));
    for (int i = 0; i < n; ++i) {
        double z = 1 - (2 * i + 1.0) / n, r = std::sqrt(1 - z * z);
        p[static_cast<std::size_t>(i)] = Vec3d(r * std::cos(ga * i), r * std::sin(ga * i), z);
    }
    return p;
}
}  // namespace

TEST(SphericalHarmonics, IndexAndCount) {
    EXPECT_EQ(sh::coefficient_count(10), 100);
    EXPECT_EQ(sh::index(0, 0), 0);
    EXPECT_EQ(sh::index(1, -1), 1);
    EXPECT_EQ(sh::index(1, 1), 3);
    EXPECT_EQ(sh::index(3, 2), 14);
}

TEST(SphericalHarmonics, ClosedFormsWithCondonShortleyPhase) {
    const double c0 = 0.5 / std::sqrt(kPiD), c1 = std::sqrt(3 / (4 * kPiD));
    const double c2 = 0.5 * std::sqrt(15 / kPiD), c20 = 0.25 * std::sqrt(5 / kPiD);
    std::mt19937 rng(3);
    std::normal_distribution<double> g;
    for (int i = 0; i < 50; ++i) {
        Vec3d d(g(rng), g(rng), g(rng));
        d.normalize();
        const double x = d.x(), y = d.y(), z = d.z();
        auto y_ = sh::evaluate(4, d);
        EXPECT_NEAR(y_[0], c0, kClosedFormTolerance);
        EXPECT_NEAR(y_[sh::index(1, -1)], -c1 * y, kClosedFormTolerance);
        EXPECT_NEAR(y_[sh::index(1, 0)], c1 * z, kClosedFormTolerance);
        EXPECT_NEAR(y_[sh::index(1, 1)], -c1 * x, kClosedFormTolerance);
        EXPECT_NEAR(y_[sh::index(2, -2)], c2 * x * y, kClosedFormTolerance);
        EXPECT_NEAR(y_[sh::index(2, -1)], -c2 * y * z, kClosedFormTolerance);
        EXPECT_NEAR(y_[sh::index(2, 0)], c20 * (3 * z * z - 1), kClosedFormTolerance);
        EXPECT_NEAR(y_[sh::index(2, 1)], -c2 * x * z, kClosedFormTolerance);
        EXPECT_NEAR(y_[sh::index(2, 2)], 0.5 * c2 * (x * x - y * y), kClosedFormTolerance);
        // l = 3, m = 3: -sqrt(35 / (32 pi)) (x^3 - 3 x y^2)
        EXPECT_NEAR(y_[sh::index(3, 3)], -std::sqrt(35 / (32 * kPiD)) * (x * x * x - 3 * x * y * y), kClosedFormTolerance);
    }
}

TEST(SphericalHarmonics, OrthonormalUpToOrderTen) {
    const int order = 10, k = sh::coefficient_count(order);
    const auto pts = fibonacci_sphere(kSpherePoints);
    Eigen::MatrixXd gram = Eigen::MatrixXd::Zero(k, k);
    std::vector<double> y(static_cast<std::size_t>(k));
    for (const auto& p : pts) {
        sh::evaluate(order, p, y.data());
        Eigen::Map<Eigen::VectorXd> v(y.data(), k);
        gram.noalias() += v * v.transpose();
    }
    gram *= 4 * kPiD / kSpherePoints;
    EXPECT_LT((gram - Eigen::MatrixXd::Identity(k, k)).cwiseAbs().maxCoeff(), kOrthonormalTolerance);
}

TEST(SphericalHarmonics, ProjectionAndReconstructionOfKnownFunctions) {
    // f(w) = 1 + 2 z + (x^2 - y^2) is band-limited to l <= 2: its projection has exactly
    // c_00 = 2 sqrt(pi), c_10 = 2 / c1, c_22 = 2 / c2 and reconstructs f everywhere.
    const int order = 5, k = sh::coefficient_count(order);
    const auto pts = fibonacci_sphere(kSpherePoints);
    std::vector<double> c(static_cast<std::size_t>(k), 0.0), y(static_cast<std::size_t>(k));
    auto f = [](const Vec3d& p) { return 1 + 2 * p.z() + (p.x() * p.x() - p.y() * p.y()); };
    for (const auto& p : pts) {
        sh::evaluate(order, p, y.data());
        for (int i = 0; i < k; ++i) c[static_cast<std::size_t>(i)] += f(p) * y[static_cast<std::size_t>(i)] * 4 * kPiD / kSpherePoints;
    }
    const double c1 = std::sqrt(3 / (4 * kPiD)), c2 = 0.5 * std::sqrt(15 / kPiD);
    EXPECT_NEAR(c[0], 2 * std::sqrt(kPiD), 1e-3);
    EXPECT_NEAR(c[sh::index(1, 0)], 2 / c1, 1e-3);
    EXPECT_NEAR(c[sh::index(2, 2)], 2 / c2, 1e-3);
    for (int i = 0; i < k; ++i)
        if (i != 0 && i != sh::index(1, 0) && i != sh::index(2, 2)) {
            EXPECT_NEAR(c[static_cast<std::size_t>(i)], 0, 1e-3) << i;
        }
    for (int i = 0; i < 20; ++i) {
        const Vec3d& p = pts[static_cast<std::size_t>(i * 997)];
        sh::evaluate(order, p, y.data());
        double r = 0;
        for (int j = 0; j < k; ++j) r += c[static_cast<std::size_t>(j)] * y[static_cast<std::size_t>(j)];
        EXPECT_NEAR(r, f(p), 5e-3);
    }
}

TEST(SphericalHarmonics, ClampedCosineMatchesRamamoorthiHanrahan) {
    // max(0, z) has zonal coefficients A_l sqrt((2l+1)/(4 pi)) with A_0 = pi, A_1 = 2 pi / 3,
    // A_2 = pi / 4 (Ramamoorthi and Hanrahan 2001, eq. 8 divided by the Y_l0 normalisation).
    const auto pts = fibonacci_sphere(kSpherePoints);
    const int order = 3;
    std::vector<double> c(9, 0.0), y(9);
    for (const auto& p : pts) {
        sh::evaluate(order, p, y.data());
        for (int i = 0; i < 9; ++i)
            c[static_cast<std::size_t>(i)] += std::max(0.0, p.z()) * y[static_cast<std::size_t>(i)] * 4 * kPiD / kSpherePoints;
    }
    const double a[3] = {kPiD, 2 * kPiD / 3, kPiD / 4};
    for (int l = 0; l < 3; ++l)
        EXPECT_NEAR(c[static_cast<std::size_t>(sh::index(l, 0))], a[l] / std::sqrt(4 * kPiD / (2 * l + 1)), 2e-3) << l;
}
