#include "exr_fixtures.h"
#include "slf/core/error.h"
#include "slf/slf/view_folder.h"
#include "test_util.h"

#include <nlohmann/json.hpp>

#include <fstream>

namespace slf {
namespace {

namespace fs = std::filesystem;

using test::error_of;

SurfaceLightField sample(const DirectionSet& set) {
    SurfaceLightField slf(6, 4, set);
    for (size_t t = 0; t < slf.texel_count(); ++t)
        for (size_t d = 0; d < set.size(); ++d) slf.set_radiance(t, d, Vec3f(0.5f * t, float(d), 0.25f));
    slf.set_valid(5, false);
    for (size_t d = 0; d < set.size(); ++d) slf.set_radiance(5, d, Vec3f::Zero());
    return slf;
}

void write_manifest(const fs::path& dir, const nlohmann::json& j) { std::ofstream(dir / "directions.json") << j.dump(); }

TEST(ViewFolder, ExportImportRoundTripIsLossless) {
    auto dir = test::scratch_dir();
    SurfaceLightField slf = sample(DirectionSet::parabolic(4));
    export_view_folder(slf, dir / "views", ExrPixelType::Float);
    EXPECT_TRUE(fs::exists(dir / "views" / "view_015.exr"));
    SurfaceLightField back = import_view_folder(dir / "views");
    EXPECT_EQ(back.directions().name(), "parabolic:4");  // recognised from its directions
    EXPECT_EQ(back.mask(), slf.mask());
    for (size_t i = 0; i < slf.value_count(); ++i) ASSERT_EQ(back.data()[i], slf.data()[i]);
    EXPECT_TRUE(test::temporaries(dir).empty());
}

TEST(ViewFolder, ParabolicCentresInAnotherOrderResampleLosslessly) {
    // A renderer elsewhere wrote the in-disk parabolic texel centres in its own order; importing
    // and resampling to the map reproduces them exactly.
    auto dir = test::scratch_dir();
    DirectionSet p8 = DirectionSet::parabolic(8);
    nlohmann::json j;
    std::vector<size_t> order;
    for (size_t d = 0; d < p8.size(); ++d)
        if (p8.in_domain(d)) order.push_back(d);
    std::reverse(order.begin(), order.end());
    for (size_t k = 0; k < order.size(); ++k) {
        const Vec3f& v = p8.direction(order[k]);
        j["directions"].push_back({v.x(), v.y(), v.z()});
        std::string name = fmt::format("img{}.exr", k);
        j["files"].push_back(name);
        test::write_plain_exr(dir / name, 3, 2, {"R", "G", "B"}, 0.1f * float(order[k]));
    }
    j["renderer"] = "ignored";
    write_manifest(dir, j);
    SurfaceLightField imported = import_view_folder(dir);
    EXPECT_EQ(imported.directions().kind(), DirectionSetKind::Explicit);
    SurfaceLightField mapped = imported.resampled(p8);
    for (size_t d = 0; d < p8.size(); ++d)
        if (p8.in_domain(d)) {
            ASSERT_EQ(mapped.radiance(0, d).x(), 0.1f * float(d)) << d;
        }
}

TEST(ViewFolder, AlphaBecomesTheMaskAndManifestCanBeNamed) {
    auto dir = test::scratch_dir();
    RgbaImage img;
    img.width = 2, img.height = 1, img.has_alpha = true;
    img.rgba = {1, 1, 1, 1, 2, 2, 2, 0};
    write_rgba_exr(dir / "a.exr", img, ExrPixelType::Half);
    nlohmann::json j = {{"directions", {{0, 0, 1}}}, {"files", {"a.exr"}}};
    std::ofstream(dir / "other.json") << j.dump();
    SurfaceLightField slf = import_view_folder(dir, dir / "other.json");
    EXPECT_TRUE(slf.valid(0));
    EXPECT_FALSE(slf.valid(1));
    EXPECT_EQ(slf.radiance(1, 0), Vec3f::Zero());
}

TEST(ViewFolder, BadFoldersAreClearErrors) {
    auto dir = test::scratch_dir();
    fs::create_directories(dir / "empty");
    EXPECT_NE(error_of([&] { import_view_folder(dir / "empty"); }).find("found an empty folder"), std::string::npos);
    EXPECT_NE(error_of([&] { import_view_folder(dir / "nope"); }).find("no such folder"), std::string::npos);

    test::write_plain_exr(dir / "a.exr", 4, 4, {"R", "G", "B"});
    test::write_plain_exr(dir / "b.exr", 4, 3, {"R", "G", "B"});
    test::write_plain_exr(dir / "z.exr", 4, 4, {"Z"});
    struct Case {
        nlohmann::json manifest;
        std::string expected;
    };
    const Case cases[] = {
        {{{"directions", {{0, 0, 1}}}}, "an object with keys \"directions\" and \"files\""},
        {{{"directions", {{0, 0, 1}, {1, 0, 0}}}, {"files", {"a.exr"}}}, "one file per direction (2 directions), found 1 files"},
        {{{"directions", {{0, 0, 2}}}, {"files", {"a.exr"}}}, "unit direction 0"},
        {{{"directions", {{0, 0.6, -0.8}}}, {"files", {"a.exr"}}}, "upper hemisphere"},
        {{{"directions", {{0, 0}}}, {"files", {"a.exr"}}}, "directions[0] as [x, y, z]"},
        {{{"directions", {{0, 0, 1}}}, {"files", {"missing.exr"}}}, "missing.exr: expected an image listed in"},
        {{{"directions", {{0, 0, 1}, {1, 0, 0}}}, {"files", {"a.exr", "b.exr"}}}, "b.exr: expected 4 x 4 pixels"},
        {{{"directions", {{0, 0, 1}}}, {"files", {"z.exr"}}}, "z.exr: expected channels R, G, B (or Y), found channels Z"},
        {{{"directions", nlohmann::json::array()}, {"files", nlohmann::json::array()}}, "at least one direction"},
    };
    for (const auto& c : cases) {
        write_manifest(dir, c.manifest);
        std::string e = error_of([&] { import_view_folder(dir); });
        EXPECT_NE(e.find(c.expected), std::string::npos) << c.manifest.dump() << " -> " << e;
    }
    std::ofstream(dir / "directions.json") << "{ not json";
    EXPECT_NE(error_of([&] { import_view_folder(dir); }).find("expected valid JSON"), std::string::npos);

    // NaN in an image: reported with its count.
    test::write_plain_exr(dir / "nan.exr", 4, 4, {"R", "G", "B"}, NAN);
    write_manifest(dir, {{"directions", {{0, 0, 1}}}, {"files", {"nan.exr"}}});
    EXPECT_NE(error_of([&] { import_view_folder(dir); }).find("48 NaN/Inf values"), std::string::npos);
}

}  // namespace
}  // namespace slf
