// Materials a host application binds to draw a mesh: the SLF material (the paper's scene-graph
// ChunkMaterial: textures + GLSL program + uniforms) and a plain diffuse-texture material (the
// benchmark baseline).
//
// SLF textures (docs/conventions.md, "Rendering"):
//   unit 0  bases     2D array RGBA32F, N x N per layer, layer c * (K + 1) + k (k = 0: mean),
//                     linear filtering, clamp to edge: hardware bilinear over the parabolic map
//   unit 1  clusters  2D R16UI, every mip level packed in one atlas (level 0 at the origin,
//                     levels >= 1 stacked to its right), fetched with texelFetch
//   unit 2  weights   2D array RGBA16F (half encoding) or RGBA32F, same packing, ceil(K / 4)
//                     layers holding weights 4k..4k+3; block encodings: the file's own blocks,
//                     COMPRESSED_RED_RGTC1 (bc4, K layers) or COMPRESSED_RG_RGTC2 (bc5,
//                     ceil(K / 2) layers), each level's blocks at its origin (a multiple of 4),
//                     sampled as s = q / 255; the bases then carry each cluster's ranges
//                     (mean + sum_k lo_k B_k, (hi_k - lo_k) B_k), so the shaders' sum is unchanged
//   unit 3  shaded    2D RGBA16F: the radiance atlas of the texel-space pass (texel shading
//                     only): a GL mip chain filtered by the hardware when the level sizes are
//                     GL's (power-of-two atlases), else the same packing, linear filtering
//   unit 4-6          2D RGBA32F position, RGBA16F normal and tangent, same packing: the texel
//                     geometry (slf/render/texel_geometry.h) the texel-space pass reads
//   unit 7  albedo    2D SRGB8_ALPHA8 mip chain (albedo_mip_chain, every level uploaded),
//                     LINEAR_MIPMAP_LINEAR, clamp to edge: the albedo detail atlas A_hi
//                     (set_albedo_detail; none by default)
//   unit 8  albedo_lo 2D RGBA16F, the packed level atlas: the albedo at atlas resolution of every
//                     level (albedo_at_levels), linear filtering: A_lo filtered as the SLF is
//   unit 9            texel shading of a mip chain: the same as a GL mip chain, sampled with the
//                     radiance atlas's filter, level limit and bias
//   unit 10 diffuse_lo 2D RGBA16F, packed as unit 8: the diffuse radiance of every level
//                     (diffuse_at_levels; a diffuse share given to set_albedo_detail)
//   unit 11           texel shading of a mip chain: the same as a GL mip chain, as unit 9
//   unit 12 reflection 2D RGBA16F of the frame's size: a planar mirror's reflection pass
//                     (set_reflection), read at the fragment's pixel
//   unit 13 probe     cube map RGBA16F, mip-mapped: a curved mirror's reflection probe
//                     (set_probe), read along the reflected view direction
#pragma once

#include "slf/compress/compressed_slf.h"
#include "slf/core/error.h"
#include "slf/render/camera.h"
#include "slf/render/face_culling.h"
#include "slf/render/gl_util.h"
#include "slf/render/gpu_mesh.h"
#include "slf/render/planar_mirror.h"
#include "slf/render/render_settings.h"
#include "slf/render/texel_geometry.h"
#include "slf/render/texel_tiles.h"
#include "slf/scene/albedo_atlas.h"
#include "slf/slf/exr_io.h"

#include <array>
#include <map>
#include <optional>
#include <string>

