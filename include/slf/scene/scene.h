// Scenes for the bake (normative schema: docs/file-formats.md, "Scene files").
//
// A scene is the object that carries the SLF (a mesh with a UV atlas), the environment around it
// (meshes, quads and boxes, each with a diffuse colour, a mirror fraction and optionally an
// emission), quad area lights, an optional environment (constant radiance or an equirectangular
// EXR map) and named cameras. World space is right-handed with +z up; lengths in metres.
#pragma once

#include "slf/scene/mesh.h"
#include "slf/scene/texture.h"

#include <filesystem>
#include <optional>
#include <string>
#include <vector>

namespace slf {

// A surface's reflectance: (1 - mirror) * (Lambert(diffuse) + GGX specular) + mirror * perfect
// mirror. specular = 0 means no glossy lobe (the default); roughness is the GGX alpha.
//
// Textured materials (docs/file-formats.md, "material"): with a diffuse (emission) texture, the
// diffuse colour (emission) at a surface point is the texture evaluated at its material uv
// (Mesh::material_uvs, TEXCOORD_0) -- the texture's factor (the scene file's "diffuse") times the
// filtered image. `diffuse` and `emission` then hold factor x the image's mean: what every reader
// that does not sample textures (the GL diffuse baseline, light selection by power, BTF generation)
// sees. Only the path tracer and the albedo-detail stage of the renderers sample textures.
struct SurfaceMaterial {
    Vec3f diffuse{0.5f, 0.5f, 0.5f};
    float mirror = 0;
    float specular = 0;  // Schlick F0 of the GGX lobe
    float roughness = 0.3f;
    Vec3f emission = Vec3f::Zero();                                            // radiance leaving the surface (both sides)
    std::shared_ptr<const MaterialTexture> diffuse_texture, emission_texture;  // null: untextured
    // glTF's metallic-roughness form (docs/file-formats.md, "material"): with this texture the
    // diffuse colour (diffuse_texture's factor, or base_colour) is the base colour, and at each
    // point metallic m = B x factor.z, perceptual roughness r = G x factor.y (the texture's factor is
    // (1, roughnessFactor, metallicFactor), linear data) give diffuse, specular and roughness by
    // metallic_roughness_lobes(). `diffuse`, `specular` and `roughness` then hold the lobes of the
    // textures' means. Read with MaterialTexture::evaluate_exact.
    std::shared_ptr<const MaterialTexture> metallic_roughness_texture;
    Vec3f base_colour = Vec3f::Ones();  // the base colour without a diffuse texture (metallic-roughness form)
    // A tangent-space normal map (ColourSpace::Normal, factor (scale, scale, 1)) perturbing the
    // shading normal of the BSDF in the path tracer (docs/conventions.md, "Normal maps"); it needs
    // the mesh's material tangents (Mesh::material_tangents).
    std::shared_ptr<const MaterialTexture> normal_texture;

    bool is_emissive() const { return emission.maxCoeff() > 0; }
    bool is_textured() const { return diffuse_texture || emission_texture || metallic_roughness_texture || normal_texture; }
};

// glTF 2.0's metallic-roughness model (3.9.2) as the scene's lobes, inputs clamped to [0, 1]:
// diffuse = base (1 - m), specular (Schlick F0) = 0.04 (1 - m) + m luminance(base), roughness
// (GGX alpha) = max(1e-3, r^2). The importer's factors and the path tracer's textured points both
// use it.
struct MetallicRoughnessLobes {
    Vec3f diffuse;
    float specular = 0, roughness = 1;
};
MetallicRoughnessLobes metallic_roughness_lobes(const Vec3f& base_colour, float metallic, float perceptual_roughness);

struct Surface {
    std::string name;
    Mesh mesh;
    SurfaceMaterial material;
};

// A one-sided rectangular emitter corner + s * edge_u + t * edge_v, s, t in [0, 1], emitting
// `radiance` towards edge_u x edge_v.
struct QuadLight {
    std::string name;
    Vec3f corner = Vec3f::Zero();
    Vec3f edge_u = Vec3f::UnitX();
    Vec3f edge_v = Vec3f::UnitY();
    Vec3f radiance = Vec3f::Ones();

    Vec3f normal() const { return edge_u.cross(edge_v).normalized(); }
    float area() const { return edge_u.cross(edge_v).norm(); }
};

// A point light, or a spot light when cos_outer > -1: radiant intensity `intensity` (radiance x
// area per steradian, W/sr in the scene's units) towards directions within the cone about
// `direction`, smoothly falling off between the inner and outer cone (glTF KHR_lights_punctual's
// profile). Delta lights: sampled only by next-event estimation.
struct PointLight {
    std::string name;
    Vec3f position = Vec3f::Zero();
    Vec3f intensity = Vec3f::Ones();
    Vec3f direction = -Vec3f::UnitZ();     // spot axis (unit), the way the light shines
    float cos_inner = -1, cos_outer = -1;  // spot cone; -1: a point light (all directions)

