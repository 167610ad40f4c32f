// Tone-mapping pass: HDR texel -> exposure -> operator -> sRGB (8-bit exact).
#include "tonemap_common.glsl"

layout(binding = 0) uniform sampler2D u_hdr;
layout(std430, binding = 1) readonly buffer Exposure { vec4 u_log_sum; };  // (sum log(eps+L), count)

uniform int u_op;
uniform float u_exposure_ev;
uniform int u_auto;
uniform float u_key;
uniform float u_white;
uniform ivec2 u_offset;  // viewport origin in window pixels

out vec4 o_color;

void main() {
    ivec2 p = ivec2(gl_FragCoord.xy) - u_offset;
    vec4 h = texelFetch(u_hdr, p, 0);
    vec3 c = h.rgb;
    for (int i = 0; i < 3; ++i)
        if (isnan(c[i]) || isinf(c[i])) c[i] = 0.0;
    float ev = u_exposure_ev;
    if (u_auto != 0 && u_log_sum.y > 0.0) ev += log2(u_key / exp(u_log_sum.x / u_log_sum.y));
    vec3 d = tonemap_apply(u_op, c * exp2(ev), u_white);
    o_color = vec4(srgb_encode8(d.r), srgb_encode8(d.g), srgb_encode8(d.b), 1.0);
}
