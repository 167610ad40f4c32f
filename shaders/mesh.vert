// Mesh vertex shader shared by the SLF and diffuse materials: world-space attributes out
// (the model transform is the identity: meshes are drawn in world coordinates).
layout(location = 0) in vec3 a_position;
layout(location = 1) in vec3 a_normal;
layout(location = 2) in vec3 a_tangent;
layout(location = 3) in vec2 a_uv;

uniform mat4 u_view_projection;
// A view reflected in a planar mirror keeps what lies in front of the mirror's plane (the
// renderer enables GL_CLIP_DISTANCE0 for it; ignored otherwise).
uniform vec4 u_clip_plane;

out vec3 v_position;
out vec3 v_normal;
out vec3 v_tangent;
out vec2 v_uv;

void main() {
    v_position = a_position;
    v_normal = a_normal;
    v_tangent = a_tangent;
    v_uv = a_uv;
    gl_Position = u_view_projection * vec4(a_position, 1.0);
    gl_ClipDistance[0] = dot(u_clip_plane, vec4(a_position, 1.0));
}
