#include "exr_fixtures.h"
#include "slf/core/error.h"
#include "slf/core/memory_limit.h"
#include "slf/dist/shared_read.h"
#include "slf/slf/exr_io.h"
#include "test_util.h"

#include <Imath/half.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstring>
#include <fstream>

namespace slf {
namespace {

namespace fs = std::filesystem;

// HALF keeps 11 significant bits: relative error <= 2^-11.
constexpr float kHalfRelativeError = 1.0f / 2048;

SurfaceLightField sample_slf(const DirectionSet& set, int w = 7, int h = 5) {
    SurfaceLightField slf(w, h, set);
    for (size_t t = 0; t < slf.texel_count(); ++t)
        for (size_t d = 0; d < slf.direction_count(); ++d)
            slf.set_radiance(t, d, Vec3f(0.01f * t + d, std::sin(float(t * d)) + 1.5f, 1e-3f * d));
    slf.set_valid(2, false);
    for (size_t d = 0; d < slf.direction_count(); ++d) slf.set_radiance(2, d, Vec3f::Zero());
    return slf;
}

using test::error_of;

TEST(ExrIo, FloatRoundTripIsExact) {
    auto dir = test::scratch_dir();
    for (const char* spec : {"parabolic:4", "ubo81"}) {
        SurfaceLightField slf = sample_slf(DirectionSet::parse(spec));
        SlfWriteOptions o;
        o.pixel_type = ExrPixelType::Float;
        write_slf_exr(dir / "f.exr", slf, o);
        SurfaceLightField back = read_slf_exr(dir / "f.exr");
        EXPECT_EQ(back.directions().name(), spec);
        EXPECT_EQ(back.mask(), slf.mask());
        ASSERT_EQ(back.value_count(), slf.value_count());
        for (size_t i = 0; i < slf.value_count(); ++i) ASSERT_EQ(back.data()[i], slf.data()[i]);
        SlfFileInfo info = read_slf_exr_info(dir / "f.exr");
        EXPECT_EQ(info.pixel_type, ExrPixelType::Float);
        EXPECT_EQ(info.width, 7);
        EXPECT_EQ(info.height, 5);
        EXPECT_EQ(info.compression, "zip");
    }
    EXPECT_TRUE(test::temporaries(dir).empty());
}

// SlfReadOptions::first_row / last_row (the shares of read_slf_exr_shared under mpirun): the
// rows asked for have the bits of a whole read, the others are zero, the mask is whole. 70 rows
// of 7 texels decode in two bands of 64 rows (exr_io.cpp), so ranges cross a band boundary.
TEST(ExrIo, ARowRangeDecodesOnlyThoseRowsAndTheWholeMask) {
    auto dir = test::scratch_dir();
    const SurfaceLightField slf = sample_slf(DirectionSet::parabolic(4), 7, 70);
    for (auto c : {ExrCompression::Zip, ExrCompression::Piz}) {
        SlfWriteOptions o;
        o.compression = c;
        write_slf_exr(dir / "rows.exr", slf, o);
        const SurfaceLightField whole = read_slf_exr(dir / "rows.exr");
        const std::size_t row_values = 7 * whole.texel_stride();
        for (auto [first, last] : {std::pair{0, 70}, {3, 41}, {60, 70}, {64, 65}, {69, 200}, {50, 20}, {-5, 2}, {0, 0}}) {
            SlfReadOptions ro;
            ro.first_row = first, ro.last_row = last;
            const SurfaceLightField part = read_slf_exr(dir / "rows.exr", ro);
            EXPECT_EQ(part.mask(), whole.mask());
            const int y0 = std::clamp(first, 0, 70), y1 = std::clamp(last, y0, 70);
            std::size_t wrong = 0;
            for (int y = 0; y < 70; ++y)
                for (std::size_t i = 0; i < row_values; ++i) {
                    const float got = part.data()[y * row_values + i];
                    wrong += y >= y0 && y < y1 ? got != whole.data()[y * row_values + i] : got != 0.0f;
                }
            EXPECT_EQ(wrong, 0u) << "rows " << first << " to " << last;
        }
        // One process: the shared read is the whole read.
        const SurfaceLightField shared = read_slf_exr_shared(dir / "rows.exr");
        EXPECT_EQ(std::memcmp(shared.data(), whole.data(), whole.value_count() * sizeof(float)), 0);
        EXPECT_EQ(shared.mask(), whole.mask());
    }
}

TEST(ExrIo, ABandHoldsOnlyItsRowsWithTheWholeMask) {
    auto dir = test::scratch_dir();
    SurfaceLightField slf = sample_slf(DirectionSet::parabolic(4), 7, 70);
    for (std::size_t t = 0; t < slf.texel_count(); t += 5) slf.set_valid(t, false);
    write_slf_exr(dir / "band.exr", slf);
    const SurfaceLightField whole = read_slf_exr(dir / "band.exr");
    const std::size_t row_values = 7 * whole.texel_stride();
    for (auto [first, last] : {std::pair{0, 70}, {3, 41}, {64, 65}, {69, 200}, {-5, 2}, {50, 20}, {0, 0}}) {
        const SlfBand band = read_slf_exr_band(dir / "band.exr", first, last);
        const int y0 = std::clamp(first, 0, 70), y1 = std::clamp(last, y0, 70);
        EXPECT_EQ(band.first_row, y0);
        EXPECT_EQ(band.info.width, 7);
        EXPECT_EQ(band.info.height, 70);
        EXPECT_EQ(band.info.directions, whole.directions());
        ASSERT_EQ(band.atlas_mask.size(), whole.texel_count());
        for (std::size_t t = 0; t < whole.texel_count(); ++t) ASSERT_EQ(band.atlas_mask[t], whole.mask()[t]) << t;
        if (y1 == y0) {
            EXPECT_EQ(band.slf.texel_count(), 0u) << "rows " << first << " to " << last;
            continue;
        }
        ASSERT_EQ(band.slf.width(), 7);
        ASSERT_EQ(band.slf.height(), y1 - y0);
        EXPECT_EQ(std::memcmp(band.slf.data(), whole.data() + static_cast<std::size_t>(y0) * row_values,
                              static_cast<std::size_t>(y1 - y0) * row_values * sizeof(float)),
                  0)
            << "rows " << first << " to " << last;
        for (std::size_t t = 0; t < band.slf.texel_count(); ++t)
            ASSERT_EQ(band.slf.valid(t), whole.valid(static_cast<std::size_t>(y0) * 7 + t));
        EXPECT_EQ(band.slf.provenance().kind, whole.provenance().kind);
    }
}

TEST(ExrIo, HalfRoundTripWithinHalfPrecision) {
    auto dir = test::scratch_dir();
    SurfaceLightField slf = sample_slf(DirectionSet::parabolic(8));
    for (auto c : {ExrCompression::Zip, ExrCompression::Piz, ExrCompression::None}) {
        SlfWriteOptions o;
        o.compression = c;
        write_slf_exr(dir / "h.exr", slf, o);
        SurfaceLightField back = read_slf_exr(dir / "h.exr");
        for (size_t i = 0; i < slf.value_count(); ++i) {
            ASSERT_NEAR(back.data()[i], slf.data()[i], kHalfRelativeError * std::abs(slf.data()[i]) + 1e-7f);
            ASSERT_EQ(back.data()[i], float(Imath::half(slf.data()[i])));  // exactly the HALF rounding
        }
    }
}

TEST(ExrIo, ExplicitDirectionsKeepTheirSolidAnglesAndOrder) {
    auto dir = test::scratch_dir();
    std::vector<Vec3f> dirs = {Vec3f(0, 0, 1), Vec3f(0.6f, 0, 0.8f), Vec3f(0, -0.6f, 0.8f)};
    SurfaceLightField slf = sample_slf(DirectionSet::from_directions(dirs));
    write_slf_exr(dir / "e.exr", slf);
    SurfaceLightField back = read_slf_exr(dir / "e.exr");
    EXPECT_EQ(back.directions().kind(), DirectionSetKind::Explicit);
    EXPECT_TRUE(back.directions() == slf.directions());
}

TEST(ExrIo, HalfOverflowIsRefusedAndLeavesNoFile) {
    auto dir = test::scratch_dir();
    SurfaceLightField slf = sample_slf(DirectionSet::parabolic(2));
    slf.set_radiance(0, 0, Vec3f(1e6f, 0, 0));
    std::string e = error_of([&] { write_slf_exr(dir / "o.exr", slf); });
    EXPECT_NE(e.find("HALF"), std::string::npos) << e;
    EXPECT_FALSE(fs::exists(dir / "o.exr"));
    EXPECT_TRUE(test::temporaries(dir).empty());
}

TEST(ExrIo, NonFiniteValuesAreReportedWithTheirCount) {
    auto dir = test::scratch_dir();
    SurfaceLightField slf = sample_slf(DirectionSet::parabolic(2));
    slf.set_radiance(4, 1, Vec3f(NAN, INFINITY, 1));
    slf.set_radiance(6, 3, Vec3f(NAN, 0, 1));
    SlfWriteOptions o;
    o.pixel_type = ExrPixelType::Float;
    write_slf_exr(dir / "n.exr", slf, o);
    std::string e = error_of([&] { read_slf_exr(dir / "n.exr"); });
    EXPECT_NE(e.find("3 NaN/Inf values"), std::string::npos) << e;
    EXPECT_NE(e.find("n.exr"), std::string::npos) << e;
    SlfReadOptions allow;
    allow.allow_non_finite = true;
    EXPECT_EQ(compute_stats(read_slf_exr(dir / "n.exr", allow)).non_finite, 3u);
}

TEST(ExrIo, MissingTruncatedAndGarbageFiles) {
    auto dir = test::scratch_dir();
    EXPECT_NE(error_of([&] { read_slf_exr(dir / "none.exr"); }).find("no such file"), std::string::npos);
    EXPECT_NE(error_of([&] { read_slf_exr(dir); }).find("a directory"), std::string::npos);
    std::ofstream(dir / "garbage.exr") << "this is not an EXR file at all";
    EXPECT_NE(error_of([&] { read_slf_exr(dir / "garbage.exr"); }).find("garbage.exr: expected a readable OpenEXR file"),
              std::string::npos);
    // Truncated: every prefix length class (header only, part of the offsets, part of the data).
    SurfaceLightField slf = sample_slf(DirectionSet::parabolic(4), 64, 64);
    write_slf_exr(dir / "full.exr", slf);
    auto size = fs::file_size(dir / "full.exr");
    std::ifstream in(dir / "full.exr", std::ios::binary);
    std::string bytes((std::istreambuf_iterator<char>(in)), {});
    for (double frac : {0.02, 0.1, 0.5, 0.9, 0.999}) {
        fs::path cut = dir / "cut.exr";
        std::ofstream(cut, std::ios::binary).write(bytes.data(), std::streamsize(size * frac));
        std::string e = error_of([&] { read_slf_exr(cut); });
        EXPECT_NE(e.find("cut.exr"), std::string::npos) << frac << ": " << e;
    }
}

TEST(ExrIo, PlainImagesAndWrongStructureAreRefused) {
    auto dir = test::scratch_dir();
    test::write_plain_exr(dir / "plain.exr", 4, 4, {"R", "G", "B"});
    EXPECT_NE(error_of([&] { read_slf_exr(dir / "plain.exr"); }).find("expected a raw SLF"), std::string::npos);

    auto write_parts = [&](const fs::path& path, int declared, int views, bool wrong_channels, bool wrong_window) {
        const Imath::Box2i win(Imath::V2i(0, 0), Imath::V2i(3, 3));
        std::vector<Imf::Header> headers;
        Imf::Header mask(win, win);
        mask.setName("mask");
        mask.setType(Imf::SCANLINEIMAGE);
        mask.channels().insert("valid", Imf::Channel(Imf::UINT));
        mask.insert("slf:format", Imf::StringAttribute("slf-raw"));
        mask.insert("slf:version", Imf::IntAttribute(1));
        mask.insert("slf:directionSet", Imf::StringAttribute("uniform:" + std::to_string(declared)));
        mask.insert("slf:directionCount", Imf::IntAttribute(declared));
        mask.insert("slf:atlasSize", Imf::V2iAttribute(Imath::V2i(4, 4)));
        headers.push_back(mask);
        DirectionSet set = DirectionSet::uniform(declared);
        for (int d = 0; d < views; ++d) {
            const Imath::Box2i vwin = wrong_window && d == 0 ? Imath::Box2i(Imath::V2i(0, 0), Imath::V2i(2, 3)) : win;
            Imf::Header v(win, vwin);  // (display window, data window)
            v.setName(fmt::format("view_{:03d}", d));
            v.setType(Imf::SCANLINEIMAGE);
            for (const char* c : {"R", "G", wrong_channels ? "Z" : "B"}) v.channels().insert(c, Imf::Channel(Imf::HALF));
            const Vec3f& dd = set.direction(size_t(d));
            v.insert("slf:direction", Imf::V3fAttribute(Imath::V3f(dd.x(), dd.y(), dd.z())));
            v.insert("slf:directionIndex", Imf::IntAttribute(d));
            v.insert("slf:format", Imf::StringAttribute("slf-raw"));
            v.insert("slf:version", Imf::IntAttribute(1));
            headers.push_back(v);
        }
        Imf::MultiPartOutputFile out(path.c_str(), headers.data(), int(headers.size()));
        std::vector<std::uint32_t> m(16, 1);
        Imf::OutputPart p0(out, 0);
        Imf::FrameBuffer fb;
        fb.insert("valid", Imf::Slice(Imf::UINT, reinterpret_cast<char*>(m.data()), 4, 16));
        p0.setFrameBuffer(fb);
        p0.writePixels(4);
        std::vector<Imath::half> px(16 * 3, Imath::half(1.0f));
        for (int d = 0; d < views; ++d) {
            Imf::OutputPart p(out, d + 1);
            Imf::FrameBuffer f;
            int w = wrong_window && d == 0 ? 3 : 4;
            for (const char* c : {"R", "G", wrong_channels ? "Z" : "B"})
                f.insert(c, Imf::Slice(Imf::HALF, reinterpret_cast<char*>(px.data()), 2, 2 * w));
            p.setFrameBuffer(f);
            p.writePixels(4);
        }
    };
    write_parts(dir / "ok.exr", 3, 3, false, false);
    EXPECT_NO_THROW(read_slf_exr(dir / "ok.exr"));
    write_parts(dir / "parts.exr", 3, 2, false, false);
    EXPECT_NE(error_of([&] { read_slf_exr(dir / "parts.exr"); }).find("expected 4 parts (mask + 3 views), found 3 parts"),
              std::string::npos);
    write_parts(dir / "channels.exr", 3, 3, true, false);
    EXPECT_NE(error_of([&] { read_slf_exr(dir / "channels.exr"); }).find("found no channel B"), std::string::npos);
    write_parts(dir / "window.exr", 3, 3, false, true);
    EXPECT_NE(error_of([&] { read_slf_exr(dir / "window.exr"); }).find("with the data window of the mask"), std::string::npos);
}

TEST(ExrIo, RgbaImagesRoundTrip) {
    auto dir = test::scratch_dir();
    RgbaImage img;
    img.width = 3, img.height = 2, img.has_alpha = true;
    for (int i = 0; i < 24; ++i) img.rgba.push_back(0.125f * i);
    write_rgba_exr(dir / "i.exr", img, ExrPixelType::Float);
    RgbaImage back = read_rgba_exr(dir / "i.exr");
    EXPECT_TRUE(back.has_alpha);
    EXPECT_EQ(back.rgba, img.rgba);
    test::write_plain_exr(dir / "grey.exr", 2, 2, {"Y"}, 0.25f);
    RgbaImage grey = read_rgba_exr(dir / "grey.exr");
    EXPECT_FALSE(grey.has_alpha);
    EXPECT_EQ(grey.rgba[0], 0.25f);
    EXPECT_EQ(grey.rgba[2], 0.25f);
    EXPECT_EQ(grey.rgba[3], 1.0f);
    test::write_plain_exr(dir / "depth.exr", 2, 2, {"Z"});
    EXPECT_NE(error_of([&] { read_rgba_exr(dir / "depth.exr"); }).find("expected channels R, G, B (or Y), found channels Z"),
              std::string::npos);
}

}  // namespace
}  // namespace slf

