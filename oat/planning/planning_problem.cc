#include "oat/planning/planning_problem.h"

#include <cmath>
#include <limits>

#include "oat/common/error.h"

namespace oat {

PlanningProblem::PlanningProblem(const FlatTrajectory<double>& layout, const Eigen::Vector4d& start,
                                 const Eigen::Vector4d& end, const MotionLimits& limits,
                                 bool fix_yaw, PlanningCost cost,
                                 std::shared_ptr<const ObservabilityObjective> observability)
    : order_(layout.order()),
      num_points_(layout.num_control_points()),
      t0_(layout.t0()),
      dt_(layout.knot_spacing()),
      start_(start),
      end_(end),
      limits_(limits),
      fix_yaw_(fix_yaw),
      cost_(cost),
      observability_(std::move(observability)) {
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
  CheckFeasibility();

  const int n = num_variables();
  const double inf = std::numeric_limits<double>::infinity();
  x_lower_ = Eigen::VectorXd::Constant(n, -inf);
  x_upper_ = Eigen::VectorXd::Constant(n, inf);
  for (int j = 0; j < order_; ++j) {
    x_lower_.segment<4>(4 * j) = start_ - limits_.epsilon;
    x_upper_.segment<4>(4 * j) = start_ + limits_.epsilon;
    const int e = num_points_ - 1 - j;
    x_lower_.segment<4>(4 * e) = end_ - limits_.epsilon;
    x_upper_.segment<4>(4 * e) = end_ + limits_.epsilon;
  }
  if (fix_yaw_) {
    for (int j = 0; j < num_points_; ++j)
      x_lower_(4 * j + kYaw) = x_upper_(4 * j + kYaw) = start_(kYaw);
  }

  // Velocity rows (c_i − c_{i−1}) / Δt, then acceleration rows (c_i − 2c_{i−1} + c_{i−2}) / Δt².
  const int num_v = 4 * (num_points_ - 1), num_a = 4 * (num_points_ - 2);
  std::vector<Eigen::Triplet<double>> triplets;
  g_lower_.resize(num_v + num_a);
  g_upper_.resize(num_v + num_a);
  int row = 0;
  for (int i = 1; i < num_points_; ++i) {
    for (int a = 0; a < 4; ++a, ++row) {
      triplets.emplace_back(row, 4 * i + a, 1.0 / dt_);
      triplets.emplace_back(row, 4 * (i - 1) + a, -1.0 / dt_);
      g_lower_(row) = -limits_.v_max(a);
      g_upper_(row) = limits_.v_max(a);
    }
  }
  const double dt2 = dt_ * dt_;
  for (int i = 2; i < num_points_; ++i) {
    for (int a = 0; a < 4; ++a, ++row) {
      triplets.emplace_back(row, 4 * i + a, 1.0 / dt2);
      triplets.emplace_back(row, 4 * (i - 1) + a, -2.0 / dt2);
      triplets.emplace_back(row, 4 * (i - 2) + a, 1.0 / dt2);
      g_lower_(row) = -limits_.a_max(a);
      g_upper_(row) = limits_.a_max(a);
    }
  }
  A_.resize(num_v + num_a, n);
  A_.setFromTriplets(triplets.begin(), triplets.end());

  H_ = layout.spline().DerivativeEnergyMatrix(2, cost_.acceleration_axis_weights.asDiagonal());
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
  double worst = -std::numeric_limits<double>::infinity();
  for (Eigen::Index i = 0; i < x.size(); ++i) {
    worst = std::max({worst, x_lower_(i) - x(i), x(i) - x_upper_(i)});
  }
  const Eigen::VectorXd g = A_ * x;
  for (Eigen::Index i = 0; i < g.size(); ++i) {
    worst = std::max({worst, g_lower_(i) - g(i), g(i) - g_upper_(i)});
  }
  return worst;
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
