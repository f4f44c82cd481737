#include "oat/config/experiment_config.h"

#include "oat/common/error.h"
#include "oat/common/yaml.h"
#include "oat/config/estimation_config.h"
#include "oat/config/observability_config.h"
#include "oat/config/planning_config.h"
#include "oat/config/simulation_config.h"
#include "oat/config/trajectory_config.h"

namespace oat::config {

experiment::ExperimentOptions ReadExperimentOptions(const YAML::Node& root,
                                                    const std::string& where) {
  yaml::CheckKeys(
      root, where,
      {"experiment", "observability", "methods", "random_trajectory", "simulation", "estimator"});
  experiment::ExperimentOptions o;
  if (const YAML::Node e = root["experiment"]) {
    const std::string at = yaml::Field(where, "experiment");
    yaml::CheckKeys(e, at, {"trials", "seed", "landmarks", "jobs", "sample_rate"});
    if (e["trials"]) o.trials = yaml::ReadInt(e["trials"], yaml::Field(at, "trials"));
    if (e["seed"]) o.seed = yaml::ReadUint64(e["seed"], yaml::Field(at, "seed"));
    if (e["landmarks"]) {
      const YAML::Node levels = e["landmarks"];
      const std::string field = yaml::Field(at, "landmarks");
      if (!levels.IsSequence()) throw Error(field + ": expected a list such as [4, 40, 400]");
      o.landmark_levels.clear();
      for (size_t i = 0; i < levels.size(); ++i) {
        o.landmark_levels.push_back(
            yaml::ReadInt(levels[i], field + "[" + std::to_string(i) + "]"));
      }
    }
    if (e["jobs"]) o.jobs = yaml::ReadInt(e["jobs"], yaml::Field(at, "jobs"));
    if (e["sample_rate"])
      o.sample_rate = yaml::ReadDouble(e["sample_rate"], yaml::Field(at, "sample_rate"));
  }
  if (root["simulation"]) {
    o.simulation = ReadSimulationOptions(root["simulation"], yaml::Field(where, "simulation"));
  }
  ObservabilityOptions observability;
  if (root["observability"]) {
    observability =
        ReadObservabilityOptions(root["observability"], yaml::Field(where, "observability"));
  }
  if (const YAML::Node methods = root["methods"]) {
    const std::string at = yaml::Field(where, "methods");
    if (!methods.IsSequence() || methods.size() == 0)
      throw Error(at + ": expected a list of methods");
    o.methods.clear();
    for (size_t i = 0; i < methods.size(); ++i) {
      const YAML::Node m = methods[i];
      const std::string mat = at + "[" + std::to_string(i) + "]";
      yaml::CheckKeys(m, mat, {"name", "label", "paper", "planner", "observability", "rig"});
      experiment::MethodSpec spec;
      spec.name = yaml::ReadString(yaml::Require(m, "name", mat), yaml::Field(mat, "name"));
      spec.label = m["label"] ? yaml::ReadString(m["label"], yaml::Field(mat, "label")) : spec.name;
      if (m["paper"]) spec.paper = yaml::ReadBool(m["paper"], yaml::Field(mat, "paper"));
      const YAML::Node planner = yaml::Require(m, "planner", mat);
      if (planner.IsScalar() && planner.as<std::string>() == "none") {
        spec.plan = false;
      } else {
        spec.planner = ReadPlannerOptions(planner, yaml::Field(mat, "planner"));
        ObservabilityOptions method_observability = observability;
        if (m["observability"]) {
          method_observability = ReadObservabilityOptions(
              m["observability"], yaml::Field(mat, "observability"), observability);
        }
        spec.planner.observability = method_observability;
        // A method's own rig: the given sections over the simulated sensors' rig.
        if (m["rig"]) {
          spec.rig = ReadRig(m["rig"], yaml::Field(mat, "rig"), o.simulation.calibration);
        }
      }
      if (!spec.plan && m["rig"]) {
        throw Error(yaml::Field(mat, "rig") + ": only a planner plans for a rig");
      }
      o.methods.push_back(spec);
    }
  } else {
    for (experiment::MethodSpec& m : o.methods) {
      const bool marginal = m.planner.observability.metric.marginal;
      m.planner.observability = observability;
      m.planner.observability.metric.marginal = marginal || observability.metric.marginal;
    }
  }
  if (root["random_trajectory"]) {
    o.random_trajectory = ReadRandomTrajectoryOptions(root["random_trajectory"],
                                                      yaml::Field(where, "random_trajectory"));
  }
  if (root["estimator"]) {
    o.estimator = ReadMsckfOptions(root["estimator"], yaml::Field(where, "estimator"));
  }
  try {
    o.Validate();
  } catch (const Error& e) {
    throw Error(where + " " + e.what());
  }
  return o;
}

YAML::Node ToYaml(const experiment::ExperimentOptions& o) {
  YAML::Node root;
  YAML::Node e;
  e["trials"] = o.trials;
  e["seed"] = o.seed;
  YAML::Node levels(YAML::NodeType::Sequence);
  for (const int n : o.landmark_levels) levels.push_back(n);
  levels.SetStyle(YAML::EmitterStyle::Flow);
  e["landmarks"] = levels;
  e["jobs"] = o.jobs;
  e["sample_rate"] = yaml::Number(o.sample_rate);
  root["experiment"] = e;
  YAML::Node methods(YAML::NodeType::Sequence);
  for (const experiment::MethodSpec& m : o.methods) {
    YAML::Node node;
    node["name"] = m.name;
    node["label"] = m.label;
    node["paper"] = m.paper;
    if (m.plan) {
      node["planner"] = ToYaml(m.planner);
      node["observability"] = ToYaml(m.planner.observability);
      if (m.rig) node["rig"] = RigToYaml(*m.rig);
    } else {
      node["planner"] = "none";
    }
    methods.push_back(node);
  }
  root["methods"] = methods;
  root["random_trajectory"] = ToYaml(o.random_trajectory);
  root["simulation"] = ToYaml(o.simulation);
  root["estimator"] = ToYaml(o.estimator);
  return root;
}

}  // namespace oat::config
