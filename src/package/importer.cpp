// Scene import, glTF side and the format-independent stages (lightmaps, JSON, writing). The
// geometry (accessors, hierarchy, primitives) is slf/scene/gltf_reader.h's; this file reads what
// makes it a scene: materials, lights and cameras.
//
// Khronos Group 2021, "glTF 2.0 Specification" (3.9 metallic-roughness materials and sRGB
// textures, 3.10 cameras); Khronos 2018, "KHR_lights_punctual"; Khronos 2021,
// "KHR_materials_emissive_strength". The structure follows
// Filament's gltfio (structure and materials read apart from resource loading) and pbrt-v4's
// plain intermediate scene description.
#include "slf/package/importer.h"

#include "slf/core/clock.h"
#include "slf/core/colour.h"
#include "slf/core/files.h"
#include "slf/core/image.h"
#include "slf/package/mesh_output.h"

#include "slf/atlas/atlas_generator.h"
#include "slf/core/atomic_file.h"
#include "slf/core/error.h"
#include "slf/core/parallel.h"
#include "slf/scene/gltf_reader.h"
#include "slf/slf/synth.h"

#include <nlohmann/json.hpp>
#include <tiny_gltf.h>

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <cstring>
#include <exception>
#include <fstream>
#include <map>

#include <unistd.h>