namespace slf {

struct ViewUniforms {
    Mat4f view_projection = Mat4f::Identity();
    Vec3f eye = Vec3f::Zero();
    Vec2f viewport{1, 1};
    // A view reflected in a planar mirror (slf/render/planar_mirror.h): view_projection includes
    // the reflection, eye is the reflected eye, the triangles' winding is flipped (front faces
    // clockwise) and only what lies in front of the mirror's plane is drawn (gl_ClipDistance[0]
    // = clip_plane . (x, 1) in mesh.vert, enabled by draw()).
    bool mirrored = false;
    bool clipped = false;
    Vec4f clip_plane = Vec4f(0, 0, 0, 1);
    static ViewUniforms from_camera(const Camera& camera, int width, int height);
    // This view seen in the mirror `plane` (planar_mirror.h): reflected, clipped to its front.
    ViewUniforms reflected(const Vec4f& plane) const;
};

class Material {
public:
    virtual ~Material() = default;
    // Binds program, textures and uniforms for drawing with this view.
    virtual void bind(const ViewUniforms& view) const = 0;
    // Work done before the frame's draws, into the material's own targets (the SLF's texel-space
    // pass). A frame of many objects prepares them all before it binds its render target, so the
    // rasteriser switches targets once rather than twice per object (on llvmpipe each switch
    // flushes the frame's binned geometry). bind() does it itself when it was not done.
    virtual void prepare(const ViewUniforms& view) const { (void)view; }
    // A planar mirror drawn at render time (the SLF holds its non-mirror part only): the
    // renderer draws the scene seen in it before the frame (OffscreenRenderer) and passes it to
    // set_reflection() before bind(). Null: not a mirror.
    virtual const PlanarMirror* planar_mirror() const { return nullptr; }
    // The resolved reflection (an RGBA16F texture of the frame's size, read at the fragment's
    // pixel), or 0: the mirror's mean reflected radiance instead (past the recursion depth).
    virtual void set_reflection(unsigned texture) const { (void)texture; }
    // A curved mirror drawn with a reflection probe (the SLF holds its non-mirror part only):
    // the renderer draws the cube map once and passes it to set_probe() before bind(). Null:
    // not one.
    virtual const MirrorProbe* mirror_probe() const { return nullptr; }
    // The probe's cube map (RGBA16F, mip-mapped), or 0: the mean reflected radiance instead.
    virtual void set_probe(unsigned cube_texture) const { (void)cube_texture; }
};

class SlfMaterial final : public Material {
public:
    // Uploads the textures and the texel geometry of `slfc` on `mesh` (prepared for
    // rendering; the mesh the material is drawn on). Throws slf::Error(where, ...) when they
    // exceed the GL limits or the file has more levels or components than the shader supports.
    // `culling` must be the GpuMesh's: the texel pass skips back-facing tiles only when the
    // mesh's back faces are culled.
    SlfMaterial(const CompressedSlf& slfc, const Mesh& mesh, const std::string& where, FaceCulling culling = FaceCulling::Auto);
    // For texel shading of radiance, first runs the texel-space pass into the material's own
    // framebuffer (the draw framebuffer, viewport, scissor and depth test are restored), then
    // binds. Texel shading of a mesh whose charts overlap throws slf::Error naming the file.
    void bind(const ViewUniforms& view) const override;
    // Runs the texel-space pass for this view now (texel shading); the next bind() with the same
    // view reuses it.
    void prepare(const ViewUniforms& view) const override;

