// The slfkit side of the OpenSceneGraph kit (object_data.h): the render module's own arrays
// and shader sources, nothing recomputed differently.
#include "object_data.h"

#include "slf/compress/slfc_io.h"
#include "slf/core/error.h"
#include "slf/render/face_culling.h"
#include "slf/render/gl_util.h"
#include "slf/render/gpu_mesh.h"
#include "slf/render/slf_material.h"
#include "slf/render/texel_geometry.h"
#include "slf/scene/mesh.h"

#include <stdexcept>

namespace osgSLF::detail {

namespace {

MeshArrays arrays_of(const slf::Mesh& mesh, bool cull_back) {
    MeshArrays a;
    a.cull_back = cull_back;
    const std::size_t n = mesh.positions.size();
    a.positions.reserve(n * 3);
    for (const auto& p : mesh.positions) a.positions.insert(a.positions.end(), {p.x(), p.y(), p.z()});
    for (const auto& v : mesh.normals) a.normals.insert(a.normals.end(), {v.x(), v.y(), v.z()});
    for (const auto& v : mesh.tangents) a.tangents.insert(a.tangents.end(), {v.x(), v.y(), v.z()});
    for (const auto& v : mesh.uvs) a.uvs.insert(a.uvs.end(), {v.x(), v.y()});
    for (const auto& t : mesh.triangles) a.indices.insert(a.indices.end(), {t[0], t[1], t[2]});
    return a;
}

}  // namespace

std::string message_of(const std::exception& e) { return e.what(); }

ObjectArrays load_object(const std::string& slfc_path, const std::string& mesh_path) {
    try {
        const slf::CompressedSlf slfc = slf::read_slfc(slfc_path);
        slfc.validate(slfc_path);
        const slf::Mesh mesh = slf::prepare_mesh_for_rendering(slf::load_mesh(mesh_path), mesh_path);
        slf::check_atlas_fits(mesh, slfc, slfc_path);
        if (slfc.levels.empty()) throw slf::Error(slfc_path, "at least one level", "none");
        if (static_cast<int>(slfc.levels.size()) > slf::kMaxRenderLevels)
            throw slf::Error(slfc_path, fmt::format("at most {} levels", slf::kMaxRenderLevels), std::to_string(slfc.levels.size()));
        if (slfc.components > slf::SlfMaterial::kMaxComponents)
            throw slf::Error(slfc_path, fmt::format("at most {} components", slf::SlfMaterial::kMaxComponents),
                             std::to_string(slfc.components));
        if (slfc.clusters > 65536) throw slf::Error(slfc_path, "at most 65536 clusters (R16UI indices)", std::to_string(slfc.clusters));
        ObjectArrays o;
        o.mesh = arrays_of(mesh, slf::culls_back_faces(mesh, slf::FaceCulling::Auto));
        SlfArrays& s = o.slf;
        const slf::LevelPacking packing = slf::pack_levels(slfc);
        slf::SlfTextureArrays t = slf::slf_texture_arrays(slfc, packing);
        s.map_side = slfc.map_side;
        s.layers = t.layers;
        s.components = slfc.components;
        s.weight_layers = t.weight_layers;
        s.levels = static_cast<int>(slfc.levels.size());
        s.atlas_width = slfc.atlas_width;
        s.atlas_height = slfc.atlas_height;
        s.packed_width = packing.width;
        s.packed_height = packing.height;
        s.half_weights = t.half_weights;
        s.mipmapped = slf::slf_radiance_mipmapped(slfc, packing);
        s.bases = std::move(t.bases);
        s.clusters = std::move(t.clusters);
        s.weights = std::move(t.weights);
        s.origin = packing.origin;
        s.size = packing.size;
        try {
            slf::TexelGeometry g = slf::compute_texel_geometry(mesh, slfc, slfc_path);
            s.position = std::move(g.position);
            s.normal = std::move(g.normal);
            s.tangent = std::move(g.tangent);
        } catch (const slf::Error& e) {
            s.texel_error = e.what();
        }
        return o;
    } catch (const slf::Error& e) {
        throw std::runtime_error(e.what());
    }
}

MeshArrays load_plain_mesh(const std::string& mesh_path) {
    try {
        const slf::Mesh mesh = slf::load_mesh(mesh_path);
        return arrays_of(mesh, slf::culls_back_faces(mesh, slf::FaceCulling::Auto));
    } catch (const slf::Error& e) {
        throw std::runtime_error(e.what());
    }
}

MeshArrays quad_mesh(const std::array<float, 3>& corner, const std::array<float, 3>& edge_u, const std::array<float, 3>& edge_v) {
    const slf::Mesh mesh = slf::make_quad_mesh(slf::Vec3f(corner[0], corner[1], corner[2]), slf::Vec3f(edge_u[0], edge_u[1], edge_u[2]),
                                               slf::Vec3f(edge_v[0], edge_v[1], edge_v[2]));
    return arrays_of(mesh, slf::culls_back_faces(mesh, slf::FaceCulling::Auto));
}

Sources slf_program(int components, int filter, int shading, bool mipmapped) {
    slf::SlfDrawSettings s;
    s.filter = static_cast<slf::SpatialFilter>(filter);
    s.shading = static_cast<slf::ShadingSpace>(shading);
    const auto defines = slf::slf_program_defines(s, components, mipmapped);
    return {slf::gl::assemble_shader("mesh.vert", defines), slf::gl::assemble_shader("slf.frag", defines)};
}

Sources texel_program(int components) {
    const auto defines = slf::slf_texel_program_defines(components);
    return {slf::gl::assemble_shader("fullscreen.vert", defines), slf::gl::assemble_shader("slf_texel.frag", defines)};
}

Sources emissive_program() { return {slf::gl::assemble_shader("mesh.vert"), slf::gl::assemble_shader("emissive.frag")}; }

}  // namespace osgSLF::detail
