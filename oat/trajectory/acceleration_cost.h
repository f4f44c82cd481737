#pragma once

/// The knot acceleration cost of the paper's Table I (§VI-B; docs/math.md §11), the motion
/// cost that the study reports, that budgeted planners bound and that cost-matched random
/// trajectories match:
///
///     J_knot = Σ_{i=1}^{K−1} ‖a_i‖²,  a_i = (p(t_{i+1}) − 2 p(t_i) + p(t_{i−1})) / Δt²,
///
/// the finite-difference acceleration of the position at the spline's knots t_i = t0 + iΔt,
/// i = 0 … K. The spline is linear in its control points, so a = D x for a constant
/// 3(K − 1) × 4N matrix D over x = C.reshaped() (PlanningProblem's variables) and
/// J_knot = ‖D x‖², a convex quadratic with gradient 2 Dᵀ D x.
///
/// Each a_i is the average of p̈ over [t_{i−1}, t_{i+1}] under a hat kernel, so per axis
/// |a_i| ≤ a_max whenever the motion limits hold: J_knot ≤ (K − 1) ‖a_max[xyz]‖², the
/// envelope of KnotAccelerationEnvelope.

#include <Eigen/Core>

#include "oat/trajectory/flat_trajectory.h"
#include "oat/trajectory/motion_constraints.h"

namespace oat {

/// J_knot of `trajectory` [m²/s⁴], evaluated from the spline directly.
double KnotAccelerationCost(const FlatTrajectory<double>& trajectory);

/// D of the header comment for the layout (order, spacing, number of control points) of
/// `layout`: J_knot(x) = ‖D x‖².
Eigen::MatrixXd KnotAccelerationMatrix(const FlatTrajectory<double>& layout);

/// (K − 1) ‖a_max[x, y, z]‖²: the largest J_knot any trajectory of this layout within
/// `limits` can have [m²/s⁴].
double KnotAccelerationEnvelope(const FlatTrajectory<double>& layout, const MotionLimits& limits);

}  // namespace oat
