#pragma once

/// The trajectory optimisation problem over the control points (paper eqs. 34–37;
/// docs/math.md §8), formulated independently of any solver.
///
/// Variables x = the N control points stacked point by point (x = C.reshaped(), 4N).
///     minimise   f(x) = −w_obs J_obs(x) + w_acc J_accel(x)
///     subject to |y_j − y_start| ≤ ε   for the first k control points   (variable bounds)
///                |y_j − y_end|   ≤ ε   for the last k control points    (variable bounds)
///                |Δy_i| / Δt     ≤ v_max per axis, i ≥ 1               (linear rows)
///                |Δ²y_i| / Δt²   ≤ a_max per axis, i ≥ 2               (linear rows)
///                yaw_j = yaw_start for all j, if the yaw is fixed       (variable bounds)
///                J_knot(x) / B   ≤ 1, if a budget B > 0 is given          (one quadratic row)
/// with J_obs an observability metric (maximised) and J_accel = ∫ ÿᵀ W3 ÿ dt = xᵀ H x the
/// exact minimum-acceleration ("MMA") cost. The motion constraints are linear, so their
/// Jacobian is constant and sparse (two or three non-zeros a row). The budget bounds the
/// knot acceleration cost the study reports, J_knot = ‖D x‖² (acceleration_cost.h), as an
/// exact constraint with gradient 2 Dᵀ D x / B, scaled by B so that its violation is
/// relative.

#include <Eigen/Core>
#include <Eigen/SparseCore>
#include <memory>
#include <string>
#include <vector>

#include "oat/objective/trajectory_objective.h"
#include "oat/trajectory/motion_constraints.h"

namespace oat {

struct PlanningCost {
  /// Weight of the observability metric (maximised); 0 for the pure MMA planner.
  double observability_weight = 1.0;
  /// Weight of J_accel (minimised); the MMA planner is observability 0, acceleration 1.
  double acceleration_weight = 0.0;
  /// Diagonal of W3 in J_accel (x, y, z, yaw); the paper uses the identity.
  Eigen::Vector4d acceleration_axis_weights = Eigen::Vector4d::Ones();
  /// J_accel is the knot acceleration cost J_knot = ‖D x‖² (acceleration_cost.h) instead
  /// of the integral (the axis weights are then unused): the least J_knot the limits allow.
  bool knot_acceleration = false;
};

class PlanningProblem {
 public:
  /// `layout` fixes order, spacing and the number of control points; `start`, `end` are
  /// the boundary flat outputs. `observability` may be null when the cost has
  /// observability_weight 0. Throws Error for invalid limits or settings that cannot be
  /// feasible (see CheckFeasibility).
  PlanningProblem(const FlatTrajectory<double>& layout, const Eigen::Vector4d& start,
                  const Eigen::Vector4d& end, const MotionLimits& limits, bool fix_yaw,
                  PlanningCost cost, std::shared_ptr<const ObservabilityObjective> observability,
                  double knot_acceleration_budget = 0.0);

  int num_variables() const { return 4 * num_points_; }
  /// The linear rows, then the budget row if there is one.
  int num_constraints() const { return num_linear_constraints() + (has_budget() ? 1 : 0); }
  int num_linear_constraints() const { return static_cast<int>(polytope_.A.rows()); }

  /// Variable bounds (±inf where free).
  const Eigen::VectorXd& lower_bounds() const { return polytope_.x_lower; }
  const Eigen::VectorXd& upper_bounds() const { return polytope_.x_upper; }
  /// Linear constraints g(x) = A x within [g_lower, g_upper].
  const Eigen::SparseMatrix<double, Eigen::RowMajor>& constraint_matrix() const {
    return polytope_.A;
  }
  const Eigen::VectorXd& constraint_lower() const { return polytope_.g_lower; }
  const Eigen::VectorXd& constraint_upper() const { return polytope_.g_upper; }

  /// The budget B on J_knot [m²/s⁴] (0: none).
  bool has_budget() const { return budget_ > 0.0; }
  double budget() const { return budget_; }
  /// The budget row J_knot(x) / B (feasible ≤ 1); with `gradient`, its gradient.
  double BudgetConstraint(const Eigen::VectorXd& x, Eigen::VectorXd* gradient = nullptr) const;
  /// J_knot(x), the study's acceleration cost.
  double KnotAccelerationCost(const Eigen::VectorXd& x) const { return (D_ * x).squaredNorm(); }

  /// f(x); with `gradient`, ∇f(x).
  double Objective(const Eigen::VectorXd& x, Eigen::VectorXd* gradient = nullptr) const;
  /// True when f is quadratic (no observability term): its Hessian is then constant.
  bool IsQuadratic() const { return cost_.observability_weight == 0.0; }
  /// The constant Hessian 2 w_acc H of a quadratic f (lower triangle used by solvers).
  Eigen::MatrixXd QuadraticHessian() const { return 2.0 * cost_.acceleration_weight * H_; }

  /// The observability metric J_obs and the acceleration cost J_accel at x.
  double ObservabilityMetric(const Eigen::VectorXd& x) const;
  double AccelerationCost(const Eigen::VectorXd& x) const { return x.dot(H_ * x); }
  /// The largest violation of any bound or constraint at x (≤ 0 when feasible); the
  /// budget's is relative, J_knot / B − 1.
  double MaxViolation(const Eigen::VectorXd& x) const;

  Eigen::Matrix4Xd ToControlPoints(const Eigen::VectorXd& x) const;
  static Eigen::VectorXd ToVariables(const Eigen::Matrix4Xd& control_points);
  FlatTrajectory<double> ToTrajectory(const Eigen::VectorXd& x) const;

  /// Throws Error if the limits cannot be met by any trajectory of this layout: the
  /// start-to-end distance per axis must be coverable at v_max in the N − 2k + 1 steps
  /// between the boundary groups (less 2ε of slack).
  void CheckFeasibility() const;

 private:
  int order_, num_points_;
  double t0_, dt_;
  Eigen::Vector4d start_, end_;
  MotionLimits limits_;
  bool fix_yaw_;
  PlanningCost cost_;
  std::shared_ptr<const ObservabilityObjective> observability_;
  MotionPolytope polytope_;
  Eigen::MatrixXd H_;
  double budget_ = 0.0;
  Eigen::MatrixXd D_;  ///< J_knot = ‖D x‖²
};

}  // namespace oat
