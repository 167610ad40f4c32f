// Texel-space shading pass: one fragment per texel of a level (fullscreen.vert over the level's
// mip level or its rectangle of the packed atlas, or texel_tile.vert's point sprites over the
// tiles a frame reads).
#include "slf_texel_common.glsl"

uniform ivec2 u_offset;  // packed-atlas texel = gl_FragCoord + u_offset

out vec4 o_color;

void main() { o_color = texel_radiance(ivec2(gl_FragCoord.xy) + u_offset); }
