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
// weights; docs/conventions.md, "Albedo detail").
// Filter, view and shading are compile-time: one program per combination, so that no fragment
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
#if SLF_ALBEDO == 1
layout(binding = 7) uniform sampler2D u_albedo;           // A_hi: SRGB8_ALPHA8 mip chain, LINEAR_MIPMAP_LINEAR
layout(binding = 8) uniform sampler2D u_albedo_lo;        // A_lo of every level, packed, LINEAR
layout(binding = 9) uniform sampler2D u_albedo_lo_chain;  // A_lo as u_shaded's mip chain (texel shading, mipmapped)
const float ALBEDO_FLOOR = 1e-4;                          // kAlbedoRatioFloor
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

#if SLF_ALBEDO == 1
// A_lo as radiance_bilinear filters the radiance (the hardware's 4-texel blend at the clamped
// coordinate; fragment shading's blend of 4 reconstructions has the same weights).
vec3 albedo_lo_bilinear(int l, vec2 uv) {
    vec2 q = clamp(level_coord(l, uv), vec2(0.5), vec2(u_level_size[l]) - 0.5) + vec2(u_level_origin[l]);
    return textureLod(u_albedo_lo, q / u_packed_size, 0.0).rgb;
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
#if SLF_ALBEDO == 1
    vec3 albedo_lo;
#if SLF_SHADING == 0 && SLF_MIPMAPPED == 1
    albedo_lo = texture(u_albedo_lo_chain, v_uv).rgb;
#elif SLF_FILTER == 0
    albedo_lo = texelFetch(u_albedo_lo, nearest_texel(int(floor(lambda + 0.5)), v_uv), 0).rgb;
#elif SLF_FILTER == 1
    albedo_lo = albedo_lo_bilinear(int(floor(lambda + 0.5)), v_uv);
#else
    int a0 = int(floor(lambda));
    int a1 = min(a0 + 1, u_levels - 1);
    float as = lambda - float(a0);
    albedo_lo = albedo_lo_bilinear(a0, v_uv);
    if (as > 0.0) albedo_lo = mix(albedo_lo, albedo_lo_bilinear(a1, v_uv), as);
#endif
    radiance *= texture(u_albedo, v_uv).rgb / max(albedo_lo, vec3(ALBEDO_FLOOR));
#endif
    radiance += u_emission;
#endif
    o_color = vec4(radiance, 1.0);
}
