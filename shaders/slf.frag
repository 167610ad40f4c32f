// The SLF material's fragment shader: spatial filtering of a local-PCA compressed surface light
// field over its manually computed mip levels (docs/conventions.md, "Rendering").
//
// Defines: SLF_K, SLF_LAYERS (slf_common.glsl), SLF_FILTER (0 nearest, 1 bilinear,
// 2 trilinear), SLF_VIEW (0 radiance, 1 clusters, 2 levels), SLF_SHADING (0 texel: filter the
// radiance atlas of the texel-space pass, slf_texel.frag; 1 fragment: reconstruct the texels
// here, towards this fragment's view direction), SLF_MIPMAPPED (texel shading: 1 when the
// radiance atlas is a GL mip chain, which texture() filters with GL's level selection, the
// same lambda; 0 for the packed layout), SLF_ALBEDO (1: the radiance view multiplies the filtered
// SLF by the albedo detail ratio A_hi / A_lo: A_hi an sRGB mip chain sampled trilinearly at the
// atlas uv, A_lo the albedo at atlas resolution filtered exactly as the SLF is, same levels and
// weights; 2: the same ratio scales only the diffuse part of the filtered SLF, its diffuse
// radiance D filtered alike: L + min(D, L) (ratio - 1); docs/conventions.md, "Albedo detail").
// SLF_MIRROR: a mirror drawn at render time (below). Filter, view, shading, albedo and mirror are
// compile-time: one program per combination, so that no fragment
// pays for the paths it does not take (llvmpipe executes both sides of a branch on a SIMD vector).
#include "slf_common.glsl"

const int MAX_LEVELS = 16;

layout(binding = 3) uniform sampler2D u_shaded;  // texel shading: the radiance atlas

uniform ivec2 u_level_origin[MAX_LEVELS];
uniform ivec2 u_level_size[MAX_LEVELS];
uniform vec2 u_atlas_size;   // level 0
uniform vec2 u_packed_size;  // the packed level atlas
uniform int u_levels;
uniform float u_lod_bias;
uniform vec3 u_eye;
uniform vec3 u_emission;  // the surface's own emission (not in its SLF), added in the radiance view
// A mirror drawn at render time (slf/render/planar_mirror.h): u_mirror times the scene seen in it
// -- for a planar mirror the reflection pass's resolved frame at this pixel, for a curved one its
// reflection probe along the reflected view direction, past the recursion depth the mirror's
// mean reflected radiance -- added in the radiance view (0: not a mirror).
// SLF_MIRROR: 0 none, 1 the mean (u_mirror_radiance), 2 a planar mirror's reflection pass
// (u_reflection), 3 a reflection probe (u_probe).
#if SLF_MIRROR >= 1
uniform float u_mirror;
uniform vec3 u_mirror_radiance;
#endif
#if SLF_MIRROR == 2
layout(binding = 12) uniform sampler2D u_reflection;
#endif
#if SLF_MIRROR == 3
layout(binding = 13) uniform samplerCube u_probe;
#endif
#if SLF_ALBEDO >= 1
layout(binding = 7) uniform sampler2D u_albedo;           // A_hi: SRGB8_ALPHA8 mip chain, LINEAR_MIPMAP_LINEAR
layout(binding = 8) uniform sampler2D u_albedo_lo;        // A_lo of every level, packed, LINEAR
layout(binding = 9) uniform sampler2D u_albedo_lo_chain;  // A_lo as u_shaded's mip chain (texel shading, mipmapped)
const float ALBEDO_FLOOR = 1e-4;                          // kAlbedoRatioFloor
#endif
#if SLF_ALBEDO == 2
layout(binding = 10) uniform sampler2D u_diffuse_lo;        // the diffuse radiance of every level, packed as u_albedo_lo
layout(binding = 11) uniform sampler2D u_diffuse_lo_chain;  // the same as u_shaded's mip chain
#endif

in vec3 v_position;
in vec3 v_normal;
in vec3 v_tangent;
in vec2 v_uv;

out vec4 o_color;

// Level l texel coordinates of atlas uv: level l texel x covers level-0 texels [x 2^l, (x+1) 2^l).
vec2 level_coord(int l, vec2 uv) { return uv * u_atlas_size / exp2(float(l)); }

ivec2 nearest_texel(int l, vec2 uv) {
    return clamp(ivec2(floor(level_coord(l, uv))), ivec2(0), u_level_size[l] - 1) + u_level_origin[l];
}

#if SLF_SHADING == 0

vec3 radiance_nearest(int l, vec2 uv, vec2 pm) { return texelFetch(u_shaded, nearest_texel(l, uv), 0).rgb; }

// Hardware bilinear over the level's rectangle of the radiance atlas: the coordinate clamped
// to the outer texel centres equals the 4-texel blend with clamped indices below.
vec3 radiance_bilinear(int l, vec2 uv, vec2 pm) {
    vec2 q = clamp(level_coord(l, uv), vec2(0.5), vec2(u_level_size[l]) - 0.5) + vec2(u_level_origin[l]);
    return textureLod(u_shaded, q / u_packed_size, 0.0).rgb;
}

#else

vec3 radiance_nearest(int l, vec2 uv, vec2 pm) { return reconstruct_texel(nearest_texel(l, uv), pm); }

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
    // Always four reconstructions: a "same cluster" fast path is a divergent branch, and
    // SIMD rasterisers (llvmpipe) execute both of its sides (bench/render.cpp).
    vec3 sum = vec3(0.0);
    for (int i = 0; i < 4; ++i) sum += bw[i] * reconstruct_texel(p[i], pm);
    return sum;
}

#endif

