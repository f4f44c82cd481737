#include "oat/experiment/experiment_file.h"

#include <filesystem>

#include "oat/common/error.h"
#include "oat/common/limits.h"
#include "oat/common/run_record.h"
#include "oat/common/yaml.h"
#include "oat/common/yaml_archive.h"
#include "oat/estimation/estimator.h"
#include "oat/objective/observability_section.h"

namespace oat::experiment {

ExperimentOptions ReadExperimentOptions(const YAML::Node& root, const std::string& where) {
  yaml::CheckKeys(root, where,
                  {"experiment", "observability", "methods", "random_trajectory", "simulation",
                   "rig", "estimator", "batch"});
  ExperimentOptions o;
  if (root["experiment"]) {
    // The experiment: section through ExperimentOptions' field list; the other sections
    // through their own readers, which validate them with their path.
    YAML::Node only(YAML::NodeType::Map);
    only["experiment"] = root["experiment"];
    ReadYaml(only, where, &o);
  }
  if (root["simulation"]) {
    o.simulation =
        ReadValidated(root["simulation"], yaml::Field(where, "simulation"), o.simulation);
  }
  if (const YAML::Node rig = root["rig"]) {
    // The rig file's section (docs/file_formats.md, "The rig"): the simulated sensors, the
    // true T_IC and its prior, which every trial's guess is drawn from. The same sections
    // under simulation: are the older spelling; one study gives them once.
    const YAML::Node simulation = root["simulation"];
    for (const char* key : {"sensor", "imu", "camera", "pose_sensor", "extrinsics"}) {
      if (simulation && simulation.IsMap() && simulation[key]) {
        throw Error(yaml::Field(where, "rig") + ": the rig is given twice, here and as " +
                    yaml::Field(yaml::Field(where, "simulation"), key) + "; give it once");
      }
    }
    o.simulation.calibration =
        ReadValidated(rig, yaml::Field(where, "rig"), o.simulation.calibration);
  }
  // The landmark model's depth range defaults to the simulated camera's (docs/experiment.md).
  ObservabilityOptions observability;
  observability.landmarks.min_depth = o.simulation.camera.min_depth;
  observability.landmarks.max_depth = o.simulation.camera.max_depth;
  if (root["observability"]) {
    observability = ReadObservabilityOptions(root["observability"],
                                             yaml::Field(where, "observability"), observability);
  }
  const auto gives_per_frame = [](const YAML::Node& node) {
    return node && node.IsMap() && node["landmarks"] && node["landmarks"].IsMap() &&
           node["landmarks"]["per_frame"];
  };
  if (const YAML::Node methods = root["methods"]) {
    const std::string at = yaml::Field(where, "methods");
    if (!methods.IsSequence() || methods.size() == 0)
      throw Error(at + ": expected a list of methods");
    o.methods.clear();
    for (size_t i = 0; i < methods.size(); ++i) {
      const YAML::Node m = methods[i];
      const std::string mat = at + "[" + std::to_string(i) + "]";
      yaml::Require(m, "name", mat);
      yaml::Require(m, "planner", mat);
      // MethodSpec's field list, over the file's observability: and, for a method's own
      // rig, the simulated sensors' rig.
      MethodSpec spec;
      spec.planner.observability = observability;
      spec.rig = o.simulation.calibration;
      ReadYaml(m, mat, &spec);
      if (!m["rig"]) spec.rig.reset();
      if (spec.rig) {
        if (!spec.plan) throw Error(yaml::Field(mat, "rig") + ": only a planner plans for a rig");
        try {
          spec.rig->Validate();
        } catch (const Error& e) {
          throw Error(yaml::Field(yaml::Field(mat, "rig"), e.what()));
        }
      }
      if (!m["label"]) spec.label = spec.name;
      // A landmark-model planner that flies at one level (its own, or the study's only one)
      // plans for that level's landmark count unless its observability: (or the file's)
      // gives one.
      const std::vector<int>& levels =
          spec.landmark_levels.empty() ? o.landmark_levels : spec.landmark_levels;
      if (spec.plan && spec.planner.observability.model == ObservationModel::kLandmarks &&
          levels.size() == 1 && !gives_per_frame(m["observability"]) &&
          !gives_per_frame(root["observability"])) {
        spec.planner.observability.landmarks.per_frame = levels.front();
      }
      o.methods.push_back(spec);
    }
  } else {
    for (MethodSpec& m : o.methods) {
      const bool marginal = m.planner.observability.metric.marginal;
      m.planner.observability = observability;
      m.planner.observability.metric.marginal = marginal || observability.metric.marginal;
    }
  }
  o.observability = observability;
  if (root["random_trajectory"]) {
    o.random_trajectory = ReadValidated(
        root["random_trajectory"], yaml::Field(where, "random_trajectory"), o.random_trajectory);
  }
  if (root["estimator"]) {
    o.estimator = ReadValidated(root["estimator"], yaml::Field(where, "estimator"), o.estimator);
  }
  o.batch = estimation::SharedBatchOptions(o.estimator);
  if (root["batch"]) {
    ReadYaml(root["batch"], yaml::Field(where, "batch"), &o.batch);
    if (!o.RunsBatch()) {
      throw Error(yaml::Field(where, "batch") +
                  ": given, but experiment.estimators does not list batch (add estimators: "
                  "[msckf, batch])");
    }
  }
  try {
    o.Validate();
  } catch (const Error& e) {
    throw Error(where + " " + e.what());
  }
  return o;
}

ExperimentOptions ReadRecordedExperiment(const std::string& directory) {
  const std::string record =
      RunRecordPath((std::filesystem::path(directory) / "experiment").string());
  if (!std::filesystem::exists(record)) {
    throw Error(record + ": not found (not an experiment directory?)");
  }
  return ReadExperimentOptions(
      yaml::Require(yaml::ParseFile(record, limits::kMaxRunRecordBytes), "config", record),
      record + ": config:");
}

YAML::Node ResolvedConfiguration(const ExperimentOptions& options) {
  YAML::Node root;
  const YAML::Node fields = WriteYaml(options);
  root["experiment"] = fields["experiment"];
  // A study of the MSCKF alone writes no `estimators` or `batch` (its configuration, and so
  // its study digest, stay those of the versions before the batch estimator).
  if (!options.RunsBatch()) root["experiment"].remove("estimators");
  root["experiment"].remove("jobs");
  YAML::Node methods(YAML::NodeType::Sequence);
  for (const MethodSpec& m : options.methods) methods.push_back(WriteYaml(m));
  root["methods"] = methods;
  root["observability"] = WriteYaml(options.observability);
  for (const char* key : {"random_trajectory", "simulation", "estimator"}) root[key] = fields[key];
  if (options.RunsBatch()) root["batch"] = fields["batch"];
  return root;
}

}  // namespace oat::experiment
