// Per-fragment reconstruction of a local-PCA compressed surface light field.
//
// W. Heidrich and H.-P. Seidel 1998, "View-independent Environment Maps" (parabolic map);
// the local-PCA reconstruction L = mean_c + sum_k w_k B_ck per texel (docs/file-formats.md,
// "Compressed SLF (.slfc)"); spatial filtering per docs/conventions.md, "Rendering". The CPU
// reference renderer (src/render/reference_renderer.cpp) computes the same formulas.
//
// Defines: SLF_K (components), SLF_LAYERS (weight texture layers, max(1, ceil(K / 4))),
// SLF_FILTER (0 nearest, 1 bilinear, 2 trilinear), SLF_VIEW (0 radiance, 1 clusters, 2 levels).
// Filter and view are compile-time: one program per combination, so that no fragment pays for
// the paths it does not take (llvmpipe executes both sides of a branch on a SIMD vector).

const int K = SLF_K;
const int LAYERS = SLF_LAYERS;
const int MAX_LEVELS = 16;
const int FILTER_NEAREST = 0;
const int FILTER_BILINEAR = 1;
const int FILTER_TRILINEAR = 2;

layout(binding = 0) uniform sampler2DArray u_bases;
layout(binding = 1) uniform usampler2D u_clusters;
layout(binding = 2) uniform sampler2DArray u_weights;

uniform ivec2 u_level_origin[MAX_LEVELS];
uniform ivec2 u_level_size[MAX_LEVELS];
uniform vec2 u_atlas_size;  // level 0
uniform int u_levels;
uniform float u_lod_bias;
uniform vec3 u_eye;

in vec3 v_position;
in vec3 v_normal;
in vec3 v_tangent;
in vec2 v_uv;

out vec4 o_color;

// Duff et al. 2017, "Building an Orthonormal Basis, Revisited" (as slf::Frame::from_normal).
void duff_basis(vec3 n, out vec3 t, out vec3 b) {
    float s = n.z >= 0.0 ? 1.0 : -1.0;
    float a = -1.0 / (s + n.z);
    float c = n.x * n.y * a;
    t = vec3(1.0 + s * n.x * n.x * a, s * c, -s * n.x);
    b = vec3(c, s + n.y * n.y * a, -n.y);
}

vec3 reconstruct(uint c, vec4 w[LAYERS], vec2 pm) {
    float base = float(c) * float(K + 1);
    vec3 l = texture(u_bases, vec3(pm, base)).rgb;
    for (int k = 0; k < K; ++k) l += w[k >> 2][k & 3] * texture(u_bases, vec3(pm, base + float(k + 1))).rgb;
    return l;
}

void fetch_weights(ivec2 p, out vec4 w[LAYERS]) {
    for (int j = 0; j < LAYERS; ++j) w[j] = texelFetch(u_weights, ivec3(p, j), 0);
}

// Level l texel coordinates of atlas uv: level l texel x covers level-0 texels [x 2^l, (x+1) 2^l).
vec2 level_coord(int l, vec2 uv) { return uv * u_atlas_size / exp2(float(l)); }

ivec2 nearest_texel(int l, vec2 uv) {
    return clamp(ivec2(floor(level_coord(l, uv))), ivec2(0), u_level_size[l] - 1) + u_level_origin[l];
}

vec3 radiance_nearest(int l, vec2 uv, vec2 pm) {
    ivec2 p = nearest_texel(l, uv);
    vec4 w[LAYERS];
    fetch_weights(p, w);
    return reconstruct(texelFetch(u_clusters, p, 0).r, w, pm);
}

vec3 radiance_bilinear(int l, vec2 uv, vec2 pm) {
    vec2 q = level_coord(l, uv) - 0.5;
    vec2 q0 = floor(q);
    vec2 f = q - q0;
    ivec2 i0 = ivec2(q0);
    ivec2 hi = u_level_size[l] - 1;
    ivec2 o = u_level_origin[l];
    ivec2 a = clamp(i0, ivec2(0), hi) + o;
    ivec2 b = clamp(i0 + 1, ivec2(0), hi) + o;
    ivec2 p[4] = ivec2[4](a, ivec2(b.x, a.y), ivec2(a.x, b.y), b);
    float bw[4] = float[4]((1.0 - f.x) * (1.0 - f.y), f.x * (1.0 - f.y), (1.0 - f.x) * f.y, f.x * f.y);
    uint c[4];
    for (int i = 0; i < 4; ++i) c[i] = texelFetch(u_clusters, p[i], 0).r;
    // Always four reconstructions: a "same cluster" fast path is a divergent branch, and
    // SIMD rasterisers (llvmpipe) execute both of its sides (bench/render.cpp).
    vec3 sum = vec3(0.0);
    for (int i = 0; i < 4; ++i) {
        vec4 w[LAYERS];
        fetch_weights(p[i], w);
        sum += bw[i] * reconstruct(c[i], w, pm);
    }
    return sum;
}

vec3 false_colour(uint c) {
    uint h = c * 2654435761u;
    return vec3(float((h >> 8) & 255u), float((h >> 16) & 255u), float((h >> 24) & 255u)) / 255.0 * 0.8 + 0.2;
}

vec3 level_colour(float lambda) {
    float t = clamp(lambda / max(float(u_levels - 1), 1.0), 0.0, 1.0);
    return clamp(vec3(1.5 - abs(4.0 * t - 3.0), 1.5 - abs(4.0 * t - 2.0), 1.5 - abs(4.0 * t - 1.0)), 0.0, 1.0);
}

void main() {
    // Local frame (t, b, n) as slf::Frame::from_normal_tangent.
    vec3 n = normalize(v_normal);
    vec3 t = v_tangent - n * dot(n, v_tangent);
    float len = length(t);
    vec3 b;
    if (len > 1e-6) {
        t /= len;
        b = cross(n, t);
    } else {
        duff_basis(n, t, b);
    }
    vec3 v = normalize(u_eye - v_position);
    vec3 d = vec3(dot(v, t), dot(v, b), dot(v, n));
    vec2 pm = 0.5 * (d.xy / (1.0 + max(d.z, 0.0)) + 1.0);

    vec2 texel = v_uv * u_atlas_size;
    vec2 dx = dFdx(texel), dy = dFdy(texel);
    float rho2 = max(max(dot(dx, dx), dot(dy, dy)), 1e-20);
    float lambda = clamp(0.5 * log2(rho2) + u_lod_bias, 0.0, float(u_levels - 1));

    vec3 radiance;
#if SLF_VIEW == 2
    radiance = level_colour(lambda);
#elif SLF_VIEW == 1
    radiance = false_colour(texelFetch(u_clusters, nearest_texel(int(floor(lambda + 0.5)), v_uv), 0).r);
#elif SLF_FILTER == 0
    radiance = radiance_nearest(int(floor(lambda + 0.5)), v_uv, pm);
#elif SLF_FILTER == 1
    radiance = radiance_bilinear(int(floor(lambda + 0.5)), v_uv, pm);
#else
    int l0 = int(floor(lambda));
    int l1 = min(l0 + 1, u_levels - 1);
    float s = lambda - float(l0);
    radiance = radiance_bilinear(l0, v_uv, pm);
    if (s > 0.0) radiance = mix(radiance, radiance_bilinear(l1, v_uv, pm), s);
#endif
    o_color = vec4(radiance, 1.0);
}
