// The SLF material: local-PCA textures + program (the paper's ChunkMaterial) and the diffuse
// baseline. W. Heidrich and H.-P. Seidel 1998, "View-independent Environment Maps" (the
// parabolic map sampled with hardware bilinear filtering).
#include "slf/render/slf_material.h"

#include "slf/core/error.h"
#include "slf/directions/parabolic.h"
#include "slf/render/reference_renderer.h"

#include <algorithm>
#include <cmath>
#include <cstdlib>

namespace slf {

namespace {

int weight_layers(int k) { return std::max(1, (k + 3) / 4); }

}  // namespace

unsigned gl_block_format(WeightEncoding e) {
    return e == WeightEncoding::Bc4 ? GL_COMPRESSED_RED_RGTC1 : e == WeightEncoding::Bc5 ? GL_COMPRESSED_RG_RGTC2 : 0u;
}

bool gl_can_sample(WeightEncoding e) {
    const unsigned format = gl_block_format(e);
    if (format == 0) return true;
    if (const char* deny = std::getenv("SLF_GL_DENY_FORMATS")) {
        const std::string list = fmt::format(",{},", deny), name = fmt::format(",{},", to_string(e));
        if (list.find(name) != std::string::npos) return false;
    }
    GLint supported = GL_FALSE;
    glGetInternalformativ(GL_TEXTURE_2D_ARRAY, format, GL_INTERNALFORMAT_SUPPORTED, 1, &supported);
    return supported == GL_TRUE;
}

ViewUniforms ViewUniforms::from_camera(const Camera& camera, int width, int height) {
    ViewUniforms v;
    v.view_projection = camera.view_projection(static_cast<float>(width) / static_cast<float>(height));
    v.eye = camera.eye;
    v.viewport = Vec2f(static_cast<float>(width), static_cast<float>(height));
    return v;
}

ViewUniforms ViewUniforms::reflected(const Vec4f& plane) const {
    const Mat4f r = reflection_matrix(plane);
    ViewUniforms v = *this;
    v.view_projection = view_projection * r;
    v.eye = (r * eye.homogeneous()).head<3>();
    v.mirrored = !mirrored;
    v.clipped = true;
    v.clip_plane = plane;
    return v;
}

void SlfMaterial::set_planar_mirror(const PlanarMirror& mirror) {
    m_mirror = mirror;
    m_mirror->lo = m_mesh_lo, m_mirror->hi = m_mesh_hi;
}

SlfTextureArrays slf_texture_arrays(const CompressedSlf& slfc, const LevelPacking& packing, bool blocks) {
    SlfTextureArrays a;
    const int n = slfc.map_side, k = slfc.components;
    SLF_CHECK(!blocks || (is_block_encoding(slfc.encoding) && packing.width % 4 == 0 && packing.height % 4 == 0),
              "block textures of {} weights", to_string(slfc.encoding));
    a.layers = static_cast<int>(slfc.layer_count());
    a.weight_layers = blocks ? std::max(1, block_layers(slfc.encoding, k)) : weight_layers(k);
    a.half_weights = slfc.encoding == WeightEncoding::Half;
    a.block_channels = blocks ? block_channels(slfc.encoding) : 0;
    a.bases.assign(static_cast<std::size_t>(a.layers) * n * n * 4, 1.0f);
    for (std::size_t i = 0; i < static_cast<std::size_t>(a.layers) * n * n; ++i)
        for (int c = 0; c < 3; ++c) a.bases[i * 4 + c] = slfc.bases[i * 3 + c];
    const int pw = packing.width, ph = packing.height, wl = a.weight_layers;
    a.clusters.assign(static_cast<std::size_t>(pw) * ph, 0);
    if (blocks) {
        // Each level's blocks at its origin's block, layer by layer; the rest zero blocks.
        const std::size_t bb = a.block_channels == 1 ? 8 : 16, bpw = static_cast<std::size_t>(pw / 4);
        const std::size_t layer_bytes = bpw * static_cast<std::size_t>(ph / 4) * bb;
        a.weight_blocks.assign(layer_bytes * static_cast<std::size_t>(wl), 0);
        for (std::size_t l = 0; l < slfc.levels.size(); ++l) {
            const CompressedLevel& lv = slfc.levels[l];
            const std::size_t bx = static_cast<std::size_t>((lv.width + 3) / 4), by = static_cast<std::size_t>((lv.height + 3) / 4);
            const std::size_t ox = static_cast<std::size_t>(packing.origin[l][0] / 4),
                              oy = static_cast<std::size_t>(packing.origin[l][1] / 4);
            for (int j = 0; j < block_layers(slfc.encoding, k); ++j)
                for (std::size_t y = 0; y < by; ++y)
                    std::copy_n(lv.blocks.data() + ((static_cast<std::size_t>(j) * by + y) * bx) * bb, bx * bb,
                                a.weight_blocks.data() + static_cast<std::size_t>(j) * layer_bytes + ((oy + y) * bpw + ox) * bb);
        }
        // The ranges folded into the bases: w_k = lo_k + s_k (hi_k - lo_k) for the sample
        // s_k = q_k / 255, so mean' = mean + sum_k lo_k B_k and B'_k = (hi_k - lo_k) B_k.
        const std::size_t d = static_cast<std::size_t>(n) * n;
        for (int c = 0; c < slfc.clusters; ++c) {
            float* mean = a.bases.data() + static_cast<std::size_t>(c) * (k + 1) * d * 4;
            for (int j = 0; j < k; ++j) {
                const std::size_t r = static_cast<std::size_t>(c) * k + static_cast<std::size_t>(j);
                const float lo = slfc.range_lo[r], span = slfc.range_hi[r] - slfc.range_lo[r];
                float* b = mean + static_cast<std::size_t>(j + 1) * d * 4;
                for (std::size_t i = 0; i < d; ++i)
                    for (int ch = 0; ch < 3; ++ch) {
                        mean[i * 4 + ch] += lo * b[i * 4 + ch];
                        b[i * 4 + ch] *= span;
                    }
            }
        }
    } else {
        a.weights.assign(static_cast<std::size_t>(pw) * ph * 4 * wl, 0.0f);
    }
    const std::size_t layer_stride = static_cast<std::size_t>(pw) * ph * 4;
    for (std::size_t l = 0; l < slfc.levels.size(); ++l) {
        const CompressedLevel& lv = slfc.levels[l];
        const auto [ox, oy] = packing.origin[l];
        for (int y = 0; y < lv.height; ++y)
            for (int x = 0; x < lv.width; ++x) {
                const std::size_t t = static_cast<std::size_t>(y) * lv.width + x;
                const std::size_t p = static_cast<std::size_t>(oy + y) * pw + (ox + x);
                a.clusters[p] = static_cast<std::uint16_t>(lv.cluster[t]);
                if (blocks) continue;
                for (int j = 0; j < k; ++j)
                    a.weights[static_cast<std::size_t>(j / 4) * layer_stride + p * 4 + static_cast<std::size_t>(j % 4)] = slfc.weight(
                        lv, t, j);
            }
    }
    if (slfc.cluster_block > 1) {
        SLF_CHECK(pw % slfc.cluster_block == 0 && ph % slfc.cluster_block == 0, "cluster blocks in a {}x{} packing", pw, ph);
        const int cb = slfc.cluster_block, bw = pw / cb, bh = ph / cb;
        a.cluster_block = cb;
        a.block_clusters.assign(static_cast<std::size_t>(bw) * static_cast<std::size_t>(bh), 0);
        for (int by = 0; by < bh; ++by)
            for (int bx = 0; bx < bw; ++bx)
                a.block_clusters[static_cast<std::size_t>(by) * static_cast<std::size_t>(bw) + static_cast<std::size_t>(bx)] =
                    a.clusters[static_cast<std::size_t>(by * cb) * static_cast<std::size_t>(pw) + static_cast<std::size_t>(bx * cb)];
    }
    return a;
}

namespace {
int cluster_shift(int cluster_block) {
    int s = 0;
    while ((1 << s) < cluster_block) ++s;
    return s;
}
}  // namespace

std::vector<std::string> slf_program_defines(const SlfDrawSettings& s, int components, bool mipmapped, int block_channels, int albedo,
                                             int cluster_block, int mirror) {
    std::vector<std::string> d = {fmt::format("SLF_K {}", components),
                                  fmt::format("SLF_BLOCKS {}", block_channels),
                                  fmt::format("SLF_LAYERS {}", weight_layers(components)),
                                  fmt::format("SLF_FILTER {}", static_cast<int>(s.filter)),
                                  fmt::format("SLF_VIEW {}", static_cast<int>(s.view)),
                                  fmt::format("SLF_SHADING {}", static_cast<int>(s.shading)),
                                  fmt::format("SLF_MIPMAPPED {}", mipmapped ? 1 : 0),
                                  fmt::format("SLF_ALBEDO {}", albedo),
                                  fmt::format("SLF_MIRROR {}", mirror)};
    if (cluster_block > 1) d.push_back(fmt::format("SLF_CLUSTER_SHIFT {}", cluster_shift(cluster_block)));
    return d;
}

std::vector<std::string> slf_texel_program_defines(int components, int block_channels, int cluster_block) {
    std::vector<std::string> d = {fmt::format("SLF_K {}", components), fmt::format("SLF_LAYERS {}", weight_layers(components)),
                                  fmt::format("SLF_BLOCKS {}", block_channels)};
    if (cluster_block > 1) d.push_back(fmt::format("SLF_CLUSTER_SHIFT {}", cluster_shift(cluster_block)));
    return d;
}

bool slf_radiance_mipmapped(const CompressedSlf& slfc, const LevelPacking& packing) {
    bool mipmapped = true;
    for (std::size_t l = 0; l < slfc.levels.size(); ++l)
        mipmapped = mipmapped && packing.size[l][0] == std::max(1, slfc.atlas_width >> l) &&
                    packing.size[l][1] == std::max(1, slfc.atlas_height >> l);
    return mipmapped;
}

SlfMaterial::SlfMaterial(const CompressedSlf& slfc, const Mesh& mesh, const std::string& where, FaceCulling culling)
    : m_cull_back(slf::culls_back_faces(mesh, culling)) {
    slfc.validate(where);
    if (!mesh.positions.empty()) {
        m_mesh_lo = m_mesh_hi = mesh.positions[0];
        for (const Vec3f& p : mesh.positions) m_mesh_lo = m_mesh_lo.cwiseMin(p), m_mesh_hi = m_mesh_hi.cwiseMax(p);
    }
    const int n = slfc.map_side, k = slfc.components;
    if (slfc.levels.empty()) throw Error(where, "at least one level", "none");
    if (static_cast<int>(slfc.levels.size()) > kMaxRenderLevels)
        throw Error(where, fmt::format("at most {} levels", kMaxRenderLevels), std::to_string(slfc.levels.size()));
    if (k > kMaxComponents) throw Error(where, fmt::format("at most {} components", kMaxComponents), std::to_string(k));
    if (slfc.clusters > 65536) throw Error(where, "at most 65536 clusters (R16UI indices)", std::to_string(slfc.clusters));
    const int layers = static_cast<int>(slfc.layer_count());
    if (layers > gl::max_array_layers())
        throw Error(where, fmt::format("at most {} basis layers (GL_MAX_ARRAY_TEXTURE_LAYERS)", gl::max_array_layers()),
                    fmt::format("{} clusters x {} = {}", slfc.clusters, k + 1, layers));
    m_packing = pack_levels(slfc);
    if (m_packing.width > gl::max_texture_size() || m_packing.height > gl::max_texture_size())
        throw Error(where, fmt::format("a packed level atlas within GL_MAX_TEXTURE_SIZE {}", gl::max_texture_size()),
                    fmt::format("{}x{}", m_packing.width, m_packing.height));
    m_levels = static_cast<int>(slfc.levels.size());
    m_atlas_width = slfc.atlas_width;
    m_atlas_height = slfc.atlas_height;
    m_clusters_count = slfc.clusters;

    // Bases: RGBA32F array, N x N x layers, rows j in order (no flip); clusters and weights in
    // the packed level atlas (slf_texture_arrays).
    const bool blocks = is_block_encoding(slfc.encoding) && k > 0;
    if (blocks && !gl_can_sample(slfc.encoding))
        throw Error(where,
                    fmt::format("a GL context that samples {} weights ({} 2D array textures)", to_string(slfc.encoding),
                                slfc.encoding == WeightEncoding::Bc4 ? "GL_COMPRESSED_RED_RGTC1" : "GL_COMPRESSED_RG_RGTC2"),
                    fmt::format("{} without it", reinterpret_cast<const char*>(glGetString(GL_RENDERER))));
    const SlfTextureArrays arrays = slf_texture_arrays(slfc, m_packing, blocks);
    m_block_channels = arrays.block_channels;
    m_cluster_block = arrays.cluster_block;
    {
        m_bases = gl::create_texture(GL_TEXTURE_2D_ARRAY);
        // HALF bases (CompressedSlf::half_bases): RGBA16F, half the bytes (the driver converts).
        glTextureStorage3D(m_bases.id(), 1, slfc.half_bases ? GL_RGBA16F : GL_RGBA32F, n, n, layers);
        glPixelStorei(GL_UNPACK_ALIGNMENT, 1);
        glTextureSubImage3D(m_bases.id(), 0, 0, 0, 0, n, n, layers, GL_RGBA, GL_FLOAT, arrays.bases.data());
        glTextureParameteri(m_bases.id(), GL_TEXTURE_MIN_FILTER, GL_LINEAR);
        glTextureParameteri(m_bases.id(), GL_TEXTURE_MAG_FILTER, GL_LINEAR);
        glTextureParameteri(m_bases.id(), GL_TEXTURE_WRAP_S, GL_CLAMP_TO_EDGE);
        glTextureParameteri(m_bases.id(), GL_TEXTURE_WRAP_T, GL_CLAMP_TO_EDGE);
        m_texture_bytes += arrays.bases.size() * (slfc.half_bases ? 2 : sizeof(float));
    }
    const int pw = m_packing.width, ph = m_packing.height, wl = arrays.weight_layers;
    const bool half = arrays.half_weights;
    // Cluster blocks: one index per packed 4 x 4 block (SLF_CLUSTER_SHIFT).
    const std::vector<std::uint16_t>& clusters = arrays.cluster_block > 1 ? arrays.block_clusters : arrays.clusters;
    const int cw = pw / arrays.cluster_block, chh = ph / arrays.cluster_block;
    const std::vector<float>& weights = arrays.weights;
    m_clusters = gl::create_texture(GL_TEXTURE_2D);
    glPixelStorei(GL_UNPACK_ALIGNMENT, 1);
    if (slfc.clusters <= 256) {  // R8UI: one byte an index, as payload_bytes() counts them
        const std::vector<std::uint8_t> small(clusters.begin(), clusters.end());
        glTextureStorage2D(m_clusters.id(), 1, GL_R8UI, cw, chh);
        glTextureSubImage2D(m_clusters.id(), 0, 0, 0, cw, chh, GL_RED_INTEGER, GL_UNSIGNED_BYTE, small.data());
        m_texture_bytes += clusters.size();
    } else {
        glTextureStorage2D(m_clusters.id(), 1, GL_R16UI, cw, chh);
        glTextureSubImage2D(m_clusters.id(), 0, 0, 0, cw, chh, GL_RED_INTEGER, GL_UNSIGNED_SHORT, clusters.data());
        m_texture_bytes += clusters.size() * 2;
    }
    glTextureParameteri(m_clusters.id(), GL_TEXTURE_MIN_FILTER, GL_NEAREST);
    glTextureParameteri(m_clusters.id(), GL_TEXTURE_MAG_FILTER, GL_NEAREST);
    m_weights = gl::create_texture(GL_TEXTURE_2D_ARRAY);
    if (blocks) {
        const GLenum format = gl_block_format(slfc.encoding);
        glTextureStorage3D(m_weights.id(), 1, format, pw, ph, wl);
        glCompressedTextureSubImage3D(m_weights.id(), 0, 0, 0, 0, pw, ph, wl, format, static_cast<GLsizei>(arrays.weight_blocks.size()),
                                      arrays.weight_blocks.data());
        m_texture_bytes += arrays.weight_blocks.size();
    } else {
        glTextureStorage3D(m_weights.id(), 1, half ? GL_RGBA16F : GL_RGBA32F, pw, ph, wl);
        glTextureSubImage3D(m_weights.id(), 0, 0, 0, 0, pw, ph, wl, GL_RGBA, GL_FLOAT, weights.data());
        m_texture_bytes += weights.size() * (half ? 2 : 4);
    }
    glTextureParameteri(m_weights.id(), GL_TEXTURE_MIN_FILTER, GL_NEAREST);
    glTextureParameteri(m_weights.id(), GL_TEXTURE_MAG_FILTER, GL_NEAREST);

    // The radiance atlas: a GL mip chain when the level sizes are GL's (power-of-two atlases),
    // so that fragments filter it with one hardware texture() call; otherwise the packed layout,
    // filtered per level in the shader.
    m_mipmapped = slf_radiance_mipmapped(slfc, m_packing);
    // Texel geometry and the radiance atlas of the texel-space pass. A mesh whose charts overlap
    // has no texel geometry: fragment shading still draws it, texel shading reports why not
    // when asked for (bind()).
    std::optional<TexelGeometry> geometry;
    try {
        geometry = compute_texel_geometry(mesh, slfc, where);
    } catch (const Error& e) {
        m_texel_error = e;
    }
    if (geometry) {
        const TexelGeometry& g = *geometry;
        auto upload = [&](GLenum format, const std::vector<float>& data) {
            gl::Texture t = gl::create_texture(GL_TEXTURE_2D);
            glTextureStorage2D(t.id(), 1, format, pw, ph);
            glTextureSubImage2D(t.id(), 0, 0, 0, pw, ph, GL_RGBA, GL_FLOAT, data.data());
            glTextureParameteri(t.id(), GL_TEXTURE_MIN_FILTER, GL_NEAREST);
            glTextureParameteri(t.id(), GL_TEXTURE_MAG_FILTER, GL_NEAREST);
            m_texture_bytes += static_cast<std::uint64_t>(pw) * ph * (format == GL_RGBA32F ? 16 : 8);
            return t;
        };
        m_position = upload(GL_RGBA32F, g.position);
        m_normal = upload(GL_RGBA16F, g.normal);
        m_tangent = upload(GL_RGBA16F, g.tangent);
        m_shaded = gl::create_texture(GL_TEXTURE_2D);
        if (m_mipmapped) {
            glTextureStorage2D(m_shaded.id(), m_levels, GL_RGBA16F, m_atlas_width, m_atlas_height);
            glTextureParameteri(m_shaded.id(), GL_TEXTURE_BASE_LEVEL, 0);
            glTextureParameteri(m_shaded.id(), GL_TEXTURE_MAX_LEVEL, m_levels - 1);
        } else {
            glTextureStorage2D(m_shaded.id(), 1, GL_RGBA16F, pw, ph);
        }
        glTextureParameteri(m_shaded.id(), GL_TEXTURE_MIN_FILTER, GL_LINEAR);
        glTextureParameteri(m_shaded.id(), GL_TEXTURE_MAG_FILTER, GL_LINEAR);
        glTextureParameteri(m_shaded.id(), GL_TEXTURE_WRAP_S, GL_CLAMP_TO_EDGE);
        glTextureParameteri(m_shaded.id(), GL_TEXTURE_WRAP_T, GL_CLAMP_TO_EDGE);
        std::uint64_t shaded_texels = static_cast<std::uint64_t>(pw) * ph;
        if (m_mipmapped) {
            shaded_texels = 0;
            for (const auto& sz : m_packing.size) shaded_texels += static_cast<std::uint64_t>(sz[0]) * sz[1];
        }
        m_texture_bytes += shaded_texels * 8;
        // A mip chain is shaded into a packed staging atlas in one render target, then copied
        // level by level into the chain (glCopyImageSubData): one target switch per frame and
        // object instead of one per level, which llvmpipe pays with a flush each.
        if (m_mipmapped) {
            m_shaded_packed = gl::create_texture(GL_TEXTURE_2D);
            glTextureStorage2D(m_shaded_packed.id(), 1, GL_RGBA16F, pw, ph);
            m_texture_bytes += static_cast<std::uint64_t>(pw) * ph * 8;
        }
        // The culled pass draws straight into each level of a mip chain (no copy: a copy makes
        // llvmpipe wait for the pass before the frame's draws are binned).
        if (m_mipmapped)
            for (int l = 0; l < m_levels; ++l) {
                m_level_fbos.push_back(gl::create_framebuffer());
                glNamedFramebufferTexture(m_level_fbos.back().id(), GL_COLOR_ATTACHMENT0, m_shaded.id(), l);
                const GLenum st = glCheckNamedFramebufferStatus(m_level_fbos.back().id(), GL_FRAMEBUFFER);
                if (st != GL_FRAMEBUFFER_COMPLETE)
                    throw Error(where, "a complete framebuffer per level for the texel-space pass", fmt::format("status 0x{:x}", st));
            }
        m_shaded_fbo = gl::create_framebuffer();
        glNamedFramebufferTexture(m_shaded_fbo.id(), GL_COLOR_ATTACHMENT0, m_mipmapped ? m_shaded_packed.id() : m_shaded.id(), 0);
        const GLenum status = glCheckNamedFramebufferStatus(m_shaded_fbo.id(), GL_FRAMEBUFFER);
        if (status != GL_FRAMEBUFFER_COMPLETE)
            throw Error(where, "a complete framebuffer for the texel-space pass", fmt::format("status 0x{:x}", status));
        m_empty_vao = gl::create_vertex_array();
        // The tiles of the culled pass: one point sprite each, its rect an integer attribute.
        GLfloat point_range[2] = {0, 0};
        glGetFloatv(GL_POINT_SIZE_RANGE, point_range);
        if (point_range[1] < static_cast<float>(kTexelTileSize))
            throw Error(where, fmt::format("GL_POINT_SIZE_RANGE up to at least {} (the texel pass's tiles)", kTexelTileSize),
                        fmt::format("{}", point_range[1]));
        m_tiles = compute_texel_tiles(mesh, m_packing);
        m_tile_buffer = gl::create_buffer();
        m_tile_vao = gl::create_vertex_array();
        glVertexArrayVertexBuffer(m_tile_vao.id(), 0, m_tile_buffer.id(), 0, sizeof(std::array<int, 4>));
        glEnableVertexArrayAttrib(m_tile_vao.id(), 0);
        glVertexArrayAttribIFormat(m_tile_vao.id(), 0, 4, GL_INT, 0);
        glVertexArrayAttribBinding(m_tile_vao.id(), 0, 0);
        m_tile_program = gl::make_program("texel_tile.vert", "slf_texel.frag",
                                          slf_texel_program_defines(k, m_block_channels, m_cluster_block));
        // The compute pass writes a mip chain's levels through one image unit each, as many
        // levels per dispatch as the compute stage has image units (all 11 of a 1024^2 chain in
        // one dispatch on llvmpipe: each dispatch wakes its threads and waits for them).
        GLint image_uniforms = 0, image_units = 0;
        glGetIntegerv(GL_MAX_COMPUTE_IMAGE_UNIFORMS, &image_uniforms);
        glGetIntegerv(GL_MAX_IMAGE_UNITS, &image_units);
        m_max_compute_targets = m_mipmapped ? std::clamp(std::min(image_uniforms, image_units), 1, m_levels) : 1;
        m_tile_level_buffer = gl::create_buffer();
        m_compute_defines = slf_texel_program_defines(k, m_block_channels, m_cluster_block);
        m_compute_defines.push_back(fmt::format("SLF_TILE {}", kTexelTileSize));
        m_compute_defines.push_back(fmt::format("SLF_CHAIN {}", m_mipmapped ? 1 : 0));
        set_compute_levels_per_dispatch(m_max_compute_targets);
    }

    m_components = k;
    m_texel_program = gl::make_program("fullscreen.vert", "slf_texel.frag",
                                       slf_texel_program_defines(k, m_block_channels, m_cluster_block));
    program();  // compile the default variant now: shader errors surface at construction
}

const gl::Program& SlfMaterial::program() const {
    const int key = mirror_mode() * 4096 + albedo_mode() * 512 + static_cast<int>(m_settings.shading) * 64 +
                    static_cast<int>(m_settings.filter) * 8 + static_cast<int>(m_settings.view);
    auto it = m_programs.find(key);
    if (it == m_programs.end()) {
        const std::vector<std::string> defines = slf_program_defines(m_settings, m_components, m_mipmapped, m_block_channels,
                                                                     albedo_mode(), m_cluster_block, mirror_mode());
        it = m_programs.emplace(key, gl::make_program("mesh.vert", "slf.frag", defines)).first;
    }
    return it->second;
}

void SlfMaterial::set_albedo_detail(const std::vector<AlbedoAtlas>& chain, const std::string& where, const AlbedoLevels* diffuse) {
    if (chain.empty()) throw Error(where, "an albedo detail atlas", "none");
    const int side = chain[0].side;
    int lod = 0;
    while ((m_atlas_width << lod) < side) ++lod;
    if (m_atlas_width != m_atlas_height || (m_atlas_width << lod) != side)
        throw Error(
            where,
            fmt::format("an albedo detail atlas of the SLF atlas's side x a power of two ({} x {} SLF)", m_atlas_width, m_atlas_height),
            fmt::format("{} x {}", side, side));
    if (side > gl::max_texture_size())
        throw Error(where, fmt::format("an albedo detail atlas within GL_MAX_TEXTURE_SIZE {}", gl::max_texture_size()),
                    std::to_string(side));
    const int levels = static_cast<int>(chain.size());
    m_albedo = gl::create_texture(GL_TEXTURE_2D);
    glTextureStorage2D(m_albedo.id(), levels, GL_SRGB8_ALPHA8, side, side);
    glPixelStorei(GL_UNPACK_ALIGNMENT, 1);
    for (int l = 0; l < levels; ++l) {
        const AlbedoAtlas& a = chain[static_cast<std::size_t>(l)];
        glTextureSubImage2D(m_albedo.id(), l, 0, 0, a.side, a.side, GL_RGB, GL_UNSIGNED_BYTE, a.srgb_rgb.data());
    }
    glTextureParameteri(m_albedo.id(), GL_TEXTURE_BASE_LEVEL, 0);
    glTextureParameteri(m_albedo.id(), GL_TEXTURE_MAX_LEVEL, levels - 1);
    glTextureParameteri(m_albedo.id(), GL_TEXTURE_MIN_FILTER, GL_LINEAR_MIPMAP_LINEAR);
    glTextureParameteri(m_albedo.id(), GL_TEXTURE_MAG_FILTER, GL_LINEAR);
    glTextureParameteri(m_albedo.id(), GL_TEXTURE_WRAP_S, GL_CLAMP_TO_EDGE);
    glTextureParameteri(m_albedo.id(), GL_TEXTURE_WRAP_T, GL_CLAMP_TO_EDGE);
    if (diffuse && diffuse->size() != m_packing.size.size())
        throw Error(where, fmt::format("a diffuse share of the SLF's {} levels", m_packing.size.size()), std::to_string(diffuse->size()));
    std::uint64_t bytes = albedo_chain_gpu_bytes(chain);
    // Per-level RGB of every level (A_lo; the diffuse radiance): packed as the clusters are, and
    // (mip chains) as the radiance atlas is.
    auto upload_levels = [&](const AlbedoLevels& lo, gl::Texture& packed_tex, gl::Texture& chain_tex) {
        const int pw = m_packing.width, ph = m_packing.height;
        std::vector<float> packed(static_cast<std::size_t>(pw) * static_cast<std::size_t>(ph) * 4, 1.0f);
        for (std::size_t l = 0; l < lo.size(); ++l) {
            const auto [ox, oy] = m_packing.origin[l];
            const auto [lw, lh] = m_packing.size[l];
            for (int y = 0; y < lh; ++y)
                for (int x = 0; x < lw; ++x)
                    for (int c = 0; c < 3; ++c)
                        packed[(static_cast<std::size_t>(oy + y) * static_cast<std::size_t>(pw) + static_cast<std::size_t>(ox + x)) * 4 +
                               static_cast<std::size_t>(c)] =
                            lo[l][static_cast<std::size_t>(y) * static_cast<std::size_t>(lw) + static_cast<std::size_t>(x)][c];
        }
        packed_tex = gl::create_texture(GL_TEXTURE_2D);
        glTextureStorage2D(packed_tex.id(), 1, GL_RGBA16F, pw, ph);
        glTextureSubImage2D(packed_tex.id(), 0, 0, 0, pw, ph, GL_RGBA, GL_FLOAT, packed.data());
        glTextureParameteri(packed_tex.id(), GL_TEXTURE_MIN_FILTER, GL_LINEAR);
        glTextureParameteri(packed_tex.id(), GL_TEXTURE_MAG_FILTER, GL_LINEAR);
        glTextureParameteri(packed_tex.id(), GL_TEXTURE_WRAP_S, GL_CLAMP_TO_EDGE);
        glTextureParameteri(packed_tex.id(), GL_TEXTURE_WRAP_T, GL_CLAMP_TO_EDGE);
        bytes += static_cast<std::uint64_t>(pw) * static_cast<std::uint64_t>(ph) * 8;
        chain_tex = gl::Texture();
        if (m_mipmapped) {
            chain_tex = gl::create_texture(GL_TEXTURE_2D);
            glTextureStorage2D(chain_tex.id(), m_levels, GL_RGBA16F, m_atlas_width, m_atlas_height);
            for (std::size_t l = 0; l < lo.size(); ++l) {
                const auto [lw, lh] = m_packing.size[l];
                std::vector<float> rgba(static_cast<std::size_t>(lw) * static_cast<std::size_t>(lh) * 4, 1.0f);
                for (std::size_t t = 0; t < lo[l].size(); ++t)
                    for (int c = 0; c < 3; ++c) rgba[t * 4 + static_cast<std::size_t>(c)] = lo[l][t][c];
                glTextureSubImage2D(chain_tex.id(), static_cast<GLint>(l), 0, 0, lw, lh, GL_RGBA, GL_FLOAT, rgba.data());
                bytes += static_cast<std::uint64_t>(lw) * static_cast<std::uint64_t>(lh) * 8;
            }
            glTextureParameteri(chain_tex.id(), GL_TEXTURE_BASE_LEVEL, 0);
            glTextureParameteri(chain_tex.id(), GL_TEXTURE_MAX_LEVEL, m_levels - 1);
            glTextureParameteri(chain_tex.id(), GL_TEXTURE_WRAP_S, GL_CLAMP_TO_EDGE);
            glTextureParameteri(chain_tex.id(), GL_TEXTURE_WRAP_T, GL_CLAMP_TO_EDGE);
        }
    };
    upload_levels(albedo_at_levels(chain[0], m_packing.size), m_albedo_lo, m_albedo_lo_chain);
    m_diffuse_lo = gl::Texture(), m_diffuse_lo_chain = gl::Texture();
    m_albedo_split = diffuse != nullptr;
    if (diffuse) upload_levels(*diffuse, m_diffuse_lo, m_diffuse_lo_chain);
    m_texture_bytes -= m_albedo_bytes;
    m_albedo_bytes = bytes;
    m_texture_bytes += m_albedo_bytes;
    m_albedo_levels = levels;
    m_programs.clear();
    program();  // shader errors surface here
}

void SlfMaterial::set_compute_levels_per_dispatch(int levels) {
    if (m_compute_defines.empty()) return;  // no texel shading
    m_compute_targets = std::clamp(levels, 1, m_max_compute_targets);
    std::vector<std::string> defines = m_compute_defines;
    defines.push_back(fmt::format("SLF_TARGETS {}", m_compute_targets));
    m_tile_compute = gl::make_compute_program("slf_texel.comp", defines);
}

// A rectangle of the packed atlas the texel pass wrote: what a mip chain copies into its level.
struct SlfMaterial::PackedRect {
    int level, x, y, w, h;
};

namespace {

// The GL state the texel pass changes and restores: the draw framebuffer, viewport, scissor box
// and the depth, scissor and cull-face tests.
struct TexelPassGlState {
    GLint framebuffer = 0, viewport[4] = {0, 0, 0, 0};
    GLint scissor_box[4] = {0, 0, 0, 0};
    GLboolean depth = GL_FALSE, scissor = GL_FALSE, cull = GL_FALSE;
};

// Saves that state and turns the three tests off for the pass.
TexelPassGlState enter_texel_pass_state() {
    TexelPassGlState s;
    glGetIntegerv(GL_DRAW_FRAMEBUFFER_BINDING, &s.framebuffer);
    glGetIntegerv(GL_VIEWPORT, s.viewport);
    glGetIntegerv(GL_SCISSOR_BOX, s.scissor_box);
    s.depth = glIsEnabled(GL_DEPTH_TEST);
    s.scissor = glIsEnabled(GL_SCISSOR_TEST);
    s.cull = glIsEnabled(GL_CULL_FACE);
    glDisable(GL_DEPTH_TEST);
    glDisable(GL_SCISSOR_TEST);
    glDisable(GL_CULL_FACE);
    return s;
}

// Restores it; the compute pass changed neither the framebuffer nor the viewport.
void leave_texel_pass_state(const TexelPassGlState& s, bool compute) {
    if (!compute) {
        glBindFramebuffer(GL_DRAW_FRAMEBUFFER, static_cast<GLuint>(s.framebuffer));
        glViewport(s.viewport[0], s.viewport[1], s.viewport[2], s.viewport[3]);
    }
    glScissor(s.scissor_box[0], s.scissor_box[1], s.scissor_box[2], s.scissor_box[3]);
    if (s.scissor) glEnable(GL_SCISSOR_TEST);
    if (s.depth) glEnable(GL_DEPTH_TEST);
    if (s.cull) glEnable(GL_CULL_FACE);
}

}  // namespace

void SlfMaterial::bind_texel_pass_inputs() const {
    glBindTextureUnit(0, m_bases.id());
    glBindTextureUnit(1, m_clusters.id());
    glBindTextureUnit(2, m_weights.id());
    glBindTextureUnit(3, 0);  // the target: never bound for sampling while drawn into
    glBindTextureUnit(4, m_position.id());
    glBindTextureUnit(5, m_normal.id());
    glBindTextureUnit(6, m_tangent.id());
}

void SlfMaterial::select_visible_tiles(const ViewUniforms& view, int levels, std::vector<PackedRect>& written) const {
    // The tiles the view can read (texel_tiles.h), one point sprite each over the whole
    // packed atlas; the others keep what earlier frames wrote, which no fragment reads.
    const TileCuller culler(view.view_projection, view.eye, view.viewport, levels, m_settings.lod_bias,
                            m_settings.filter == SpatialFilter::Trilinear, m_cull_back);
    m_tile_rects.clear();
    m_tile_levels.clear();
    for (const TexelTile& t : m_tiles.tiles) {
        if (!culler.visible(t)) continue;
        m_tile_rects.push_back(t.rect);
        m_tile_levels.push_back(t.level);
        m_last_pass.texels_shaded += static_cast<std::size_t>(t.rect[2]) * static_cast<std::size_t>(t.rect[3]);
        PackedRect* last = written.empty() ? nullptr : &written.back();
        if (last && last->level == t.level && last->y == t.rect[1] && last->h == t.rect[3] && last->x + last->w == t.rect[0])
            last->w += t.rect[2];
        else written.push_back({t.level, t.rect[0], t.rect[1], t.rect[2], t.rect[3]});
    }
    m_last_pass.tiles_shaded = m_tile_rects.size();
}

void SlfMaterial::dispatch_tiles(const ViewUniforms& view, int levels) const {
    // One work group per tile. A dispatch covers up to m_compute_targets consecutive
    // levels of a mip chain (image unit i: level first_level + i; the tile's level from
    // u_tile_levels) or the packed atlas; at most GL's guaranteed 65535 groups each.
    constexpr std::size_t kMaxGroups = 65535;
    if (m_mipmapped)
        glNamedBufferData(m_tile_level_buffer.id(), static_cast<GLsizeiptr>(m_tile_levels.size() * sizeof(int)), m_tile_levels.data(),
                          GL_STREAM_DRAW);
    m_tile_compute.use();
    glUniform3f(m_tile_compute.uniform("u_eye"), view.eye.x(), view.eye.y(), view.eye.z());
    glBindBufferBase(GL_SHADER_STORAGE_BUFFER, 0, m_tile_buffer.id());
    glBindBufferBase(GL_SHADER_STORAGE_BUFFER, 1, m_mipmapped ? m_tile_level_buffer.id() : 0);
    std::vector<GLint> offsets(static_cast<std::size_t>(2 * m_compute_targets), 0);
    for (std::size_t first = 0; first < m_tile_rects.size();) {
        const int first_level = m_mipmapped ? m_tile_levels[first] : 0;
        const int end_level = std::min(levels, first_level + m_compute_targets);
        std::size_t end = first;
        while (end < m_tile_rects.size() && (!m_mipmapped || m_tile_levels[end] < end_level)) ++end;
        for (int i = 0; i < m_compute_targets; ++i) {
            // Units past the chain's last level repeat it: every unit of the array is bound.
            const int l = std::min(first_level + i, end_level - 1);
            glBindImageTexture(static_cast<GLuint>(i), m_shaded.id(), m_mipmapped ? l : 0, GL_FALSE, 0, GL_WRITE_ONLY, GL_RGBA16F);
            const auto& o = m_packing.origin[static_cast<std::size_t>(l)];
            offsets[static_cast<std::size_t>(2 * i)] = m_mipmapped ? o[0] : 0;
            offsets[static_cast<std::size_t>(2 * i + 1)] = m_mipmapped ? o[1] : 0;
        }
        glUniform2iv(m_tile_compute.uniform("u_offset"), m_compute_targets, offsets.data());
        glUniform1i(m_tile_compute.uniform("u_first_level"), first_level);
        for (std::size_t g = first; g < end; g += kMaxGroups) {
            glUniform1i(m_tile_compute.uniform("u_first"), static_cast<GLint>(g));
            glDispatchCompute(static_cast<GLuint>(std::min(kMaxGroups, end - g)), 1, 1);
            ++m_last_pass.dispatches;
        }
        first = end;
    }
    for (int i = 0; i < m_compute_targets; ++i) glBindImageTexture(static_cast<GLuint>(i), 0, 0, GL_FALSE, 0, GL_WRITE_ONLY, GL_RGBA16F);
    glBindBufferBase(GL_SHADER_STORAGE_BUFFER, 0, 0);
    glBindBufferBase(GL_SHADER_STORAGE_BUFFER, 1, 0);
    glMemoryBarrier(GL_TEXTURE_FETCH_BARRIER_BIT);
}

void SlfMaterial::draw_tiles(const ViewUniforms& view, int levels) const {
    m_tile_program.use();
    glUniform3f(m_tile_program.uniform("u_eye"), view.eye.x(), view.eye.y(), view.eye.z());
    glBindVertexArray(m_tile_vao.id());
    glEnable(GL_PROGRAM_POINT_SIZE);
    if (m_mipmapped) {
        // Level by level into the chain's own level (target texel = packed texel - origin).
        std::size_t first = 0;
        for (int l = 0; l < levels && first < m_tile_rects.size(); ++l) {
            std::size_t end = first;
            while (end < m_tile_rects.size() && m_tile_levels[end] == l) ++end;
            if (end == first) continue;
            const auto& o = m_packing.origin[static_cast<std::size_t>(l)];
            const auto& sz = m_packing.size[static_cast<std::size_t>(l)];
            glBindFramebuffer(GL_DRAW_FRAMEBUFFER, m_level_fbos[static_cast<std::size_t>(l)].id());
            glViewport(0, 0, sz[0], sz[1]);
            glUniform2i(m_tile_program.uniform("u_offset"), o[0], o[1]);
            glUniform2f(m_tile_program.uniform("u_target_size"), static_cast<float>(sz[0]), static_cast<float>(sz[1]));
            glDrawArrays(GL_POINTS, static_cast<GLint>(first), static_cast<GLsizei>(end - first));
            first = end;
        }
    } else {
        glUniform2i(m_tile_program.uniform("u_offset"), 0, 0);
        glUniform2f(m_tile_program.uniform("u_target_size"), static_cast<float>(m_packing.width), static_cast<float>(m_packing.height));
        glViewport(0, 0, m_packing.width, m_packing.height);
        glDrawArrays(GL_POINTS, 0, static_cast<GLsizei>(m_tile_rects.size()));
    }
    glDisable(GL_PROGRAM_POINT_SIZE);
}

void SlfMaterial::draw_all_levels(const ViewUniforms& view, int levels, std::vector<PackedRect>& written) const {
    // One draw per level into its rectangle of the packed atlas (the pass reads packed texel
    // gl_FragCoord + u_offset).
    m_texel_program.use();
    glUniform3f(m_texel_program.uniform("u_eye"), view.eye.x(), view.eye.y(), view.eye.z());
    glUniform2i(m_texel_program.uniform("u_offset"), 0, 0);
    glBindVertexArray(m_empty_vao.id());
    for (int l = 0; l < levels; ++l) {
        const auto& o = m_packing.origin[static_cast<std::size_t>(l)];
        const auto& sz = m_packing.size[static_cast<std::size_t>(l)];
        glViewport(o[0], o[1], sz[0], sz[1]);
        glDrawArrays(GL_TRIANGLES, 0, 3);
        written.push_back({l, o[0], o[1], sz[0], sz[1]});
        m_last_pass.texels_shaded += static_cast<std::size_t>(sz[0]) * static_cast<std::size_t>(sz[1]);
    }
    m_last_pass.tiles_shaded = m_tiles.grid_tiles;
}

void SlfMaterial::copy_written_to_chain(const std::vector<PackedRect>& written) const {
    for (const PackedRect& w : written) {
        const auto& o = m_packing.origin[static_cast<std::size_t>(w.level)];
        glCopyImageSubData(m_shaded_packed.id(), GL_TEXTURE_2D, 0, w.x, w.y, 0, m_shaded.id(), GL_TEXTURE_2D, w.level, w.x - o[0],
                           w.y - o[1], 0, w.w, w.h, 1);
    }
}

void SlfMaterial::shade_texels(const ViewUniforms& view) const {
    const TexelPassGlState saved = enter_texel_pass_state();
    bind_texel_pass_inputs();
    const int levels = m_settings.max_level >= 0 ? std::min(m_levels, m_settings.max_level + 1) : m_levels;
    const bool compute = m_settings.cull_texels && m_settings.texel_pass == TexelPassKind::Compute;
    // The compute pass binds no framebuffer: on llvmpipe a target switch flushes the frame's
    // binned draws.
    if (!compute) glBindFramebuffer(GL_DRAW_FRAMEBUFFER, m_shaded_fbo.id());
    // The packed-atlas rectangles the pass wrote: what a mip chain copies into its levels.
    // Culled: runs of adjacent tiles along each row of tiles.
    std::vector<PackedRect> written;
    m_last_pass = {};
    m_last_pass.tiles_total = m_tiles.grid_tiles;
    if (m_settings.cull_texels) {
        select_visible_tiles(view, levels, written);
        if (!m_tile_rects.empty()) {
            // New storage every frame: the rasteriser may still read last frame's.
            glNamedBufferData(m_tile_buffer.id(), static_cast<GLsizeiptr>(m_tile_rects.size() * sizeof(std::array<int, 4>)),
                              m_tile_rects.data(), GL_STREAM_DRAW);
        }
        if (!m_tile_rects.empty() && compute) {
            dispatch_tiles(view, levels);
            written.clear();  // written in place: nothing to copy
        } else if (!m_tile_rects.empty()) {
            draw_tiles(view, levels);
            if (m_mipmapped) written.clear();  // drawn into the chain's levels: nothing to copy
        }
    } else {
        draw_all_levels(view, levels, written);
    }
    for (int l = 0; l < levels; ++l) {
        const auto& sz = m_packing.size[static_cast<std::size_t>(l)];
        m_last_pass.texels_total += static_cast<std::size_t>(sz[0]) * static_cast<std::size_t>(sz[1]);
    }
    if (m_mipmapped) copy_written_to_chain(written);
    leave_texel_pass_state(saved, compute);
}

void SlfMaterial::fill_radiance_atlas(float value) const {
    if (!m_shaded) return;
    const float rgba[4] = {value, value, value, value};
    for (int l = 0; l < (m_mipmapped ? m_levels : 1); ++l) glClearTexImage(m_shaded.id(), l, GL_RGBA, GL_FLOAT, rgba);
    if (m_shaded_packed) glClearTexImage(m_shaded_packed.id(), 0, GL_RGBA, GL_FLOAT, rgba);
    m_prepared = false;
}

void SlfMaterial::prepare(const ViewUniforms& view) const {
    const bool texel = m_settings.shading == ShadingSpace::Texel && m_settings.view == DebugView::Radiance;
    if (!texel) return;
    if (m_texel_error) throw *m_texel_error;
    shade_texels(view);
    m_prepared = true;
    m_prepared_view = view.view_projection;
    m_prepared_eye = view.eye;
}

void SlfMaterial::bind(const ViewUniforms& view) const {
    const bool texel = m_settings.shading == ShadingSpace::Texel && m_settings.view == DebugView::Radiance;
    if (texel && m_texel_error) throw *m_texel_error;
    const bool reuse = m_prepared && m_prepared_view == view.view_projection && m_prepared_eye == view.eye;
    if (texel && !reuse) shade_texels(view);
    m_prepared = false;  // one frame: settings may change before the next
    const gl::Program& prog = program();
    prog.use();
    glUniformMatrix4fv(prog.uniform("u_view_projection"), 1, GL_FALSE, view.view_projection.data());
    glUniform3f(prog.uniform("u_eye"), view.eye.x(), view.eye.y(), view.eye.z());
    glUniform2f(prog.uniform("u_atlas_size"), static_cast<float>(m_atlas_width), static_cast<float>(m_atlas_height));
    const int levels = m_settings.max_level >= 0 ? std::min(m_levels, m_settings.max_level + 1) : m_levels;
    glUniform1i(prog.uniform("u_levels"), levels);
    glUniform1f(prog.uniform("u_lod_bias"), m_settings.lod_bias);
    glUniform3f(prog.uniform("u_emission"), m_emission.x(), m_emission.y(), m_emission.z());
    glUniform4fv(prog.uniform("u_clip_plane"), 1, view.clip_plane.data());
    // A planar mirror: its reflection (or past the depth its mean reflected radiance) times the
    // mirror fraction, added in the radiance view (shaders/slf.frag).
    // A reflection probe's cube map instead for a curved mirror.
    glUniform1f(prog.uniform("u_mirror"), m_mirror ? m_mirror->fraction : m_probe ? m_probe->fraction : 0.0f);
    const Vec3f mean = m_mirror ? m_mirror->mean_reflected : m_probe ? m_probe->mean_reflected : Vec3f::Zero();
    glUniform3f(prog.uniform("u_mirror_radiance"), mean.x(), mean.y(), mean.z());
    glBindTextureUnit(12, m_mirror ? m_reflection : 0);
    glBindTextureUnit(13, m_probe ? m_probe_texture : 0);
    std::vector<GLint> origin, size;
    for (int l = 0; l < m_levels; ++l) {
        origin.insert(origin.end(), m_packing.origin[static_cast<std::size_t>(l)].begin(),
                      m_packing.origin[static_cast<std::size_t>(l)].end());
        size.insert(size.end(), m_packing.size[static_cast<std::size_t>(l)].begin(), m_packing.size[static_cast<std::size_t>(l)].end());
    }
    glUniform2iv(prog.uniform("u_level_origin"), m_levels, origin.data());
    glUniform2iv(prog.uniform("u_level_size"), m_levels, size.data());
    glUniform2f(prog.uniform("u_packed_size"), static_cast<float>(m_packing.width), static_cast<float>(m_packing.height));
    glBindTextureUnit(0, m_bases.id());
    glBindTextureUnit(1, m_clusters.id());
    glBindTextureUnit(2, m_weights.id());
    if (texel && m_mipmapped) {
        // The filter modes as GL's (docs/conventions.md, "Rendering"): level floor(lambda + 0.5)
        // for nearest and bilinear, a blend of the two around lambda for trilinear.
        const GLint min = m_settings.filter == SpatialFilter::Nearest    ? GL_NEAREST_MIPMAP_NEAREST
                          : m_settings.filter == SpatialFilter::Bilinear ? GL_LINEAR_MIPMAP_NEAREST
                                                                         : GL_LINEAR_MIPMAP_LINEAR;
        glTextureParameteri(m_shaded.id(), GL_TEXTURE_MIN_FILTER, min);
        glTextureParameteri(m_shaded.id(), GL_TEXTURE_MAG_FILTER, m_settings.filter == SpatialFilter::Nearest ? GL_NEAREST : GL_LINEAR);
        glTextureParameteri(m_shaded.id(), GL_TEXTURE_MAX_LEVEL, levels - 1);
        glTextureParameterf(m_shaded.id(), GL_TEXTURE_LOD_BIAS, m_settings.lod_bias);
    }
    glBindTextureUnit(3, texel ? m_shaded.id() : 0);
    if (albedo_active()) {
        glBindTextureUnit(7, m_albedo.id());
        glBindTextureUnit(8, m_albedo_lo.id());
        if (texel && m_mipmapped) {
            // A_lo filtered as the radiance atlas is: the same sizes, filters, level limit and bias.
            for (GLenum p : {GL_TEXTURE_MIN_FILTER, GL_TEXTURE_MAG_FILTER, GL_TEXTURE_MAX_LEVEL}) {
                GLint v = 0;
                glGetTextureParameteriv(m_shaded.id(), p, &v);
                glTextureParameteri(m_albedo_lo_chain.id(), p, v);
            }
            glTextureParameterf(m_albedo_lo_chain.id(), GL_TEXTURE_LOD_BIAS, m_settings.lod_bias);
            glBindTextureUnit(9, m_albedo_lo_chain.id());
            if (m_albedo_split) {
                for (GLenum p : {GL_TEXTURE_MIN_FILTER, GL_TEXTURE_MAG_FILTER, GL_TEXTURE_MAX_LEVEL}) {
                    GLint v = 0;
                    glGetTextureParameteriv(m_shaded.id(), p, &v);
                    glTextureParameteri(m_diffuse_lo_chain.id(), p, v);
                }
                glTextureParameterf(m_diffuse_lo_chain.id(), GL_TEXTURE_LOD_BIAS, m_settings.lod_bias);
                glBindTextureUnit(11, m_diffuse_lo_chain.id());
            }
        }
        if (m_albedo_split) glBindTextureUnit(10, m_diffuse_lo.id());
    }
}

DiffuseMaterial::DiffuseMaterial(const RgbaImage& albedo) : m_program(gl::make_program("mesh.vert", "diffuse.frag")) {
    const int levels = 1 + static_cast<int>(std::floor(std::log2(std::max(albedo.width, albedo.height))));
    m_texture = gl::create_texture(GL_TEXTURE_2D);
    glTextureStorage2D(m_texture.id(), levels, GL_RGBA16F, albedo.width, albedo.height);
    glPixelStorei(GL_UNPACK_ALIGNMENT, 1);
    glTextureSubImage2D(m_texture.id(), 0, 0, 0, albedo.width, albedo.height, GL_RGBA, GL_FLOAT, albedo.rgba.data());
    glGenerateTextureMipmap(m_texture.id());
    glTextureParameteri(m_texture.id(), GL_TEXTURE_MIN_FILTER, GL_LINEAR_MIPMAP_LINEAR);
    glTextureParameteri(m_texture.id(), GL_TEXTURE_MAG_FILTER, GL_LINEAR);
    glTextureParameteri(m_texture.id(), GL_TEXTURE_WRAP_S, GL_CLAMP_TO_EDGE);
    glTextureParameteri(m_texture.id(), GL_TEXTURE_WRAP_T, GL_CLAMP_TO_EDGE);
}

void DiffuseMaterial::set_filter(SpatialFilter filter) {
    const GLint min = filter == SpatialFilter::Nearest    ? GL_NEAREST_MIPMAP_NEAREST
                      : filter == SpatialFilter::Bilinear ? GL_LINEAR_MIPMAP_NEAREST
                                                          : GL_LINEAR_MIPMAP_LINEAR;
    glTextureParameteri(m_texture.id(), GL_TEXTURE_MIN_FILTER, min);
    glTextureParameteri(m_texture.id(), GL_TEXTURE_MAG_FILTER, filter == SpatialFilter::Nearest ? GL_NEAREST : GL_LINEAR);
}

void DiffuseMaterial::bind(const ViewUniforms& view) const {
    m_program.use();
    glUniformMatrix4fv(m_program.uniform("u_view_projection"), 1, GL_FALSE, view.view_projection.data());
    glUniform4fv(m_program.uniform("u_clip_plane"), 1, view.clip_plane.data());
    glBindTextureUnit(0, m_texture.id());
}

EmissiveMaterial::EmissiveMaterial(const Vec3f& radiance)
    : m_program(gl::make_program("mesh.vert", "emissive.frag")), m_radiance(radiance) {}

void EmissiveMaterial::bind(const ViewUniforms& view) const {
    m_program.use();
    glUniformMatrix4fv(m_program.uniform("u_view_projection"), 1, GL_FALSE, view.view_projection.data());
    glUniform3f(m_program.uniform("u_radiance"), m_radiance.x(), m_radiance.y(), m_radiance.z());
    glUniform4fv(m_program.uniform("u_clip_plane"), 1, view.clip_plane.data());
}

void draw(const GpuMesh& mesh, const Material& material, const ViewUniforms& view) {
    // Bound first: an SLF material not prepared for this view runs its texel pass here, with
    // the state it needs; the draw's state follows.
    material.bind(view);
    glEnable(GL_DEPTH_TEST);
    glDepthFunc(GL_LESS);
    if (mesh.culls_back_faces()) {
        glEnable(GL_CULL_FACE);
        glCullFace(GL_BACK);
    } else {
        glDisable(GL_CULL_FACE);
    }
    // A reflected view mirrors the winding and is clipped to the mirror's front
    // (ViewUniforms::reflected); left as it was found for the passes that follow.
    glFrontFace(view.mirrored ? GL_CW : GL_CCW);
    if (view.clipped) glEnable(GL_CLIP_DISTANCE0);
    glDisable(GL_BLEND);
    mesh.draw();
    glFrontFace(GL_CCW);
    if (view.clipped) glDisable(GL_CLIP_DISTANCE0);
}

RgbaImage normal_view_texture(const CompressedSlf& slfc) {
    const CompressedLevel& lv = slfc.levels.at(0);
    RgbaImage img;
    img.width = lv.width;
    img.height = lv.height;
    img.has_alpha = true;
    img.rgba.assign(lv.texel_count() * 4, 0.0f);
    const int n = slfc.map_side, k = slfc.components;
    const Vec2f centre(0.5f, 0.5f);
    for (std::size_t t = 0; t < lv.texel_count(); ++t) {
        const int c = static_cast<int>(lv.cluster[t]);
        Vec3f l = sample_parabolic_bilinear(slfc.layer(c, 0), n, centre);
        for (int j = 0; j < k; ++j) l += slfc.weight(lv, t, j) * sample_parabolic_bilinear(slfc.layer(c, j + 1), n, centre);
        for (int ch = 0; ch < 3; ++ch) img.rgba[t * 4 + static_cast<std::size_t>(ch)] = l[ch];
        img.rgba[t * 4 + 3] = 1.0f;
    }
    return img;
}

void check_atlas_fits(const Mesh& mesh, const CompressedSlf& slfc, const std::string& where) {
    const CompressedLevel& lv = slfc.levels.at(0);
    for (const Vec2f& uv : mesh.uvs)
        if (!(uv.x() >= -kUvSlack && uv.x() <= 1 + kUvSlack && uv.y() >= -kUvSlack && uv.y() <= 1 + kUvSlack))
            throw Error(where, "mesh uvs inside the atlas [0, 1]^2", fmt::format("uv ({}, {})", uv.x(), uv.y()));
    auto covered = [&](const Vec2f& uv) {
        const int x = std::clamp(static_cast<int>(uv.x() * lv.width), 0, lv.width - 1);
        const int y = std::clamp(static_cast<int>(uv.y() * lv.height), 0, lv.height - 1);
        for (int dy = -1; dy <= 1; ++dy)
            for (int dx = -1; dx <= 1; ++dx) {
                const int xx = x + dx, yy = y + dy;
                if (xx >= 0 && yy >= 0 && xx < lv.width && yy < lv.height && lv.valid[static_cast<std::size_t>(yy) * lv.width + xx])
                    return true;
            }
        return false;
    };
    std::size_t samples = 0, uncovered = 0;
    for (const auto& tri : mesh.triangles) {
        Vec2f centroid = Vec2f::Zero();
        for (std::uint32_t i : tri) {
            centroid += mesh.uvs[i] / 3.0f;
            ++samples;
            uncovered += covered(mesh.uvs[i]) ? 0 : 1;
        }
        ++samples;
        uncovered += covered(centroid) ? 0 : 1;
    }
    const double fraction = samples ? static_cast<double>(uncovered) / static_cast<double>(samples) : 0.0;
    if (fraction > kMaxUncoveredFraction)
        throw Error(
            where,
            fmt::format("an atlas whose valid texels cover the mesh's uvs (at most {:.0f}% uncovered)", 100 * kMaxUncoveredFraction),
            fmt::format("{:.1f}% of uv samples on invalid texels ({} x {} atlas)", 100 * fraction, lv.width, lv.height));
}

}  // namespace slf
