#include "slf/compress/compressor.h"
#include "slf/compress/metrics.h"
#include "slf/compress/rd_study.h"
#include "slf/compress/slfc_io.h"
#include "slf/core/error.h"
#include "slf/slf/exr_io.h"
#include "slf/slf/synth.h"
#include "test_util.h"

#include <ImfHeader.h>
#include <ImfInputPart.h>
#include <ImfIntAttribute.h>
#include <ImfMultiPartInputFile.h>

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>

namespace slf {
namespace {

namespace fs = std::filesystem;

void expect_same(const CompressedSlf& a, const CompressedSlf& b) {
    EXPECT_EQ(a.method, b.method);
    EXPECT_EQ(a.map_side, b.map_side);
    EXPECT_EQ(a.clusters, b.clusters);
    EXPECT_EQ(a.components, b.components);
    EXPECT_EQ(a.atlas_width, b.atlas_width);
    EXPECT_EQ(a.atlas_height, b.atlas_height);
    EXPECT_EQ(a.encoding, b.encoding);
    EXPECT_EQ(a.seed, b.seed);
    EXPECT_EQ(a.iterations, b.iterations);
    EXPECT_EQ(a.bases, b.bases);
    EXPECT_EQ(a.range_lo, b.range_lo);
    EXPECT_EQ(a.range_hi, b.range_hi);
    ASSERT_EQ(a.levels.size(), b.levels.size());
    for (std::size_t l = 0; l < a.levels.size(); ++l) {
        EXPECT_EQ(a.levels[l].width, b.levels[l].width);
        EXPECT_EQ(a.levels[l].cluster, b.levels[l].cluster);
        EXPECT_EQ(a.levels[l].valid, b.levels[l].valid);
        EXPECT_EQ(a.levels[l].weights, b.levels[l].weights);
        EXPECT_EQ(a.levels[l].blocks, b.levels[l].blocks);
    }
}

const SurfaceLightField& small_slf() {
    static const SurfaceLightField slf = SynthObject().make_slf(40, 24, DirectionSet::parabolic(8));
    return slf;
}

TEST(Slfc, RoundTripEveryEncoding) {
    const fs::path dir = test::scratch_dir();
    for (auto [method, enc] :
         {std::pair{CompressionMethod::LocalPca, WeightEncoding::Half}, std::pair{CompressionMethod::LocalPca, WeightEncoding::Unorm16},
          std::pair{CompressionMethod::LocalPca, WeightEncoding::Unorm8}, std::pair{CompressionMethod::Vq, WeightEncoding::Half},
          std::pair{CompressionMethod::Pca, WeightEncoding::Unorm8}, std::pair{CompressionMethod::LocalPca, WeightEncoding::Bc4},
          std::pair{CompressionMethod::LocalPca, WeightEncoding::Bc5}, std::pair{CompressionMethod::Pca, WeightEncoding::Bc4}}) {
        CompressOptions o;
        o.method = method, o.fit.clusters = 6, o.fit.components = 3, o.encoding = enc, o.fit.max_iterations = 5;
        CompressResult r = compress(small_slf(), o);
        const fs::path p = dir / fmt::format("{}_{}.slfc", to_string(method), to_string(enc));
        write_slfc(p, r.compressed);
        CompressedSlf back = read_slfc(p);
        expect_same(r.compressed, back);
        // Decompressing what was read equals decompressing what was written.
        SurfaceLightField a = r.compressed.decompress(0), b = back.decompress(0);
        EXPECT_TRUE(std::equal(a.data(), a.data() + a.value_count(), b.data()));
        EXPECT_EQ(a.mask(), small_slf().mask());
    }
    EXPECT_TRUE(test::temporaries(dir).empty());
}

TEST(Slfc, QuantisationErrorIsBounded) {
    for (auto enc : {WeightEncoding::Unorm16, WeightEncoding::Unorm8}) {
        const float lo = -3.0f, hi = 5.0f, step = (hi - lo) / (enc == WeightEncoding::Unorm8 ? 255.0f : 65535.0f);
        for (float w = lo; w <= hi; w += 0.0137f)
            EXPECT_LE(std::abs(decode_weight(encode_weight(w, enc, lo, hi), enc, lo, hi) - w), 0.5f * step * 1.001f);
    }
    EXPECT_EQ(decode_weight(encode_weight(1.5f, WeightEncoding::Half, 0, 0), WeightEncoding::Half, 0, 0), 1.5f);
}

void write_bytes(const fs::path& p, const std::string& bytes) {
    std::ofstream out(p, std::ios::binary);
    out << bytes;
}

std::string read_bytes(const fs::path& p) {
    std::ifstream in(p, std::ios::binary);
    return {std::istreambuf_iterator<char>(in), {}};
}

TEST(Slfc, CorruptFilesAreClearErrors) {
    const fs::path dir = test::scratch_dir();
    CompressOptions o;
    o.fit.clusters = 4, o.fit.components = 2, o.fit.max_iterations = 3, o.encoding = WeightEncoding::Unorm8;
    const fs::path good = dir / "good.slfc";
    write_slfc(good, compress(small_slf(), o).compressed);
    const std::string bytes = read_bytes(good);

    auto expect_error = [](const fs::path& p, const std::string& fragment) {
        try {
            read_slfc(p);
            ADD_FAILURE() << p << " was accepted";
        } catch (const Error& e) {
            EXPECT_NE(std::string(e.what()).find(fragment), std::string::npos) << e.what();
        }
    };
    expect_error(dir / "missing.slfc", "no such file");
    write_bytes(dir / "truncated.slfc", bytes.substr(0, bytes.size() * 2 / 3));
    expect_error(dir / "truncated.slfc", "truncated.slfc");
    write_bytes(dir / "header.slfc", bytes.substr(0, 200));
    expect_error(dir / "header.slfc", "header.slfc");
    write_bytes(dir / "garbage.slfc", std::string(4096, 'x'));
    expect_error(dir / "garbage.slfc", "OpenEXR");
    // Pixel data corrupted in the middle (zip streams no longer decode, or values invalid).
    std::string flipped = bytes;
    for (std::size_t i = bytes.size() / 2; i < bytes.size() / 2 + 64; ++i) flipped[i] = static_cast<char>(~flipped[i]);
    write_bytes(dir / "flipped.slfc", flipped);
    expect_error(dir / "flipped.slfc", "flipped.slfc");
    // A raw SLF is not a compressed one.
    write_slf_exr(dir / "raw.exr", small_slf());
    expect_error(dir / "raw.exr", "slf-compressed");
}

// Block weights: 8-bit codes that are the decode of the blocks, a version-2 file, and an error
// no more than a few times the 8-bit codes' on the same fit; old files keep version 1.
TEST(Slfc, BlockWeightsAreDecodedCodesInAVersion2File) {
    const fs::path dir = test::scratch_dir();
    CompressOptions o;
    o.fit.clusters = 6, o.fit.components = 3, o.fit.max_iterations = 5;
    o.encoding = WeightEncoding::Unorm8;
    const CompressResult u8 = compress(small_slf(), o);
    double e8 = compute_metrics(small_slf(), u8.compressed).relative_rms;
    for (WeightEncoding enc : {WeightEncoding::Bc4, WeightEncoding::Bc5}) {
        o.encoding = enc;
        const CompressResult r = compress(small_slf(), o);
        const CompressedSlf& c = r.compressed;
        EXPECT_EQ(c.range_lo, u8.compressed.range_lo);  // the same fit, the same ranges
        for (const CompressedLevel& lv : c.levels) {
            EXPECT_EQ(lv.blocks.size(), static_cast<std::size_t>(block_layers(enc, 3)) * ((lv.width + 3) / 4) * ((lv.height + 3) / 4) *
                                            (enc == WeightEncoding::Bc4 ? 8u : 16u));
            CompressedLevel d = lv;
            decode_level_blocks(d, enc, 3);
            EXPECT_EQ(d.weights, lv.weights);
        }
        const double e = compute_metrics(small_slf(), c).relative_rms;
        EXPECT_LT(e, 3.0 * e8) << to_string(enc);
        EXPECT_GE(e, e8 * 0.9) << to_string(enc);
        // GPU bytes: blocks are 4 bits a weight.
        EXPECT_LT(c.payload_bytes(), u8.compressed.payload_bytes());
        const fs::path p = dir / fmt::format("{}.slfc", to_string(enc));
        write_slfc(p, c);
        Imf::MultiPartInputFile in(p.c_str());
        EXPECT_EQ(in.header(0).findTypedAttribute<Imf::IntAttribute>("slfc:version")->value(), 2);
        EXPECT_EQ(in.parts(), 2 + 2 * static_cast<int>(c.levels.size()));
    }
    write_slfc(dir / "u8.slfc", u8.compressed);
    Imf::MultiPartInputFile in((dir / "u8.slfc").c_str());
    EXPECT_EQ(in.header(0).findTypedAttribute<Imf::IntAttribute>("slfc:version")->value(), 1);
}

// Blocks that disagree with the codes, or are missing, are refused.
TEST(Slfc, InconsistentBlocksAreRefused) {
    CompressOptions o;
    o.fit.clusters = 4, o.fit.components = 2, o.fit.max_iterations = 2, o.encoding = WeightEncoding::Bc4;
    const CompressedSlf good = compress(small_slf(), o).compressed;
    CompressedSlf c = good;
    c.levels[0].blocks.resize(c.levels[0].blocks.size() - 8);  // a block short
    EXPECT_THROW(c.validate("truncated"), Error);
    c = good;
    c.levels[0].blocks[0] ^= 0x55;  // an endpoint changed: the codes no longer decode from it
    c.levels[0].blocks[1] ^= 0x0f;
    EXPECT_THROW(c.validate("changed"), Error);
    c = good;
    c.encoding = WeightEncoding::Unorm8;  // blocks without a block encoding
    EXPECT_THROW(c.validate("extra"), Error);
}

TEST(Slfc, InvalidContentIsRefusedOnWrite) {
    CompressOptions o;
    o.fit.clusters = 4, o.fit.components = 2, o.fit.max_iterations = 2;
    CompressedSlf c = compress(small_slf(), o).compressed;
    c.levels[0].cluster[5] = 4;  // out of range
    EXPECT_THROW(write_slfc(test::scratch_dir() / "bad.slfc", c), Error);
}

TEST(MipLevels, AverageOverValidTexelsAndDilate) {
    SurfaceLightField fine(3, 3, DirectionSet::parabolic(2));
    for (std::size_t t = 0; t < 9; ++t)
        for (std::size_t i = 0; i < fine.texel_stride(); ++i) fine.texel(t)[i] = float(t);
    std::vector<std::uint32_t> count(9, 1), coarse_count;
    count[0] = 0, count[4] = 3;  // texel 0 invalid, texel 4 stands for 3 level-0 texels
    SurfaceLightField coarse = downsample_level(fine, count, coarse_count);
    ASSERT_EQ(coarse.width(), 2);
    ASSERT_EQ(coarse.height(), 2);
    // (0,0) covers texels 0 (invalid), 1, 3, 4 (x3): (1 + 3 + 3 * 4) / 5.
    EXPECT_FLOAT_EQ(coarse.texel(0)[0], 16.0f / 5);
    EXPECT_EQ(coarse_count[0], 5u);
    EXPECT_FLOAT_EQ(coarse.texel(1)[0], (2 + 5) / 2.0f);
    EXPECT_FLOAT_EQ(coarse.texel(3)[0], 8.0f);
    EXPECT_EQ(full_mip_chain(1024, 1024), 11);
    EXPECT_EQ(full_mip_chain(5, 3), 4);

    CompressedLevel lv;
    lv.width = 6, lv.height = 1;
    lv.cluster = {0, 0, 7, 0, 0, 0};
    lv.valid = {0, 0, 1, 0, 0, 0};
    lv.weights = {0, 0, 0, 0, 11, 12, 0, 0, 0, 0, 0, 0};
    dilate_level(lv, 2, 2);
    EXPECT_EQ(lv.cluster, (std::vector<std::uint32_t>{7, 7, 7, 7, 7, 0}));
    EXPECT_EQ(lv.weights, (std::vector<std::uint16_t>{11, 12, 11, 12, 11, 12, 11, 12, 11, 12, 0, 0}));
    EXPECT_EQ(lv.valid, (std::vector<std::uint8_t>{0, 0, 1, 0, 0, 0}));  // coverage unchanged
}

TEST(MipLevels, CompressedLevelsCoverTheAtlasAndGutter) {
    CompressOptions o;
    o.fit.clusters = 16, o.fit.components = 3, o.fit.max_iterations = 5, o.gutter_rings = 1;
    CompressedSlf c = compress(small_slf(), o).compressed;
    ASSERT_EQ(static_cast<int>(c.levels.size()), full_mip_chain(40, 24));
    EXPECT_EQ(c.levels.back().width, 1);
    // Level 1 reconstructs the average of the raw data well.
    std::vector<std::uint32_t> count(small_slf().texel_count()), cc;
    for (std::size_t t = 0; t < count.size(); ++t) count[t] = small_slf().valid(t);
    SurfaceLightField l1 = downsample_level(small_slf(), count, cc);
    // Level 1 (averaged raw data projected on the level-0 bases) is about as good as level 0.
    Metrics m0 = compute_metrics(small_slf(), c, 0), m1 = compute_metrics(l1, c, 1);
    EXPECT_LT(m1.relative_rms, 1.5 * m0.relative_rms) << m0.relative_rms;
    // Every covered texel's 8-neighbours hold a cluster copied from a covered texel.
    const CompressedLevel& lv = c.levels[0];
    const std::size_t K = static_cast<std::size_t>(c.components);
    for (int y = 0; y < lv.height; ++y)
        for (int x = 0; x < lv.width; ++x) {
            const std::size_t t = std::size_t(y) * lv.width + x;
            if (lv.valid[t]) continue;
            bool near = false;
            for (int dy = -1; dy <= 1; ++dy)
                for (int dx = -1; dx <= 1; ++dx) {
                    int nx = x + dx, ny = y + dy;
                    if (nx >= 0 && ny >= 0 && nx < lv.width && ny < lv.height && lv.valid[std::size_t(ny) * lv.width + nx]) near = true;
                }
            if (!near) continue;
            bool match = false;
            for (int dy = -1; dy <= 1; ++dy)
                for (int dx = -1; dx <= 1; ++dx) {
                    int nx = x + dx, ny = y + dy;
                    if (nx < 0 || ny < 0 || nx >= lv.width || ny >= lv.height) continue;
                    const std::size_t s = std::size_t(ny) * lv.width + nx;
                    if (lv.valid[s] && lv.cluster[s] == lv.cluster[t] &&
                        std::equal(lv.weights.begin() + s * K, lv.weights.begin() + s * K + K, lv.weights.begin() + t * K))
                        match = true;
                }
            EXPECT_TRUE(match) << "gutter texel " << x << ", " << y;
        }
}

TEST(Metrics, PercentileIsExactAndIdenticalDataHasNoError) {
    SurfaceLightField slf(7, 5, DirectionSet::parabolic(4));
    std::vector<float> vals;
    for (std::size_t t = 0; t < slf.texel_count(); ++t) {
        slf.set_valid(t, t % 3 != 0);
        for (std::size_t d = 0; d < slf.direction_count(); ++d)
            for (int c = 0; c < 3; ++c) {
                float v = std::sin(float(t * 31 + d * 7 + c)) * 10.0f;
                slf.texel(t)[d * 3 + c] = v;
                if (slf.valid(t) && slf.directions().in_domain(d)) vals.push_back(v);
            }
    }
    std::sort(vals.begin(), vals.end());
    for (double q : {0.0, 0.5, 0.999, 1.0}) {
        std::size_t rank = std::max<std::size_t>(1, static_cast<std::size_t>(std::ceil(q * vals.size()))) - 1;
        EXPECT_EQ(value_percentile(slf, q), vals[rank]) << q;
    }
    Rgb8 lo = heat_colour(0), hi = heat_colour(1);
    EXPECT_EQ(lo.r + lo.g + lo.b, 0);
    EXPECT_GT(hi.r + hi.g + hi.b, 600);
}

TEST(Metrics, HeatMapsAndZipBytes) {
    const fs::path dir = test::scratch_dir();
    CompressOptions o;
    o.fit.clusters = 4, o.fit.components = 2, o.fit.max_iterations = 3;
    CompressedSlf c = compress(small_slf(), o).compressed;
    auto maps = write_error_heat_maps(small_slf(), c, dir / "heat");
    EXPECT_EQ(maps.size(), small_slf().directions().domain_size() + 1);
    for (const auto& p : maps) EXPECT_TRUE(fs::exists(p)) << p;
    Metrics m = compute_metrics(small_slf(), c);
    EXPECT_GT(m.relative_rms, 0);
    EXPECT_GT(m.psnr_db, 10);
    EXPECT_GE(m.max_error, m.rmse);
    EXPECT_EQ(m.raw_half_bytes, small_slf().raw_float_bytes() / 2);
    const std::uint64_t zip = zip_half_exr_bytes(small_slf());
    EXPECT_GT(zip, 0u);
    EXPECT_LT(zip, m.raw_half_bytes);
}

TEST(RdStudy, TableJsonAndPlot) {
    RdOptions o;
    o.local_pca_clusters = {2, 8};
    o.local_pca_components = {1, 3};
    o.pca_components = {1, 2, 4, 8};
    o.vq_clusters = {4, 16, 2000};  // 2000 > valid texels: skipped
    o.max_iterations = 4;
    RdStudy s = run_rd_study(small_slf(), o);
    EXPECT_EQ(s.points.size(), 4u + 4u + 2u);
    ASSERT_EQ(s.skipped.size(), 1u);
    const std::string md = rd_markdown(s);
    EXPECT_NE(md.find("| local-pca | 8 | 3 |"), std::string::npos) << md;
    nlohmann::json j = rd_json(s);
    EXPECT_EQ(j["points"].size(), 10u);
    Image8 plot = rd_plot(s);
    EXPECT_GT(plot.width(), 100);
    // Interpolation at a measured PCA point returns it.
    for (const auto& p : s.points)
        if (p.method == CompressionMethod::Pca) {
            auto e = error_at_bytes(s, CompressionMethod::Pca, p.payload_bytes);
            ASSERT_TRUE(e.has_value());
            EXPECT_NEAR(*e, p.relative_rms, 1e-12);
        }
}

}  // namespace
}  // namespace slf
