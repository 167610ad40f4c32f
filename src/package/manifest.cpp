// The scene package manifest (slf/package/manifest.h): reading and checking it. Apart from
// scene_package.cpp (the precompute job, which writes it) so that readers of packages -- the
// OpenSceneGraph kit (src/osg) among them -- need neither the bake nor the scene module.
#include "slf/package/manifest.h"

#include "slf/core/error.h"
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

std::string read_text(const fs::path& path) {
    std::ifstream in(path, std::ios::binary);
    if (!in) throw Error(path.string(), "a readable file", std::strerror(errno));
    std::stringstream ss;
    ss << in.rdbuf();
    return ss.str();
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
        root = json::parse(read_text(file));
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
        throw Error(at("/version"), fmt::format("version {}", kPackageVersion), root.contains("version") ? root["version"].dump() : "none");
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
        if (j.contains("material") && j["material"].is_object()) {
            const json& mj = j["material"];
            if (mj.contains("diffuse")) o.diffuse = json_vec(mj["diffuse"], at(ptr + "/material/diffuse"));
            if (mj.contains("emission")) o.emission = json_vec(mj["emission"], at(ptr + "/material/emission"));
            o.mirror = json_float(mj, "mirror", 0.0f, at(ptr + "/material"));
            o.specular = json_float(mj, "specular", 0.0f, at(ptr + "/material"));
            o.roughness = json_float(mj, "roughness", 0.3f, at(ptr + "/material"));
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
            PackageLight l;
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
            PackageCamera c;
            c.name = str(j, "name", ptr);
            if (j.contains("position")) c.position = json_vec(j["position"], at(ptr + "/position"));
            if (j.contains("look_at")) c.look_at = json_vec(j["look_at"], at(ptr + "/look_at"));
            if (j.contains("up")) c.up = json_vec(j["up"], at(ptr + "/up"));
            c.fov_deg = json_float(j, "fov_deg", 45.0f, at(ptr));
            if (!(c.fov_deg > 0 && c.fov_deg < 180)) throw Error(at(ptr + "/fov_deg"), "a field of view in (0, 180)", std::to_string(c.fov_deg));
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

}  // namespace slf
