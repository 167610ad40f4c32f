// The slfkit side of the OpenSceneGraph kit: everything an SLF object needs, as plain arrays and
// shader sources, computed by the render module's own functions (slf_texture_arrays,
// compute_texel_geometry, the embedded shaders). No OSG and no GL types here: object_data.cpp
// includes the render module (epoxy's GL header), the OSG files include OSG's; neither sees the
// other's.
#pragma once

#include <array>
#include <cstdint>
#include <string>
#include <vector>

namespace osgSLF::detail {

struct MeshArrays {
    std::vector<float> positions, normals, tangents, uvs;  // 3, 3, 3, 2 floats per vertex
    std::vector<std::uint32_t> indices;                    // triangles
    bool cull_back = false;                                // closed mesh: back faces culled, as slf render does (face_culling.h)
};

struct SlfArrays {
    int map_side = 0, layers = 0, components = 0, weight_layers = 0, levels = 0;
    int atlas_width = 0, atlas_height = 0, packed_width = 0, packed_height = 0;
    bool half_weights = false, mipmapped = false;
    std::vector<float> bases;  // layers x N x N RGBA
    std::vector<std::uint16_t> clusters;
    std::vector<float> weights;                    // weight_layers x packed RGBA
    std::vector<std::array<int, 2>> origin, size;  // per level, in the packed atlas
    // Texel geometry (texel shading); empty with the reason in texel_error when the charts overlap.
    std::vector<float> position, normal, tangent;
    std::string texel_error;
};

struct ObjectArrays {
    MeshArrays mesh;
    SlfArrays slf;
};

// Reads the .slfc and the mesh (prepared as slf render prepares it) and checks that the atlas
// fits. Throws std::runtime_error with slf's "error:"-style message naming the file.
ObjectArrays load_object(const std::string& slfc_path, const std::string& mesh_path);
// A mesh drawn with a constant radiance (package surfaces and quad emitters).
MeshArrays load_plain_mesh(const std::string& mesh_path);
MeshArrays quad_mesh(const std::array<float, 3>& corner, const std::array<float, 3>& edge_u, const std::array<float, 3>& edge_v);

// GLSL sources of the project's shaders, as the render module assembles them (#version, the
// defines, includes expanded). filter: 0 nearest, 1 bilinear, 2 trilinear; shading: 0 texel,
// 1 fragment.
struct Sources {
    std::string vertex, fragment;
};
Sources slf_program(int components, int filter, int shading, bool mipmapped);
Sources texel_program(int components);
Sources emissive_program();

// slf's message for an exception in flight (slf::Error's what(), std::exception's otherwise).
std::string message_of(const std::exception& e);

}  // namespace osgSLF::detail
