// oat.optimize: the paper's planners (and the minimum-acceleration baseline) from Python.

#include <optional>
#include <string>

#include "oat/common/error.h"
#include "oat/planning/planner.h"
#include "python/src/options.h"

namespace oat::python {

namespace {

py::object SummaryObject(const PlanResult& plan) {
  // The plan's record (PlanResult::Serialize, the keys of a planned trajectory file's
  // metadata.plan), with what is derived from it.
  py::dict fields = RecordDict(plan);
  fields["succeeded"] = plan.solver.Succeeded();
  py::dict constraints = fields["constraints"];
  constraints["max_violation"] = plan.constraints.max_violation();
  fields["report"] = plan.solver.BriefReport();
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
      "oat.metric. summary is a namespace of the plan's record, the keys of a planned "
      "trajectory file's metadata.plan: status, ipopt_status, iterations, evaluations, "
      "objective_initial/final, max_violation, wall_time [s], metric_initial/final (J_obs), "
      "acceleration_cost_initial/final (J_accel), knot_acceleration_cost_initial/final (J_knot "
      "[m^2/s^4]), constraints (margins; > 0 is a violation); and succeeded and report (one "
      "line). A solver failure is a status, not an exception; "
      "invalid options or an infeasible start raise oat.Error with Ipopt's message. The GIL "
      "is released while it plans.");
}

}  // namespace oat::python
