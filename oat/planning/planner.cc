#include "oat/planning/planner.h"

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
  if (method != PlannerMethod::kMinimumAcceleration &&
      observability.lie_method == LieMethod::kGeneric) {
    throw Error(
        "observability.lie_method = generic: the planners need gradients, which use the "
        "model's closed form; use auto");
  }
}

PlanResult PlanTrajectory(const PlannerOptions& options, const FlatTrajectory<double>& initial,
                          const sensor::Calibration& rig, const sensor::PriorStdDevs& prior) {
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
                                cost.observability_weight > 0.0 ? objective : nullptr);

  const Eigen::VectorXd x0 = PlanningProblem::ToVariables(initial.control_points());
  PlanResult result{problem.ToTrajectory(x0), {}, 0, 0, 0, 0, {}};
  const Eigen::VectorXd x = SolveWithIpopt(problem, x0, options.solver, &result.solver);
  result.trajectory = problem.ToTrajectory(x);
  result.metric_initial = objective->Evaluate(initial.control_points());
  result.metric_final = objective->Evaluate(result.trajectory.control_points());
  result.acceleration_initial = problem.AccelerationCost(x0);
  result.acceleration_final = problem.AccelerationCost(x);
  result.constraints = CheckMotionConstraints(result.trajectory, options.limits, start, end);
  return result;
}

}  // namespace oat
