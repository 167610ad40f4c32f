// The radiance of one texel of the texel-space pass, shared by slf_texel.frag (a fragment per
// texel) and slf_texel.comp (an invocation per texel): towards the eye from the texel's surface
// point (slf/render/texel_geometry.h). Texels without one get zero.
#include "slf_common.glsl"

layout(binding = 4) uniform sampler2D u_position;  // xyz, w = 1 where the texel is defined
layout(binding = 5) uniform sampler2D u_normal;
layout(binding = 6) uniform sampler2D u_tangent;
uniform vec3 u_eye;

// Packed-atlas texel p.
vec4 texel_radiance(ivec2 p) {
    vec4 position = texelFetch(u_position, p, 0);
    if (position.w < 0.5) return vec4(0.0);
    // The stored frame is orthonormal (Frame::from_normal_tangent on the CPU, then HALF): no
    // Gram-Schmidt here.
    vec3 n = texelFetch(u_normal, p, 0).xyz;
    vec3 t = texelFetch(u_tangent, p, 0).xyz;
    vec3 v = normalize(u_eye - position.xyz);
    vec3 d = vec3(dot(v, t), dot(v, cross(n, t)), dot(v, n));
    vec2 pm = 0.5 * (d.xy / (1.0 + max(d.z, 0.0)) + 1.0);
    return vec4(reconstruct_texel(p, pm), 1.0);
}
