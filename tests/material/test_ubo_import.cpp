#include "slf/core/atomic_file.h"
#include "slf/core/error.h"
#include "slf/core/image.h"
#include "slf/directions/frame.h"
#include "slf/material/ubo_import.h"
#include "slf/slf/exr_io.h"

#include "test_util.h"

#include <cmath>

using namespace slf;

namespace {
constexpr float kExactTolerance = 1e-6f;
constexpr float kSrgbTolerance = 1e-3f;

// A small explicit dome: the pole and 6 directions at 30 degrees.
std::vector<Vec3f> small_dome() {
    std::vector<Vec3f> d = {Vec3f(0, 0, 1)};
    for (int i = 0; i < 6; ++i) d.push_back(direction_from_angles(radians(30), radians(60.0f * i)));
    return d;
}

float value_of(std::size_t l, std::size_t v, int x, int y, int c) {
    return 0.01f * static_cast<float>(l) + 0.1f * static_cast<float>(v) + 0.001f * static_cast<float>(x + 3 * y) + 0.0001f * c;
}

void write_folder(const std::filesystem::path& dir, const std::vector<Vec3f>& lights, const std::vector<Vec3f>& views, int w, int h) {
    std::filesystem::create_directories(dir);
    for (std::size_t l = 0; l < lights.size(); ++l)
        for (std::size_t v = 0; v < views.size(); ++v) {
            RgbaImage img;
            img.width = w, img.height = h;
            img.rgba.resize(static_cast<std::size_t>(w) * h * 4);
            for (int y = 0; y < h; ++y)
                for (int x = 0; x < w; ++x)
                    for (int c = 0; c < 4; ++c)
                        img.rgba[(static_cast<std::size_t>(y) * w + x) * 4 + c] = c < 3 ? value_of(l, v, x, y, c) : 1.0f;
            write_rgba_exr(dir / ubo_file_name(lights[l], views[v], ".exr"), img, ExrPixelType::Float);
        }
}
}  // namespace

TEST(UboImport, FileNamesCarryTheAngles) {
    EXPECT_EQ(ubo_file_name(Vec3f(0, 0, 1), direction_from_angles(radians(30), radians(120)), ".exr"), "tl000_pl000_tv030_pv120.exr");
    EXPECT_EQ(ubo_file_name(direction_from_angles(radians(22.5f), radians(45)), Vec3f(0, 0, 1), ".png"), "tl022.5_pl045_tv000_pv000.png");
}

TEST(UboImport, ExplicitDomeFromExrFolder) {
    auto dir = test::scratch_dir() / "material";
    const auto dome = small_dome();
    write_folder(dir, dome, dome, 3, 2);
    // Unrelated files are ignored.
    write_file_atomic(dir / "README.txt", "notes");
    Btf btf = import_ubo_folder(dir);
    ASSERT_EQ(btf.width(), 3);
    ASSERT_EQ(btf.height(), 2);
    ASSERT_EQ(btf.light_count(), 7u);
    ASSERT_EQ(btf.view_count(), 7u);
    EXPECT_EQ(btf.name(), "material");
    // Stored in (theta, phi) order, which is the order the dome was written in.
    for (std::size_t l = 0; l < 7; ++l) {
        EXPECT_LT((btf.lights().direction(l) - dome[l]).norm(), 1e-4f);
        for (std::size_t v = 0; v < 7; ++v)
            for (int y = 0; y < 2; ++y)
                for (int x = 0; x < 3; ++x)
                    ASSERT_NEAR(btf.value(static_cast<std::size_t>(y) * 3 + x, l, v).y(), value_of(l, v, x, y, 1), kExactTolerance);
    }
}

TEST(UboImport, Ubo81FolderOfPngsIsRecognised) {
    auto dir = test::scratch_dir() / "ubo";
    std::filesystem::create_directories(dir);
    const DirectionSet ubo = DirectionSet::ubo81();
    for (std::size_t l = 0; l < ubo.size(); ++l)
        for (std::size_t v = 0; v < ubo.size(); ++v) {
            Image8 img(2, 2, Rgb8{static_cast<std::uint8_t>(l), static_cast<std::uint8_t>(v), 255});
            write_png(dir / ubo_file_name(ubo.direction(l), ubo.direction(v), ".png"), img);
        }
    UboImportOptions options;
    options.scale = 2.0f;
    Btf btf = import_ubo_folder(dir, options);
    EXPECT_EQ(btf.lights().kind(), DirectionSetKind::Ubo81);
    EXPECT_EQ(btf.views().kind(), DirectionSetKind::Ubo81);
    auto srgb = [](float c) { return c <= 0.04045f ? c / 12.92f : std::pow((c + 0.055f) / 1.055f, 2.4f); };
    const Vec3f got = btf.value(3, 40, 77);
    EXPECT_NEAR(got.x(), 2 * srgb(40 / 255.0f), kSrgbTolerance);
    EXPECT_NEAR(got.y(), 2 * srgb(77 / 255.0f), kSrgbTolerance);
    EXPECT_NEAR(got.z(), 2.0f, kSrgbTolerance);
}

TEST(UboImport, MissingImagesAreNamed) {
    auto dir = test::scratch_dir() / "m";
    const auto dome = small_dome();
    write_folder(dir, dome, dome, 2, 2);
    std::filesystem::remove(dir / ubo_file_name(dome[2], dome[5], ".exr"));
    try {
        import_ubo_folder(dir);
        FAIL();
    } catch (const Error& e) {
        const std::string msg = e.what();
        EXPECT_NE(msg.find("1 missing"), std::string::npos) << msg;
        EXPECT_NE(msg.find(ubo_file_name(dome[2], dome[5], ".*")), std::string::npos) << msg;
    }
}

TEST(UboImport, InconsistentSizesAndEmptyFolders) {
    auto dir = test::scratch_dir() / "s";
    const auto dome = small_dome();
    write_folder(dir, dome, dome, 2, 2);
    RgbaImage odd;
    odd.width = 3, odd.height = 2;
    odd.rgba.assign(3 * 2 * 4, 0.5f);
    write_rgba_exr(dir / ubo_file_name(dome[1], dome[1], ".exr"), odd, ExrPixelType::Half);
    try {
        import_ubo_folder(dir);
        FAIL();
    } catch (const Error& e) {
        EXPECT_NE(std::string(e.what()).find("2 x 2 pixels"), std::string::npos) << e.what();
    }
    auto empty = test::scratch_dir() / "empty";
    std::filesystem::create_directories(empty);
    EXPECT_THROW(import_ubo_folder(empty), Error);
    EXPECT_THROW(import_ubo_folder(empty / "nope"), Error);
}
