#pragma once

/// The planners of the paper (§V-D, §VI): from an initial trajectory, maximise an
/// observability metric (deterministic E²LOG or the stochastic interval filter) or
/// minimise the acceleration cost (MMA), or a weighted sum, under the motion constraints.
///
///     oat::PlannerOptions options;                     // deterministic, tr(A_Ξ[p_IC])
///     options.method = oat::PlannerMethod::kStochastic;
///     oat::sensor::Calibration rig;                    // or a dataset's calibration.yaml
///     rig.T_IC_initial = nominal;                      // the extrinsics to plan for
///     const oat::PlanResult plan = oat::PlanTrajectory(options, initial, rig, {});
///     std::puts(plan.solver.BriefReport().c_str());

#include <string>
#include <string_view>

#include "oat/objective/trajectory_objective.h"
#include "oat/planning/ipopt_solver.h"
#include "oat/planning/planning_problem.h"
#include "oat/trajectory/motion_constraints.h"

namespace oat {

enum class PlannerMethod {
  kDeterministic,        ///< maximise the E²LOG metric (Preiss et al.)
  kStochastic,           ///< maximise the interval-filter metric (Frey et al.)
  kMinimumAcceleration,  ///< minimise J_accel ("MMA")
};
template <>
struct EnumNames<PlannerMethod> {
  static constexpr std::array<std::pair<PlannerMethod, std::string_view>, 3> kValues{
      {{PlannerMethod::kDeterministic, "deterministic"},
       {PlannerMethod::kStochastic, "stochastic"},
       {PlannerMethod::kMinimumAcceleration, "mma"}}};
};
inline std::string_view PlannerMethodName(PlannerMethod method) { return EnumName(method); }
inline PlannerMethod ParsePlannerMethod(std::string_view text, std::string_view field = "method") {
  return ParseEnum<PlannerMethod>(text, field);
}

struct PlannerOptions {
  PlannerMethod method = PlannerMethod::kDeterministic;
  /// Metric, selection, order, window … (its `method` is set from `method` for the
  /// observability planners; for MMA it is the metric reported before and after).
  ObservabilityOptions observability;
  /// Weight of J_accel added to the observability planners' cost (0: pure observability,
  /// as in the paper). Ignored by MMA, whose cost is J_accel alone.
  double acceleration_weight = 0.0;
  /// Diagonal of W3 (x, y, z, yaw).
  Eigen::Vector4d acceleration_axis_weights = Eigen::Vector4d::Ones();
  /// Upper bound B on the knot acceleration cost J_knot of the plan [m²/s⁴]
  /// (acceleration_cost.h; the cost the study reports), imposed as an exact constraint; 0:
  /// none. Only for the observability planners (MMA minimises an acceleration cost).
  double accel_budget = 0.0;
  /// v_max, a_max, ε.
  MotionLimits limits;
  /// Keep the yaw at the start's value throughout.
  bool fix_yaw = false;
  SolverOptions solver;

  /// Every field but `observability`, which files carry in a section of its own beside
  /// `planner:` (`oat optimize --config`, the methods of an experiment).
  template <typename Archive>
  void Serialize(Archive* a) {
    a->Visit("method", &method);
    a->Visit("acceleration_weight", &acceleration_weight, NonNegative());
    a->Visit("acceleration_axis_weights", &acceleration_axis_weights, NonNegative());
    a->Visit("accel_budget", &accel_budget, NonNegative());
    a->Visit("fix_yaw", &fix_yaw);
    a->Visit("limits", &limits);
    a->Visit("solver", &solver);
  }
  /// Throws Error naming the first invalid field (observability.*, limits.*, solver.*).
  void Validate() const;
};

struct PlanResult {
  FlatTrajectory<double> trajectory;
  SolverSummary solver;
  double metric_initial = 0, metric_final = 0;              ///< J_obs (see options)
  double acceleration_initial = 0, acceleration_final = 0;  ///< J_accel
  double knot_cost_initial = 0, knot_cost_final = 0;        ///< J_knot (acceleration_cost.h)
  /// Of the result: the motion constraints and, with a budget, J_knot / B − 1.
  ConstraintReport constraints;

  /// One record of a plan, for every reader: a planned trajectory file's `metadata.plan`
  /// (`oat optimize` and a study's alike), the planning worker's message and Python's
  /// summary. The trajectory itself is written beside it.
  template <typename Archive>
  void Serialize(Archive* a) {
    solver.Serialize(a);
    a->Visit("metric_initial", &metric_initial);
    a->Visit("metric_final", &metric_final);
    a->Visit("acceleration_cost_initial", &acceleration_initial);
    a->Visit("acceleration_cost_final", &acceleration_final);
    a->Visit("knot_acceleration_cost_initial", &knot_cost_initial);
    a->Visit("knot_acceleration_cost_final", &knot_cost_final);
    a->Visit("constraints", &constraints);
  }
};

/// Plans from `initial` (its first and last control points are the start and end) for the
/// sensor rig (its nominal extrinsics T_IC_initial, rates and noise) and the estimator's
/// IMU-state prior (ObservabilityObjective). Throws Error for invalid options or
/// infeasible settings, among them a budget below the least J_knot the limits allow (found
/// by a minimum-J_knot solve when Ipopt reports the problem infeasible); other solver
/// trouble is in PlanResult::solver. `progress` sees each iteration of the plan's solve.
PlanResult PlanTrajectory(const PlannerOptions& options, const FlatTrajectory<double>& initial,
                          const sensor::Calibration& rig, const sensor::PriorStdDevs& prior = {},
                          const SolverProgress& progress = {});

}  // namespace oat