#if SLF_ALBEDO >= 1
// A_lo (or the diffuse radiance) as radiance_bilinear filters the radiance (the hardware's
// 4-texel blend at the clamped coordinate; fragment shading's blend of 4 reconstructions has the
// same weights).
vec3 level_bilinear(sampler2D s, int l, vec2 uv) {
    vec2 q = clamp(level_coord(l, uv), vec2(0.5), vec2(u_level_size[l]) - 0.5) + vec2(u_level_origin[l]);
    return textureLod(s, q / u_packed_size, 0.0).rgb;
}
// A_hi filtered over the fragment's footprint (sample_albedo_footprint): ALBEDO_TAPS trilinear
// lookups along its longer axis at the level of detail of max(shorter, longer / ALBEDO_TAPS).
const int ALBEDO_TAPS = 4;  // kAlbedoTaps
vec3 albedo_hi() {
    vec2 side = vec2(textureSize(u_albedo, 0));
    vec2 dx = dFdx(v_uv), dy = dFdy(v_uv);
    float lx = dot(dx * side, dx * side), ly = dot(dy * side, dy * side);
    vec2 major = lx >= ly ? dx : dy;
    float taps = float(ALBEDO_TAPS);
    float lod = log2(max(max(sqrt(min(lx, ly)), sqrt(max(lx, ly)) / taps), 1e-10));
    vec3 sum = vec3(0.0);
    for (int i = 0; i < ALBEDO_TAPS; ++i) sum += textureLod(u_albedo, v_uv + major * ((float(i) + 0.5) / taps - 0.5), lod).rgb;
    return sum / taps;
}
// A per-level RGB atlas (level_atlas packed; `chain` its mip chain) filtered as the SLF is at this fragment.
vec3 filtered_levels(sampler2D level_atlas, sampler2D chain, float lambda) {
#if SLF_SHADING == 0 && SLF_MIPMAPPED == 1
    return texture(chain, v_uv).rgb;
#elif SLF_FILTER == 0
    return texelFetch(level_atlas, nearest_texel(int(floor(lambda + 0.5)), v_uv), 0).rgb;
#elif SLF_FILTER == 1
    return level_bilinear(level_atlas, int(floor(lambda + 0.5)), v_uv);
#else
    int a0 = int(floor(lambda));
    int a1 = min(a0 + 1, u_levels - 1);
    float as = lambda - float(a0);
    vec3 a = level_bilinear(level_atlas, a0, v_uv);
    if (as > 0.0) a = mix(a, level_bilinear(level_atlas, a1, v_uv), as);
    return a;
#endif
}
#endif

vec3 false_colour(uint c) {
    uint h = c * 2654435761u;
    return vec3(float((h >> 8) & 255u), float((h >> 16) & 255u), float((h >> 24) & 255u)) / 255.0 * 0.8 + 0.2;
}

vec3 level_colour(float lambda) {
    float t = clamp(lambda / max(float(u_levels - 1), 1.0), 0.0, 1.0);
    return clamp(vec3(1.5 - abs(4.0 * t - 3.0), 1.5 - abs(4.0 * t - 2.0), 1.5 - abs(4.0 * t - 1.0)), 0.0, 1.0);
}

void main() {
#if SLF_SHADING == 1
    vec2 pm = parabolic_coords(normalize(u_eye - v_position), v_normal, v_tangent);
#else
    vec2 pm = vec2(0.5);  // unused: the texel-space pass shaded the atlas
#endif

    vec2 texel = v_uv * u_atlas_size;
    vec2 dx = dFdx(texel), dy = dFdy(texel);
    float rho2 = max(max(dot(dx, dx), dot(dy, dy)), 1e-20);
    float lambda = clamp(0.5 * log2(rho2) + u_lod_bias, 0.0, float(u_levels - 1));

    vec3 radiance;
#if SLF_VIEW == 2
    radiance = level_colour(lambda);
#elif SLF_VIEW == 0 && SLF_SHADING == 0 && SLF_MIPMAPPED == 1
    // The sampler's filters, GL_TEXTURE_MAX_LEVEL and GL_TEXTURE_LOD_BIAS implement SLF_FILTER,
    // u_levels and u_lod_bias (a bias argument here would cost llvmpipe a per-pixel lambda).
    radiance = texture(u_shaded, v_uv).rgb;
#elif SLF_VIEW == 1
    radiance = false_colour(cluster_at(nearest_texel(int(floor(lambda + 0.5)), v_uv)));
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
#if SLF_VIEW == 0
#if SLF_ALBEDO >= 1
    vec3 albedo_lo = filtered_levels(u_albedo_lo, u_albedo_lo_chain, lambda);
    vec3 ratio = albedo_hi() / max(albedo_lo, vec3(ALBEDO_FLOOR));
#if SLF_ALBEDO == 1
    radiance *= ratio;
#else
    vec3 diffuse = min(filtered_levels(u_diffuse_lo, u_diffuse_lo_chain, lambda), radiance);
    radiance += diffuse * (ratio - 1.0);
#endif
#endif
    radiance += u_emission;
#if SLF_MIRROR >= 1
    vec3 seen = u_mirror_radiance;
#if SLF_MIRROR == 2
    seen = texelFetch(u_reflection, ivec2(gl_FragCoord.xy), 0).rgb;
#elif SLF_MIRROR == 3
    seen = texture(u_probe, reflect(normalize(v_position - u_eye), normalize(v_normal))).rgb;
#endif
    radiance += (gl_FrontFacing ? u_mirror : 0.0) * seen;  // the back of a mirror reflects nothing
#endif
#endif
    o_color = vec4(radiance, 1.0);
}
