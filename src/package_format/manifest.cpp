// The scene package manifest (slf/package_format/manifest.h): reading, checking and writing it.
// A module of its own so that readers of packages -- the viewers and the OpenSceneGraph kit
// (src/osg) -- need neither the precompute job nor its bake (Embree) and MPI.
#include "slf/package_format/manifest.h"

#include "slf/core/atomic_file.h"
#include "slf/core/error.h"
#include "slf/core/files.h"
#include "slf/slf/exr_io.h"

#include <nlohmann/json.hpp>

#include <cerrno>
#include <cmath>
#include <cstring>
#include <fstream>
#include <limits>
#include <set>
#include <sstream>

namespace slf {

namespace fs = std::filesystem;
using nlohmann::json;

namespace {

Vec3f json_vec(const json& j, const std::string& where) {
    if (!j.is_array() || j.size() != 3) throw Error(where, "an array of 3 numbers", j.dump());
    Vec3f v;
    for (int i = 0; i < 3; ++i) {
        if (!j[static_cast<size_t>(i)].is_number()) throw Error(where, "an array of 3 numbers", j.dump());
        // In double first: a double outside float's range converted to float is undefined.
        const double d = j[static_cast<size_t>(i)].get<double>();
        if (!(std::abs(d) <= std::numeric_limits<float>::max())) throw Error(where, "finite numbers within float range", j.dump());
        v[i] = static_cast<float>(d);
    }
    return v;
}

// j[key] as a float within float's range, `fallback` when absent; anything else is an error.
float json_float(const json& j, const char* key, float fallback, const std::string& where) {
    if (!j.contains(key)) return fallback;
    const json& v = j[key];
    if (!v.is_number() || !(std::abs(v.get<double>()) <= std::numeric_limits<float>::max()))
        throw Error(where + "/" + key, "a finite number", v.dump());
    return static_cast<float>(v.get<double>());
}

// j[key] as an int in [lo, hi], `fallback` when absent.
int json_int(const json& j, const char* key, int fallback, int lo, int hi, const std::string& where) {
    if (!j.contains(key)) return fallback;
    const json& v = j[key];
    if (!v.is_number_integer() || v.get<long long>() < lo || v.get<long long>() > hi)
        throw Error(where + "/" + key, fmt::format("an integer in [{}, {}]", lo, hi), v.dump());
    return static_cast<int>(v.get<long long>());
}

// j[key] as a string, `fallback` when absent.
std::string json_string(const json& j, const char* key, const std::string& fallback, const std::string& where) {
    if (!j.contains(key)) return fallback;
    if (!j[key].is_string()) throw Error(where + "/" + key, "a string", j[key].dump());
    return j[key].get<std::string>();
}

json vec_json(const Vec3f& v) { return {v.x(), v.y(), v.z()}; }

json material_json(const SurfaceMaterial& m) {
    return {{"diffuse", vec_json(m.diffuse)},
            {"mirror", m.mirror},
            {"specular", m.specular},
            {"roughness", m.roughness},
            {"emission", vec_json(m.emission)}};
}

}  // namespace

std::size_t PackageManifest::object_index(const std::string& name) const {
    for (std::size_t i = 0; i < objects.size(); ++i)
        if (objects[i].name == name) return i;
    std::string names;
    for (const auto& o : objects) names += (names.empty() ? "" : ", ") + o.name;
    throw Error(folder.string(), fmt::format("an object named one of: {}", names), "'" + name + "'");
}

bool is_scene_package(const fs::path& path) {
    std::error_code ec;
    return fs::is_directory(path, ec) && fs::is_regular_file(path / kManifestName, ec);
}

PackageManifest read_package(const fs::path& folder) {
    const fs::path file = folder / kManifestName;
    if (!is_scene_package(folder)) throw Error(folder.string(), "a scene package (a folder with scene.json)", "none");
    json root;
    try {
        root = json::parse(read_text_file(file));
    } catch (const json::exception& e) {
        throw Error(file.string(), "a valid scene package manifest", e.what());
    }
    auto at = [&](const std::string& ptr) { return file.string() + ": " + ptr; };
    auto str = [&](const json& j, const char* key, const std::string& ptr) {
        if (!j.is_object() || !j.contains(key) || !j[key].is_string()) throw Error(at(ptr), fmt::format("a string '{}'", key), "none");
        return j[key].get<std::string>();
    };
    auto file_in = [&](const json& j, const char* key, const std::string& ptr) {
        fs::path p = folder / str(j, key, ptr);
        std::error_code ec;
        if (!fs::is_regular_file(p, ec)) throw Error(at(ptr + "/" + key), "an existing file", "no such file '" + p.string() + "'");
        return p;
    };
    if (!root.is_object() || !root.contains("format") || root["format"] != "slfscene")
        throw Error(file.string(), "a manifest with \"format\": \"slfscene\"", "another JSON file");
    if (!root.contains("version") || !root["version"].is_number_integer() || root["version"].get<int>() != kPackageVersion)
        throw Error(at("/version"), fmt::format("version {}", kPackageVersion),
                    root.contains("version") ? root["version"].dump() : "none");
    PackageManifest m;
    m.folder = fs::absolute(folder);
    m.source = json_string(root, "source", "", at(""));
    m.quality = json_string(root, "quality", "", at(""));
    if (!root.contains("objects") || !root["objects"].is_array() || root["objects"].empty())
        throw Error(at("/objects"), "a non-empty array of objects", "none");
    std::set<std::string> names;
    for (size_t i = 0; i < root["objects"].size(); ++i) {
        const json& j = root["objects"][i];
        const std::string ptr = "/objects/" + std::to_string(i);
        PackageObject o;
        o.name = str(j, "name", ptr);
        if (!names.insert(o.name).second) throw Error(at(ptr + "/name"), "a unique object name", "'" + o.name + "'");
        o.mesh = file_in(j, "mesh", ptr);
        o.slfc = file_in(j, "slfc", ptr);
        if (j.contains("incoming")) o.incoming = file_in(j, "incoming", ptr);
        if (j.contains("btf")) o.btf = str(j, "btf", ptr);
        o.uv_scale = json_float(j, "uv_scale", o.uv_scale, at(ptr));
        o.atlas_size = json_int(j, "atlas_size", 0, 0, kMaxAtlasSide, at(ptr));
        if (j.contains("slfc_bytes") && j["slfc_bytes"].is_number_unsigned()) o.slfc_bytes = j["slfc_bytes"].get<std::uint64_t>();
        if (j.contains("albedo_detail")) {
            const json& a = j["albedo_detail"];
            const std::string aptr = ptr + "/albedo_detail";
            if (!a.is_object()) throw Error(at(aptr), "an object", a.dump());
            o.albedo_detail = file_in(a, "image", aptr);
            o.albedo_side = json_int(a, "side", 0, 1, 1 << 16, at(aptr));
            if (a.contains("gpu_bytes") && a["gpu_bytes"].is_number_unsigned()) o.albedo_gpu_bytes = a["gpu_bytes"].get<std::uint64_t>();
            if (a.contains("diffuse_share")) o.diffuse_share = file_in(a, "diffuse_share", aptr);
        }
        if (j.contains("material") && j["material"].is_object()) {
            const json& mj = j["material"];
            if (mj.contains("diffuse")) o.material.diffuse = json_vec(mj["diffuse"], at(ptr + "/material/diffuse"));
            if (mj.contains("emission")) o.material.emission = json_vec(mj["emission"], at(ptr + "/material/emission"));
            o.material.mirror = json_float(mj, "mirror", 0.0f, at(ptr + "/material"));
            o.material.specular = json_float(mj, "specular", 0.0f, at(ptr + "/material"));
            o.material.roughness = json_float(mj, "roughness", 0.3f, at(ptr + "/material"));
        }
        // A mirror entry's mean reflected radiance, checked with the material's mirror fraction.
        auto mirror_mean = [&](const json& pm, const std::string& mptr, const char* kind) {
            const Vec3f mean = json_vec(pm["mean_reflected"], at(mptr + "/mean_reflected"));
            if (!(mean.minCoeff() >= 0)) throw Error(at(mptr + "/mean_reflected"), "radiance >= 0", pm["mean_reflected"].dump());
            if (!(o.material.mirror > 0 && o.material.mirror <= 1))
                throw Error(at(ptr + "/material/mirror"), fmt::format("a mirror fraction in (0, 1] for {}", kind),
                            std::to_string(o.material.mirror));
            return mean;
        };
        if (j.contains("planar_mirror")) {
            const json& pm = j["planar_mirror"];
            const std::string mptr = ptr + "/planar_mirror";
            if (!pm.is_object() || !pm.contains("plane") || !pm.contains("mean_reflected"))
                throw Error(at(mptr), "an object with 'plane' and 'mean_reflected'", pm.dump());
            const json& pl = pm["plane"];
            const std::string what = "[nx, ny, nz, d]: 4 finite numbers, (nx, ny, nz) of unit length";
            if (!pl.is_array() || pl.size() != 4) throw Error(at(mptr + "/plane"), what, pl.dump());
            PackageObject::Mirror mirror;
            for (int k = 0; k < 4; ++k) {
                const json& v = pl[static_cast<size_t>(k)];
                const double d = v.is_number() ? v.get<double>() : std::numeric_limits<double>::quiet_NaN();
                if (!(std::abs(d) <= std::numeric_limits<float>::max())) throw Error(at(mptr + "/plane"), what, pl.dump());
                mirror.plane[k] = static_cast<float>(d);
            }
            if (!(std::abs(mirror.plane.head<3>().norm() - 1.0f) <= 1e-3f)) throw Error(at(mptr + "/plane"), what, pl.dump());
            mirror.mean_reflected = mirror_mean(pm, mptr, "a planar mirror");
            o.planar_mirror = mirror;
        }
        if (j.contains("mirror_probe")) {
            const json& pm = j["mirror_probe"];
            const std::string mptr = ptr + "/mirror_probe";
            if (!pm.is_object() || !pm.contains("centre") || !pm.contains("mean_reflected"))
                throw Error(at(mptr), "an object with 'centre' and 'mean_reflected'", pm.dump());
            if (o.planar_mirror) throw Error(at(mptr), "either a planar mirror or a mirror probe", "both");
            PackageObject::Probe probe;
            probe.centre = json_vec(pm["centre"], at(mptr + "/centre"));
            probe.mean_reflected = mirror_mean(pm, mptr, "a mirror probe");
            o.mirror_probe = probe;
        }
        m.objects.push_back(std::move(o));
    }
    if (root.contains("surfaces") && root["surfaces"].is_array())
        for (size_t i = 0; i < root["surfaces"].size(); ++i) {
            const json& j = root["surfaces"][i];
            const std::string ptr = "/surfaces/" + std::to_string(i);
            PackageSurface s;
            s.name = str(j, "name", ptr);
            s.mesh = file_in(j, "mesh", ptr);
            if (j.contains("emission")) s.emission = json_vec(j["emission"], at(ptr + "/emission"));
            m.surfaces.push_back(std::move(s));
        }
    if (root.contains("lights") && root["lights"].is_array())
        for (size_t i = 0; i < root["lights"].size(); ++i) {
            const json& j = root["lights"][i];
            const std::string ptr = "/lights/" + std::to_string(i);
            QuadLight l;
            l.name = str(j, "name", ptr);
            for (const char* k : {"corner", "edge_u", "edge_v", "radiance"})
                if (!j.contains(k)) throw Error(at(ptr), fmt::format("a key '{}'", k), "none");
            l.corner = json_vec(j["corner"], at(ptr + "/corner"));
            l.edge_u = json_vec(j["edge_u"], at(ptr + "/edge_u"));
            l.edge_v = json_vec(j["edge_v"], at(ptr + "/edge_v"));
            l.radiance = json_vec(j["radiance"], at(ptr + "/radiance"));
            m.lights.push_back(l);
        }
    if (root.contains("cameras") && root["cameras"].is_array())
        for (size_t i = 0; i < root["cameras"].size(); ++i) {
            const json& j = root["cameras"][i];
            const std::string ptr = "/cameras/" + std::to_string(i);
            SceneCamera c;
            c.name = str(j, "name", ptr);
            if (j.contains("position")) c.position = json_vec(j["position"], at(ptr + "/position"));
            if (j.contains("look_at")) c.look_at = json_vec(j["look_at"], at(ptr + "/look_at"));
            if (j.contains("up")) c.up = json_vec(j["up"], at(ptr + "/up"));
            c.fov_deg = json_float(j, "fov_deg", 45.0f, at(ptr));
            if (!(c.fov_deg > 0 && c.fov_deg < 180))
                throw Error(at(ptr + "/fov_deg"), "a field of view in (0, 180)", std::to_string(c.fov_deg));
            c.width = json_int(j, "width", 320, 1, 16384, at(ptr));
            c.height = json_int(j, "height", 240, 1, 16384, at(ptr));
            m.cameras.push_back(c);
        }
    if (root.contains("environment") && root["environment"].is_object()) {
        const json& e = root["environment"];
        if (e.contains("radiance")) m.environment = json_vec(e["radiance"], at("/environment/radiance"));
        if (e.contains("map")) {
            m.environment_map = file_in(e, "map", "/environment");
            m.environment_scale = json_float(e, "scale", 1.0f, at("/environment"));
            m.environment_rotate_deg = json_float(e, "rotate_deg", 0.0f, at("/environment"));
        }
    }
    return m;
}

void write_manifest(const PackageManifest& m) {
    auto rel = [&](const fs::path& p) { return p.empty() ? std::string() : fs::relative(p, m.folder).generic_string(); };
    json objects = json::array(), surfaces = json::array(), lights = json::array(), cameras = json::array();
    for (const auto& o : m.objects) {
        json j = {{"name", o.name},
                  {"mesh", rel(o.mesh)},
                  {"slfc", rel(o.slfc)},
                  {"atlas_size", o.atlas_size},
                  {"material", material_json(o.material)},
                  {"slfc_bytes", o.slfc_bytes}};
        if (!o.btf.empty()) j["btf"] = fs::absolute(o.btf).string(), j["uv_scale"] = o.uv_scale;
        if (!o.incoming.empty()) j["incoming"] = rel(o.incoming);
        if (!o.albedo_detail.empty()) {
            j["albedo_detail"] = {{"image", rel(o.albedo_detail)}, {"side", o.albedo_side}, {"gpu_bytes", o.albedo_gpu_bytes}};
            if (!o.diffuse_share.empty()) j["albedo_detail"]["diffuse_share"] = rel(o.diffuse_share);
        }
        if (o.planar_mirror) {
            const Vec4f& pl = o.planar_mirror->plane;
            j["planar_mirror"] = {{"plane", {pl.x(), pl.y(), pl.z(), pl.w()}},
                                  {"mean_reflected", vec_json(o.planar_mirror->mean_reflected)}};
        }
        if (o.mirror_probe)
            j["mirror_probe"] = {{"centre", vec_json(o.mirror_probe->centre)},
                                 {"mean_reflected", vec_json(o.mirror_probe->mean_reflected)}};
        objects.push_back(j);
    }
    for (const auto& s : m.surfaces) surfaces.push_back({{"name", s.name}, {"mesh", rel(s.mesh)}, {"emission", vec_json(s.emission)}});
    for (const auto& l : m.lights)
        lights.push_back({{"name", l.name},
                          {"corner", vec_json(l.corner)},
                          {"edge_u", vec_json(l.edge_u)},
                          {"edge_v", vec_json(l.edge_v)},
                          {"radiance", vec_json(l.radiance)}});
    for (const auto& c : m.cameras)
        cameras.push_back({{"name", c.name},
                           {"position", vec_json(c.position)},
                           {"look_at", vec_json(c.look_at)},
                           {"up", vec_json(c.up)},
                           {"fov_deg", c.fov_deg},
                           {"width", c.width},
                           {"height", c.height}});
    json root = {{"format", "slfscene"}, {"version", kPackageVersion}, {"source", m.source},
                 {"quality", m.quality}, {"objects", objects},         {"surfaces", surfaces},
                 {"lights", lights},     {"cameras", cameras},         {"environment", {{"radiance", vec_json(m.environment)}}}};
    if (!m.environment_map.empty()) {
        root["environment"]["map"] = rel(m.environment_map), root["environment"]["scale"] = m.environment_scale;
        if (m.environment_rotate_deg != 0) root["environment"]["rotate_deg"] = m.environment_rotate_deg;
    }
    write_file_atomic(m.folder / kManifestName, root.dump(2) + "\n");
}

}  // namespace slf
