// Scene import: a designer's scene (glTF 2.0 through tinygltf; FBX, COLLADA, OBJ, PLY ... through
// Assimp) into the project's scene JSON plus one world-space OBJ per object (docs/file-formats.md,
// "Scene files" and "Scene import").
//
// As Filament's gltfio (AssetLoader apart from resource loading) and pbrt-v4 (a plain scene
// description before any renderer object), the readers produce an ImportedScene -- the JSON
// model, in the project's frame (+z up, right-handed, metres) -- and nothing downstream knows
// glTF or Assimp. The stages:
//   1. read_gltf() / read_assimp(): node hierarchy flattened (every node x mesh primitive one
//      object, world space), materials mapped to the scene's SurfaceMaterial, punctual lights, cameras;
//   2. assign_lightmaps(): per object the lightmap atlas -- TEXCOORD_1 when usable, else
//      TEXCOORD_0 when usable, else a generated atlas (slf/atlas/atlas_generator.h);
//   3. write_imported_scene(): scene.json + scene.meshes/NAME.obj, all into a temporary folder
//      renamed into place at the end (a failed import leaves no output behind).
//
// References: Khronos glTF 2.0 Specification (2021), sections 3.5 (node hierarchy, transforms),
// 3.6 (accessors, sparse accessors), 3.7.2 (primitive modes), 3.9 (metallic-roughness material,
// sRGB textures), 3.10 (cameras); KHR_lights_punctual (Khronos 2018); KHR_materials_emissive_strength
// (Khronos 2021); KHR_mesh_quantization (Khronos 2020).
#pragma once

#include "slf/scene/mesh.h"
#include "slf/scene/scene.h"
#include "slf/scene/texture.h"

#include <cstdint>
#include <filesystem>
#include <set>
#include <string>
#include <vector>

