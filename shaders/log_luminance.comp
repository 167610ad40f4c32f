// Auto exposure, pass 1: per 16 x 16 tile, the sum of log(eps + L) over covered pixels and their
// count (Reinhard et al. 2002, log-average luminance).
#include "tonemap_common.glsl"

layout(local_size_x = 16, local_size_y = 16) in;
layout(binding = 0) uniform sampler2D u_hdr;
layout(std430, binding = 2) writeonly buffer Partials { vec2 u_partials[]; };

uniform ivec2 u_size;
uniform float u_epsilon;

shared vec2 s_acc[256];

void main() {
    ivec2 p = ivec2(gl_GlobalInvocationID.xy);
    vec2 v = vec2(0.0);
    if (p.x < u_size.x && p.y < u_size.y) {
        vec4 h = texelFetch(u_hdr, p, 0);
        bool finite = !any(isnan(h.rgb)) && !any(isinf(h.rgb));
        if (h.a > 0.5 && finite) v = vec2(log(u_epsilon + max(luminance709(h.rgb), 0.0)), 1.0);
    }
    uint i = gl_LocalInvocationIndex;
    s_acc[i] = v;
    barrier();
    for (uint s = 128u; s > 0u; s >>= 1u) {
        if (i < s) s_acc[i] += s_acc[i + s];
        barrier();
    }
    if (i == 0u) u_partials[gl_WorkGroupID.y * gl_NumWorkGroups.x + gl_WorkGroupID.x] = s_acc[0];
}
