#include "oat/config/planning_config.h"

#include "oat/common/error.h"
#include "oat/common/yaml.h"
#include "oat/config/trajectory_config.h"

namespace oat::config {

PlannerOptions ReadPlannerOptions(const YAML::Node& node, std::string_view where,
                                  PlannerOptions o) {
  yaml::CheckKeys(node, where,
                  {"method", "acceleration_weight", "acceleration_axis_weights", "fix_yaw",
                   "limits", "solver"});
  const auto field = [&](const char* key) { return yaml::Field(where, key); };
  if (node["method"]) {
    o.method =
        ParsePlannerMethod(yaml::ReadString(node["method"], field("method")), field("method"));
  }
  if (node["acceleration_weight"]) {
    o.acceleration_weight =
        yaml::ReadDouble(node["acceleration_weight"], field("acceleration_weight"));
  }
  if (node["acceleration_axis_weights"]) {
    o.acceleration_axis_weights =
        yaml::ReadVector(node["acceleration_axis_weights"], field("acceleration_axis_weights"), 4);
  }
  if (node["fix_yaw"]) o.fix_yaw = yaml::ReadBool(node["fix_yaw"], field("fix_yaw"));
  if (node["limits"]) o.limits = ReadMotionLimits(node["limits"], field("limits"), o.limits);
  if (node["solver"]) {
    const YAML::Node s = node["solver"];
    const std::string w = field("solver");
    yaml::CheckKeys(s, w,
                    {"tolerance", "acceptable_tolerance", "constraint_tolerance", "max_iterations",
                     "max_cpu_time", "lbfgs_memory", "exact_hessian_if_quadratic",
                     "scale_objective", "print_level"});
    SolverOptions& so = o.solver;
    const auto dbl = [&](const char* key, double* v) {
      if (s[key]) *v = yaml::ReadDouble(s[key], yaml::Field(w, key));
    };
    const auto integer = [&](const char* key, int* v) {
      if (s[key]) *v = yaml::ReadInt(s[key], yaml::Field(w, key));
    };
    const auto boolean = [&](const char* key, bool* v) {
      if (s[key]) *v = yaml::ReadBool(s[key], yaml::Field(w, key));
    };
    dbl("tolerance", &so.tolerance);
    dbl("acceptable_tolerance", &so.acceptable_tolerance);
    dbl("constraint_tolerance", &so.constraint_tolerance);
    integer("max_iterations", &so.max_iterations);
    dbl("max_cpu_time", &so.max_cpu_time);
    integer("lbfgs_memory", &so.lbfgs_memory);
    boolean("exact_hessian_if_quadratic", &so.exact_hessian_if_quadratic);
    boolean("scale_objective", &so.scale_objective);
    integer("print_level", &so.print_level);
  }
  std::string error;
  if (!o.IsValid(&error)) throw Error(yaml::Field(where, error));
  return o;
}

YAML::Node ToYaml(const PlannerOptions& o) {
  YAML::Node node;
  node["method"] = std::string(PlannerMethodName(o.method));
  node["acceleration_weight"] = yaml::Number(o.acceleration_weight);
  node["acceleration_axis_weights"] = yaml::VectorNode(o.acceleration_axis_weights);
  node["fix_yaw"] = o.fix_yaw;
  node["limits"] = ToYaml(o.limits);
  YAML::Node s;
  s["tolerance"] = yaml::Number(o.solver.tolerance);
  s["acceptable_tolerance"] = yaml::Number(o.solver.acceptable_tolerance);
  s["constraint_tolerance"] = yaml::Number(o.solver.constraint_tolerance);
  s["max_iterations"] = o.solver.max_iterations;
  s["max_cpu_time"] = yaml::Number(o.solver.max_cpu_time);
  s["lbfgs_memory"] = o.solver.lbfgs_memory;
  s["exact_hessian_if_quadratic"] = o.solver.exact_hessian_if_quadratic;
  s["scale_objective"] = o.solver.scale_objective;
  s["print_level"] = o.solver.print_level;
  node["solver"] = s;
  return node;
}

}  // namespace oat::config
