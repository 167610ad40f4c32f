// Plain diffuse texture: the benchmark baseline.
layout(binding = 0) uniform sampler2D u_albedo;
in vec3 v_position;
in vec3 v_normal;
in vec3 v_tangent;
in vec2 v_uv;
out vec4 o_color;
void main() { o_color = vec4(texture(u_albedo, v_uv).rgb, 1.0); }
