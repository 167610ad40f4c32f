// Math types: Eigen for vectors and matrices, Imath's half for 16-bit storage.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>

#include <numbers>

namespace slf {

using Vec2f = Eigen::Vector2f;
using Vec3f = Eigen::Vector3f;
using Vec4f = Eigen::Vector4f;
using Vec2d = Eigen::Vector2d;
using Vec3d = Eigen::Vector3d;
using Vec2i = Eigen::Vector2i;

inline constexpr float kPi = std::numbers::pi_v<float>;
inline constexpr double kPiD = std::numbers::pi;

inline float radians(float deg) { return deg * kPi / 180.0f; }
inline float degrees(float rad) { return rad * 180.0f / kPi; }

}  // namespace slf