    bool is_spot() const { return cos_outer > -1; }
    // Intensity towards unit direction d (from the light): intensity x the spot falloff.
    Vec3f intensity_towards(const Vec3f& d) const;
};

// A distant light: `irradiance` on a surface facing it, arriving along `direction` (unit, the
// way the light travels).
struct DirectionalLight {
    std::string name;
    Vec3f direction = -Vec3f::UnitZ();
    Vec3f irradiance = Vec3f::Ones();
};

// What rays that leave the scene see. With a map: radiance = scale * map(direction), where the
// map is equirectangular over world directions as Blender's world texture maps it
// (equirect_uv below), turned by rotate_deg about +z. Without one: the constant `radiance`.
struct Environment {
    Vec3f radiance = Vec3f::Zero();
    std::filesystem::path map;  // empty: constant
    float scale = 1;
    float rotate_deg = 0;  // the map turned about +z (counter-clockwise seen from above), as a Mapping node's Z rotation in Blender

    bool is_black() const { return map.empty() && radiance.maxCoeff() <= 0; }
};

// Blender's equirectangular world mapping (Cycles and EEVEE; +z up): for the unit direction d,
// turned by -rotate_deg about +z, u = 0.5 - phi / 2 pi with phi = atan2(d.y, d.x) (so +x is
// at the image's centre column, +y at a quarter of its width, -y at three quarters), wrapped to
// [0, 1), and v = theta / pi with theta = acos(d.z) (row 0 at the zenith, as images are stored).
// shaders/background.frag computes the same.
Vec2f equirect_uv(const Vec3f& d, float rotate_deg);
// The inverse: the unit world direction of map coordinates uv.
Vec3f equirect_direction(const Vec2f& uv, float rotate_deg);

struct SceneCamera {
    std::string name;
    Vec3f position{0, -3, 1};
    Vec3f look_at{0, 0, 1};
    Vec3f up{0, 0, 1};
    float fov_deg = 45;  // vertical
    int width = 320, height = 240;
};

// A surface that carries an SLF in a whole scene (docs/file-formats.md, "objects"), with what
// its precomputation needs.
struct SlfObject {
    Surface surface;            // its mesh has a validated UV atlas
    std::filesystem::path btf;  // empty: it reflects by surface.material (reference outgoing bake)
    float uv_scale = 1;         // BTF tile repetitions across its atlas
    int atlas_size = 0;         // atlas side in texels; 0: from the texel density (atlas_side_for)
    // Its mesh has no usable lightmap atlas (no uvs, uvs outside [0, 1] or overlapping charts):
    // slf precompute generates one (src/atlas) before baking; the per-object bake refuses it.
    bool needs_atlas = false;
};

struct Scene {
    std::string name;  // file path or builtin name, for messages
    Surface object;    // carries the SLF; its mesh has a validated UV atlas (objects[0])
    // Every surface that carries an SLF, `object` first (the single `object` key gives one).
    std::vector<SlfObject> objects;
    std::vector<Surface> surfaces;  // light and occlude the objects, carry no SLF
    std::vector<QuadLight> lights;
    std::vector<PointLight> point_lights;              // "type": "point" and "spot"
    std::vector<DirectionalLight> directional_lights;  // "type": "directional"
    Environment environment;
    std::vector<SceneCamera> cameras;

    const SceneCamera& camera(const std::string& name) const;  // throws slf::Error listing the names
    // Index of the SLF object called `name`; throws slf::Error listing the names.
    std::size_t object_index(const std::string& name) const;
    // The one-object view of a whole scene that the bake works on: `object` = objects[i], every
    // other SLF object joins `surfaces` with its analytic material (a BTF object's `material` is
    // what it shows to the others: the bake carries one BTF at a time).
    Scene for_object(std::size_t i) const;
    // Axis-aligned bounds of everything (object, surfaces, lights).
    void bounds(Vec3f& lo, Vec3f& hi) const;
    // A 64-bit digest of the geometry, materials, lights and environment (checkpoint identity).
    std::uint64_t digest() const;
};

// Atlas side (texels) for a mesh at `texels_per_metre`: sqrt(3D area / uv area) * density,
// rounded to the nearest power of two (in log scale: the renderer filters power-of-two atlases
// with hardware mip maps) and clamped to [min_side, max_side].
int atlas_side_for(const Mesh& mesh, float texels_per_metre, int min_side = 16, int max_side = 2048);
// The texel density (texels per metre) of a mesh's uvs at side x side texels: sqrt(uv area /
// 3D area) * side; 0 for a mesh without area or uv area.
float atlas_texel_density(const Mesh& mesh, int side);

// Loads a scene file; paths in it are relative to the file's folder. Throws slf::Error with the
// file and the JSON path of the offending entry on any problem: missing files, unknown keys,
// wrong types, a mesh without uvs, overlapping UV charts.
Scene load_scene(const std::filesystem::path& path);
// Parses scene JSON text; `where` names it in errors, `base_dir` resolves relative paths.
Scene parse_scene(const std::string& json_text, const std::string& where, const std::filesystem::path& base_dir);

// The built-in scenes (builtin.h) or a file: "cushion-box", "sphere-furnace", or a path.
Scene load_scene_or_builtin(const std::string& name_or_path);

}  // namespace slf
