#pragma once

/// Motion constraints of the planning problem (paper eq. 36; docs/math.md §8), imposed on
/// the control points so that, by the convex-hull property, they hold along the whole
/// continuous trajectory:
///
///     |Δy_i| / Δt   ≤ v_max  (per axis, every velocity control point),
///     |Δ²y_i| / Δt² ≤ a_max  (per axis, every acceleration control point),
///     |y_j − y_start| ≤ ε for the first k control points, |y_j − y_end| ≤ ε for the last k.

#include <Eigen/Core>
#include <Eigen/SparseCore>
#include <limits>
#include <string>

#include "oat/common/archive.h"
#include "oat/trajectory/flat_trajectory.h"

namespace oat {

struct MotionLimits {
  /// Per-axis speed limit for x, y, z [m/s] and yaw [rad/s]. The paper does not state its
  /// limits; these keep the RotorS hummingbird well inside its thrust envelope.
  Eigen::Vector4d v_max{2.0, 2.0, 1.5, 1.5};
  /// Per-axis acceleration limit for x, y, z [m/s²] and yaw [rad/s²]; with 4 m/s² on both
  /// horizontal axes and 3 m/s² vertically the tilt stays below atan(√32 / 6.81) = 40°.
  Eigen::Vector4d a_max{4.0, 4.0, 3.0, 3.0};
  /// Half-width ε of the box around y_start (first k control points) and y_end (last k)
  /// [m, m, m, rad].
  Eigen::Vector4d epsilon{0.05, 0.05, 0.05, 0.05};

  template <typename Archive>
  void Serialize(Archive* a) {
    a->Visit("v_max", &v_max);
    a->Visit("a_max", &a_max);
    a->Visit("epsilon", &epsilon);
  }
  /// Throws Error unless every limit is finite and positive (ε may be zero), naming the
  /// axis ("v_max[z] = 0: must be finite and > 0").
  void Validate() const;
};

/// The largest violation of each constraint family (≤ 0 means satisfied; the value is how
/// far the worst control point is outside its bound, in the bound's units).
struct ConstraintReport {
  double velocity = 0.0;
  double acceleration = 0.0;
  double start = 0.0;
  double end = 0.0;
  /// J_knot / B − 1 of a planner's acceleration budget B (PlanTrajectory fills it; −inf
  /// where there is no budget).
  double budget = -std::numeric_limits<double>::infinity();
  std::string worst;  ///< which constraint is worst, e.g. "velocity[y] at control point 3"

  template <typename Archive>
  void Serialize(Archive* a) {
    a->Visit("velocity", &velocity);
    a->Visit("acceleration", &acceleration);
    a->Visit("start", &start);
    a->Visit("end", &end);
    a->Visit("budget", &budget);
    a->Visit("worst", &worst);
  }

  double max_violation() const;
  bool Satisfied(double tolerance = 1e-9) const { return max_violation() <= tolerance; }
};

/// Evaluates every constraint of the header comment on `trajectory`.
ConstraintReport CheckMotionConstraints(const FlatTrajectory<double>& trajectory,
                                        const MotionLimits& limits, const Eigen::Vector4d& y_start,
                                        const Eigen::Vector4d& y_end);

/// The constraints of the header comment as a polytope over the stacked control points
/// x = C.reshaped() (point by point, 4N): variable bounds x_lower ≤ x ≤ x_upper (the ε
/// boxes of the first and last k points, and the start's yaw everywhere with `fix_yaw`;
/// ±inf elsewhere) and linear rows g_lower ≤ A x ≤ g_upper (velocity rows (c_i − c_{i−1}) /
/// Δt, i ≥ 1, then acceleration rows (c_i − 2c_{i−1} + c_{i−2}) / Δt², i ≥ 2, four axes
/// each). The planners' constraint set and the cost-matched sampler's domain.
struct MotionPolytope {
  Eigen::VectorXd x_lower, x_upper;
  Eigen::SparseMatrix<double, Eigen::RowMajor> A;
  Eigen::VectorXd g_lower, g_upper;

  /// The largest violation of any bound or row at x (≤ 0 when feasible). With
  /// `skip_equalities`, bounds of zero width (ε = 0, a fixed yaw) are left out, so that a
  /// negative value means strictly inside every inequality.
  double MaxViolation(const Eigen::VectorXd& x, bool skip_equalities = false) const;
};

/// The polytope of N control points of order k, Δt apart, from `y_start` to `y_end`.
MotionPolytope BuildMotionPolytope(int order, int num_points, double dt, const MotionLimits& limits,
                                   const Eigen::Vector4d& y_start, const Eigen::Vector4d& y_end,
                                   bool fix_yaw);

}  // namespace oat
