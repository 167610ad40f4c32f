#include "slf/render/planar_mirror.h"

namespace slf {

Mat4f reflection_matrix(const Vec4f& plane) {
    const Vec3f n = plane.head<3>();
    Mat4f r = Mat4f::Identity();
    r.topLeftCorner<3, 3>() -= 2.0f * n * n.transpose();
    r.topRightCorner<3, 1>() = -2.0f * plane.w() * n;
    return r;
}

Mat4f probe_face_view_projection(const Vec3f& centre, int face, float near_plane, float far_plane) {
    // The camera's x and y axes in world space per face (camera looking down its -z): NDC (x, y)
    // maps to the direction forward + x X + y Y, with (x, y) = (sc, tc) / |ma| of the spec's table.
    static const float axes[6][2][3] = {
        {{0, 0, -1}, {0, -1, 0}},  // +x: sc = -rz, tc = -ry
        {{0, 0, 1}, {0, -1, 0}},   // -x: sc = +rz, tc = -ry
        {{1, 0, 0}, {0, 0, 1}},    // +y: sc = +rx, tc = +rz
        {{1, 0, 0}, {0, 0, -1}},   // -y: sc = +rx, tc = -rz
        {{1, 0, 0}, {0, -1, 0}},   // +z: sc = +rx, tc = -ry
        {{-1, 0, 0}, {0, -1, 0}},  // -z: sc = -rx, tc = -ry
    };
    const Vec3f x(axes[face][0][0], axes[face][0][1], axes[face][0][2]);
    const Vec3f y(axes[face][1][0], axes[face][1][1], axes[face][1][2]);
    const Vec3f z = x.cross(y);  // the camera's +z: backwards
    Mat4f view = Mat4f::Identity();
    view.block<1, 3>(0, 0) = x.transpose(), view.block<1, 3>(1, 0) = y.transpose(), view.block<1, 3>(2, 0) = z.transpose();
    view(0, 3) = -x.dot(centre), view(1, 3) = -y.dot(centre), view(2, 3) = -z.dot(centre);
    Mat4f projection = Mat4f::Zero();  // 90 degrees, aspect 1, OpenGL depth [-1, 1]
    projection(0, 0) = 1, projection(1, 1) = 1;
    projection(2, 2) = -(far_plane + near_plane) / (far_plane - near_plane);
    projection(2, 3) = -2 * far_plane * near_plane / (far_plane - near_plane);
    projection(3, 2) = -1;
    return projection * view;
}

}  // namespace slf
