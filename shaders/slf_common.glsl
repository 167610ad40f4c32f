// Local-PCA reconstruction shared by slf.frag (per-fragment shading) and slf_texel.frag
// (texel-space shading). W. Heidrich and H.-P. Seidel 1998, "View-independent Environment
// Maps" (parabolic map); L = mean_c + sum_k w_k B_ck per texel (docs/file-formats.md,
// "Compressed SLF (.slfc)"). The CPU reference renderer (src/render/reference_renderer.cpp)
// computes the same formulas.
//
// Defines: SLF_K (components), SLF_LAYERS (max(1, ceil(K / 4)): the weights the reconstruction
// holds as vec4s, and the weight texture's layers of the float encodings), SLF_BLOCKS (0 or
// undefined: float weights, 4 per layer; 1: BC4 layers, component k in layer k; 2: BC5 layers,
// components 2j, 2j + 1 in layer j's red and green). Block weights are the samples s = q / 255
// of their 8-bit codes q; the uploaded bases fold each cluster's ranges in (slf_texture_arrays:
// mean + sum_k lo_k B_k, and (hi_k - lo_k) B_k), so that the reconstruction is the same sum.

#ifndef SLF_BLOCKS
#define SLF_BLOCKS 0
#endif
// log2 of the cluster block side: u_clusters holds one index per 2^SLF_CLUSTER_SHIFT square
// block of packed-atlas texels (0: per texel; 2: per 4 x 4 block, CompressedSlf::cluster_block).
#ifndef SLF_CLUSTER_SHIFT
#define SLF_CLUSTER_SHIFT 0
#endif

const int K = SLF_K;
const int LAYERS = SLF_LAYERS;

layout(binding = 0) uniform sampler2DArray u_bases;
layout(binding = 1) uniform usampler2D u_clusters;
layout(binding = 2) uniform sampler2DArray u_weights;

// Duff et al. 2017, "Building an Orthonormal Basis, Revisited" (as slf::Frame::from_normal).
void duff_basis(vec3 n, out vec3 t, out vec3 b) {
    float s = n.z >= 0.0 ? 1.0 : -1.0;
    float a = -1.0 / (s + n.z);
    float c = n.x * n.y * a;
    t = vec3(1.0 + s * n.x * n.x * a, s * c, -s * n.x);
    b = vec3(c, s + n.y * n.y * a, -n.y);
}

// Parabolic map coordinates of the unit direction v (world) in the frame of slf::Frame::
// from_normal_tangent(normal, tangent).
vec2 parabolic_coords(vec3 v, vec3 normal, vec3 tangent) {
    vec3 n = normalize(normal);
    vec3 t = tangent - n * dot(n, tangent);
    float len = length(t);
    vec3 b;
    if (len > 1e-6) {
        t /= len;
        b = cross(n, t);
    } else {
        duff_basis(n, t, b);
    }
    vec3 d = vec3(dot(v, t), dot(v, b), dot(v, n));
    return 0.5 * (d.xy / (1.0 + max(d.z, 0.0)) + 1.0);
}

vec3 reconstruct(uint c, vec4 w[LAYERS], vec2 pm) {
    float base = float(c) * float(K + 1);
    vec3 l = texture(u_bases, vec3(pm, base)).rgb;
    for (int k = 0; k < K; ++k) l += w[k >> 2][k & 3] * texture(u_bases, vec3(pm, base + float(k + 1))).rgb;
    return max(l, vec3(0.0));  // radiance is never negative (as the CPU reference)
}

// The cluster of packed-atlas texel p.
uint cluster_at(ivec2 p) { return texelFetch(u_clusters, p >> SLF_CLUSTER_SHIFT, 0).r; }

// The weights of packed-atlas texel p.
void fetch_weights(ivec2 p, out vec4 w[LAYERS]) {
#if SLF_BLOCKS == 0
    for (int j = 0; j < LAYERS; ++j) w[j] = texelFetch(u_weights, ivec3(p, j), 0);
#else
    for (int j = 0; j < LAYERS; ++j) w[j] = vec4(0.0);
#if SLF_BLOCKS == 1
    for (int k = 0; k < K; ++k) w[k >> 2][k & 3] = texelFetch(u_weights, ivec3(p, k), 0).r;
#else
    for (int j = 0; 2 * j < K; ++j) {
        vec2 q = texelFetch(u_weights, ivec3(p, j), 0).rg;
        w[j >> 1][(2 * j) & 3] = q.x;
        if (2 * j + 1 < K) w[j >> 1][(2 * j + 1) & 3] = q.y;
    }
#endif
#endif
}

// Radiance of packed-atlas texel p towards parabolic coordinates pm.
vec3 reconstruct_texel(ivec2 p, vec2 pm) {
    vec4 w[LAYERS];
    fetch_weights(p, w);
    return reconstruct(cluster_at(p), w, pm);
}