    SlfDrawSettings& settings() { return m_settings; }
    const SlfDrawSettings& settings() const { return m_settings; }
    // Radiance the surface emits itself, added to the reconstructed (reflected) radiance in the
    // radiance view: the bakes leave an object's own emission out of its SLF.
    void set_emission(const Vec3f& emission) { m_emission = emission; }
    const Vec3f& emission() const { return m_emission; }
    // Makes the object a planar mirror drawn at render time (its SLF without the mirror part);
    // `mirror.lo` / `hi` are filled from the mesh here.
    void set_planar_mirror(const PlanarMirror& mirror);
    const PlanarMirror* planar_mirror() const override { return m_mirror ? &*m_mirror : nullptr; }
    void set_reflection(unsigned texture) const override { m_reflection = texture; }
    // Makes the object a curved mirror drawn with a reflection probe (its SLF without the mirror
    // part).
    void set_mirror_probe(const MirrorProbe& probe) { m_probe = probe; }
    const MirrorProbe* mirror_probe() const override { return m_probe ? &*m_probe : nullptr; }
    void set_probe(unsigned cube_texture) const override { m_probe_texture = cube_texture; }
    // A textured object's albedo detail (its package's albedo atlas): uploads the atlas's mip chain
    // (albedo_mip_chain; its side the SLF atlas's times a power of two) and the albedo at atlas
    // resolution of every level; the radiance view then multiplies the filtered SLF by their ratio
    // per fragment (SlfDrawSettings::albedo; docs/conventions.md, "Albedo detail"). `diffuse`
    // (diffuse_at_levels(), one per SLF level; null: none): the diffuse radiance of every level,
    // uploaded as A_lo is; the ratio then scales only that part of the filtered SLF (SLF_ALBEDO
    // 2). Throws slf::Error(where, ...) for a chain that does not fit the atlas or
    // GL_MAX_TEXTURE_SIZE, or levels that do not match the SLF's.
    void set_albedo_detail(const std::vector<AlbedoAtlas>& chain, const std::string& where, const AlbedoLevels* diffuse = nullptr);
    bool has_albedo_detail() const { return m_albedo_levels > 0; }
    // GPU bytes of the albedo textures (the detail chain and A_lo), also in texture_bytes().
    std::uint64_t albedo_bytes() const { return m_albedo_bytes; }
    int levels() const { return m_levels; }
    // What the last texel-space pass shaded: tiles (texels_* counts the tiles' texels) out of
    // the tiles of every level's grid; without culling every texel of the levels used.
    struct TexelPassStats {
        std::size_t tiles_shaded = 0, tiles_total = 0, texels_shaded = 0, texels_total = 0;
        std::size_t dispatches = 0;  // compute dispatches (0: the rasterised or unculled pass)
    };
    const TexelPassStats& last_texel_pass() const { return m_last_pass; }
    bool culls_back_faces() const { return m_cull_back; }
    // Tests: fills every texel of the radiance atlas (each level, and the staging atlas) with
    // `value`, so that a fragment that reads a texel no later texel pass wrote shows it.
    void fill_radiance_atlas(float value) const;
    // The compute pass's levels per dispatch (image units bound at once): by default as many as
    // the context has compute image units, up to the chain's levels; tests lower it to check the
    // pass over several dispatches. Clamped to 1 .. that default.
    void set_compute_levels_per_dispatch(int levels);
    int compute_levels_per_dispatch() const { return m_compute_targets; }
    std::uint64_t texture_bytes() const { return m_texture_bytes; }
    // The radiance atlas the texel pass writes (GL texture name; 0 without texel shading).
    unsigned radiance_atlas_texture() const { return m_shaded.id(); }

