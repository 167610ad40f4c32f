// Texel-space pass over the tiles a frame can read (slf/render/texel_tiles.h) as a compute
// shader: one work group per tile, one invocation per texel, written with imageStore into the
// packed radiance atlas or, for a mip chain, into the tiles' level (bound as u_target). Only
// the tile's own texels are written. Compute work leaves no render-target reference behind for
// the frame's draws to wait on (llvmpipe flushes a texture bound for sampling when the frame
// still draws into it).
//
// Defines: SLF_K, SLF_LAYERS (slf_common.glsl), SLF_TILE (texels per tile side).
#include "slf_texel_common.glsl"

layout(local_size_x = SLF_TILE, local_size_y = SLF_TILE) in;

layout(std430, binding = 0) readonly buffer Tiles {
    ivec4 u_rects[];  // packed-atlas x, y, width, height
};
layout(rgba16f, binding = 0) writeonly uniform image2D u_target;
uniform int u_first;     // the dispatch's first tile in u_rects
uniform ivec2 u_offset;  // target texel = packed-atlas texel - u_offset

void main() {
    ivec4 r = u_rects[u_first + int(gl_WorkGroupID.x)];
    ivec2 local = ivec2(gl_LocalInvocationID.xy);
    if (any(greaterThanEqual(local, r.zw))) return;
    ivec2 p = r.xy + local;
    imageStore(u_target, p - u_offset, texel_radiance(p));
}
