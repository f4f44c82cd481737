// oat.optimize: the paper's planners (and the minimum-acceleration baseline) from Python.

#include <optional>
#include <string>

#include "oat/common/error.h"
#include "oat/planning/planner.h"
#include "python/src/options.h"

namespace oat::python {

namespace {

py::object SummaryObject(const PlanResult& plan) {
  const SolverSummary& s = plan.solver;
  py::dict fields;
  fields["status"] = std::string(SolverStatusName(s.status));
  fields["succeeded"] = s.Succeeded();
  fields["ipopt_status"] = s.ipopt_status;
  fields["iterations"] = s.iterations;
  fields["evaluations"] = s.evaluations;
  fields["failed_evaluations"] = s.failed_evaluations;
  fields["objective_initial"] = s.objective_initial;
  fields["objective_final"] = s.objective_final;
  fields["max_violation"] = s.max_violation;
  fields["returned_best_feasible"] = s.returned_best_feasible;
  fields["wall_time"] = s.wall_time;
  fields["metric_initial"] = plan.metric_initial;
  fields["metric_final"] = plan.metric_final;
  fields["acceleration_initial"] = plan.acceleration_initial;
  fields["acceleration_final"] = plan.acceleration_final;
  fields["knot_cost_initial"] = plan.knot_cost_initial;
  fields["knot_cost_final"] = plan.knot_cost_final;
  py::dict constraints;
  constraints["velocity"] = plan.constraints.velocity;
  constraints["acceleration"] = plan.constraints.acceleration;
  constraints["start"] = plan.constraints.start;
  constraints["end"] = plan.constraints.end;
  constraints["budget"] = plan.constraints.budget;
  constraints["worst"] = plan.constraints.worst;
  constraints["max_violation"] = plan.constraints.max_violation();
  fields["constraints"] = constraints;
  fields["report"] = s.BriefReport();
  return Namespace(fields);
}

}  // namespace

void BindPlanning(py::module_& m) {
  m.def(
      "optimize",
      [](const FlatTrajectory<double>& initial, py::handle method, py::handle planner,
         py::handle observability, py::handle rig, py::handle prior, py::kwargs fields) {
        if (!method.is_none()) fields["method"] = method;
        PlannerOptions options = ToOptions<PlannerOptions>(planner, fields);
        options.observability = ToOptions<ObservabilityOptions>(observability);
        const sensor::Calibration r = ToOptions<sensor::Calibration>(rig);
        const sensor::PriorStdDevs p = ToOptions<sensor::PriorStdDevs>(prior);
        std::optional<PlanResult> plan;
        {
          py::gil_scoped_release release;
          plan = PlanTrajectory(options, initial, r, p);
        }
        return py::make_tuple(plan->trajectory, SummaryObject(*plan));
      },
      py::arg("trajectory"), py::arg("method") = py::none(), py::arg("planner") = py::none(),
      py::arg("observability") = py::none(), py::arg("rig") = py::none(),
      py::arg("prior") = py::none(),
      "Plans from `trajectory` (its layout and start/end states are kept), as `oat optimize` "
      "does, and returns (plan, summary). method: 'deterministic' (E2LOG), 'stochastic' "
      "(interval filter) or 'mma' (minimum acceleration); planner: PlannerOptions or dict, "
      "with keyword arguments overriding its fields (accel_budget=..., "
      "solver={'max_iterations': 50}, limits=...); observability, rig, prior: as for "
      "oat.metric. summary is a namespace: status, succeeded, ipopt_status, iterations, "
      "evaluations, wall_time [s], metric_initial/final (J_obs), acceleration_initial/final "
      "(J_accel), knot_cost_initial/final (J_knot [m^2/s^4]), constraints (margins; > 0 is a "
      "violation) and report (one line). A solver failure is a status, not an exception; "
      "invalid options or an infeasible start raise oat.Error with Ipopt's message. The GIL "
      "is released while it plans.");
}

}  // namespace oat::python