namespace slf {

struct ImportOptions {
    float texel_density = 32;   // texels per metre of generated atlases and of atlas_size
    int max_atlas_size = 8192;  // largest atlas side (texels): beyond it an object's density is lowered (a warning)
    // false: a TEXCOORD_1 set is taken as the lightmap without the atlas_is_usable() test (for
    // files whose lightmap uvs are known good; load_scene still validates them).
    bool check_lightmap_uvs = true;
    // Total texels of all SLF objects' atlases (0: no budget): above it every object's density
    // is scaled by one factor until the sum fits (assign_lightmaps; a warning names the factor).
    std::int64_t texel_budget = 0;
    // Largest number of atlas pages per object (1: one atlas, the density lowered to fit): an
    // object whose generated atlas cannot hold the texel density is cut into up to this many
    // pages, each an object with an atlas of its own (assign_lightmaps).
    int max_pages = 1;
};

// Where an object's lightmap uvs came from.
enum class UvSource { Texcoord1, Texcoord0, Generated, None };
const char* uv_source_name(UvSource s);  // "TEXCOORD_1", "TEXCOORD_0", "generated", "none"

// A texture a material keeps: an image of ImportedScene::images, its sampler and transform, the
// factor it multiplies (the scene file's "diffuse" or "emission").
struct ImportedTexture {
    int image = -1;  // -1: none (the material's colour is the factor x the texture's mean, or the factor)
    WrapMode wrap_s = WrapMode::Repeat, wrap_t = WrapMode::Repeat;
    UvTransform transform;
    Vec3f factor = Vec3f::Ones();
    bool kept() const { return image >= 0; }
};

// An image file a kept texture reads, written beside the scene as STEM.textures/file_name.
struct ImportedImage {
    std::string file_name;            // unique (ignoring case), portable
    std::vector<std::uint8_t> bytes;  // the encoded file as it came (PNG, JPEG, ...)
};

struct ImportedObject {
    std::string name;    // unique among the objects
    std::string origin;  // for messages: "node 'Lamp' (3), mesh 'Shade' (1), primitive 0"
    // World space, project frame: positions, normals, triangles. uvs are empty until
    // assign_lightmaps() fills them with the chosen atlas.
    Mesh mesh;
    std::vector<Vec2f> uv0, uv1;  // the file's texture coordinate sets 0 and 1 (empty: none)
    SurfaceMaterial material;     // untextured view: colours are factor x texture mean
    // Kept textures, read at the mesh's material uvs (mesh.material_uvs: TEXCOORD_0, v down).
    ImportedTexture diffuse_texture, emission_texture;
    // Kept material maps (glTF), read at the material uvs too: the metallic-roughness texture
    // (factor (1, roughnessFactor, metallicFactor); the material is then in the metallic-roughness
    // form: diffuse_texture's factor and `base_colour` are the base colour) and the normal map
    // (factor (scale, scale, 1)).
    ImportedTexture metallic_roughness_texture, normal_texture;
    Vec3f base_colour = Vec3f::Ones();  // the base colour factor (metallic-roughness form)
    bool slf = true;                    // false: a pure emitter (emissive, black base colour): lights, carries no SLF
    int atlas_size = 0;
    UvSource uv_source = UvSource::None;
    std::size_t charts = 0;   // of a generated atlas
    float texel_density = 0;  // texels per metre its atlas got: sqrt(uv area x atlas_size^2 / area)
};

// KHR_lights_punctual semantics in the project's frame. Radiometric values are the file's
// photometric ones taken 1:1 as scene units (candela -> W/sr, lux -> W/m^2).
struct ImportedLight {
    enum class Type { Point, Spot, Directional };
    Type type = Type::Point;
    std::string name;                               // unique among the lights
    Vec3f position = Vec3f::Zero();                 // point, spot
    Vec3f direction = -Vec3f::UnitZ();              // spot, directional: unit, the way light travels
    Vec3f intensity = Vec3f::Ones();                // point, spot: radiant intensity (per steradian)
    Vec3f irradiance = Vec3f::Ones();               // directional: at normal incidence
    float inner_cone_deg = 0, outer_cone_deg = 45;  // spot: half-angles from the axis
};

struct ImportedScene {
    std::filesystem::path source;
    std::string format;  // "glTF" or the Assimp importer's name
    std::vector<ImportedObject> objects;
    std::vector<ImportedLight> lights;
    std::vector<SceneCamera> cameras;   // names unique
    std::vector<ImportedImage> images;  // the kept textures' images
    std::vector<std::string> warnings;  // what was skipped or approximated, one line each
};

// --- Building blocks the readers share -------------------------------------------------------

// A metallic-roughness material (glTF 2.0 3.9.2), every factor already multiplied by the mean of
// its texture (colours linear).
struct MetallicRoughness {
    Vec3f base_colour = Vec3f::Ones();
    float metallic = 1, perceptual_roughness = 1;
    Vec3f emission = Vec3f::Zero();  // emissiveFactor x texture x KHR_materials_emissive_strength
};
// The scene's material (docs/file-formats.md, "material"): diffuse = base (1 - metallic);
// specular (Schlick F0) = 0.04 (1 - metallic) + metallic luminance(base); roughness (GGX alpha)
// = max(1e-3, perceptual^2); mirror = metallic when alpha^2 < 0.01 (a polished metal), else 0;
// emission as given. Inputs are clamped to their ranges first.
SurfaceMaterial material_from_metallic_roughness(const MetallicRoughness& m);
// Binds the kept textures `base` and `emissive` (either may be none) to `o`, reading them at its
// TEXCOORD_0 (o.uv0, which becomes o.mesh.material_uvs): the diffuse texture's factor is the
// diffuse colour of `mr` with the base colour factor alone (`base_factor`), the emission
// texture's the emissive factor x strength. Without TEXCOORD_0 nothing is kept (a warning: the
// means in o.material stand).
void keep_textures(ImportedObject& o, const MetallicRoughness& mr, const Vec3f& base_factor, const Vec3f& emission_factor,
                   const ImportedTexture& base, const ImportedTexture& emissive, const std::string& where,
                   std::vector<std::string>& warnings);
// Binds the kept glTF material maps (either may be none) to `o` at its TEXCOORD_0: the
// metallic-roughness texture unless the material is a polished metal (o.material.mirror > 0: its
// means stand, with a warning), which puts the material in the metallic-roughness form (the
// diffuse texture's factor becomes `base_factor`); the normal map. Without TEXCOORD_0 neither (a
// warning).
void keep_material_maps(ImportedObject& o, const Vec3f& base_factor, const ImportedTexture& metallic_roughness,
                        const ImportedTexture& normal, const std::string& where, std::vector<std::string>& warnings);
// Emissive with a black base colour: it lights the scene but carries no SLF ("slf": false).
bool is_pure_emitter(const MetallicRoughness& m);
// A +y-up right-handed frame (glTF, Assimp's default) -> the project's +z-up one:
// (x, y, z) -> (x, -z, y), a rotation by +90 degrees about x.
Eigen::Matrix3f z_up_from_y_up();
// A scene camera at `position` looking along `forward` with `up` (both unit, not parallel):
// 1280 pixels wide, round(1280 / aspect) high (720 when aspect <= 0), the vertical field of view
// clamped to the scene parser's [1, 170] degrees. Name left empty.
SceneCamera camera_looking(const Vec3f& position, const Vec3f& forward, const Vec3f& up, float yfov_deg, float aspect);
// `base` (`fallback` when empty) made unique among `used` by appending .1, .2, ...; inserted.
std::string unique_name(std::set<std::string>& used, const std::string& base, const std::string& fallback);

// --- Readers ---------------------------------------------------------------------------------

// glTF 2.0 (.gltf, .glb). Throws slf::Error naming the file and the node / mesh / accessor on a
// missing buffer, an unsupported required extension, a non-triangle primitive, non-finite
// positions, a cycle in the node hierarchy or an out-of-range index.
ImportedScene read_gltf(const std::filesystem::path& path);
// Any other format Assimp reads. The file's axes come from its metadata where Assimp exposes them
// (FBX: UpAxis, UpAxisSign, FrontAxis, FrontAxisSign, CoordAxis, CoordAxisSign, UnitScaleFactor);
// otherwise +y up in metres (COLLADA: Assimp has already applied <up_axis> and <unit>).
ImportedScene read_assimp(const std::filesystem::path& path);
// read_gltf for .gltf / .glb, read_assimp otherwise.
ImportedScene read_scene_file(const std::filesystem::path& path);

// Chooses or generates every SLF object's lightmap atlas and its atlas_size (pure emitters get
// file uvs or none). Any unit, any size: an object whose atlas would exceed
// options.max_atlas_size at the texel density gets a lower density (a file atlas: the largest
// side; a generated one: AtlasOptions::fit_density) and a warning naming it and the density it
// got. With options.texel_budget, when the objects' texels sum above it, every SLF object's
// density is scaled by sqrt(budget / sum) and its atlas chosen again (generated atlases
// regenerated), up to four rounds (the last ones 5 % lower: sides round to powers of two and to
// at least 16 texels); a warning gives the factor and the total. Throws slf::Error naming the
// object only when no density fits (too many charts for one atlas).
// With options.max_pages > 1, before the budget: an object whose generated atlas got a lower
// density is cut in two halves of equal area across the longest axis of its triangles'
// centroids, and each half gets its own atlas at the requested density; halves that still get
// less are cut again, until the object has max_pages pages. The pages are objects named
// NAME.page1 ... NAME.pageK (a warning says so), with the object's material; where two pages
// meet, their SLFs meet as two objects' do.
void assign_lightmaps(ImportedScene& scene, const ImportOptions& options);

struct ImportReport {
    struct Object {
        std::string name, mesh;  // mesh: relative to the scene file's folder
        std::size_t vertices = 0, triangles = 0;
        std::string uv_source;
        int atlas_size = 0;
        float texel_density = 0;  // texels per metre its atlas got
        bool slf = true;
        bool emissive = false;
    };
    std::filesystem::path scene, meshes;  // the written scene file and mesh folder
    std::filesystem::path textures;       // the texture folder (empty: no texture kept)
    std::size_t texture_files = 0;
    std::string format;
    std::vector<Object> objects;
    std::size_t lights = 0, cameras = 0;
    std::int64_t texels = 0;  // over the SLF objects' atlases
    std::vector<std::string> warnings;
    double seconds_read = 0, seconds_lightmaps = 0, seconds_write = 0;
};

// The scene JSON of an imported scene (after assign_lightmaps), mesh paths as `mesh_files`
// (one per object, relative to the JSON's folder), images as `texture_folder`/file_name.
std::string imported_scene_json(const ImportedScene& scene, const std::vector<std::string>& mesh_files,
                                const std::string& texture_folder = "textures");

// Writes `json_path` and its mesh folder (json_path's stem + ".meshes") beside it, and the kept
// textures' images in STEM.textures. Objects with kept textures get a .glb mesh (TEXCOORD_0 the
// material uvs, TEXCOORD_1 the atlas), the others an OBJ. Everything is written into a temporary
// folder first and renamed into place; on failure nothing is left.
ImportReport write_imported_scene(const ImportedScene& scene, const std::filesystem::path& json_path);

// read_scene_file + assign_lightmaps + write_imported_scene, timed.
ImportReport import_scene(const std::filesystem::path& input, const std::filesystem::path& json_path, const ImportOptions& options = {});

}  // namespace slf
