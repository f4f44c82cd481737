#pragma once

/// Physical constants and frame conventions (docs/architecture.md §3): the world frame W is z-up.

#include <Eigen/Core>
#include <numbers>

namespace oat {

/// Standard gravity magnitude [m/s²].
inline constexpr double kGravity = 9.81;

/// One degree in radians, and radians to degrees.
inline constexpr double kDegree = std::numbers::pi / 180.0;
inline constexpr double kRadToDeg = 180.0 / std::numbers::pi;
inline constexpr double kSecondsToMilliseconds = 1e3;

/// Gravity in the world frame, g_W = (0, 0, −9.81) m/s².
inline Eigen::Vector3d GravityW() { return {0.0, 0.0, -kGravity}; }

}  // namespace oat
