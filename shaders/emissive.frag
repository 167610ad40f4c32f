// Constant radiance: emitters and surfaces without an SLF in whole-scene renders.
uniform vec3 u_radiance;
in vec3 v_position;
in vec3 v_normal;
in vec3 v_tangent;
in vec2 v_uv;
out vec4 o_color;
void main() { o_color = vec4(u_radiance, 1.0); }
