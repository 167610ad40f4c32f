#include "slf/scene/scene.h"
#include "slf/core/hash.h"

#include "slf/core/colour.h"
#include "slf/core/error.h"
#include "slf/core/image.h"
#include "slf/scene/atlas.h"
#include "slf/scene/builtin.h"

#include <nlohmann/json.hpp>

#include <cmath>
#include <cstring>
#include <fstream>
#include <initializer_list>
#include <limits>
#include <map>
#include <set>
#include <sstream>

namespace slf {

namespace fs = std::filesystem;
using nlohmann::json;

namespace {

constexpr int kSceneVersion = 1;

// Parsing context: the file (for messages) and the folder relative paths are resolved against.
struct Context {
    std::string file;
    fs::path base;
    // Texture images decoded so far, by (file, colour space): each file decoded once per scene.
    std::shared_ptr<std::map<std::pair<std::string, int>, std::shared_ptr<const TextureImage>>> images =
        std::make_shared<std::map<std::pair<std::string, int>, std::shared_ptr<const TextureImage>>>();

    std::string at(const std::string& pointer) const { return file + ": " + (pointer.empty() ? "/" : pointer); }
};

std::string type_name(const json& j) { return j.type_name(); }

void check_keys(const Context& c, const json& j, const std::string& ptr, std::initializer_list<const char*> allowed) {
    if (!j.is_object()) throw Error(c.at(ptr), "an object", type_name(j));
    for (auto it = j.begin(); it != j.end(); ++it) {
        bool ok = false;
        for (const char* k : allowed) ok |= it.key() == k;
        if (!ok) {
            std::string list;
            for (const char* k : allowed) list += (list.empty() ? "" : ", ") + std::string(k);
            throw Error(c.at(ptr), "only the keys " + list, fmt::format("unknown key '{}'", it.key()));
        }
    }
}

float get_float(const Context& c, const json& j, const std::string& ptr) {
    if (!j.is_number()) throw Error(c.at(ptr), "a number", type_name(j));
    // Checked in double: converting a double outside float's range to float is undefined.
    const double v = j.get<double>();
    if (!(std::abs(v) <= std::numeric_limits<float>::max()))
        throw Error(c.at(ptr), "a finite number within float range (|x| < 3.4e38)", j.dump());
    return static_cast<float>(v);
}

float get_float_in(const Context& c, const json& j, const std::string& ptr, float lo, float hi) {
    float v = get_float(c, j, ptr);
    if (!(v >= lo && v <= hi)) throw Error(c.at(ptr), fmt::format("a number in [{}, {}]", lo, hi), fmt::format("{}", v));
    return v;
}

int get_int_in(const Context& c, const json& j, const std::string& ptr, int lo, int hi) {
    if (!j.is_number_integer()) throw Error(c.at(ptr), "an integer", type_name(j));
    long long v = j.get<long long>();
    if (v < lo || v > hi) throw Error(c.at(ptr), fmt::format("an integer in [{}, {}]", lo, hi), std::to_string(v));
    return static_cast<int>(v);
}

Vec3f get_vec3(const Context& c, const json& j, const std::string& ptr) {
    if (!j.is_array() || j.size() != 3) throw Error(c.at(ptr), "an array of 3 numbers", j.dump());
    Vec3f v;
    for (int i = 0; i < 3; ++i) v[i] = get_float(c, j[static_cast<size_t>(i)], ptr + "/" + std::to_string(i));
    return v;
}

// A colour: three non-negative numbers, or one number for grey.
Vec3f get_colour(const Context& c, const json& j, const std::string& ptr, float hi) {
    Vec3f v = j.is_number() ? Vec3f::Constant(get_float(c, j, ptr)) : get_vec3(c, j, ptr);
    for (int i = 0; i < 3; ++i)
        if (!(v[i] >= 0 && v[i] <= hi)) throw Error(c.at(ptr), fmt::format("values in [0, {}]", hi), fmt::format("{}", v[i]));
    return v;
}

std::string get_string(const Context& c, const json& j, const std::string& ptr) {
    if (!j.is_string()) throw Error(c.at(ptr), "a string", type_name(j));
    return j.get<std::string>();
}

fs::path get_file(const Context& c, const json& j, const std::string& ptr) {
    fs::path p = get_string(c, j, ptr);
    if (p.is_relative()) p = c.base / p;
    std::error_code ec;
    if (!fs::is_regular_file(p, ec)) throw Error(c.at(ptr), "an existing file", fmt::format("no such file '{}'", p.string()));
    return p;
}

WrapMode parse_wrap(const Context& c, const json& j, const std::string& ptr) {
    const std::string w = get_string(c, j, ptr);
    if (w == "repeat") return WrapMode::Repeat;
    if (w == "clamp") return WrapMode::ClampToEdge;
    if (w == "mirror") return WrapMode::MirroredRepeat;
    throw Error(c.at(ptr), "'repeat', 'clamp' or 'mirror'", j.dump());
}

// A material texture (docs/file-formats.md, "material"): {"file", "colour_space", "wrap",
// "transform": {"offset", "rotation", "scale"}}; the image decoded once per scene.
// Data textures (metallic-roughness, normal maps) have a fixed decoding and keys of their own
// (checked by the caller): no "colour_space".
MaterialTexture parse_texture(const Context& c, const json& j, const std::string& ptr, ColourSpace default_space) {
    if (default_space == ColourSpace::Linear) check_keys(c, j, ptr, {"file", "wrap", "transform", "metallic", "roughness"});
    else if (default_space == ColourSpace::Normal) check_keys(c, j, ptr, {"file", "wrap", "transform", "scale"});
    else check_keys(c, j, ptr, {"file", "colour_space", "wrap", "transform"});
    if (!j.contains("file")) throw Error(c.at(ptr), "a key 'file' (the texture's image)", "none");
    MaterialTexture t;
    fs::path p = get_string(c, j["file"], ptr + "/file");
    if (p.is_relative()) p = c.base / p;
    t.file = p;
    ColourSpace space = default_space;
    if (default_space == ColourSpace::Srgb && j.contains("colour_space")) {
        const std::string s = get_string(c, j["colour_space"], ptr + "/colour_space");
        if (s == "srgb") space = ColourSpace::Srgb;
        else if (s == "linear") space = ColourSpace::Linear;
        else throw Error(c.at(ptr + "/colour_space"), "'srgb' or 'linear'", j["colour_space"].dump());
    }
    if (j.contains("wrap")) {
        const json& w = j["wrap"];
        if (w.is_array()) {
            if (w.size() != 2) throw Error(c.at(ptr + "/wrap"), "one wrap mode or two (s, t)", w.dump());
            t.wrap_s = parse_wrap(c, w[0], ptr + "/wrap/0");
            t.wrap_t = parse_wrap(c, w[1], ptr + "/wrap/1");
        } else {
            t.wrap_s = t.wrap_t = parse_wrap(c, w, ptr + "/wrap");
        }
    }
    if (j.contains("transform")) {
        const json& x = j["transform"];
        const std::string xp = ptr + "/transform";
        check_keys(c, x, xp, {"offset", "rotation", "scale"});
        auto vec2 = [&](const json& v, const std::string& vp) {
            if (v.is_number()) return Vec2f::Constant(get_float(c, v, vp)).eval();
            if (!v.is_array() || v.size() != 2) throw Error(c.at(vp), "an array of 2 numbers", v.dump());
            return Vec2f(get_float(c, v[0], vp + "/0"), get_float(c, v[1], vp + "/1"));
        };
        if (x.contains("offset")) t.transform.offset = vec2(x["offset"], xp + "/offset");
        if (x.contains("rotation")) t.transform.rotation = get_float_in(c, x["rotation"], xp + "/rotation", -1e3f, 1e3f);
        if (x.contains("scale")) t.transform.scale = vec2(x["scale"], xp + "/scale");
        if (!t.transform.offset.allFinite() || !(t.transform.offset.cwiseAbs().maxCoeff() <= 1e6f) ||
            !(t.transform.scale.cwiseAbs().maxCoeff() <= 1e6f))
            throw Error(c.at(xp), "offsets and scales within [-1e6, 1e6]", x.dump());
    }
    const auto key = std::make_pair(p.lexically_normal().string(), static_cast<int>(space));
    auto it = c.images->find(key);
    if (it == c.images->end())
        it = c.images->emplace(key, std::make_shared<const TextureImage>(load_texture_image(p, space, c.at(ptr)))).first;
    t.image = it->second;
    return t;
}

// A material; `m` is the one it overrides (box faces: the entry's material). With a texture, the
// scene file's colour is the texture's factor and m.diffuse (m.emission) the factor x its mean.
SurfaceMaterial parse_material(const Context& c, const json& j, const std::string& ptr, SurfaceMaterial m = {}) {
    check_keys(c, j, ptr,
               {"diffuse", "mirror", "specular", "roughness", "emission", "diffuse_texture", "emission_texture",
                "metallic_roughness_texture", "normal_texture"});
    // The metallic-roughness form: "diffuse" is the base colour; specular and roughness come from the texture.
    const bool metallic_roughness = j.contains("metallic_roughness_texture") || m.metallic_roughness_texture;
    if (metallic_roughness && (j.contains("specular") || j.contains("roughness")))
        throw Error(c.at(ptr), "no 'specular' or 'roughness' beside a 'metallic_roughness_texture' (they come from it)",
                    j.contains("specular") ? "'specular'" : "'roughness'");
    Vec3f diffuse = m.diffuse_texture ? m.diffuse_texture->factor : m.metallic_roughness_texture ? m.base_colour : m.diffuse;
    Vec3f emission = m.emission_texture ? m.emission_texture->factor : m.emission;
    if (j.contains("diffuse")) diffuse = get_colour(c, j["diffuse"], ptr + "/diffuse", 1);
    if (j.contains("mirror")) m.mirror = get_float_in(c, j["mirror"], ptr + "/mirror", 0, 1);
    if (j.contains("specular")) m.specular = get_float_in(c, j["specular"], ptr + "/specular", 0, 1);
    if (j.contains("roughness")) m.roughness = get_float_in(c, j["roughness"], ptr + "/roughness", 1e-3f, 1);
    if (j.contains("emission")) emission = get_colour(c, j["emission"], ptr + "/emission", 1e6f);
    auto bind = [&](std::shared_ptr<const MaterialTexture>& slot, const char* key, const Vec3f& factor) {
        if (j.contains(key)) {
            MaterialTexture t = parse_texture(c, j[key], ptr + "/" + key, ColourSpace::Srgb);
            t.factor = factor;
            slot = std::make_shared<const MaterialTexture>(std::move(t));
        } else if (slot && slot->factor != factor) {
            MaterialTexture t = *slot;
            t.factor = factor;
            slot = std::make_shared<const MaterialTexture>(std::move(t));
        }
    };
    bind(m.diffuse_texture, "diffuse_texture", diffuse);
    bind(m.emission_texture, "emission_texture", emission);
    m.diffuse = m.diffuse_texture ? m.diffuse_texture->mean() : diffuse;
    m.emission = m.emission_texture ? m.emission_texture->mean() : emission;
    if (j.contains("metallic_roughness_texture")) {
        const json& t = j["metallic_roughness_texture"];
        const std::string tp = ptr + "/metallic_roughness_texture";
        MaterialTexture mr = parse_texture(c, t, tp, ColourSpace::Linear);
        const float metallic = t.contains("metallic") ? get_float_in(c, t["metallic"], tp + "/metallic", 0, 1) : 1.0f;
        const float rough = t.contains("roughness") ? get_float_in(c, t["roughness"], tp + "/roughness", 0, 1) : 1.0f;
        mr.factor = Vec3f(1, rough, metallic);
        m.metallic_roughness_texture = std::make_shared<const MaterialTexture>(std::move(mr));
    }
    if (j.contains("normal_texture")) {
        const json& t = j["normal_texture"];
        const std::string tp = ptr + "/normal_texture";
        MaterialTexture n = parse_texture(c, t, tp, ColourSpace::Normal);
        const float scale = t.contains("scale") ? get_float_in(c, t["scale"], tp + "/scale", -100, 100) : 1.0f;
        n.factor = Vec3f(scale, scale, 1);
        m.normal_texture = std::make_shared<const MaterialTexture>(std::move(n));
    }
    if (m.metallic_roughness_texture) {  // what readers that sample no textures see: the lobes of the means
        m.base_colour = diffuse;
        const Vec3f mean = m.metallic_roughness_texture->mean();
        const MetallicRoughnessLobes lobes = metallic_roughness_lobes(m.diffuse, mean.z(), mean.y());
        m.diffuse = lobes.diffuse, m.specular = lobes.specular, m.roughness = lobes.roughness;
    }
    return m;
}

// A textured material reads the mesh's material uvs: TEXCOORD_0 of a glTF mesh, else its (atlas)
// uvs (an OBJ's, a quad's or a box face's).
// A normal map is read in the material uvs' tangent frame: the mesh file's (glTF TANGENT) or
// generated (compute_material_tangents).
void give_material_tangents(Surface& s) {
    if (!s.material.normal_texture || s.mesh.material_tangents.size() == s.mesh.positions.size()) return;
    if (!s.mesh.has_normals()) compute_vertex_normals(s.mesh);
    compute_material_tangents(s.mesh);
}

void give_material_uvs(const Context& c, Surface& s, const std::string& ptr) {
    if (!s.material.is_textured()) return;
    if (!s.mesh.has_material_uvs()) {
        if (!s.mesh.has_uvs())
            throw Error(c.at(ptr), fmt::format("a mesh with texture coordinates for the textured material of '{}'", s.name),
                        "a mesh without uvs");
        s.mesh.material_uvs = s.mesh.uvs;
    }
    give_material_tangents(s);
}

}  // namespace

MetallicRoughnessLobes metallic_roughness_lobes(const Vec3f& base_colour, float metallic, float perceptual_roughness) {
    const Vec3f base = base_colour.cwiseMax(0.0f).cwiseMin(1.0f);
    const float metal = std::clamp(metallic, 0.0f, 1.0f);
    const float perceptual = std::clamp(perceptual_roughness, 0.0f, 1.0f);
    MetallicRoughnessLobes l;
    l.diffuse = base * (1 - metal);
    l.specular = std::clamp(0.04f * (1 - metal) + metal * luminance(base), 0.0f, 1.0f);
    l.roughness = std::max(1e-3f, perceptual * perceptual);
    return l;
}

namespace {

Transform parse_transform(const Context& c, const json& j, const std::string& ptr) {
    check_keys(c, j, ptr, {"translate", "rotate_deg", "scale"});
    Vec3f t = Vec3f::Zero(), r = Vec3f::Zero(), s = Vec3f::Ones();
    if (j.contains("translate")) t = get_vec3(c, j["translate"], ptr + "/translate");
    if (j.contains("rotate_deg")) r = get_vec3(c, j["rotate_deg"], ptr + "/rotate_deg");
    if (j.contains("scale")) {
        s = j["scale"].is_number() ? Vec3f::Constant(get_float(c, j["scale"], ptr + "/scale")) : get_vec3(c, j["scale"], ptr + "/scale");
        if (!(s.cwiseAbs().minCoeff() > 0)) throw Error(c.at(ptr + "/scale"), "non-zero scale factors", j["scale"].dump());
    }
    return Transform::from_trs(t, r, s);
}

Mesh parse_quad(const Context& c, const json& j, const std::string& ptr) {
    check_keys(c, j, ptr, {"corner", "edge_u", "edge_v"});
    for (const char* k : {"corner", "edge_u", "edge_v"})
        if (!j.contains(k)) throw Error(c.at(ptr), fmt::format("a key '{}'", k), "none");
    Vec3f eu = get_vec3(c, j["edge_u"], ptr + "/edge_u"), ev = get_vec3(c, j["edge_v"], ptr + "/edge_v");
    if (!(eu.cross(ev).norm() > 0)) throw Error(c.at(ptr), "edges spanning a non-zero area", "parallel edges");
    return make_quad_mesh(get_vec3(c, j["corner"], ptr + "/corner"), eu, ev);
}

// The geometry of an object or surface entry: exactly one of mesh, quad, builtin (object) or box.
Mesh parse_shape(const Context& c, const json& j, const std::string& ptr, bool object) {
    int count = int(j.contains("mesh")) + int(j.contains("quad")) + int(j.contains("builtin")) + int(j.contains("box"));
    if (count != 1)
        throw Error(c.at(ptr), object ? "exactly one of 'mesh', 'quad', 'builtin'" : "exactly one of 'mesh', 'quad', 'box'",
                    fmt::format("{} of them", count));
    Mesh mesh;
    if (j.contains("mesh")) {
        fs::path p = get_file(c, j["mesh"], ptr + "/mesh");
        mesh = load_mesh(p);
    } else if (j.contains("quad")) {
        mesh = parse_quad(c, j["quad"], ptr + "/quad");
    } else if (j.contains("builtin")) {
        std::string name = get_string(c, j["builtin"], ptr + "/builtin");
        if (name == "cushion") mesh = make_cushion_mesh();
        else if (name == "sphere") mesh = make_sphere_mesh();
        else throw Error(c.at(ptr + "/builtin"), "'cushion' or 'sphere'", fmt::format("'{}'", name));
    }
    if (j.contains("transform")) transform_mesh(mesh, parse_transform(c, j["transform"], ptr + "/transform"));
    return mesh;
}

SceneCamera parse_camera(const Context& c, const json& j, const std::string& ptr) {
    check_keys(c, j, ptr, {"name", "position", "look_at", "up", "fov_deg", "width", "height"});
    SceneCamera cam;
    if (!j.contains("name")) throw Error(c.at(ptr), "a key 'name'", "none");
    cam.name = get_string(c, j["name"], ptr + "/name");
    if (j.contains("position")) cam.position = get_vec3(c, j["position"], ptr + "/position");
    if (j.contains("look_at")) cam.look_at = get_vec3(c, j["look_at"], ptr + "/look_at");
    if (j.contains("up")) cam.up = get_vec3(c, j["up"], ptr + "/up");
    if (j.contains("fov_deg")) cam.fov_deg = get_float_in(c, j["fov_deg"], ptr + "/fov_deg", 1, 170);
    if (j.contains("width")) cam.width = get_int_in(c, j["width"], ptr + "/width", 1, kMaxImageSide);
    if (j.contains("height")) cam.height = get_int_in(c, j["height"], ptr + "/height", 1, kMaxImageSide);
    Vec3f fwd = cam.look_at - cam.position;
    if (!(fwd.norm() > 0) || !(fwd.normalized().cross(cam.up.normalized()).norm() > 1e-3f))
        throw Error(c.at(ptr), "a look_at away from the position and an up not along the view", "a degenerate camera");
    return cam;
}

}  // namespace

const SceneCamera& Scene::camera(const std::string& camera_name) const {
    for (const auto& c : cameras)
        if (c.name == camera_name) return c;
    std::string names;
    for (const auto& c : cameras) names += (names.empty() ? "" : ", ") + c.name;
    throw Error(name, fmt::format("a camera named one of: {}", names.empty() ? "(none defined)" : names),
                fmt::format("'{}'", camera_name));
}

void Scene::bounds(Vec3f& lo, Vec3f& hi) const {
    lo = Vec3f::Constant(std::numeric_limits<float>::max());
    hi = -lo;
    auto add = [&](const Vec3f& p) { lo = lo.cwiseMin(p), hi = hi.cwiseMax(p); };
    for (const auto& p : object.mesh.positions) add(p);
    for (const auto& o : objects)
        for (const auto& p : o.surface.mesh.positions) add(p);
    for (const auto& s : surfaces)
        for (const auto& p : s.mesh.positions) add(p);
    for (const auto& l : lights) add(l.corner), add(l.corner + l.edge_u + l.edge_v);
    for (const auto& l : point_lights) add(l.position);
}

Vec3f PointLight::intensity_towards(const Vec3f& d) const {
    if (!is_spot()) return intensity;
    const float c = d.dot(direction);
    if (c <= cos_outer) return Vec3f::Zero();
    if (c >= cos_inner) return intensity;
    // KHR_lights_punctual's smooth profile: the square of a linear ramp in cos between the cones.
    const float t = (c - cos_outer) / std::max(cos_inner - cos_outer, 1e-6f);
    return intensity * (t * t);
}

std::size_t Scene::object_index(const std::string& object_name) const {
    if (objects.empty() && object.name == object_name) return 0;
    for (std::size_t i = 0; i < objects.size(); ++i)
        if (objects[i].surface.name == object_name) return i;
    std::string names;
    for (const auto& o : objects) names += (names.empty() ? "" : ", ") + o.surface.name;
    throw Error(name, fmt::format("an object named one of: {}", names), fmt::format("'{}'", object_name));
}

Scene Scene::for_object(std::size_t i) const {
    if (objects.empty() && i == 0) return *this;  // a scene built in code with `object` only
    SLF_CHECK(i < objects.size(), "object {} of {}", i, objects.size());
    Scene s;
    s.name = name;
    s.object = objects[i].surface;
    s.objects = {objects[i]};
    for (std::size_t k = 0; k < objects.size(); ++k)
        if (k != i) s.surfaces.push_back(objects[k].surface);
    s.surfaces.insert(s.surfaces.end(), surfaces.begin(), surfaces.end());
    s.lights = lights;
    s.point_lights = point_lights;
    s.directional_lights = directional_lights;
    s.environment = environment;
    s.cameras = cameras;
    return s;
}

int atlas_side_for(const Mesh& mesh, float texels_per_metre, int min_side, int max_side) {
    double uv_area = 0;
    for (const auto& t : mesh.triangles) {
        const Vec2f a = mesh.uvs[t[1]] - mesh.uvs[t[0]], b = mesh.uvs[t[2]] - mesh.uvs[t[0]];
        uv_area += 0.5 * std::abs(double(a.x()) * b.y() - double(a.y()) * b.x());
    }
    if (!(uv_area > 0)) return min_side;
    // The nearest power of two (in log scale): the renderer's texel shading filters such atlases
    // with one hardware trilinear lookup, NPOT ones level by level in the shader.
    const double side = std::sqrt(mesh.area() / uv_area) * texels_per_metre;
    const int rounded = 1 << std::clamp(static_cast<int>(std::lround(std::log2(std::max(side, 1.0)))), 0, 30);
    return std::clamp(rounded, min_side, max_side);
}

float atlas_texel_density(const Mesh& mesh, int side) {
    if (mesh.uvs.size() != mesh.positions.size()) return 0;
    double uv_area = 0;
    for (const auto& t : mesh.triangles) {
        const Vec2f a = mesh.uvs[t[1]] - mesh.uvs[t[0]], b = mesh.uvs[t[2]] - mesh.uvs[t[0]];
        uv_area += 0.5 * std::abs(double(a.x()) * b.y() - double(a.y()) * b.x());
    }
    const double area = mesh.area();
    return area > 0 && uv_area > 0 ? float(std::sqrt(uv_area / area) * side) : 0.0f;
}

Vec2f equirect_uv(const Vec3f& d, float rotate_deg) {
    const float phi = std::atan2(d.y(), d.x()) - rotate_deg * (kPi / 180.0f);
    float u = 0.5f - phi / (2 * kPi);
    u -= std::floor(u);
    if (u >= 1.0f) u = 0.0f;  // -tiny - floor(-tiny) rounds to 1
    return {u, std::acos(std::clamp(d.z(), -1.0f, 1.0f)) / kPi};
}

Vec3f equirect_direction(const Vec2f& uv, float rotate_deg) {
    const float phi = 2 * kPi * (0.5f - uv.x()) + rotate_deg * (kPi / 180.0f), theta = kPi * uv.y();
    return {std::sin(theta) * std::cos(phi), std::sin(theta) * std::sin(phi), std::cos(theta)};
}

std::uint64_t Scene::digest() const {
    std::uint64_t h = kFnv1aOffset;
    auto mesh = [&](const Mesh& m) {
        h = fnv1a(h, m.positions.data(), m.positions.size() * sizeof(Vec3f));
        h = fnv1a(h, m.normals.data(), m.normals.size() * sizeof(Vec3f));
        h = fnv1a(h, m.tangents.data(), m.tangents.size() * sizeof(Vec3f));
        h = fnv1a(h, m.uvs.data(), m.uvs.size() * sizeof(Vec2f));
        h = fnv1a(h, m.triangles.data(), m.triangles.size() * sizeof(m.triangles[0]));
    };
    auto material = [&](const SurfaceMaterial& m) {
        float v[10] = {m.diffuse.x(), m.diffuse.y(),  m.diffuse.z(),  m.mirror,       m.specular,
                       m.roughness,   m.emission.x(), m.emission.y(), m.emission.z(), 0};
        h = fnv1a(h, v, sizeof v);
        // Textured materials only (untextured scenes keep their digests): the textures and uvs.
        for (const auto* t : {m.diffuse_texture.get(), m.emission_texture.get()}) {
            const std::uint64_t d = t ? t->digest() : 0;
            if (m.is_textured()) h = fnv1a(h, &d, sizeof d);
        }
        // Material maps only where present (base-colour scenes keep their digests).
        for (const auto* t : {m.metallic_roughness_texture.get(), m.normal_texture.get()}) {
            if (!t) continue;
            const std::uint64_t d = t->digest();
            h = fnv1a(h, &d, sizeof d);
        }
        if (m.metallic_roughness_texture) h = fnv1a(h, m.base_colour.data(), sizeof(float) * 3);
    };
    auto textured = [&](const Surface& s) {
        if (s.material.is_textured()) h = fnv1a(h, s.mesh.material_uvs.data(), s.mesh.material_uvs.size() * sizeof(Vec2f));
        if (s.material.normal_texture) h = fnv1a(h, s.mesh.material_tangents.data(), s.mesh.material_tangents.size() * sizeof(Vec4f));
    };
    textured(object);
    for (std::size_t i = 1; i < objects.size(); ++i) textured(objects[i].surface);
    for (const auto& s : surfaces) textured(s);
    mesh(object.mesh);
    material(object.material);
    for (std::size_t i = 1; i < objects.size(); ++i) mesh(objects[i].surface.mesh), material(objects[i].surface.material);
    for (const auto& s : surfaces) mesh(s.mesh), material(s.material);
    for (const auto& l : lights) {
        Vec3f v[4] = {l.corner, l.edge_u, l.edge_v, l.radiance};
        h = fnv1a(h, v, sizeof v);
    }
    for (const auto& l : point_lights) {
        float v[11] = {l.position.x(),  l.position.y(),  l.position.z(),  l.intensity.x(), l.intensity.y(), l.intensity.z(),
                       l.direction.x(), l.direction.y(), l.direction.z(), l.cos_inner,     l.cos_outer};
        h = fnv1a(h, v, sizeof v);
    }
    for (const auto& l : directional_lights) {
        Vec3f v[2] = {l.direction, l.irradiance};
        h = fnv1a(h, v, sizeof v);
    }
    h = fnv1a(h, environment.radiance.data(), sizeof(Vec3f));
    std::string map = environment.map.string();
    h = fnv1a(h, map.data(), map.size());
    h = fnv1a(h, &environment.scale, sizeof(float));
    if (environment.rotate_deg != 0) h = fnv1a(h, &environment.rotate_deg, sizeof(float));  // older scenes keep their hash
    return h;
}

namespace {

// The SLF objects so far and their names (unique). `strict`: the single `object` key needs a
// valid atlas; entries of `objects` without one are marked needs_atlas (precompute generates it).
void add_object(const Context& c, std::set<std::string>& object_names, Scene& scene, SlfObject o, const std::string& ptr,
                const std::string& atlas_where, bool strict) {
    if (!object_names.insert(o.surface.name).second)
        throw Error(c.at(ptr + "/name"), "a unique object name", fmt::format("a second object '{}'", o.surface.name));
    if (strict) {
        validate_atlas(o.surface.mesh, atlas_where);
    } else {
        try {
            validate_atlas(o.surface.mesh, atlas_where);
        } catch (const Error&) {
            o.needs_atlas = true;
        }
    }
    scene.objects.push_back(std::move(o));
}

// The single `object` key.
void parse_single_object(const Context& c, const json& root, std::set<std::string>& object_names, Scene& scene) {
    const json& j = root["object"];
    check_keys(c, j, "/object", {"name", "mesh", "quad", "builtin", "transform", "material"});
    SlfObject o;
    o.surface.name = j.contains("name") ? get_string(c, j["name"], "/object/name") : "object";
    o.surface.mesh = parse_shape(c, j, "/object", true);
    if (j.contains("material")) o.surface.material = parse_material(c, j["material"], "/object/material");
    give_material_uvs(c, o.surface, "/object");
    std::string at = c.at(j.contains("mesh") ? "/object/mesh" : "/object");
    if (j.contains("mesh")) at = get_file(c, j["mesh"], "/object/mesh").string();
    add_object(c, object_names, scene, std::move(o), "/object", at, true);
}

// An entry of `objects` or `surfaces`: one surface, or six for a box (named NAME-x ... NAME+z).
std::vector<Surface> parse_entry(const Context& c, const json& j, const std::string& ptr, const std::string& default_name, bool object) {
    std::string name = j.contains("name") ? get_string(c, j["name"], ptr + "/name") : default_name;
    SurfaceMaterial mat = j.contains("material") ? parse_material(c, j["material"], ptr + "/material") : SurfaceMaterial{};
    std::vector<Surface> out;
    if (j.contains("box")) {
        if (int(j.contains("mesh")) + int(j.contains("quad")) + int(j.contains("builtin")) > 0)
            throw Error(c.at(ptr), "exactly one of 'mesh', 'quad', 'builtin', 'box'", "more than one");
        const json& b = j["box"];
        const std::string bp = ptr + "/box";
        check_keys(c, b, bp, {"min", "max", "inward", "faces"});
        if (!b.contains("min") || !b.contains("max")) throw Error(c.at(bp), "keys 'min' and 'max'", "one missing");
        Vec3f lo = get_vec3(c, b["min"], bp + "/min"), hi = get_vec3(c, b["max"], bp + "/max");
        if (!((hi - lo).minCoeff() > 0)) throw Error(c.at(bp), "max > min on every axis", b.dump());
        bool inward = false;
        if (b.contains("inward")) {
            if (!b["inward"].is_boolean()) throw Error(c.at(bp + "/inward"), "true or false", type_name(b["inward"]));
            inward = b["inward"].get<bool>();
        }
        if (b.contains("faces")) check_keys(c, b["faces"], bp + "/faces", {"-x", "+x", "-y", "+y", "-z", "+z"});
        Transform xf = j.contains("transform") ? parse_transform(c, j["transform"], ptr + "/transform") : Transform{};
        for (auto& face : make_box_faces(lo, hi, inward)) {
            Surface s;
            s.name = name + face.name;
            s.mesh = std::move(face.mesh);
            transform_mesh(s.mesh, xf);
            s.material = mat;
            if (b.contains("faces") && b["faces"].contains(face.name)) {
                const json& f = b["faces"][face.name];
                if (f.is_null()) continue;  // null: leave this face out
                s.material = parse_material(c, f, bp + "/faces/" + face.name, mat);
            }
            give_material_uvs(c, s, ptr);
            out.push_back(std::move(s));
        }
        return out;
    }
    Surface s;
    s.name = name;
    s.mesh = parse_shape(c, j, ptr, object);
    s.material = mat;
    give_material_uvs(c, s, ptr);
    out.push_back(std::move(s));
    return out;
}

// The `objects` array: SLF objects, and entries with "slf": false, which join the surfaces.
void parse_objects(const Context& c, const json& root, std::set<std::string>& object_names, Scene& scene) {
    const json& arr = root["objects"];
    if (!arr.is_array()) throw Error(c.at("/objects"), "an array", type_name(arr));
    for (size_t i = 0; i < arr.size(); ++i) {
        const std::string ptr = "/objects/" + std::to_string(i);
        const json& j = arr[i];
        check_keys(c, j, ptr,
                   {"name", "mesh", "quad", "builtin", "box", "transform", "material", "slf", "btf", "uv_scale", "atlas_size"});
        bool slf = true;
        if (j.contains("slf")) {
            if (!j["slf"].is_boolean()) throw Error(c.at(ptr + "/slf"), "true or false", type_name(j["slf"]));
            slf = j["slf"].get<bool>();
        }
        std::vector<Surface> parts = parse_entry(c, j, ptr, fmt::format("object{}", i), true);
        if (!slf) {
            for (auto& p : parts) scene.surfaces.push_back(std::move(p));
            continue;
        }
        for (auto& p : parts) {
            SlfObject o;
            o.surface = std::move(p);
            if (j.contains("btf")) o.btf = get_file(c, j["btf"], ptr + "/btf");
            if (j.contains("uv_scale")) o.uv_scale = get_float_in(c, j["uv_scale"], ptr + "/uv_scale", 1e-3f, 1e4f);
            if (j.contains("atlas_size")) o.atlas_size = get_int_in(c, j["atlas_size"], ptr + "/atlas_size", 4, 8192);
            const std::string at = j.contains("mesh") ? get_file(c, j["mesh"], ptr + "/mesh").string()
                                                      : c.at(ptr) + " (" + o.surface.name + ")";
            add_object(c, object_names, scene, std::move(o), ptr, at, false);
        }
    }
    if (scene.objects.empty()) throw Error(c.at("/objects"), "at least one object with \"slf\": true", "none");
}

void parse_surfaces(const Context& c, const json& root, Scene& scene) {
    const json& arr = root["surfaces"];
    if (!arr.is_array()) throw Error(c.at("/surfaces"), "an array", type_name(arr));
    for (size_t i = 0; i < arr.size(); ++i) {
        const std::string ptr = "/surfaces/" + std::to_string(i);
        const json& j = arr[i];
        check_keys(c, j, ptr, {"name", "mesh", "quad", "box", "transform", "material"});
        for (auto& p : parse_entry(c, j, ptr, fmt::format("surface{}", i), false)) scene.surfaces.push_back(std::move(p));
    }
}

// Quad, point, spot and directional lights.
void parse_lights(const Context& c, const json& root, Scene& scene) {
    const json& arr = root["lights"];
    if (!arr.is_array()) throw Error(c.at("/lights"), "an array", type_name(arr));
    for (size_t i = 0; i < arr.size(); ++i) {
        const std::string ptr = "/lights/" + std::to_string(i);
        const json& j = arr[i];
        const std::string type = j.contains("type") ? get_string(c, j["type"], ptr + "/type") : "quad";
        const std::string light_name = j.contains("name") ? get_string(c, j["name"], ptr + "/name") : fmt::format("light{}", i);
        auto unit = [&](const char* key) {
            if (!j.contains(key)) throw Error(c.at(ptr), fmt::format("a key '{}'", key), "none");
            const Vec3f d = get_vec3(c, j[key], ptr + "/" + key);
            if (!(d.norm() > 0) || !d.allFinite()) throw Error(c.at(ptr + "/" + key), "a non-zero direction", j[key].dump());
            return Vec3f(d.normalized());
        };
        if (type == "point" || type == "spot") {
            check_keys(c, j, ptr, {"name", "type", "position", "intensity", "direction", "inner_cone_deg", "outer_cone_deg"});
            PointLight l;
            l.name = light_name;
            if (!j.contains("position") || !j.contains("intensity"))
                throw Error(c.at(ptr), "keys 'position' and 'intensity'", "one missing");
            l.position = get_vec3(c, j["position"], ptr + "/position");
            l.intensity = get_colour(c, j["intensity"], ptr + "/intensity", 1e12f);
            if (type == "spot") {
                l.direction = unit("direction");
                const float outer = j.contains("outer_cone_deg")
                                        ? get_float_in(c, j["outer_cone_deg"], ptr + "/outer_cone_deg", 0.01f, 90)
                                        : 45;
                const float inner = j.contains("inner_cone_deg") ? get_float_in(c, j["inner_cone_deg"], ptr + "/inner_cone_deg", 0, outer)
                                                                 : 0;
                l.cos_outer = std::cos(radians(outer));
                l.cos_inner = std::cos(radians(inner));
            }
            scene.point_lights.push_back(l);
            continue;
        }
        if (type == "directional") {
            check_keys(c, j, ptr, {"name", "type", "direction", "irradiance"});
            DirectionalLight l;
            l.name = light_name;
            l.direction = unit("direction");
            if (!j.contains("irradiance")) throw Error(c.at(ptr), "a key 'irradiance'", "none");
            l.irradiance = get_colour(c, j["irradiance"], ptr + "/irradiance", 1e12f);
            scene.directional_lights.push_back(l);
            continue;
        }
        if (type != "quad") throw Error(c.at(ptr + "/type"), "'quad', 'point', 'spot' or 'directional'", j["type"].dump());
        check_keys(c, j, ptr, {"name", "type", "corner", "edge_u", "edge_v", "radiance"});
        for (const char* k : {"corner", "edge_u", "edge_v", "radiance"})
            if (!j.contains(k)) throw Error(c.at(ptr), fmt::format("a key '{}'", k), "none");
        QuadLight l;
        l.name = j.contains("name") ? get_string(c, j["name"], ptr + "/name") : fmt::format("light{}", i);
        l.corner = get_vec3(c, j["corner"], ptr + "/corner");
        l.edge_u = get_vec3(c, j["edge_u"], ptr + "/edge_u");
        l.edge_v = get_vec3(c, j["edge_v"], ptr + "/edge_v");
        l.radiance = get_colour(c, j["radiance"], ptr + "/radiance", 1e9f);
        if (!(l.area() > 0)) throw Error(c.at(ptr), "edges spanning a non-zero area", "parallel edges");
        scene.lights.push_back(l);
    }
}

void parse_environment(const Context& c, const json& root, Scene& scene) {
    const json& j = root["environment"];
    check_keys(c, j, "/environment", {"radiance", "map", "scale", "rotate_deg"});
    if (j.contains("radiance") && j.contains("map")) throw Error(c.at("/environment"), "one of 'radiance' or 'map'", "both");
    if (j.contains("radiance")) scene.environment.radiance = get_colour(c, j["radiance"], "/environment/radiance", 1e9f);
    if (j.contains("map")) scene.environment.map = get_file(c, j["map"], "/environment/map");
    if (j.contains("scale")) scene.environment.scale = get_float_in(c, j["scale"], "/environment/scale", 0, 1e9f);
    if (j.contains("rotate_deg")) scene.environment.rotate_deg = get_float_in(c, j["rotate_deg"], "/environment/rotate_deg", -360, 360);
}

// Named cameras, the names unique.
void parse_cameras(const Context& c, const json& root, Scene& scene) {
    const json& arr = root["cameras"];
    if (!arr.is_array()) throw Error(c.at("/cameras"), "an array", type_name(arr));
    std::set<std::string> names;
    for (size_t i = 0; i < arr.size(); ++i) {
        SceneCamera cam = parse_camera(c, arr[i], "/cameras/" + std::to_string(i));
        if (!names.insert(cam.name).second)
            throw Error(c.at("/cameras/" + std::to_string(i) + "/name"), "a unique camera name", cam.name);
        scene.cameras.push_back(cam);
    }
}

}  // namespace

Scene parse_scene(const std::string& text, const std::string& where, const fs::path& base_dir) {
    Context c{where, base_dir};
    json root;
    try {
        root = json::parse(text);
    } catch (const json::exception& e) {  // parse_error, and out_of_range for numbers such as 1e999
        throw Error(where, "valid JSON", e.what());
    }
    check_keys(c, root, "", {"version", "object", "objects", "surfaces", "lights", "environment", "cameras"});
    if (root.contains("version") && get_int_in(c, root["version"], "/version", 1, 1000) != kSceneVersion)
        throw Error(c.at("/version"), fmt::format("scene version {}", kSceneVersion), root["version"].dump());
    Scene scene;
    scene.name = where;
    if (!root.contains("object") && !root.contains("objects"))
        throw Error(where, "a key 'object' or 'objects' (the meshes that carry SLFs)", "neither");
    std::set<std::string> object_names;
    if (root.contains("object")) parse_single_object(c, root, object_names, scene);
    if (root.contains("objects")) parse_objects(c, root, object_names, scene);
    scene.object = scene.objects.front().surface;  // (its atlas may still be missing: needs_atlas)
    if (root.contains("surfaces")) parse_surfaces(c, root, scene);
    if (root.contains("lights")) parse_lights(c, root, scene);
    if (root.contains("environment")) parse_environment(c, root, scene);
    if (root.contains("cameras")) parse_cameras(c, root, scene);
    return scene;
}

Scene load_scene(const fs::path& path) {
    std::error_code ec;
    if (!fs::is_regular_file(path, ec)) throw Error(path.string(), "an existing scene file", "no such file");
    std::ifstream in(path, std::ios::binary);
    if (!in) throw Error(path.string(), "a readable scene file", std::strerror(errno));
    std::stringstream ss;
    ss << in.rdbuf();
    return parse_scene(ss.str(), path.string(), path.parent_path());
}

Scene load_scene_or_builtin(const std::string& name_or_path) {
    for (const auto& n : builtin_scene_names())
        if (n == name_or_path) return builtin_scene(n);
    return load_scene(name_or_path);
}

}  // namespace slf
