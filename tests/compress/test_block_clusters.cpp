// Block-coherent cluster assignment (slf/compress/block_clusters.h), cluster blocks through
// compress() and the .slfc file (version 3).
#include "slf/compress/block_clusters.h"
#include "slf/compress/compressor.h"
#include "slf/compress/metrics.h"
#include "slf/compress/slfc_io.h"
#include "slf/core/error.h"
#include "slf/slf/synth.h"
#include "test_util.h"

#include <ImfChannelList.h>
#include <ImfHeader.h>
#include <ImfIntAttribute.h>
#include <ImfMultiPartInputFile.h>

#include <gtest/gtest.h>

#include <Imath/half.h>

#include <cmath>
#include <random>

namespace slf {
namespace {

namespace fs = std::filesystem;

// ||x - mu_c - B_c B_c^T (x - mu_c)||^2 in double (an independent formula).
double error_of(const LocalPcaModel& m, const float* x, int c, std::vector<double>* w = nullptr) {
    const std::size_t D = static_cast<std::size_t>(m.dims);
    std::vector<double> r(D);
    for (std::size_t j = 0; j < D; ++j) r[j] = double(x[j]) - m.mean_of(c)[j];
    std::vector<double> wk(static_cast<std::size_t>(m.components), 0.0);
    for (int k = 0; k < m.components; ++k)
        for (std::size_t j = 0; j < D; ++j) wk[static_cast<std::size_t>(k)] += double(m.basis_of(c, k)[j]) * r[j];
    double e = 0;
    for (std::size_t j = 0; j < D; ++j) {
        double v = r[j];
        for (int k = 0; k < m.components; ++k) v -= wk[static_cast<std::size_t>(k)] * m.basis_of(c, k)[j];
        e += v * v;
    }
    if (w) *w = wk;
    return e;
}

// A 10 x 7 level (blocks past the edge are partial), some texels invalid, a random model with
// orthonormal bases: every block takes the candidate of least total error (by brute force),
// weights and errors are the projections on it, coherent blocks are unchanged, block 1 is a no-op.
TEST(BlockClusters, EachBlockTakesItsCandidateOfLeastTotalError) {
    const int W = 10, H = 7, D = 6, C = 5, K = 2;
    std::mt19937 rng(3);
    std::normal_distribution<float> g(0.0f, 1.0f);
    LocalPcaModel m;
    m.clusters = C, m.components = K, m.dims = D;
    m.mean.resize(static_cast<std::size_t>(C) * D);
    m.basis.resize(static_cast<std::size_t>(C) * K * D);
    for (float& v : m.mean) v = 3.0f * g(rng);
    for (int c = 0; c < C; ++c) {  // Gram-Schmidt
        for (int k = 0; k < K; ++k) {
            float* b = m.basis.data() + (static_cast<std::size_t>(c) * K + k) * D;
            for (int j = 0; j < D; ++j) b[j] = g(rng);
            for (int q = 0; q < k; ++q) {
                const float* p = m.basis_of(c, q);
                float d = 0;
                for (int j = 0; j < D; ++j) d += p[j] * b[j];
                for (int j = 0; j < D; ++j) b[j] -= d * p[j];
            }
            float n = 0;
            for (int j = 0; j < D; ++j) n += b[j] * b[j];
            for (int j = 0; j < D; ++j) b[j] /= std::sqrt(n);
        }
    }
    std::vector<float> values(static_cast<std::size_t>(W) * H * D);
    for (float& v : values) v = 3.0f * g(rng);
    FitData data;
    data.data = values.data();
    data.stride = D;
    for (int j = 0; j < D; ++j) data.columns.push_back(static_cast<std::uint32_t>(j));
    for (std::uint32_t t = 0; t < static_cast<std::uint32_t>(W * H); ++t)
        if (t % 7 != 3) data.rows.push_back(t);
    const Assignment per_texel = assign_rows(data, m);
    Assignment a = per_texel;
    assign_blocks(data, m, W, 1, a);
    EXPECT_EQ(a.cluster, per_texel.cluster);
    a = per_texel;
    assign_blocks(data, m, W, 4, a);
    const int bw = (W + 3) / 4, bh = (H + 3) / 4;
    double total = 0;
    std::size_t changed = 0;
    for (int by = 0; by < bh; ++by)
        for (int bx = 0; bx < bw; ++bx) {
            std::vector<std::size_t> rows;
            std::vector<std::uint32_t> cand;
            for (std::size_t r = 0; r < data.rows.size(); ++r) {
                const int x = static_cast<int>(data.rows[r]) % W, y = static_cast<int>(data.rows[r]) / W;
                if (x / 4 == bx && y / 4 == by) rows.push_back(r), cand.push_back(per_texel.cluster[r]);
            }
            if (rows.empty()) continue;
            double least = 1e300;
            std::uint32_t best = 0;
            for (std::uint32_t c : cand) {
                double e = 0;
                for (std::size_t r : rows) e += error_of(m, values.data() + data.rows[r] * D, static_cast<int>(c));
                if (e < least - 1e-9 * least || (std::abs(e - least) <= 1e-9 * least && c < best)) least = e, best = c;
            }
            for (std::size_t r : rows) {
                ASSERT_EQ(a.cluster[r], best) << "block " << bx << ", " << by;
                std::vector<double> w;
                const double e = error_of(m, values.data() + data.rows[r] * D, static_cast<int>(best), &w);
                EXPECT_NEAR(a.error[r], e, 1e-4 * (1 + e));
                for (int k = 0; k < K; ++k) EXPECT_NEAR(a.weights[r * K + k], w[static_cast<std::size_t>(k)], 1e-4);
                changed += a.cluster[r] != per_texel.cluster[r];
                total += a.error[r];
            }
        }
    EXPECT_GT(changed, 0u);  // random data: blocks mixed clusters
    EXPECT_NEAR(a.total_error, total, 1e-9 * total);
    EXPECT_GE(a.total_error, per_texel.total_error * (1 - 1e-6));  // the constraint costs error
}

const SurfaceLightField& slf_48x40() {
    static const SurfaceLightField slf = SynthObject().make_slf(48, 40, DirectionSet::parabolic(8));
    return slf;
}

// compress() with cluster blocks: every level (gutter included) one cluster per block, index
// bytes per block, the refits lower the fit's error, and the file round trip (version 3,
// slfc:clusterBlock, HALF bases) gives back the same data.
TEST(BlockClusters, CompressGivesCoherentLevelsAndAVersion3File) {
    const fs::path dir = test::scratch_dir();
    CompressOptions o;
    o.fit.clusters = 8, o.fit.components = 3, o.fit.max_iterations = 6;
    o.encoding = WeightEncoding::Bc4;
    const CompressedSlf plain = compress(slf_48x40(), o).compressed;
    o.cluster_block = 4;
    o.block_refits = 0;
    const CompressedSlf r0 = compress(slf_48x40(), o).compressed;
    o.block_refits = 4;
    o.half_bases = true;
    const CompressedSlf c = compress(slf_48x40(), o).compressed;
    EXPECT_EQ(c.cluster_block, 4);
    EXPECT_TRUE(c.half_bases);
    EXPECT_NO_THROW(c.validate("compressed"));
    std::uint64_t index_texels = 0;
    for (const CompressedLevel& lv : c.levels) {
        bool coherent = false;
        const std::vector<std::uint32_t> map = block_cluster_map(lv.cluster, lv.width, lv.height, 4, &coherent);
        EXPECT_TRUE(coherent);
        EXPECT_EQ(map.size(), static_cast<std::size_t>((lv.width + 3) / 4) * ((lv.height + 3) / 4));
        index_texels += lv.texel_count();
    }
    for (float v : c.bases) EXPECT_EQ(static_cast<float>(Imath::half(v)), v);
    // Bytes: the same blocks, 1-byte indices per block instead of per texel, bases at 2 bytes.
    std::uint64_t blocks = 0;
    for (const CompressedLevel& lv : c.levels) blocks += static_cast<std::uint64_t>((lv.width + 3) / 4) * ((lv.height + 3) / 4);
    EXPECT_EQ(plain.payload_bytes() - c.payload_bytes(), (index_texels - blocks) + plain.bases.size() * 2);
    // The refits fit the model to the blocks: the fit's error falls (the first assignment keeps
    // the per-texel model, whose clusters split what a block holds).
    EXPECT_LT(c.fit_relative_rms, r0.fit_relative_rms);
    // Reconstruction error against the SLF: within 2x of per-texel clusters on this small atlas
    // (its 48 x 40 texels hold few whole blocks of one material; the paper-scale figures are
    // bench/block_weights.cpp's).
    const double e_plain = compute_metrics(slf_48x40(), plain).relative_rms, e = compute_metrics(slf_48x40(), c).relative_rms;
    EXPECT_LT(e, 2.0 * e_plain);
    const fs::path p = dir / "blocks.slfc";
    write_slfc(p, c);
    {
        Imf::MultiPartInputFile in(p.c_str());
        EXPECT_EQ(in.header(0).findTypedAttribute<Imf::IntAttribute>("slfc:version")->value(), 3);
        EXPECT_EQ(in.header(0).findTypedAttribute<Imf::IntAttribute>("slfc:clusterBlock")->value(), 4);
        EXPECT_EQ(in.header(0).channels().findChannel("R")->type, Imf::HALF);
    }
    const CompressedSlf back = read_slfc(p);
    EXPECT_EQ(back.cluster_block, 4);
    EXPECT_TRUE(back.half_bases);
    EXPECT_EQ(back.bases, c.bases);
    EXPECT_EQ(back.payload_bytes(), c.payload_bytes());
    for (std::size_t l = 0; l < c.levels.size(); ++l) {
        EXPECT_EQ(back.levels[l].cluster, c.levels[l].cluster);
        EXPECT_EQ(back.levels[l].weights, c.levels[l].weights);
        EXPECT_EQ(back.levels[l].blocks, c.levels[l].blocks);
    }
    // Per-texel files keep their version.
    write_slfc(dir / "plain.slfc", plain);
    Imf::MultiPartInputFile in((dir / "plain.slfc").c_str());
    EXPECT_EQ(in.header(0).findTypedAttribute<Imf::IntAttribute>("slfc:version")->value(), 2);
}

// A block of several clusters, a cluster block other than 1 or 4, bases that HALF cannot hold:
// refused by validate (and so by write_slfc and read_slfc); bad options by compress.
TEST(BlockClusters, BadBlocksAndOptionsAreRefused) {
    CompressOptions o;
    o.fit.clusters = 4, o.fit.components = 2, o.fit.max_iterations = 2, o.encoding = WeightEncoding::Bc4;
    o.cluster_block = 4, o.half_bases = true;
    const CompressedSlf good = compress(slf_48x40(), o).compressed;
    CompressedSlf c = good;
    c.levels[0].cluster[1] = (c.levels[0].cluster[0] + 1) % 4;  // texel (1, 0) leaves block (0, 0)'s cluster
    EXPECT_THROW(c.validate("mixed"), Error);
    EXPECT_THROW(write_slfc(test::scratch_dir() / "mixed.slfc", c), Error);
    c = good;
    c.cluster_block = 2;
    EXPECT_THROW(c.validate("two"), Error);
    c = good;
    c.bases[0] = 1.0f + 1.0f / 4096;  // not a HALF value
    EXPECT_THROW(c.validate("bases"), Error);
    o.cluster_block = 3;
    EXPECT_THROW((void)compress(slf_48x40(), o), Error);
    o.cluster_block = 4, o.block_refits = -1;
    EXPECT_THROW((void)compress(slf_48x40(), o), Error);
}

}  // namespace
}  // namespace slf
