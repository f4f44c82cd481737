// oat defaults: the built-in default of every field of every configuration section, as the
// YAML the commands read and record. It is generated from the options structs' field lists
// (oat/common/archive.h), so it cannot drift from what the tool accepts.

#include <cstdio>
#include <memory>

#include "apps/oat/commands.h"
#include "oat/common/error.h"
#include "oat/common/yaml.h"
#include "oat/common/yaml_archive.h"
#include "oat/estimation/estimator.h"
#include "oat/experiment/experiment_file.h"
#include "oat/objective/trajectory_objective.h"
#include "oat/planning/planner.h"
#include "oat/sensor/calibration.h"
#include "oat/sim/simulator.h"
#include "oat/trajectory/random_trajectory.h"

namespace oat::cli {
namespace {

constexpr const char* kSections =
    "random_trajectory, observability, rig, prior, planner, simulation, estimator, batch, "
    "experiment or methods";

/// Every section, in the order a configuration file lists them.
YAML::Node Defaults() {
  YAML::Node root;
  root["random_trajectory"] = WriteYaml(RandomTrajectoryOptions{});
  root["observability"] = WriteYaml(ObservabilityOptions{});
  root["rig"] = WriteYaml(sensor::Calibration{});
  root["prior"] = WriteYaml(sensor::PriorStdDevs{});
  root["planner"] = WriteYaml(PlannerOptions{});
  root["simulation"] = WriteYaml(sim::SimulationOptions{});
  root["estimator"] =
      estimation::EstimatorSection(estimation::EstimatorOptions{}, sensor::SensorMode::kStereo);
  // The experiment file's own sections: the study, its methods and the batch estimator's
  // (oat experiment; every other section above is one it reads too).
  const YAML::Node study = WriteYaml(experiment::ExperimentOptions{});
  root["batch"] = study["batch"];
  root["experiment"] = study["experiment"];
  root["methods"] = experiment::ResolvedConfiguration(experiment::ExperimentOptions{})["methods"];
  return root;
}

}  // namespace

void AddDefaultsCommand(CLI::App& app, const Context&) {
  auto section = std::make_shared<std::string>();
  CLI::App* cmd = app.add_subcommand(
      "defaults", "Print the built-in default of every configuration field, as YAML");
  cmd->add_option("section", *section, std::string("Only this section: ") + kSections);
  cmd->callback([section] {
    const YAML::Node all = Defaults();
    // Every quaternion of every section is written (x, y, z, w), as every file holds it.
    const char* header = "# oat defaults (docs/file_formats.md): quaternions are (x, y, z, w)\n";
    if (section->empty()) {
      std::printf("%s%s\n", header, yaml::Emit(all).c_str());
      return;
    }
    if (!all[*section]) {
      throw Error("oat defaults: section '" + *section + "': expected " + kSections);
    }
    YAML::Node one;
    one[*section] = all[*section];
    std::printf("%s%s\n", header, yaml::Emit(one).c_str());
  });
}

}  // namespace oat::cli