    static constexpr int kMaxComponents = 16;

private:
    const gl::Program& program() const;  // for the current settings, compiled on first use
    void shade_texels(const ViewUniforms& view) const;
    // The stages of shade_texels, the texel-space pass into the radiance atlas.
    struct PackedRect;  // a rectangle of the packed atlas the pass wrote (level, x, y, w, h)
    // Binds the pass's inputs to texture units 0-6 (unit 3, the target, to none).
    void bind_texel_pass_inputs() const;
    // Culled pass: the tiles this view can read into m_tile_rects and m_tile_levels, their
    // counts into m_last_pass, and the runs of adjacent tiles along each row into `written`.
    void select_visible_tiles(const ViewUniforms& view, int levels, std::vector<PackedRect>& written) const;
    // Culled pass, compute shader: the selected tiles, imageStore into the radiance atlas itself.
    void dispatch_tiles(const ViewUniforms& view, int levels) const;
    // Culled pass, rasterised: the selected tiles as point sprites, into each level of a mip
    // chain or into the packed atlas.
    void draw_tiles(const ViewUniforms& view, int levels) const;
    // Unculled pass: every texel of the first `levels` levels, one draw each into its rectangle
    // of the packed atlas (added to `written`).
    void draw_all_levels(const ViewUniforms& view, int levels, std::vector<PackedRect>& written) const;
    // Mip chains: copies the rectangles the pass wrote into the packed staging atlas into the
    // chain's levels.
    void copy_written_to_chain(const std::vector<PackedRect>& written) const;
    mutable std::map<int, gl::Program> m_programs;
    mutable bool m_prepared = false;  // the shaded atlas holds m_prepared_view's texel pass
    mutable Mat4f m_prepared_view = Mat4f::Zero();
    mutable Vec3f m_prepared_eye = Vec3f::Zero();
    gl::Program m_texel_program;
    gl::Program m_tile_program;  // the texel pass over culled tiles (texel_tile.vert)
    gl::Program m_tile_compute;  // the same as a compute shader (slf_texel.comp)
    TexelTiles m_tiles;
    gl::Buffer m_tile_buffer;        // per frame: the rects of the tiles shaded
    gl::Buffer m_tile_level_buffer;  // per frame, mip chains: the level of each (the compute pass)
    int m_compute_targets = 1;       // image units (levels) per dispatch of the compute pass
    int m_max_compute_targets = 1;   // the most the context allows
    std::vector<std::string> m_compute_defines;
    gl::VertexArray m_tile_vao;
    std::vector<gl::Framebuffer> m_level_fbos;  // mip chains: one per level of m_shaded
    mutable std::vector<std::array<int, 4>> m_tile_rects;
    mutable std::vector<int> m_tile_levels;
    mutable TexelPassStats m_last_pass;
    bool m_cull_back = false;
    int m_components = 0;
    gl::Texture m_bases, m_clusters, m_weights;
    int m_block_channels = 0;  // 1: BC4 weights, 2: BC5, 0: float weights
    int m_cluster_block = 1;   // 4: one cluster index per 4 x 4 block (SLF_CLUSTER_SHIFT 2)
    gl::Texture m_shaded, m_position, m_normal, m_tangent;
    gl::Texture m_shaded_packed;   // mip chains: the packed staging atlas the texel pass draws into
    gl::Framebuffer m_shaded_fbo;  // the packed atlas the texel pass draws into (m_shaded or m_shaded_packed)
    bool m_mipmapped = false;
    std::optional<Error> m_texel_error;  // why texel shading is unavailable (overlapping charts)
    gl::VertexArray m_empty_vao;
    LevelPacking m_packing;
    int m_levels = 0, m_atlas_width = 0, m_atlas_height = 0, m_clusters_count = 0;
    std::uint64_t m_texture_bytes = 0;
    SlfDrawSettings m_settings;
    Vec3f m_emission = Vec3f::Zero();
    std::optional<PlanarMirror> m_mirror;
    Vec3f m_mesh_lo = Vec3f::Zero(), m_mesh_hi = Vec3f::Zero();  // the mesh's bounds
    mutable unsigned m_reflection = 0;
    std::optional<MirrorProbe> m_probe;
    mutable unsigned m_probe_texture = 0;
    gl::Texture m_albedo, m_albedo_lo, m_albedo_lo_chain;  // A_hi; A_lo packed; A_lo as a mip chain (mipmapped only)
    gl::Texture m_diffuse_lo, m_diffuse_lo_chain;          // the diffuse radiance, as A_lo (a diffuse share given)
    int m_albedo_levels = 0;                               // 0: no albedo detail
    bool m_albedo_split = false;                           // the ratio scales the diffuse radiance only
    std::uint64_t m_albedo_bytes = 0;
    bool albedo_active() const { return m_albedo_levels > 0 && m_settings.albedo != AlbedoDetail::None; }
    int albedo_mode() const { return !albedo_active() ? 0 : m_albedo_split ? 2 : 1; }  // SLF_ALBEDO
    // SLF_MIRROR (slf_program_defines).
    int mirror_mode() const { return m_mirror ? (m_reflection ? 2 : 1) : m_probe ? (m_probe_texture ? 3 : 1) : 0; }
};

// Radiance = texture(albedo, uv) (RGB, linear), trilinear mip-mapped: the plain diffuse-texture
// shader used as the benchmark baseline.
class DiffuseMaterial final : public Material {
public:
    explicit DiffuseMaterial(const RgbaImage& albedo);  // rows in atlas order (v with the row)
    void bind(const ViewUniforms& view) const override;
    // The mip filter, as the SLF's texel shading samples its radiance atlas (trilinear by default).
    void set_filter(SpatialFilter filter);

private:
    gl::Program m_program;
    gl::Texture m_texture;
};

// Constant radiance (linear RGB) on every fragment: emitters drawn with their radiance, and the
// surfaces of a whole scene that carry no SLF (black unless emissive).
class EmissiveMaterial final : public Material {
public:
    explicit EmissiveMaterial(const Vec3f& radiance);
    void bind(const ViewUniforms& view) const override;

private:
    gl::Program m_program;
    Vec3f m_radiance;
};

// What SlfMaterial uploads, as plain arrays (also what the OpenSceneGraph kit, src/osg, uploads
// through OSG): bases RGBA (layer-major, N x N each, alpha 1), the packed cluster indices and
// ceil(K / 4) layers of packed weights (4 per texel), the layout of the header's comment.
// With `blocks` (a block encoding only), the weights are the file's blocks instead: `weight_blocks`
// holds weight_layers images of packing.width / 4 x packing.height / 4 blocks, and the bases
// carry the ranges (mean + sum_k lo_k B_k, (hi_k - lo_k) B_k) for weights sampled as q / 255.
struct SlfTextureArrays {
    int layers = 0, weight_layers = 0;
    bool half_weights = false;  // RGBA16F weights (else RGBA32F)
    int block_channels = 0;     // 1 (BC4) or 2 (BC5) when the weights are blocks
    std::vector<float> bases;
    std::vector<std::uint16_t> clusters;  // per packed texel
    // Cluster blocks (CompressedSlf::cluster_block 4): one index per packed 4 x 4 block
    // (width / 4 x height / 4), what the renderer uploads; cluster_block 1: empty.
    int cluster_block = 1;
    std::vector<std::uint16_t> block_clusters;
    std::vector<float> weights;
    std::vector<std::uint8_t> weight_blocks;
};
SlfTextureArrays slf_texture_arrays(const CompressedSlf& slfc, const LevelPacking& packing, bool blocks = false);
// The defines of slf.frag / mesh.vert (one program per combination) and of slf_texel.frag;
// block_channels as SlfTextureArrays' (0: float weights); albedo (SLF_ALBEDO): 0 none, 1 the
// filtered SLF multiplied by the albedo detail ratio, 2 only its diffuse part scaled by it;
// cluster_block: SlfTextureArrays' (SLF_CLUSTER_SHIFT); mirror (SLF_MIRROR): 0 not a mirror drawn
// at render time, 1 its mean reflected radiance, 2 a planar mirror's reflection pass, 3 a
// reflection probe -- compile-time, as the rest: on llvmpipe a uniform branch around the probe's
// lookup cost every SLF fragment of the cushion-room (1.10x the diffuse baseline without it,
// 1.84x with it).
std::vector<std::string> slf_program_defines(const SlfDrawSettings& settings, int components, bool mipmapped, int block_channels = 0,
                                             int albedo = 0, int cluster_block = 1, int mirror = 0);
std::vector<std::string> slf_texel_program_defines(int components, int block_channels = 0, int cluster_block = 1);
// The GL internal format of a block encoding's weight layers (0 for the others), and whether the
// current context can sample it in 2D array textures. SLF_GL_DENY_FORMATS=bc4,bc5 (tests) makes
// the check fail for those encodings, as on a context without RGTC.
unsigned gl_block_format(WeightEncoding e);
bool gl_can_sample(WeightEncoding e);
// True when the radiance atlas of texel shading is a GL mip chain (every level's size is GL's).
bool slf_radiance_mipmapped(const CompressedSlf& slfc, const LevelPacking& packing);

// Depth-tested, back faces culled where the mesh culls them (GpuMesh::culls_back_faces).
void draw(const GpuMesh& mesh, const Material& material, const ViewUniforms& view);

// The level-0 radiance towards the normal (parabolic map centre, bilinear) of every texel: the
// diffuse texture of the benchmark baseline.
RgbaImage normal_view_texture(const CompressedSlf& slfc);

// Checks that the mesh's uvs address valid texels of the atlas: uvs in [0, 1] and at most
// kMaxUncoveredFraction of the sample points (triangle corners and centroids) on texels that
// are invalid at level 0 (after gutter dilation, a 3 x 3 neighbourhood with a valid texel
// counts). Throws slf::Error(where, ...) otherwise.
void check_atlas_fits(const Mesh& mesh, const CompressedSlf& slfc, const std::string& where);
inline constexpr double kMaxUncoveredFraction = 0.02;
inline constexpr float kUvSlack = 1e-4f;

}  // namespace slf
