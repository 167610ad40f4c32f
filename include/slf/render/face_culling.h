// Which faces of a mesh the rasteriser draws: back faces are culled where the mesh is closed
// (a solid seen from outside never shows them), both faces are drawn where it is open (a quad,
// a room with an opening, a shell seen from behind).
//
// A mesh is closed when, after welding vertices that lie within kWeldRelative of the mesh's
// bounding-box diagonal of each other (uv charts split vertices along their seams), every edge
// of a non-degenerate triangle is used exactly twice, once in each direction: a watertight,
// consistently oriented 2-manifold. Back faces are then those wound clockwise on screen
// (GL_CCW front faces: the mesh's right-handed winding, Mesh::face_normal).
#pragma once

#include "slf/scene/mesh.h"

namespace slf {

enum class FaceCulling {
    Auto,  // back faces culled if and only if is_closed_mesh()
    Back,  // declared closed: back faces culled
    None,  // declared open: both faces drawn
};

inline constexpr float kWeldRelative = 1e-6f;

bool is_closed_mesh(const Mesh& mesh);

// Whether back faces are culled for `mesh` under `culling`.
bool culls_back_faces(const Mesh& mesh, FaceCulling culling);

}  // namespace slf
