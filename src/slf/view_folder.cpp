#include "slf/slf/view_folder.h"

#include "slf/core/atomic_file.h"
#include "slf/core/error.h"
#include "slf/core/parallel.h"
#include "slf/core/progress.h"

#include <nlohmann/json.hpp>

#include <cmath>
#include <fstream>
#include <limits>
#include <sstream>

namespace slf {

namespace fs = std::filesystem;
using nlohmann::json;

namespace {

json read_json(const fs::path& path) {
    std::ifstream in(path);
    if (!in) throw Error(path.string(), "a readable JSON file", "cannot open it");
    try {
        return json::parse(in);
    } catch (const json::exception& e) {
        throw Error(path.string(), "valid JSON", e.what());
    }
}

}  // namespace

SurfaceLightField import_view_folder(const fs::path& dir, const fs::path& manifest_arg) {
    std::error_code ec;
    if (!fs::is_directory(dir, ec)) throw Error(dir.string(), "a folder of per-view images", "no such folder");
    const fs::path manifest = manifest_arg.empty() ? dir / "directions.json" : manifest_arg;
    if (!fs::exists(manifest, ec)) {
        bool empty = fs::is_empty(dir, ec);
        throw Error(manifest.string(), "a directions manifest", empty ? "an empty folder" : "no such file");
    }
    const std::string where = manifest.string();
    json j = read_json(manifest);
    if (!j.is_object() || !j.contains("directions") || !j.contains("files"))
        throw Error(where, "an object with keys \"directions\" and \"files\"", j.is_object() ? "other keys" : j.type_name());
    const json& jd = j["directions"];
    const json& jf = j["files"];
    if (!jd.is_array() || !jf.is_array()) throw Error(where, "\"directions\" and \"files\" as arrays", "other types");
    if (jd.size() != jf.size())
        throw Error(where, fmt::format("one file per direction ({} directions)", jd.size()), fmt::format("{} files", jf.size()));
    if (jd.empty()) throw Error(where, "at least one direction", "an empty list");
    if (jd.size() > kMaxDirections) throw Error(where, fmt::format("at most {} directions", kMaxDirections), std::to_string(jd.size()));
    std::vector<Vec3f> dirs;
    std::vector<fs::path> files;
    for (size_t k = 0; k < jd.size(); ++k) {
        const json& d = jd[k];
        if (!d.is_array() || d.size() != 3 || !d[0].is_number() || !d[1].is_number() || !d[2].is_number())
            throw Error(where, fmt::format("directions[{}] as [x, y, z]", k), d.dump());
        // In double: a double outside float's range is undefined as a float, so such values are
        // refused here; validate_directions() refuses the rest that is not unit.
        const double x = d[0].get<double>(), y = d[1].get<double>(), z = d[2].get<double>();
        constexpr double kFloatMax = std::numeric_limits<float>::max();
        if (!(std::abs(x) <= kFloatMax && std::abs(y) <= kFloatMax && std::abs(z) <= kFloatMax))
            throw Error(where, fmt::format("directions[{}] as numbers within float range", k), d.dump());
        dirs.emplace_back(static_cast<float>(x), static_cast<float>(y), static_cast<float>(z));
        if (!jf[k].is_string()) throw Error(where, fmt::format("files[{}] as a file name", k), jf[k].dump());
        files.push_back(dir / jf[k].get<std::string>());
    }
    validate_directions(dirs, where);
    check_distinct_directions(dirs, where);
    for (const auto& f : files)
        if (!fs::is_regular_file(f, ec)) throw Error(f.string(), fmt::format("an image listed in {}", where), "no such file");

    DirectionSet set = DirectionSet::recognise(dirs);
    RgbaImage first = read_rgba_exr(files[0]);
    SurfaceLightField slf(first.width, first.height, set);
    std::vector<std::uint8_t> valid(slf.texel_count(), 1);
    Progress progress("import", files.size(), "views");
    for (size_t d = 0; d < files.size(); ++d) {
        RgbaImage img = d == 0 ? std::move(first) : read_rgba_exr(files[d]);
        if (img.width != slf.width() || img.height != slf.height())
            throw Error(files[d].string(), fmt::format("{} x {} pixels like {}", slf.width(), slf.height(), files[0].string()),
                        fmt::format("{} x {}", img.width, img.height));
        parallel_for(slf.texel_count(), 16384, [&](size_t b, size_t e) {
            for (size_t t = b; t < e; ++t) {
                const float* p = &img.rgba[t * 4];
                slf.set_radiance(t, d, Vec3f(p[0], p[1], p[2]));
                if (img.has_alpha && !(p[3] > 0.0f)) valid[t] = 0;
            }
        });
        progress.add(1);
    }
    size_t invalid = 0;
    for (size_t t = 0; t < slf.texel_count(); ++t) {
        slf.set_valid(t, valid[t] != 0);
        if (!valid[t]) {
            ++invalid;
            for (size_t d = 0; d < slf.direction_count(); ++d) slf.set_radiance(t, d, Vec3f::Zero());
        }
    }
    check_finite(slf, dir.string());
    progress.finish(
        fmt::format("{} x {} texels, {} valid, directions {}", slf.width(), slf.height(), slf.texel_count() - invalid, set.name()));
    return slf;
}

void export_view_folder(const SurfaceLightField& slf, const fs::path& dir, ExrPixelType pixel_type) {
    std::error_code ec;
    fs::create_directories(dir, ec);
    if (!fs::is_directory(dir, ec)) throw Error(dir.string(), "a writable folder", ec ? ec.message() : "not a folder");
    json manifest;
    manifest["directions"] = json::array();
    manifest["files"] = json::array();
    manifest["solid_angles"] = json::array();
    manifest["direction_set"] = slf.directions().name();
    manifest["atlas_size"] = {slf.width(), slf.height()};
    RgbaImage img;
    img.width = slf.width();
    img.height = slf.height();
    img.has_alpha = true;
    img.rgba.resize(slf.texel_count() * 4);
    Progress progress("export", slf.direction_count(), "views");
    for (size_t d = 0; d < slf.direction_count(); ++d) {
        parallel_for(slf.texel_count(), 16384, [&](size_t b, size_t e) {
            for (size_t t = b; t < e; ++t) {
                Vec3f v = slf.radiance(t, d);
                img.rgba[t * 4 + 0] = v.x(), img.rgba[t * 4 + 1] = v.y(), img.rgba[t * 4 + 2] = v.z();
                img.rgba[t * 4 + 3] = slf.valid(t) ? 1.0f : 0.0f;
            }
        });
        std::string name = fmt::format("view_{:03d}.exr", d);
        write_rgba_exr(dir / name, img, pixel_type);
        const Vec3f& v = slf.directions().direction(d);
        manifest["directions"].push_back({v.x(), v.y(), v.z()});
        manifest["files"].push_back(name);
        manifest["solid_angles"].push_back(slf.directions().solid_angle(d));
        progress.add(1);
    }
    write_file_atomic(dir / "directions.json", manifest.dump(2) + "\n");
    progress.finish(dir.string());
}

}  // namespace slf
