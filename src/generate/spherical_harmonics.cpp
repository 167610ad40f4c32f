// Real spherical harmonics: P.-P. Sloan, J. Kautz and J. Snyder, 2002, "Precomputed Radiance
// Transfer for Real-Time Rendering in Dynamic, Low-Frequency Lighting Environments"; R.
// Ramamoorthi and P. Hanrahan, 2001, "An Efficient Representation for Irradiance Environment
// Maps". Associated Legendre recurrences as in Numerical Recipes (W. Press et al.), 6.7.
#include "slf/generate/spherical_harmonics.h"

#include "slf/core/error.h"

#include <array>
#include <cmath>

namespace slf::sh {

namespace {

struct Normalisation {
    std::array<double, kMaxOrder * kMaxOrder> k{};
    Normalisation() {
        for (int l = 0; l < kMaxOrder; ++l)
            for (int m = 0; m <= l; ++m) {
                // (l - m)! / (l + m)! as a running product, in double.
                double ratio = 1;
                for (int i = l - m + 1; i <= l + m; ++i) ratio /= i;
                k[static_cast<std::size_t>(index(l, m))] = std::sqrt((2 * l + 1) / (4 * kPiD) * ratio);
            }
    }
};

}  // namespace

void evaluate(int order, const Vec3d& dir, double* out) {
    SLF_CHECK(order >= 1 && order <= kMaxOrder, "SH order {}", order);
    static const Normalisation kNorm;
    const Vec3d d = dir.normalized();
    const double x = d.z();  // cos theta
    const double sin_theta = std::sqrt(std::max(0.0, 1 - x * x));
    const double phi = std::atan2(d.y(), d.x());
    // P_l^m(x) with the Condon-Shortley phase, column by column in m.
    double pmm = 1;  // P_m^m
    for (int m = 0; m < order; ++m) {
        if (m > 0) pmm *= -(2 * m - 1) * sin_theta;
        const double cm = std::cos(m * phi), sm = std::sin(m * phi);
        double p_lm2 = 0, p_lm1 = pmm;
        for (int l = m; l < order; ++l) {
            double p;
            if (l == m) p = pmm;
            else if (l == m + 1) p = x * (2 * m + 1) * pmm;
            else p = ((2 * l - 1) * x * p_lm1 - (l + m - 1) * p_lm2) / (l - m);
            if (l > m) p_lm2 = p_lm1, p_lm1 = p;
            else p_lm1 = p;
            const double k = kNorm.k[static_cast<std::size_t>(index(l, m))];
            if (m == 0) {
                out[index(l, 0)] = k * p;
            } else {
                out[index(l, m)] = std::sqrt(2.0) * k * p * cm;
                out[index(l, -m)] = std::sqrt(2.0) * k * p * sm;
            }
        }
    }
}

std::vector<double> evaluate(int order, const Vec3d& dir) {
    std::vector<double> out(static_cast<std::size_t>(coefficient_count(order)));
    evaluate(order, dir, out.data());
    return out;
}

}  // namespace slf::sh
