// Tone-mapping operators (mirrored exactly by src/render/tonemap.cpp; see its references).
// Input: exposed linear Rec. 709 RGB. Output: display-linear RGB, encoded to sRGB afterwards.

const int kOpClamp = 0;
const int kOpReinhard = 1;
const int kOpAces = 2;
const int kOpNeutral = 3;
const int kOpAgx = 4;

float luminance709(vec3 c) { return dot(c, vec3(0.2126, 0.7152, 0.0722)); }

// Reinhard et al. 2002, eq. 4, on luminance with white point `white`; chroma kept.
vec3 tonemap_reinhard(vec3 c, float white) {
    float l = luminance709(c);
    if (l <= 0.0) return vec3(0.0);
    float ld = l * (1.0 + l / (white * white)) / (1.0 + l);
    return c * (ld / l);
}

// Narkowicz 2015, "ACES Filmic Tone Mapping Curve" (no 0.6 pre-scale).
vec3 tonemap_aces(vec3 x) {
    const float a = 2.51, b = 0.03, c = 2.43, d = 0.59, e = 0.14;
    return clamp((x * (a * x + b)) / (x * (c * x + d) + e), 0.0, 1.0);
}

// Khronos PBR Neutral tone mapper (reference implementation of the specification).
vec3 tonemap_neutral(vec3 color) {
    const float start_compression = 0.8 - 0.04;
    const float desaturation = 0.15;
    float x = min(color.r, min(color.g, color.b));
    float offset = x < 0.08 ? x - 6.25 * x * x : 0.04;
    color -= offset;
    float peak = max(color.r, max(color.g, color.b));
    if (peak < start_compression) return color;
    const float d = 1.0 - start_compression;
    float new_peak = 1.0 - d * d / (peak + d - start_compression);
    color *= new_peak / peak;
    float g = 1.0 - 1.0 / (desaturation * (peak - new_peak) + 1.0);
    return mix(color, vec3(new_peak), g);
}

// AgX (Troy Sobotka), the minimal fitted form: inset matrix, log2 encoding over
// [-12.47393, 4.026069] EV, 6th-order sigmoid fit, outset matrix, 2.2 power to display-linear.
vec3 agx_contrast(vec3 x) {
    vec3 x2 = x * x;
    vec3 x4 = x2 * x2;
    return 15.5 * x4 * x2 - 40.14 * x4 * x + 31.96 * x4 - 6.868 * x2 * x + 0.4298 * x2 + 0.1191 * x - 0.00232;
}
vec3 tonemap_agx(vec3 val) {
    const mat3 agx_mat = mat3(0.842479062253094, 0.0423282422610123, 0.0423756549057051,
                              0.0784335999999992, 0.878468636469772, 0.0784336,
                              0.0792237451477643, 0.0791661274605434, 0.879142973793104);
    const mat3 agx_mat_inv = mat3(1.19687900512017, -0.0528968517574562, -0.0529716355144438,
                                  -0.0980208811401368, 1.15190312990417, -0.0980434501171241,
                                  -0.0990297440797205, -0.0989611768448433, 1.15107367264116);
    const float min_ev = -12.47393;
    const float max_ev = 4.026069;
    val = agx_mat * val;
    val = clamp(log2(max(val, vec3(1e-10))), min_ev, max_ev);
    val = (val - min_ev) / (max_ev - min_ev);
    val = agx_contrast(val);
    val = agx_mat_inv * val;
    return pow(max(val, vec3(0.0)), vec3(2.2));
}

vec3 tonemap_apply(int op, vec3 c, float white) {
    c = max(c, vec3(0.0));
    if (op == kOpReinhard) return tonemap_reinhard(c, white);
    if (op == kOpAces) return tonemap_aces(c);
    if (op == kOpNeutral) return tonemap_neutral(c);
    if (op == kOpAgx) return tonemap_agx(c);
    return min(c, vec3(1.0));
}

// IEC 61966-2-1 sRGB encoding, quantised to 8 bits exactly like slf::encode_srgb8.
float srgb_encode8(float x) {
    x = clamp(x, 0.0, 1.0);
    float s = x <= 0.0031308 ? 12.92 * x : 1.055 * pow(x, 1.0 / 2.4) - 0.055;
    return floor(s * 255.0 + 0.5) / 255.0;
}
