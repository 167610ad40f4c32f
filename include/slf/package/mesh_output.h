// A scene mesh as the OBJ the renderer reads (slf/slf/synth.h's TriangleMesh): positions, atlas
// uvs and shading normals sharing one index per corner; normals computed (area-weighted) when
// the mesh has none, uvs zero when it has none (meshes that carry no SLF).
#pragma once

#include "slf/scene/mesh.h"
#include "slf/slf/synth.h"

namespace slf {

TriangleMesh triangle_mesh_of(const Mesh& mesh);

}  // namespace slf
