#include "oat/planning/planning_problem.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "oat/common/error.h"
#include "oat/trajectory/acceleration_cost.h"

namespace oat {

PlanningProblem::PlanningProblem(const FlatTrajectory<double>& layout, const Eigen::Vector4d& start,
                                 const Eigen::Vector4d& end, const MotionLimits& limits,
                                 bool fix_yaw, PlanningCost cost,
                                 std::shared_ptr<const ObservabilityObjective> observability,
                                 double knot_acceleration_budget)
    : order_(layout.order()),
      num_points_(layout.num_control_points()),
      t0_(layout.t0()),
      dt_(layout.knot_spacing()),
      start_(start),
      end_(end),
      limits_(limits),
      fix_yaw_(fix_yaw),
      cost_(cost),
      observability_(std::move(observability)),
      budget_(knot_acceleration_budget) {
  try {
    limits_.Validate();
  } catch (const Error& e) {
    throw Error(std::string("planning: limits.") + e.what());
  }
  if (!start_.allFinite() || !end_.allFinite())
    throw Error("planning: start and end must be finite");
  if (!(std::isfinite(cost_.observability_weight) && cost_.observability_weight >= 0.0 &&
        std::isfinite(cost_.acceleration_weight) && cost_.acceleration_weight >= 0.0) ||
      cost_.observability_weight + cost_.acceleration_weight == 0.0) {
    throw Error("planning: cost weights must be >= 0 and not both zero (observability_weight = " +
                ToString(cost_.observability_weight) +
                ", acceleration_weight = " + ToString(cost_.acceleration_weight) + ")");
  }
  if (cost_.observability_weight > 0.0 && observability_ == nullptr) {
    throw Error("planning: an observability weight needs an observability objective");
  }
  if (!(cost_.acceleration_axis_weights.array() >= 0.0).all() ||
      !cost_.acceleration_axis_weights.allFinite()) {
    throw Error("planning: acceleration_axis_weights must be finite and >= 0");
  }
  if (num_points_ < 2 * order_) {
    ThrowFieldError("num_control_points", num_points_,
                    "must be at least 2 * order = " + std::to_string(2 * order_));
  }
  if (!(std::isfinite(budget_) && budget_ >= 0.0)) {
    ThrowFieldError("planning: accel_budget", budget_, "must be finite and >= 0 (0: none)");
  }
  CheckFeasibility();

  polytope_ = BuildMotionPolytope(order_, num_points_, dt_, limits_, start_, end_, fix_yaw_);
  D_ = KnotAccelerationMatrix(layout);
  H_ = cost_.knot_acceleration ? Eigen::MatrixXd(D_.transpose() * D_)
                               : layout.spline().DerivativeEnergyMatrix(
                                     2, cost_.acceleration_axis_weights.asDiagonal());
}

double PlanningProblem::BudgetConstraint(const Eigen::VectorXd& x,
                                         Eigen::VectorXd* gradient) const {
  const Eigen::VectorXd a = D_ * x;
  if (gradient != nullptr) *gradient = (2.0 / budget_) * (D_.transpose() * a);
  return a.squaredNorm() / budget_;
}

void PlanningProblem::CheckFeasibility() const {
  const int steps = num_points_ - 2 * order_ + 1;
  for (int a = 0; a < 4; ++a) {
    if (fix_yaw_ && a == kYaw) {
      if (std::abs(end_(kYaw) - start_(kYaw)) > limits_.epsilon(kYaw) + 1e-12) {
        throw Error("planning: fix_yaw keeps yaw at the start's " + ToString(start_(kYaw)) +
                    " rad, but the end's yaw " + ToString(end_(kYaw)) +
                    " is more than epsilon[yaw] = " + ToString(limits_.epsilon(kYaw)) + " away");
      }
      continue;
    }
    const double distance = std::abs(end_(a) - start_(a)) - 2.0 * limits_.epsilon(a);
    const double reach = steps * limits_.v_max(a) * dt_;
    if (distance > reach) {
      throw Error("planning: infeasible: the end is " + ToString(std::abs(end_(a) - start_(a))) +
                  " from the start on axis " + FlatAxisName(a) + ", but at v_max[" +
                  FlatAxisName(a) + "] = " + ToString(limits_.v_max(a)) + " the " +
                  std::to_string(steps) + " free steps of " + ToString(dt_) + " s cover at most " +
                  ToString(reach + 2.0 * limits_.epsilon(a)) +
                  "; raise v_max, add control points or move the end");
    }
  }
}

double PlanningProblem::Objective(const Eigen::VectorXd& x, Eigen::VectorXd* gradient) const {
  double f = 0.0;
  if (gradient != nullptr) gradient->setZero(x.size());
  if (cost_.acceleration_weight > 0.0) {
    const Eigen::VectorXd Hx = H_ * x;
    f += cost_.acceleration_weight * x.dot(Hx);
    if (gradient != nullptr) *gradient += 2.0 * cost_.acceleration_weight * Hx;
  }
  if (cost_.observability_weight > 0.0) {
    Eigen::Matrix4Xd g;
    const double J = observability_->Evaluate(ToControlPoints(x), gradient ? &g : nullptr);
    f -= cost_.observability_weight * J;
    if (gradient != nullptr) *gradient -= cost_.observability_weight * g.reshaped();
  }
  return f;
}

double PlanningProblem::ObservabilityMetric(const Eigen::VectorXd& x) const {
  if (observability_ == nullptr) return std::numeric_limits<double>::quiet_NaN();
  return observability_->Evaluate(ToControlPoints(x));
}

double PlanningProblem::MaxViolation(const Eigen::VectorXd& x) const {
  const double motion = polytope_.MaxViolation(x);
  return has_budget() ? std::max(motion, BudgetConstraint(x) - 1.0) : motion;
}

Eigen::Matrix4Xd PlanningProblem::ToControlPoints(const Eigen::VectorXd& x) const {
  return x.reshaped(4, num_points_);
}

Eigen::VectorXd PlanningProblem::ToVariables(const Eigen::Matrix4Xd& control_points) {
  return control_points.reshaped();
}

FlatTrajectory<double> PlanningProblem::ToTrajectory(const Eigen::VectorXd& x) const {
  return FlatTrajectory<double>(order_, t0_, dt_, ToControlPoints(x));
}

}  // namespace oat
