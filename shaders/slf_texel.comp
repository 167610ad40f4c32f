// Texel-space pass over the tiles a frame can read (slf/render/texel_tiles.h) as a compute
// shader: one work group per tile, one invocation per texel, written with imageStore into the
// packed radiance atlas or, for a mip chain, into the tile's level: image unit i holds level
// u_first_level + i, so that one dispatch writes every level (each dispatch costs llvmpipe a
// wake-up and a wait of its threads). Only the tile's own texels are written. Compute work
// leaves no render-target reference behind for the frame's draws to wait on (llvmpipe flushes a
// texture bound for sampling when the frame still draws into it).
//
// Defines: SLF_K, SLF_LAYERS (slf_common.glsl), SLF_TILE (texels per tile side), SLF_TARGETS
// (image units bound: levels per dispatch, 1 for the packed atlas), SLF_CHAIN (1: a mip chain,
// u_tile_levels bound; 0: the packed atlas).
#include "slf_texel_common.glsl"

layout(local_size_x = SLF_TILE, local_size_y = SLF_TILE) in;

layout(std430, binding = 0) readonly buffer Tiles {
    ivec4 u_rects[];  // packed-atlas x, y, width, height
};
layout(std430, binding = 1) readonly buffer TileLevels {
    int u_tile_levels[];  // mip chains: the level of each tile
};
layout(rgba16f, binding = 0) writeonly uniform image2D u_target[SLF_TARGETS];
uniform int u_first;                  // the dispatch's first tile in u_rects
uniform int u_first_level;            // the level of u_target[0]
uniform ivec2 u_offset[SLF_TARGETS];  // u_target[i]'s texel = packed-atlas texel - u_offset[i]

void main() {
    int tile = u_first + int(gl_WorkGroupID.x);
    ivec4 r = u_rects[tile];
    ivec2 local = ivec2(gl_LocalInvocationID.xy);
    if (any(greaterThanEqual(local, r.zw))) return;
    // Dynamically uniform (one tile per work group), as indexing an image array requires.
#if SLF_CHAIN
    int i = u_tile_levels[tile] - u_first_level;
#else
    int i = 0;
#endif
    ivec2 p = r.xy + local;
    imageStore(u_target[i], p - u_offset[i], texel_radiance(p));
}
