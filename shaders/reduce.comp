// Auto exposure, pass 2: sum of the per-tile partial sums into one (sum, count).
layout(local_size_x = 256) in;
layout(std430, binding = 2) readonly buffer Partials { vec2 u_partials[]; };
layout(std430, binding = 1) writeonly buffer Exposure { vec4 u_log_sum; };

uniform uint u_count;

shared vec2 s_acc[256];

void main() {
    uint i = gl_LocalInvocationIndex;
    vec2 v = vec2(0.0);
    for (uint j = i; j < u_count; j += 256u) v += u_partials[j];
    s_acc[i] = v;
    barrier();
    for (uint s = 128u; s > 0u; s >>= 1u) {
        if (i < s) s_acc[i] += s_acc[i + s];
        barrier();
    }
    if (i == 0u) u_log_sum = vec4(s_acc[0], 0.0, 0.0);
}