namespace slf {
namespace {

std::string file_bytes(const std::filesystem::path& p) {
    std::ifstream in(p, std::ios::binary);
    return std::string((std::istreambuf_iterator<char>(in)), {});
}

// The 4 bytes after "name\0type\0" (the declared size) or after it (the value) set to `value`.
void set_int_after(std::string& bytes, const std::string& name, const std::string& type, std::size_t offset, std::int32_t value) {
    const std::string key = name + std::string(1, '\0') + type + std::string(1, '\0');
    const std::size_t at = bytes.find(key);
    ASSERT_NE(at, std::string::npos) << name;
    std::memcpy(bytes.data() + at + key.size() + offset, &value, 4);
}

// A header attribute declaring far more bytes than the file has is refused by the bounded
// header scan before OpenEXR sizes a buffer from it (unchecked, it costs seconds and GBs).
TEST(ExrIo, AttributeSizeBombsAreRefusedBeforeOpenExrReadsThem) {
    auto dir = test::scratch_dir();
    write_slf_exr(dir / "s.exr", sample_slf(DirectionSet::parabolic(2)));
    for (const char* attr : {"slf:directionSet", "slf:format"}) {
        std::string bytes = file_bytes(dir / "s.exr");
        set_int_after(bytes, attr, "string", 0, 0x7ffffff0);
        std::ofstream(dir / "bomb.exr", std::ios::binary) << bytes;
        const auto t0 = std::chrono::steady_clock::now();
        const std::string e = error_of([&] { read_slf_exr_info(dir / "bomb.exr"); });
        EXPECT_NE(e.find(fmt::format("attribute '{}' (string) lies within the file", attr)), std::string::npos) << e;
        EXPECT_NE(e.find("past the end"), std::string::npos) << e;
        EXPECT_LT(std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count(), 1.0);
    }
    // An idmanifest attribute, which OpenEXR 3.1.5 reads 4 bytes past its declared size (the
    // header then desynchronises: fuzz_slf_exr's 825 MB string from 275 bytes,
    // tests/data/fuzz/slf_exr/idmanifest-*): refused by name, at once.
    {
        std::string bytes = file_bytes(dir / "s.exr");
        // Rename the first string attribute's type to idmanifest: "slf:format\0string\0" has the
        // room for "idmanifest\0" if the name shrinks by 4 ("slf:format" -> "slf:fo").
        const std::string from = std::string("slf:format") + '\0' + "string" + '\0';
        const std::string to = std::string("slf:fo") + '\0' + "idmanifest" + '\0';
        ASSERT_EQ(from.size(), to.size());
        const std::size_t at = bytes.find(from);
        ASSERT_NE(at, std::string::npos);
        bytes.replace(at, from.size(), to);
        std::ofstream(dir / "idmanifest.exr", std::ios::binary) << bytes;
        const auto t0 = std::chrono::steady_clock::now();
        const std::string e = error_of([&] { read_slf_exr(dir / "idmanifest.exr"); });
        EXPECT_NE(e.find("without an 'idmanifest' attribute"), std::string::npos) << e;
        EXPECT_NE(e.find("attribute 'slf:fo' of type idmanifest"), std::string::npos) << e;
        EXPECT_LT(std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count(), 1.0);
    }
    // The same guard in front of the RGBA image reader (environment maps, view images).
    RgbaImage img;
    img.width = 2, img.height = 2;
    img.rgba.assign(16, 1.0f);
    write_rgba_exr(dir / "i.exr", img, ExrPixelType::Half);
    std::string bytes = file_bytes(dir / "i.exr");
    set_int_after(bytes, "channels", "chlist", 0, 0x40000000);
    std::ofstream(dir / "bomb-image.exr", std::ios::binary) << bytes;
    EXPECT_NE(error_of([&] { read_rgba_exr(dir / "bomb-image.exr"); }).find("attribute 'channels' (chlist)"), std::string::npos);
}

// Sizes from a header are bounded by what the file can hold (an 8000^2-texel
// SLF in a few KB is refused before anything is allocated) and by --max-memory.
TEST(ExrIo, AllocationsAreBoundedByTheFileAndTheMemoryLimit) {
    auto dir = test::scratch_dir();
    write_slf_exr(dir / "s.exr", sample_slf(DirectionSet::parabolic(2), 16, 16));
    std::string bytes = file_bytes(dir / "s.exr");
    const std::string key = std::string("dataWindow") + '\0' + "box2i" + '\0';
    for (std::size_t at = bytes.find(key); at != std::string::npos; at = bytes.find(key, at + 1)) {
        const std::int32_t box[4] = {0, 0, 7999, 7999};
        std::memcpy(bytes.data() + at + key.size() + 4, box, 16);
    }
    std::ofstream(dir / "huge.exr", std::ios::binary) << bytes;
    EXPECT_NE(error_of([&] { read_slf_exr(dir / "huge.exr"); }).find("chunk offset tables fit in it"), std::string::npos);
    // A window the offset tables allow but the pixels do not: 16 rows of 1 million texels,
    // 4 views, in a few KB of ZIP data (at most 1100:1).
    bytes = file_bytes(dir / "s.exr");
    for (std::size_t at = bytes.find(key); at != std::string::npos; at = bytes.find(key, at + 1)) {
        const std::int32_t box[4] = {0, 0, 999999, 15};
        std::memcpy(bytes.data() + at + key.size() + 4, box, 16);
    }
    std::ofstream(dir / "wide.exr", std::ios::binary) << bytes;
    EXPECT_NE(error_of([&] { read_slf_exr(dir / "wide.exr"); }).find("whose pixels its"), std::string::npos);

    EXPECT_NO_THROW(read_slf_exr(dir / "s.exr"));
    set_memory_limit_bytes(16 * 16 * 4 * 3 * sizeof(float) - 1);
    const std::string e = error_of([&] { read_slf_exr(dir / "s.exr"); });
    set_memory_limit_bytes(0);
    EXPECT_NE(e.find("within the memory limit"), std::string::npos) << e;
    EXPECT_NO_THROW(read_slf_exr(dir / "s.exr"));
    EXPECT_GT(memory_limit_bytes(), 0u);
    EXPECT_LE(memory_limit_bytes(), available_memory_bytes());
    EXPECT_EQ(parse_memory_size("2G", "m"), std::uint64_t(2) << 30);
    EXPECT_EQ(parse_memory_size("512M", "m"), std::uint64_t(512) << 20);
    EXPECT_EQ(parse_memory_size("1000", "m"), 1000u);
    EXPECT_NE(error_of([] { parse_memory_size("2X", "--max-memory"); }).find("--max-memory: expected a memory size"), std::string::npos);
}

// Headers that contradict themselves are refused, not read.
TEST(ExrIo, InconsistentManifestsAreRefused) {
    auto dir = test::scratch_dir();
    write_slf_exr(dir / "s.exr", sample_slf(DirectionSet::parabolic(2), 8, 8));
    const std::string good = file_bytes(dir / "s.exr");
    auto refused = [&](std::string bytes, const std::string& expected) {
        std::ofstream(dir / "bad.exr", std::ios::binary) << bytes;
        const std::string e = error_of([&] { read_slf_exr_info(dir / "bad.exr"); });
        EXPECT_NE(e.find(expected), std::string::npos) << e;
    };
    std::string b = good;
    set_int_after(b, "slf:atlasSize", "v2i", 4, 9);
    refused(b, "slf:atlasSize equal to the data window (8 x 8), found 9 x 8");
    b = good;
    set_int_after(b, "slf:directionIndex", "int", 4, 2);
    refused(b, "slf:directionIndex = 0 in part view_000, found 2");
    b = good;
    b.replace(b.find("parabolic:2"), 11, "explicit:99");
    refused(b, "slf:directionSet = \"explicit:4\" (4 view parts), found \"explicit:99\"");
    b = good;
    const std::size_t second = b.find("slf:format", b.find("slf:format") + 1);
    b.replace(second, 10, "slf:formaX");
    refused(b, "slf:format = \"slf-raw\" in part view_000, found no such attribute");
    // Explicit sets: duplicates are refused.
    std::vector<Vec3f> dirs = {Vec3f(0, 0, 1), Vec3f(0.6f, 0, 0.8f), Vec3f(0.6f, 0, 0.8f)};
    EXPECT_NE(error_of([&] { check_distinct_directions(dirs, "list"); }).find("directions 1 and 2"), std::string::npos);
    dirs[2] = Vec3f(0, 0.6f, 0.8f);
    EXPECT_NO_THROW(check_distinct_directions(dirs, "list"));
}

}  // namespace
}  // namespace slf