namespace slf {

namespace fs = std::filesystem;
using json = nlohmann::ordered_json;  // keys in the order written: the scene file is for editing

namespace {

constexpr float kPolishedAlphaSquared = 0.01f;  // GGX alpha^2 below this: a polished metal -> mirror
constexpr float kMaxEmission = 1e6f;            // the scene parser's upper bound
constexpr float kBlackBase = 1e-3f;             // base colour at or below this: black
constexpr int kCameraWidth = 1280, kCameraDefaultHeight = 720;
constexpr float kMinFovDeg = 1, kMaxFovDeg = 170;  // the scene parser's range
constexpr int kMinAtlas = 16;
constexpr std::size_t kMaxFileStem = 80;

std::string lower_extension(const fs::path& p) {
    std::string e = p.extension().string();
    std::transform(e.begin(), e.end(), e.begin(), [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
    return e;
}

}  // namespace

// --- Building blocks -------------------------------------------------------------------------

SurfaceMaterial material_from_metallic_roughness(const MetallicRoughness& p) {
    const float metal = std::clamp(p.metallic, 0.0f, 1.0f);
    const MetallicRoughnessLobes lobes = metallic_roughness_lobes(p.base_colour, p.metallic, p.perceptual_roughness);
    SurfaceMaterial m;
    m.diffuse = lobes.diffuse;
    m.specular = lobes.specular;
    m.roughness = lobes.roughness;
    m.mirror = m.roughness * m.roughness < kPolishedAlphaSquared ? metal : 0.0f;
    m.emission = p.emission.cwiseMax(0.0f).cwiseMin(kMaxEmission);
    if (!m.emission.allFinite()) m.emission = Vec3f::Zero();
    return m;
}

void keep_textures(ImportedObject& o, const MetallicRoughness& mr, const Vec3f& base_factor, const Vec3f& emission_factor,
                   const ImportedTexture& base, const ImportedTexture& emissive, const std::string& where,
                   std::vector<std::string>& warnings) {
    if (!base.kept() && !emissive.kept()) return;
    if (o.uv0.size() != o.mesh.positions.size()) {
        warnings.push_back(where + ": textured, but the mesh has no TEXCOORD_0: the textures' means are used");
        return;
    }
    if (base.kept()) {
        MetallicRoughness f = mr;
        f.base_colour = base_factor;
        o.diffuse_texture = base;
        o.diffuse_texture.factor = material_from_metallic_roughness(f).diffuse;
    }
    if (emissive.kept()) {
        o.emission_texture = emissive;
        o.emission_texture.factor = emission_factor.cwiseMax(0.0f).cwiseMin(kMaxEmission);
        if (!o.emission_texture.factor.allFinite()) o.emission_texture.factor = Vec3f::Zero();
    }
    o.mesh.material_uvs = o.uv0;
}

void keep_material_maps(ImportedObject& o, const Vec3f& base_factor, const ImportedTexture& metallic_roughness,
                        const ImportedTexture& normal, const std::string& where, std::vector<std::string>& warnings) {
    if (!metallic_roughness.kept() && !normal.kept()) return;
    if (o.uv0.size() != o.mesh.positions.size()) {
        warnings.push_back(where +
                           ": material maps, but the mesh has no TEXCOORD_0: the metallic-roughness means are used, no normal map");
        return;
    }
    if (metallic_roughness.kept()) {
        if (o.material.mirror > 0) {  // a polished metal keeps the mirror model of its means
            warnings.push_back(fmt::format("{}: metallicRoughness texture averaged (a polished metal: mirror {:.3g}), not kept", where,
                                           o.material.mirror));
        } else {
            o.metallic_roughness_texture = metallic_roughness;
            o.base_colour = base_factor.cwiseMax(0.0f).cwiseMin(1.0f);
            if (o.diffuse_texture.kept()) o.diffuse_texture.factor = o.base_colour;
        }
    }
    if (normal.kept()) o.normal_texture = normal;
    o.mesh.material_uvs = o.uv0;
}

bool is_pure_emitter(const MetallicRoughness& p) { return p.emission.maxCoeff() > 0 && p.base_colour.maxCoeff() <= kBlackBase; }

std::string unique_name(std::set<std::string>& used, const std::string& base, const std::string& fallback) {
    const std::string stem = base.empty() ? fallback : base;
    std::string name = stem;
    for (int k = 1; used.count(name); ++k) name = fmt::format("{}.{}", stem, k);
    used.insert(name);
    return name;
}

SceneCamera camera_looking(const Vec3f& position, const Vec3f& forward, const Vec3f& up, float yfov_deg, float aspect) {
    SceneCamera c;
    c.position = position;
    c.look_at = position + forward;
    c.up = up;
    c.fov_deg = std::clamp(yfov_deg, kMinFovDeg, kMaxFovDeg);
    c.width = kCameraWidth;
    c.height = aspect > 0 ? std::clamp(static_cast<int>(std::lround(kCameraWidth / aspect)), 1, kMaxImageSide) : kCameraDefaultHeight;
    return c;
}

const char* uv_source_name(UvSource s) {
    switch (s) {
    case UvSource::Texcoord1: return "TEXCOORD_1";
    case UvSource::Texcoord0: return "TEXCOORD_0";
    case UvSource::Generated: return "generated";
    case UvSource::None: break;
    }
    return "none";
}

// --- glTF reader -----------------------------------------------------------------------------

namespace {

// A glTF material: the metallic-roughness parameters with texture means, the base colour and
// emissive factors alone, and the textures kept.
struct GltfMaterial {
    MetallicRoughness mr;
    Vec3f base_factor = Vec3f::Ones(), emission_factor = Vec3f::Zero();
    ImportedTexture base_colour, emissive;
    ImportedTexture metallic_roughness, normal;  // kept maps (factors set: (1, roughness, metallic), (scale, scale, 1))
    std::string where;                           // for warnings: file, node, material
};

struct GltfReader {
    const GltfFile& gltf;
    const tinygltf::Model& model;
    std::string file;
    ImportedScene& out;
    std::set<std::string> object_names, light_names, camera_names;
    std::map<std::pair<int, bool>, std::shared_ptr<const TextureImage>> decoded;  // (image, sRGB)
    std::map<int, int> kept_image;                                                // glTF image -> out.images
    std::set<std::string> image_files;                                            // lower-case names used
    std::map<int, GltfMaterial> materials;                                        // read once (and warned about once) each
};

std::string lower(std::string s) {
    std::transform(s.begin(), s.end(), s.begin(), [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
    return s;
}

// "image 'wood' (2) 'textures/wood.png'" for messages.
std::string image_label(const tinygltf::Image& img, int index) {
    std::string label = gltf_quoted_name("image", img.name, index);
    if (!img.uri.empty() && img.uri.rfind("data:", 0) != 0) label += fmt::format(" '{}'", img.uri);
    return label;
}

// The glTF image of texture `texture` (range-checked), -1 when it has no source.
int texture_source(const GltfReader& r, int texture, const std::string& where) {
    if (texture < 0 || static_cast<std::size_t>(texture) >= r.model.textures.size())
        throw Error(where, fmt::format("a texture index below {}", r.model.textures.size()), std::to_string(texture));
    const int source = r.model.textures[static_cast<std::size_t>(texture)].source;
    if (source >= 0 && static_cast<std::size_t>(source) >= r.model.images.size())
        throw Error(fmt::format("{}, texture {}", where, texture), fmt::format("an image index below {}", r.model.images.size()),
                    std::to_string(source));
    return source;
}

// The decoded image of texture `texture` (null when it has no source). Throws naming the
// material (`where`), the texture and the image file when the file is missing or unreadable, is
// not an image, or is larger than kMaxTextureSide.
std::shared_ptr<const TextureImage> texture_image(GltfReader& r, int texture, bool srgb, const std::string& where) {
    const int source = texture_source(r, texture, where);
    if (source < 0) return nullptr;
    const auto key = std::make_pair(source, srgb);
    if (auto it = r.decoded.find(key); it != r.decoded.end()) return it->second;
    const tinygltf::Image& img = r.model.images[static_cast<std::size_t>(source)];
    const std::string at = fmt::format("{}, texture {}, {}", where, texture, image_label(img, source));
    if (img.image.empty()) {
        if (!img.uri.empty() && img.uri.rfind("data:", 0) != 0) {
            const fs::path file = fs::path(r.file).parent_path() / img.uri;
            std::error_code ec;
            throw Error(at, "an existing, readable image file",
                        fs::exists(file, ec) ? fmt::format("'{}' cannot be read", file.string())
                                             : fmt::format("no such file '{}'", file.string()));
        }
        throw Error(at, "image data (a uri or a bufferView)", "none");
    }
    auto image = std::make_shared<const TextureImage>(
        decode_texture_image(img.image.data(), img.image.size(), srgb ? ColourSpace::Srgb : ColourSpace::Linear, at));
    r.decoded[key] = image;
    return image;
}

// Mean linear RGB of a texture's image (ones when it has no source); `srgb`: decode the transfer
// function first (base colour, emissive), else the values are linear (metallic-roughness).
Vec3f texture_mean(GltfReader& r, int texture, bool srgb, const std::string& where) {
    const auto image = texture_image(r, texture, srgb, where);
    if (!image) {
        r.out.warnings.push_back(fmt::format("{}: texture {} has no image: its factor is used alone", where, texture));
        return Vec3f::Ones();
    }
    return image->mean();
}

WrapMode wrap_of(int gl) {
    switch (gl) {
    case 33071: return WrapMode::ClampToEdge;
    case 33648: return WrapMode::MirroredRepeat;
    default: return WrapMode::Repeat;  // 10497 and anything else (glTF's default)
    }
}

// The encoded file name an image is written under: its uri's file name, else its name, else
// imageN, with the extension of its format; unique ignoring case.
std::string image_file_name(GltfReader& r, const tinygltf::Image& img, int index) {
    std::string stem, ext;
    if (!img.uri.empty() && img.uri.rfind("data:", 0) != 0) {
        const fs::path p(img.uri);
        stem = p.stem().string(), ext = lower(p.extension().string());
    }
    if (stem.empty()) stem = !img.name.empty() ? img.name : fmt::format("image{}", index);
    const auto& b = img.image;
    if (b.size() >= 4 && b[0] == 0x89 && b[1] == 'P' && b[2] == 'N' && b[3] == 'G') ext = ".png";
    else if (b.size() >= 3 && b[0] == 0xFF && b[1] == 0xD8 && b[2] == 0xFF) ext = ".jpg";
    else if (ext.empty()) ext = img.mimeType == "image/jpeg" ? ".jpg" : ".png";
    stem = portable_file_name(stem);
    if (stem.size() > kMaxFileStem) stem.resize(kMaxFileStem);
    if (stem.empty() || stem[0] == '.') stem = "_" + stem;
    std::string name = stem + ext;
    for (int k = 1; r.image_files.count(lower(name)); ++k) name = fmt::format("{}-{}{}", stem, k, ext);
    r.image_files.insert(lower(name));
    return name;
}

// A texture kept for the path tracer and the renderers: its image (decoded once, to check it),
// sampler and KHR_texture_transform. Nothing kept (and a warning) for texture coordinates other
// than TEXCOORD_0.
template <class Info>  // tinygltf::TextureInfo or NormalTextureInfo
ImportedTexture keep_texture(GltfReader& r, const Info& info, bool srgb, const std::string& where) {
    ImportedTexture t;
    const auto image = texture_image(r, info.index, srgb, where);
    if (!image) return t;
    int tex_coord = info.texCoord;
    if (auto it = info.extensions.find("KHR_texture_transform"); it != info.extensions.end()) {
        const tinygltf::Value& x = it->second;
        auto number = [](const tinygltf::Value& v, double fallback) { return v.IsNumber() ? v.GetNumberAsDouble() : fallback; };
        const auto& offset = x.Get("offset");
        if (offset.IsArray() && offset.ArrayLen() == 2)
            t.transform.offset = Vec2f(float(number(offset.Get(0), 0)), float(number(offset.Get(1), 0)));
        t.transform.rotation = float(number(x.Get("rotation"), 0));
        const auto& scale = x.Get("scale");
        if (scale.IsArray() && scale.ArrayLen() == 2)
            t.transform.scale = Vec2f(float(number(scale.Get(0), 1)), float(number(scale.Get(1), 1)));
        if (x.Get("texCoord").IsInt()) tex_coord = x.Get("texCoord").GetNumberAsInt();
        if (!t.transform.offset.allFinite() || !t.transform.scale.allFinite() || !std::isfinite(t.transform.rotation)) {
            r.out.warnings.push_back(fmt::format("{}: texture {}: a non-finite KHR_texture_transform, ignored", where, info.index));
            t.transform = UvTransform{};
        }
    }
    if (tex_coord != 0) {
        r.out.warnings.push_back(
            fmt::format("{}: texture {} reads TEXCOORD_{}: only TEXCOORD_0 is kept, its mean is used", where, info.index, tex_coord));
        return t;
    }
    const int texture = info.index;
    const int sampler = r.model.textures[static_cast<std::size_t>(texture)].sampler;
    if (sampler >= 0 && static_cast<std::size_t>(sampler) < r.model.samplers.size()) {
        t.wrap_s = wrap_of(r.model.samplers[static_cast<std::size_t>(sampler)].wrapS);
        t.wrap_t = wrap_of(r.model.samplers[static_cast<std::size_t>(sampler)].wrapT);
    }
    const int source = r.model.textures[static_cast<std::size_t>(texture)].source;
    auto it = r.kept_image.find(source);
    if (it == r.kept_image.end()) {
        const tinygltf::Image& img = r.model.images[static_cast<std::size_t>(source)];
        r.out.images.push_back({image_file_name(r, img, source), img.image});
        it = r.kept_image.emplace(source, static_cast<int>(r.out.images.size()) - 1).first;
    }
    t.image = it->second;
    return t;
}

Vec3f factor3(const std::vector<double>& f, const Vec3f& fallback) {
    return f.size() >= 3 ? Vec3f(float(f[0]), float(f[1]), float(f[2])) : fallback;
}

GltfMaterial gltf_material(GltfReader& r, int index, const std::string& where) {
    GltfMaterial g;  // glTF's default material: base 1, metallic 1, roughness 1, no emission
    g.where = where;
    if (index < 0) return g;
    if (static_cast<std::size_t>(index) >= r.model.materials.size())
        throw Error(where, fmt::format("a material index below {}", r.model.materials.size()), std::to_string(index));
    if (auto it = r.materials.find(index); it != r.materials.end()) return it->second;
    const auto& m = r.model.materials[static_cast<std::size_t>(index)];
    const std::string at = fmt::format("{}, {}", where, gltf_quoted_name("material", m.name, index));
    g.where = at;
    MetallicRoughness& p = g.mr;
    const auto& pbr = m.pbrMetallicRoughness;
    g.base_factor = p.base_colour = factor3(pbr.baseColorFactor, Vec3f::Ones());
    if (pbr.baseColorTexture.index >= 0) {
        p.base_colour = p.base_colour.cwiseProduct(texture_mean(r, pbr.baseColorTexture.index, true, at));
        g.base_colour = keep_texture(r, pbr.baseColorTexture, true, at);
    }
    p.metallic = float(pbr.metallicFactor);
    p.perceptual_roughness = float(pbr.roughnessFactor);
    if (pbr.metallicRoughnessTexture.index >= 0) {
        const Vec3f mr = texture_mean(r, pbr.metallicRoughnessTexture.index, false, at);
        g.metallic_roughness = keep_texture(r, pbr.metallicRoughnessTexture, false, at);
        g.metallic_roughness.factor = Vec3f(1, std::clamp(p.perceptual_roughness, 0.0f, 1.0f), std::clamp(p.metallic, 0.0f, 1.0f));
        p.perceptual_roughness *= mr.y();  // green: roughness
        p.metallic *= mr.z();              // blue: metalness
        if (!g.metallic_roughness.kept())
            r.out.warnings.push_back(fmt::format("{}: metallicRoughness texture averaged (metallic {:.3g}, roughness {:.3g}), not kept",
                                                 at, p.metallic, p.perceptual_roughness));
    }
    if (m.normalTexture.index >= 0) {
        g.normal = keep_texture(r, m.normalTexture, false, at);  // decoded here to refuse a bad image
        const float scale = std::isfinite(m.normalTexture.scale) ? std::clamp(float(m.normalTexture.scale), -100.0f, 100.0f) : 1.0f;
        g.normal.factor = Vec3f(scale, scale, 1);
        if (!g.normal.kept()) r.out.warnings.push_back(fmt::format("{}: normal texture ignored", at));
    }
    g.emission_factor = p.emission = factor3(m.emissiveFactor, Vec3f::Zero());
    if (m.emissiveTexture.index >= 0) {
        p.emission = p.emission.cwiseProduct(texture_mean(r, m.emissiveTexture.index, true, at));
        g.emissive = keep_texture(r, m.emissiveTexture, true, at);
    }
    if (auto it = m.extensions.find("KHR_materials_emissive_strength"); it != m.extensions.end()) {
        const auto& s = it->second.Get("emissiveStrength");
        if (s.IsNumber()) p.emission *= float(s.GetNumberAsDouble()), g.emission_factor *= float(s.GetNumberAsDouble());
    }
    if (m.alphaMode == "BLEND" || m.alphaMode == "MASK")
        r.out.warnings.push_back(fmt::format("{}: alphaMode {} ignored (treated as opaque)", at, m.alphaMode));
    r.materials[index] = g;
    return g;
}

// One (node, primitive) instance as an object, in world space.
void read_primitive(GltfReader& r, int node_index, int mesh_index, int prim_index, const Transform& world) {
    std::optional<GltfPrimitive> prim = r.gltf.primitive(node_index, mesh_index, prim_index, world, r.out.warnings);
    if (!prim) return;
    const auto& node = r.model.nodes[static_cast<std::size_t>(node_index)];
    const auto& gmesh = r.model.meshes[static_cast<std::size_t>(mesh_index)];
    ImportedObject o;
    o.origin = std::move(prim->origin);
    o.mesh = std::move(prim->mesh);
    o.uv0 = std::move(prim->uv0);
    o.uv1 = std::move(prim->uv1);
    const GltfMaterial gm = gltf_material(r, prim->material, fmt::format("{}: {}", r.file, o.origin));
    const MetallicRoughness& mr = gm.mr;
    o.material = material_from_metallic_roughness(mr);
    o.slf = !is_pure_emitter(mr);
    keep_textures(o, gm.mr, gm.base_factor, gm.emission_factor, gm.base_colour, gm.emissive, gm.where, r.out.warnings);
    keep_material_maps(o, gm.base_factor, gm.metallic_roughness, gm.normal, gm.where, r.out.warnings);
    const std::string base = !node.name.empty() ? node.name : gmesh.name;
    const std::string stem = gmesh.primitives.size() > 1
                                 ? fmt::format("{}:{}", base.empty() ? fmt::format("node{}", node_index) : base, prim_index)
                                 : base;
    o.name = unique_name(r.object_names, stem, fmt::format("node{}", node_index));
    r.out.objects.push_back(std::move(o));
}

Vec3f unit_or_zero(const Vec3f& v) {
    const float n = v.norm();
    return n > 0 && std::isfinite(n) ? Vec3f(v / n) : Vec3f::Zero();
}

void read_light(GltfReader& r, int node_index, const Transform& world) {
    const auto& node = r.model.nodes[static_cast<std::size_t>(node_index)];
    auto ext = node.extensions.find("KHR_lights_punctual");
    if (ext == node.extensions.end()) return;
    const std::string where = fmt::format("{}: {}, KHR_lights_punctual", r.file, r.gltf.node_label(node_index));
    const auto& li = ext->second.Get("light");
    if (!li.IsInt()) throw Error(where, "a light index", "none");
    const int index = li.GetNumberAsInt();
    if (index < 0 || static_cast<std::size_t>(index) >= r.model.lights.size())
        throw Error(where, fmt::format("a light index below {}", r.model.lights.size()), std::to_string(index));
    const auto& gl = r.model.lights[static_cast<std::size_t>(index)];
    ImportedLight l;
    const Vec3f power = factor3(gl.color, Vec3f::Ones()) * float(gl.intensity);
    l.position = world.translation;
    l.direction = unit_or_zero(world.linear * Vec3f(0, 0, -1));  // lights shine along their -z
    if (gl.type == "point") {
        l.type = ImportedLight::Type::Point;
        l.intensity = power;
    } else if (gl.type == "spot") {
        l.type = ImportedLight::Type::Spot;
        l.intensity = power;
        l.inner_cone_deg = degrees(float(gl.spot.innerConeAngle));
        l.outer_cone_deg = degrees(float(gl.spot.outerConeAngle));
    } else if (gl.type == "directional") {
        l.type = ImportedLight::Type::Directional;
        l.irradiance = power;
    } else {
        r.out.warnings.push_back(fmt::format("{}: light type '{}' skipped", where, gl.type));
        return;
    }
    if (l.type != ImportedLight::Type::Point && l.direction.isZero()) {
        r.out.warnings.push_back(where + ": a light with a degenerate direction, skipped");
        return;
    }
    if (gl.range > 0) r.out.warnings.push_back(fmt::format("{}: range {} ignored (inverse-square falloff)", where, gl.range));
    l.name = unique_name(r.light_names, !node.name.empty() ? node.name : gl.name, fmt::format("light{}", index));
    r.out.lights.push_back(l);
}

void read_camera(GltfReader& r, int node_index, const Transform& world) {
    const auto& node = r.model.nodes[static_cast<std::size_t>(node_index)];
    const std::string where = fmt::format("{}: {}", r.file, r.gltf.node_label(node_index));
    if (static_cast<std::size_t>(node.camera) >= r.model.cameras.size())
        throw Error(where, fmt::format("a camera index below {}", r.model.cameras.size()), std::to_string(node.camera));
    const auto& gc = r.model.cameras[static_cast<std::size_t>(node.camera)];
    if (gc.type != "perspective") {
        r.out.warnings.push_back(fmt::format("{}: {} camera '{}' skipped (only perspective cameras)", where, gc.type, gc.name));
        return;
    }
    const Vec3f forward = unit_or_zero(world.linear * Vec3f(0, 0, -1)), up = unit_or_zero(world.linear * Vec3f(0, 1, 0));
    if (forward.isZero() || !(forward.cross(up).norm() > 1e-3f)) {
        r.out.warnings.push_back(where + ": a camera with a degenerate orientation, skipped");
        return;
    }
    const float fov = degrees(float(gc.perspective.yfov));
    SceneCamera c = camera_looking(world.translation, forward, up, fov, float(gc.perspective.aspectRatio));
    if (c.fov_deg != fov) r.out.warnings.push_back(fmt::format("{}: yfov {} degrees clamped to {}", where, fov, c.fov_deg));
    c.name = unique_name(r.camera_names, !node.name.empty() ? node.name : gc.name, fmt::format("camera{}", node.camera));
    r.out.cameras.push_back(c);
}

void read_node(GltfReader& r, int n, const Transform& world) {
    const auto& node = r.model.nodes[static_cast<std::size_t>(n)];
    if (const int mesh = r.gltf.node_mesh(n, r.out.warnings); mesh >= 0)
        for (std::size_t p = 0; p < r.gltf.primitive_count(mesh); ++p) read_primitive(r, n, mesh, static_cast<int>(p), world);
    if (node.camera >= 0) read_camera(r, n, world);
    read_light(r, n, world);
}

}  // namespace

ImportedScene read_gltf(const fs::path& path) {
    ImportedScene out;
    out.source = path;
    out.format = "glTF";
    const GltfFile gltf(path);
    out.warnings = gltf.load_warnings();
    GltfReader r{gltf, gltf.model(), gltf.file(), out, {}, {}, {}, {}, {}, {}, {}};
    gltf.for_each_node([&](int n, const Transform& world) { read_node(r, n, world); });
    return out;
}

ImportedScene read_scene_file(const fs::path& path) {
    const std::string ext = lower_extension(path);
    if ((ext == ".gltf" || ext == ".glb") && is_gltf1_file(path)) {
        // glTF 1.0: tinygltf reads 2.0 only; Assimp's glTF importer reads 1.0 (+y up, metres too).
        ImportedScene scene;
        try {
            scene = read_assimp(path);
        } catch (const Error& e) {
            throw Error(path.string(), "a glTF 1.0 file Assimp can read (glTF 1.0 is read through Assimp only)",
                        fmt::format("{}; convert it to glTF 2.0 (e.g. `npx gltf-pipeline -i FILE -o NEW.gltf`, or Blender)", e.what()));
        }
        scene.format = "glTF 1.0 (Assimp)";
        scene.warnings.push_back(path.string() + ": glTF 1.0, read through Assimp");
        return scene;
    }
    if (ext == ".gltf" || ext == ".glb") return read_gltf(path);
    return read_assimp(path);
}

// --- Lightmaps -------------------------------------------------------------------------------

namespace {

// The file's uvs carry an SLF when they pass atlas_is_usable() at the object's atlas size and at
// the resolution load_scene() validates them at (kOverlapCheckSize): overlaps finer than the
// object's texels would be refused there.
bool usable_at(const Mesh& mesh, int side) {
    return atlas_is_usable(mesh, side, side) &&
           (side == kOverlapCheckSize || atlas_is_usable(mesh, kOverlapCheckSize, kOverlapCheckSize));
}

// One object's lightmap at `density` texels per metre. `regenerate`: the object already has a
// generated atlas (an earlier round of the texel budget): generate it again from its mesh.
// `warning` receives a line when the atlas limit lowered the density.
void assign_lightmap(ImportedObject& o, const ImportOptions& options, float density, int max_side, bool regenerate,
                     const std::string& file, std::string& warning) {
    const std::pair<const std::vector<Vec2f>*, UvSource> candidates[] = {{&o.uv1, UvSource::Texcoord1}, {&o.uv0, UvSource::Texcoord0}};
    warning.clear();
    if (!o.slf) {  // a pure emitter carries no SLF: the file's uvs as they are, or zeros
        o.mesh.uvs = !o.uv1.empty() ? o.uv1 : !o.uv0.empty() ? o.uv0 : std::vector<Vec2f>(o.mesh.positions.size(), Vec2f::Zero());
        o.uv_source = !o.uv1.empty() ? UvSource::Texcoord1 : !o.uv0.empty() ? UvSource::Texcoord0 : UvSource::None;
        o.atlas_size = kMinAtlas;
        return;
    }
    const std::string label = fmt::format("object '{}' ({})", o.name, o.origin);
    for (const auto& [uvs, source] : candidates) {
        if (regenerate || uvs->empty()) continue;
        o.mesh.uvs = *uvs;
        const int side = atlas_side_for(o.mesh, density, std::min(kMinAtlas, max_side), max_side);
        const bool trusted = !options.check_lightmap_uvs && source == UvSource::Texcoord1;
        if (trusted || usable_at(o.mesh, side)) {
            o.uv_source = source;
            o.atlas_size = side;
            o.texel_density = atlas_texel_density(o.mesh, side);
            if (side == options.max_atlas_size && max_side == options.max_atlas_size && o.texel_density < density * 0.999f)
                warning = fmt::format("{}: {} atlas at the largest side, {} texels: {:.4g} texels per metre instead of {:.4g}", label,
                                      uv_source_name(source), side, o.texel_density, density);
            return;
        }
    }
    o.mesh.uvs.clear();
    o.mesh.tangents.clear();
    AtlasOptions ao;
    ao.texel_density = density;
    ao.max_size = max_side;
    ao.min_size = std::min(kMinAtlas, max_side);
    ao.fit_density = true;
    GeneratedAtlas g = generate_atlas(o.mesh, ao, fmt::format("{}: {}", file, label));
    // The scene's atlases are square: pad W x H to S x S (uv scaled so texel centres stay put).
    const int side = std::max(g.width, g.height);
    const Vec2f scale(float(g.width) / float(side), float(g.height) / float(side));
    for (auto& uv : g.mesh.uvs) uv = uv.cwiseProduct(scale);
    o.mesh = std::move(g.mesh);
    o.uv_source = UvSource::Generated;
    o.atlas_size = side;
    o.charts = g.charts;
    o.texel_density = float(g.texel_density);
    if (g.texel_density < density * 0.999 && max_side == options.max_atlas_size)
        warning = fmt::format(
            "{}: generated atlas of {} x {} texels at {:.4g} texels per metre instead of {:.4g} (at most {} texels a side)", label,
            g.width, g.height, g.texel_density, density, options.max_atlas_size);
}

// An object's triangles in two halves of equal area, cut across the longest axis of their
// centroids' bounding box (each half at least one triangle): two atlas pages. Vertices are
// compacted; uvs, tangents and the file's uv sets dropped (a page's atlas is generated).
std::array<ImportedObject, 2> split_in_two(const ImportedObject& o) {
    const Mesh& m = o.mesh;
    const std::size_t nt = m.triangles.size();
    std::vector<Vec3f> centroid(nt);
    std::vector<double> area(nt);
    Eigen::AlignedBox3f box;
    for (std::size_t t = 0; t < nt; ++t) {
        const auto& tri = m.triangles[t];
        centroid[t] = (m.positions[tri[0]] + m.positions[tri[1]] + m.positions[tri[2]]) / 3.0f;
        area[t] = 0.5 * double((m.positions[tri[1]] - m.positions[tri[0]]).cross(m.positions[tri[2]] - m.positions[tri[0]]).norm());
        box.extend(centroid[t]);
    }
    Eigen::Index axis = 0;
    box.sizes().maxCoeff(&axis);
    std::vector<std::uint32_t> order(nt);
    for (std::size_t t = 0; t < nt; ++t) order[t] = static_cast<std::uint32_t>(t);
    std::stable_sort(order.begin(), order.end(), [&](std::uint32_t a, std::uint32_t b) { return centroid[a][axis] < centroid[b][axis]; });
    double total = 0;
    for (double a : area) total += a;
    std::size_t cut = 0;
    for (double sum = 0; cut + 1 < nt && sum + area[order[cut]] <= total / 2; ++cut) sum += area[order[cut]];
    cut = std::clamp<std::size_t>(cut, 1, nt - 1);
    std::array<ImportedObject, 2> half;
    for (int h = 0; h < 2; ++h) {
        ImportedObject& p = half[static_cast<std::size_t>(h)];
        p.name = o.name;
        p.origin = o.origin;
        p.material = o.material;
        p.slf = o.slf;
        p.uv_source = UvSource::Generated;  // the next assignment generates its atlas
        std::vector<std::uint32_t> remap(m.positions.size(), ~0u);
        const std::size_t from = h == 0 ? 0 : cut, to = h == 0 ? cut : nt;
        std::vector<std::uint32_t> tris(order.begin() + std::ptrdiff_t(from), order.begin() + std::ptrdiff_t(to));
        std::sort(tris.begin(), tris.end());  // the file's triangle order within a page
        for (std::uint32_t t : tris) {
            TriangleIndices out{};
            for (std::size_t k = 0; k < 3; ++k) {
                const std::uint32_t v = m.triangles[t][k];
                if (remap[v] == ~0u) {
                    remap[v] = static_cast<std::uint32_t>(p.mesh.positions.size());
                    p.mesh.positions.push_back(m.positions[v]);
                    if (m.has_normals()) p.mesh.normals.push_back(m.normals[v]);
                }
                out[k] = remap[v];
            }
            p.mesh.triangles.push_back(out);
        }
    }
    return half;
}

// Runs body(i) for every i in [0, n) in parallel; rethrows the first failure in index order.
void for_each_object(std::size_t n, const std::function<void(std::size_t)>& body) {
    std::vector<std::exception_ptr> errors(n);
    parallel_for(n, 1, [&](std::size_t b, std::size_t e) {
        for (std::size_t i = b; i < e; ++i) {
            try {
                body(i);
            } catch (...) {
                errors[i] = std::current_exception();
            }
        }
    });
    for (auto& err : errors)
        if (err) std::rethrow_exception(err);
}

}  // namespace

void assign_lightmaps(ImportedScene& scene, const ImportOptions& options) {
    SLF_CHECK(options.texel_density > 0 && std::isfinite(options.texel_density), "texel density > 0");
    SLF_CHECK(options.max_atlas_size >= 4);
    SLF_CHECK(options.texel_budget >= 0);
    const std::string file = scene.source.string();
    std::size_t n = scene.objects.size();
    std::vector<std::string> warnings(n);
    std::vector<float> density(n, options.texel_density);
    std::vector<int> max_side(n, options.max_atlas_size);
    std::vector<bool> redo(n, true);
    auto assign = [&] {
        for_each_object(n, [&](std::size_t i) {
            if (!redo[i]) return;
            ImportedObject& o = scene.objects[i];
            assign_lightmap(o, options, density[i], max_side[i], o.uv_source == UvSource::Generated, file, warnings[i]);
        });
    };
    auto texels = [&] {
        std::int64_t total = 0;
        for (const auto& o : scene.objects)
            if (o.slf) total += std::int64_t(o.atlas_size) * o.atlas_size;
        return total;
    };
    assign();
    // Atlas pages: an object whose generated atlas got a lower density than asked is cut in two
    // (split_in_two) and each half gets an atlas of its own, again until every page has the
    // density or the object has options.max_pages pages. Pages are objects of the scene (the
    // renderer and the package carry them as they carry any object), named NAME.page1 ...
    std::vector<std::size_t> source(n);
    for (std::size_t i = 0; i < n; ++i) source[i] = i;
    std::vector<int> pages(n, 1);
    for (bool split = options.max_pages > 1; split;) {
        split = false;
        std::vector<ImportedObject> next;
        std::vector<std::size_t> next_source;
        std::vector<std::string> next_warnings;
        std::vector<bool> fresh;
        for (std::size_t i = 0; i < n; ++i) {
            ImportedObject& o = scene.objects[i];
            const bool lowered = o.slf && o.uv_source == UvSource::Generated && o.texel_density < options.texel_density * 0.999f;
            if (lowered && pages[source[i]] < options.max_pages && o.mesh.triangles.size() >= 2) {
                for (auto& half : split_in_two(o)) {
                    next.push_back(std::move(half));
                    next_source.push_back(source[i]);
                    next_warnings.emplace_back();
                    fresh.push_back(true);
                }
                ++pages[source[i]];
                split = true;
            } else {
                next.push_back(std::move(o));
                next_source.push_back(source[i]);
                next_warnings.push_back(std::move(warnings[i]));
                fresh.push_back(false);
            }
        }
        scene.objects = std::move(next);
        source = std::move(next_source);
        warnings = std::move(next_warnings);
        n = scene.objects.size();
        density.assign(n, options.texel_density);
        max_side.assign(n, options.max_atlas_size);
        redo = fresh;
        if (split) assign();
    }
    if (n != pages.size()) {  // names: NAME.pageK, unique among the objects
        std::set<std::string> used;
        for (std::size_t i = 0; i < n; ++i)
            if (pages[source[i]] == 1) used.insert(scene.objects[i].name);
        std::vector<int> k(pages.size(), 0);
        for (std::size_t i = 0; i < n; ++i) {
            if (pages[source[i]] == 1) continue;
            ImportedObject& o = scene.objects[i];
            const int page = ++k[source[i]];
            const std::string base = o.name;
            o.name = unique_name(used, fmt::format("{}.page{}", base, page), base);
            o.origin = fmt::format("{}, atlas page {} of {}", o.origin, page, pages[source[i]]);
            if (page == pages[source[i]]) {
                float lowest = options.texel_density;
                for (std::size_t j = 0; j < n; ++j)
                    if (source[j] == source[i]) lowest = std::min(lowest, scene.objects[j].texel_density);
                scene.warnings.push_back(
                    fmt::format("{}: object '{}': {} atlas pages ({}.page1 ... {}.page{}), {:.4g} texels per metre or more", file, base,
                                pages[source[i]], base, base, page, lowest));
            }
        }
    }
    const std::int64_t requested = texels();
    double factor = 1;
    // The budget: one factor s for every object's density, its side capped at s times the side it
    // had (file atlases: the power of two at or below, as atlas_side_for rounds), so that every
    // round lowers the sum.
    for (int round = 0; options.texel_budget > 0 && round < 4 && texels() > options.texel_budget; ++round) {
        const double s = std::sqrt(double(options.texel_budget) / double(texels())) * (round >= 2 ? 0.95 : 1.0);
        factor *= s;
        for (std::size_t i = 0; i < n; ++i) {
            const ImportedObject& o = scene.objects[i];
            redo[i] = o.slf && o.atlas_size > kMinAtlas;
            if (!redo[i]) continue;
            density[i] = float(std::max(1e-9, double(o.texel_density > 0 ? o.texel_density : density[i]) * s));
            int cap = std::max(kMinAtlas, static_cast<int>(std::floor(o.atlas_size * s)));
            if (o.uv_source != UvSource::Generated) cap = std::max(kMinAtlas, 1 << static_cast<int>(std::floor(std::log2(double(cap)))));
            max_side[i] = std::min(cap, options.max_atlas_size);
        }
        assign();
    }
    for (const auto& w : warnings)
        if (!w.empty()) scene.warnings.push_back(file + ": " + w);
    if (options.texel_budget > 0 && requested > options.texel_budget)
        scene.warnings.push_back(fmt::format("{}: texel budget {}: densities scaled by {:.3g}, {} texels instead of {}{}", file,
                                             options.texel_budget, factor, texels(), requested,
                                             texels() > options.texel_budget ? " (every atlas at least 16 texels a side)" : ""));
}

// --- Scene JSON and writing ------------------------------------------------------------------

namespace {

constexpr double kSnapToZero = 1e-6;  // |values| below this are written as 0 (float noise of rotations)

// Floats as the shortest decimal that reads back as the same float (0.8, not 0.800000011920929).
double tidy(float v) {
    if (!(std::abs(v) >= kSnapToZero)) return 0.0;
    return std::stod(fmt::format("{}", v));
}
json vec_json(const Vec3f& v) { return json::array({tidy(v.x()), tidy(v.y()), tidy(v.z())}); }

// JSON on one line with spaces after separators: {"a": [1, 2], "b": 3}.
std::string one_line(const json& j) {
    std::string out;
    if (j.is_object()) {
        for (auto it = j.begin(); it != j.end(); ++it)
            out += (out.empty() ? "{" : ", ") + json(it.key()).dump() + ": " + one_line(it.value());
        return out.empty() ? "{}" : out + "}";
    }
    if (j.is_array()) {
        for (const auto& e : j) out += (out.empty() ? "[" : ", ") + one_line(e);
        return out.empty() ? "[]" : out + "]";
    }
    return j.dump();
}

// Indented JSON whose small leaves stay on one line (vectors, materials): easy to edit by hand.
void write_pretty(std::string& out, const json& j, int depth) {
    constexpr std::size_t kOneLine = 100;
    const std::string flat = one_line(j);
    const bool leaf = std::all_of(j.begin(), j.end(), [](const json& e) { return e.is_primitive() || one_line(e).size() < 40; });
    if (j.is_primitive() || j.empty() || (leaf && flat.size() + 2 * std::size_t(depth) < kOneLine)) {
        out += flat;
        return;
    }
    const std::string pad(2 * std::size_t(depth + 1), ' ');
    bool first = true;
    out += j.is_object() ? "{\n" : "[\n";
    for (auto it = j.begin(); it != j.end(); ++it) {
        out += (first ? "" : ",\n") + pad;
        first = false;
        if (j.is_object()) out += json(it.key()).dump() + ": ";
        write_pretty(out, it.value(), depth + 1);
    }
    out += "\n" + std::string(2 * std::size_t(depth), ' ') + (j.is_object() ? "}" : "]");
}

json material_json(const SurfaceMaterial& m) {
    return {{"diffuse", vec_json(m.diffuse)},
            {"specular", tidy(m.specular)},
            {"roughness", tidy(m.roughness)},
            {"mirror", tidy(m.mirror)},
            {"emission", vec_json(m.emission)}};
}

json texture_json(const ImportedTexture& t, const ImportedScene& scene, const std::string& folder) {
    json j = {{"file", folder + "/" + scene.images[static_cast<std::size_t>(t.image)].file_name}};
    if (t.wrap_s != WrapMode::Repeat || t.wrap_t != WrapMode::Repeat)
        j["wrap"] = t.wrap_s == t.wrap_t ? json(wrap_mode_name(t.wrap_s))
                                         : json::array({wrap_mode_name(t.wrap_s), wrap_mode_name(t.wrap_t)});
    if (!t.transform.is_identity()) {
        const UvTransform& x = t.transform;
        j["transform"] = {{"offset", json::array({tidy(x.offset.x()), tidy(x.offset.y())})},
                          {"rotation", tidy(x.rotation)},
                          {"scale", json::array({tidy(x.scale.x()), tidy(x.scale.y())})}};
    }
    return j;
}

// The object's material: with kept textures, the colours are the textures' factors.
json object_material_json(const ImportedObject& o, const ImportedScene& scene, const std::string& folder) {
    json j = material_json(o.material);
    if (o.diffuse_texture.kept()) {
        j["diffuse"] = vec_json(o.diffuse_texture.factor);
        j["diffuse_texture"] = texture_json(o.diffuse_texture, scene, folder);
    }
    if (o.emission_texture.kept()) {
        j["emission"] = vec_json(o.emission_texture.factor);
        j["emission_texture"] = texture_json(o.emission_texture, scene, folder);
    }
    if (o.metallic_roughness_texture.kept()) {  // the metallic-roughness form: diffuse is the base colour
        j.erase("specular");
        j.erase("roughness");
        if (!o.diffuse_texture.kept()) j["diffuse"] = vec_json(o.base_colour);
        json t = texture_json(o.metallic_roughness_texture, scene, folder);
        t["metallic"] = tidy(o.metallic_roughness_texture.factor.z());
        t["roughness"] = tidy(o.metallic_roughness_texture.factor.y());
        j["metallic_roughness_texture"] = t;
    }
    if (o.normal_texture.kept()) {
        json t = texture_json(o.normal_texture, scene, folder);
        if (o.normal_texture.factor.x() != 1) t["scale"] = tidy(o.normal_texture.factor.x());
        j["normal_texture"] = t;
    }
    return j;
}

json light_json(const ImportedLight& l) {
    switch (l.type) {
    case ImportedLight::Type::Point:
        return {{"type", "point"}, {"name", l.name}, {"position", vec_json(l.position)}, {"intensity", vec_json(l.intensity)}};
    case ImportedLight::Type::Spot:
        return {{"type", "spot"},
                {"name", l.name},
                {"position", vec_json(l.position)},
                {"direction", vec_json(l.direction)},
                {"intensity", vec_json(l.intensity)},
                {"inner_cone_deg", tidy(l.inner_cone_deg)},
                {"outer_cone_deg", tidy(l.outer_cone_deg)}};
    case ImportedLight::Type::Directional: break;
    }
    return {{"type", "directional"}, {"name", l.name}, {"direction", vec_json(l.direction)}, {"irradiance", vec_json(l.irradiance)}};
}

json camera_json(const SceneCamera& c) {
    return {{"name", c.name},       {"position", vec_json(c.position)}, {"look_at", vec_json(c.look_at)},
            {"up", vec_json(c.up)}, {"fov_deg", tidy(c.fov_deg)},       {"width", c.width},
            {"height", c.height}};
}

// A portable file name for an object (portable_file_name), not hidden, unique ignoring case.
std::string mesh_file_name(const std::string& name, std::set<std::string>& used_lower, const char* extension = ".obj") {
    std::string stem = portable_file_name(name);
    if (stem.size() > kMaxFileStem) stem.resize(kMaxFileStem);
    if (stem.empty() || stem[0] == '.') stem = "_" + stem;
    std::string file = stem;
    auto lower = [](std::string s) {
        std::transform(s.begin(), s.end(), s.begin(), [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
        return s;
    };
    for (int k = 1; used_lower.count(lower(file)); ++k) file = fmt::format("{}-{}", stem, k);
    used_lower.insert(lower(file));
    return file + extension;
}

// A folder beside the output, removed unless commit() moved its contents into place.
class StagingFolder {
public:
    explicit StagingFolder(fs::path path) : m_path(std::move(path)) {
        std::error_code ec;
        fs::remove_all(m_path, ec);
        fs::create_directories(m_path, ec);
        if (ec) throw Error(m_path.string(), "a writable folder for the import", ec.message());
    }
    ~StagingFolder() {
        std::error_code ec;
        fs::remove_all(m_path, ec);
    }
    StagingFolder(const StagingFolder&) = delete;
    StagingFolder& operator=(const StagingFolder&) = delete;
    const fs::path& path() const { return m_path; }

private:
    fs::path m_path;
};

void rename_or_throw(const fs::path& from, const fs::path& to) {
    std::error_code ec;
    fs::rename(from, to, ec);
    if (ec) throw Error(to.string(), "a writable location", ec.message());
}

}  // namespace

std::string imported_scene_json(const ImportedScene& scene, const std::vector<std::string>& mesh_files,
                                const std::string& texture_folder) {
    SLF_CHECK(mesh_files.size() == scene.objects.size());
    json objects = json::array(), lights = json::array(), cameras = json::array();
    for (std::size_t i = 0; i < scene.objects.size(); ++i) {
        const ImportedObject& o = scene.objects[i];
        json j = {{"name", o.name},
                  {"mesh", mesh_files[i]},
                  {"atlas_size", o.atlas_size},
                  {"material", object_material_json(o, scene, texture_folder)}};
        if (!o.slf) j["slf"] = false;
        objects.push_back(std::move(j));
    }
    for (const auto& l : scene.lights) lights.push_back(light_json(l));
    for (const auto& c : scene.cameras) cameras.push_back(camera_json(c));
    const json root = {{"version", 1}, {"objects", objects}, {"lights", lights}, {"cameras", cameras}};
    std::string text;
    write_pretty(text, root, 0);
    return text + "\n";
}

ImportReport write_imported_scene(const ImportedScene& scene, const fs::path& json_path) {
    if (std::none_of(scene.objects.begin(), scene.objects.end(), [](const ImportedObject& o) { return o.slf; }))
        throw Error(scene.source.string(), "at least one mesh that is not a pure emitter (to carry an SLF)",
                    scene.objects.empty() ? "no triangle meshes" : "only emitters");
    const fs::path folder = json_path.parent_path().empty() ? fs::path(".") : json_path.parent_path();
    const std::string meshes_name = json_path.stem().string() + ".meshes";
    const std::string textures_name = json_path.stem().string() + ".textures";
    std::error_code ec;
    fs::create_directories(folder, ec);
    StagingFolder staging(folder / fmt::format(".{}.import.tmp{}", json_path.filename().string(), ::getpid()));
    fs::create_directories(staging.path() / meshes_name, ec);
    if (ec) throw Error((staging.path() / meshes_name).string(), "a writable folder", ec.message());

    ImportReport report;
    report.scene = json_path;
    report.meshes = folder / meshes_name;
    report.format = scene.format;
    report.lights = scene.lights.size();
    report.cameras = scene.cameras.size();
    report.warnings = scene.warnings;
    std::set<std::string> used;
    std::vector<std::string> files, relative;
    auto textured = [](const ImportedObject& o) {
        return (o.diffuse_texture.kept() || o.emission_texture.kept() || o.metallic_roughness_texture.kept() ||
                o.normal_texture.kept()) &&
               o.mesh.material_uvs.size() == o.mesh.positions.size();
    };
    for (const auto& o : scene.objects) {
        files.push_back(mesh_file_name(o.name, used, textured(o) ? ".glb" : ".obj"));
        relative.push_back(meshes_name + "/" + files.back());
        report.objects.push_back({o.name, relative.back(), o.mesh.vertex_count(), o.mesh.triangles.size(), uv_source_name(o.uv_source),
                                  o.atlas_size, o.texel_density, o.slf, o.material.is_emissive()});
        if (o.slf) report.texels += std::int64_t(o.atlas_size) * o.atlas_size;
    }
    for_each_object(scene.objects.size(), [&](std::size_t i) {
        const ImportedObject& o = scene.objects[i];
        const bool tangents = o.normal_texture.kept() && o.mesh.material_tangents.size() == o.mesh.positions.size();
        if (textured(o))
            write_mesh(staging.path() / meshes_name / files[i], triangle_mesh_of(o.mesh), o.name, &o.mesh.material_uvs,
                       tangents ? &o.mesh.material_tangents : nullptr);
        else write_obj(staging.path() / meshes_name / files[i], triangle_mesh_of(o.mesh));
    });
    if (!scene.images.empty()) {
        fs::create_directories(staging.path() / textures_name, ec);
        if (ec) throw Error((staging.path() / textures_name).string(), "a writable folder", ec.message());
        for (const auto& img : scene.images) {
            const std::string text(img.bytes.begin(), img.bytes.end());
            write_file_atomic(staging.path() / textures_name / img.file_name, text);
        }
        report.textures = folder / textures_name;
        report.texture_files = scene.images.size();
    }
    write_file_atomic(staging.path() / json_path.filename(), imported_scene_json(scene, relative, textures_name));

    // Into place: the mesh folder (an older one moved into the staging folder, removed with it),
    // then the scene file, which only now refers to them.
    const fs::path final_meshes = folder / meshes_name;
    if (fs::exists(final_meshes, ec)) rename_or_throw(final_meshes, staging.path() / "previous.meshes");
    rename_or_throw(staging.path() / meshes_name, final_meshes);
    const fs::path final_textures = folder / textures_name;
    if (fs::exists(final_textures, ec)) rename_or_throw(final_textures, staging.path() / "previous.textures");
    if (!scene.images.empty()) rename_or_throw(staging.path() / textures_name, final_textures);
    rename_or_throw(staging.path() / json_path.filename(), json_path);
    return report;
}

ImportReport import_scene(const fs::path& input, const fs::path& json_path, const ImportOptions& options) {
    auto t0 = std::chrono::steady_clock::now();
    ImportedScene scene = read_scene_file(input);
    const double t_read = seconds_since(t0);
    t0 = std::chrono::steady_clock::now();
    assign_lightmaps(scene, options);
    const double t_lightmaps = seconds_since(t0);
    t0 = std::chrono::steady_clock::now();
    ImportReport report = write_imported_scene(scene, json_path);
    report.seconds_read = t_read;
    report.seconds_lightmaps = t_lightmaps;
    report.seconds_write = seconds_since(t0);
    return report;
}

}  // namespace slf
