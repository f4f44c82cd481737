#pragma once

/// Physical constants and frame conventions (DESIGN.md §3): the world frame W is z-up.

#include <Eigen/Core>

namespace oat {

/// Standard gravity magnitude [m/s²].
inline constexpr double kGravity = 9.81;

/// Gravity in the world frame, g_W = (0, 0, −9.81) m/s².
inline Eigen::Vector3d GravityW() { return {0.0, 0.0, -kGravity}; }

}  // namespace oat
