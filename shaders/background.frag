// The environment map behind a whole scene: the world direction of each pixel, looked up in the
// equirectangular map (docs/file-formats.md, "environment": u = phi / 2 pi with phi from +x towards
// +y, v = theta / pi from +z, row 0 at the zenith), times the scene's scale.
layout(binding = 0) uniform sampler2D u_map;
uniform mat4 u_inverse_view_projection;
uniform vec3 u_eye;
uniform float u_scale;
in vec2 v_uv;
out vec4 o_color;
const float kPi = 3.14159265358979;
void main() {
    vec4 far_point = u_inverse_view_projection * vec4(v_uv * 2.0 - 1.0, 1.0, 1.0);
    vec3 d = normalize(far_point.xyz / far_point.w - u_eye);
    float phi = atan(d.y, d.x);
    if (phi < 0.0) phi += 2.0 * kPi;
    vec2 uv = vec2(phi / (2.0 * kPi), acos(clamp(d.z, -1.0, 1.0)) / kPi);
    o_color = vec4(u_scale * textureLod(u_map, uv, 0.0).rgb, 0.0);
}
