#include "oat/planning/planner.h"

#include <algorithm>
#include <memory>

#include "oat/common/error.h"

namespace oat {

void PlannerOptions::Validate() const {
  const auto nested = [](const char* prefix, const auto& options) {
    try {
      options.Validate();
    } catch (const Error& e) {
      throw Error(std::string(prefix) + e.what());
    }
  };
  nested("observability.", observability);
  ValidateFields(*this);
  if (accel_budget > 0.0 && method == PlannerMethod::kMinimumAcceleration) {
    ThrowFieldError("accel_budget", accel_budget,
                    "a budget bounds the observability planners' motion; mma minimises the "
                    "acceleration cost itself (use 0)");
  }
}

PlanResult PlanTrajectory(const PlannerOptions& options, const FlatTrajectory<double>& initial,
                          const sensor::Calibration& rig, const sensor::PriorStdDevs& prior,
                          const SolverProgress& progress) {
  try {
    options.Validate();
  } catch (const Error& e) {
    throw Error(std::string("planner options: ") + e.what());
  }
  ObservabilityOptions obs = options.observability;
  if (options.method == PlannerMethod::kDeterministic)
    obs.method = InformationMethod::kDeterministic;
  if (options.method == PlannerMethod::kStochastic) obs.method = InformationMethod::kStochastic;
  auto objective = std::make_shared<const ObservabilityObjective>(obs, rig, prior, initial);

  PlanningCost cost;
  cost.acceleration_axis_weights = options.acceleration_axis_weights;
  if (options.method == PlannerMethod::kMinimumAcceleration) {
    cost.observability_weight = 0.0;
    cost.acceleration_weight = 1.0;
  } else {
    cost.observability_weight = 1.0;
    cost.acceleration_weight = options.acceleration_weight;
  }
  const Eigen::Vector4d start = initial.control_points().col(0);
  const Eigen::Vector4d end = initial.control_points().col(initial.num_control_points() - 1);
  const PlanningProblem problem(initial, start, end, options.limits, options.fix_yaw, cost,
                                cost.observability_weight > 0.0 ? objective : nullptr,
                                options.accel_budget);

  const Eigen::VectorXd x0 = PlanningProblem::ToVariables(initial.control_points());
  PlanResult result{problem.ToTrajectory(x0), {}, 0, 0, 0, 0, 0, 0, {}};
  const Eigen::VectorXd x = SolveWithIpopt(problem, x0, options.solver, &result.solver, progress);
  if (problem.has_budget() && problem.MaxViolation(x) > 1e-6) {
    // Is the budget below what the limits allow? The least J_knot is a convex QP.
    PlanningCost least;
    least.observability_weight = 0.0;
    least.acceleration_weight = 1.0;
    least.knot_acceleration = true;
    const PlanningProblem minimum(initial, start, end, options.limits, options.fix_yaw, least,
                                  nullptr);
    SolverOptions quiet;  // its own defaults: the user's iteration or time limit is the plan's
    SolverSummary summary;
    const double lowest =
        minimum.KnotAccelerationCost(SolveWithIpopt(minimum, x0, quiet, &summary));
    if (summary.Succeeded() && lowest > options.accel_budget) {
      ThrowFieldError("accel_budget", options.accel_budget,
                      "below the least knot acceleration cost these limits allow from this "
                      "start to this end (about " +
                          ToString(lowest) + " m²/s⁴)");
    }
  }
  result.trajectory = problem.ToTrajectory(x);
  result.metric_initial = objective->Evaluate(initial.control_points());
  result.metric_final = objective->Evaluate(result.trajectory.control_points());
  result.acceleration_initial = problem.AccelerationCost(x0);
  result.acceleration_final = problem.AccelerationCost(x);
  result.knot_cost_initial = problem.KnotAccelerationCost(x0);
  result.knot_cost_final = problem.KnotAccelerationCost(x);
  result.constraints = CheckMotionConstraints(result.trajectory, options.limits, start, end);
  if (problem.has_budget()) {
    const double motion = result.constraints.max_violation();
    result.constraints.budget = problem.BudgetConstraint(x) - 1.0;
    if (result.constraints.budget > std::max(motion, 0.0))
      result.constraints.worst = "accel_budget";
  }
  return result;
}

}  // namespace oat
