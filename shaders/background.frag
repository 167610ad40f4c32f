// The environment map behind a whole scene: the world direction of each pixel, looked up in the
// equirectangular map as Blender maps its world texture (slf::equirect_uv, docs/conventions.md:
// u = 0.5 - phi / 2 pi with phi the azimuth from +x towards +y less the map's rotation about +z,
// v = theta / pi from +z, row 0 at the zenith), times the scene's scale.
layout(binding = 0) uniform sampler2D u_map;
uniform mat4 u_inverse_view_projection;
uniform vec3 u_eye;
uniform float u_scale;
uniform float u_rotation;  // radians about +z
in vec2 v_uv;
out vec4 o_color;
const float kPi = 3.14159265358979;
void main() {
    vec4 far_point = u_inverse_view_projection * vec4(v_uv * 2.0 - 1.0, 1.0, 1.0);
    vec3 d = normalize(far_point.xyz / far_point.w - u_eye);
    float phi = atan(d.y, d.x) - u_rotation;
    vec2 uv = vec2(fract(0.5 - phi / (2.0 * kPi)), acos(clamp(d.z, -1.0, 1.0)) / kPi);
    o_color = vec4(u_scale * textureLod(u_map, uv, 0.0).rgb, 0.0);
}
