// Texel-space pass over the tiles a frame can read (slf/render/texel_tiles.h): one point sprite
// per tile, max(width, height) pixels wide, over the tile in the packed radiance atlas or, for
// a mip chain, in its level (the viewport). A point is one axis-aligned square primitive to the
// rasteriser: no diagonal edge whose pixel blocks two triangles would both shade. Texels it
// covers beyond a narrower tile are shaded as their own (slf_texel.frag reads the texel under
// gl_FragCoord), so the overhang is only extra work.
layout(location = 0) in ivec4 a_rect;  // packed-atlas x, y, width, height

uniform vec2 u_target_size;  // of the target: the packed atlas, or one level of a mip chain
uniform ivec2 u_offset;      // target texel = packed-atlas texel - u_offset (slf_texel.frag adds it back)

void main() {
    float size = float(max(a_rect.z, a_rect.w));
    // A square wider than the tile is moved inside the atlas (it still covers the tile): a
    // point whose centre lies outside the viewport is not drawn at all.
    vec2 corner = max(min(vec2(a_rect.xy - u_offset), u_target_size - size), vec2(0.0));
    vec2 centre = corner + 0.5 * size;
    gl_Position = vec4(centre / u_target_size * 2.0 - 1.0, 0.0, 1.0);
    gl_PointSize = size;
}
