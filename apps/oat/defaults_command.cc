// oat defaults: the built-in default of every field of every configuration section, as the
// YAML the commands read and record. It is generated from the options structs' field lists
// (oat/common/archive.h), so it cannot drift from what the tool accepts.

#include <cstdio>
#include <memory>

#include "apps/oat/commands.h"
#include "oat/common/error.h"
#include "oat/common/yaml.h"
#include "oat/config/estimation_config.h"
#include "oat/config/observability_config.h"
#include "oat/config/planning_config.h"
#include "oat/config/simulation_config.h"
#include "oat/config/trajectory_config.h"

namespace oat::cli {
namespace {

/// Every section, in the order a configuration file lists them.
YAML::Node Defaults() {
  YAML::Node root;
  root["random_trajectory"] = config::ToYaml(RandomTrajectoryOptions{});
  root["observability"] = config::ToYaml(ObservabilityOptions{});
  root["rig"] = config::RigToYaml(sensor::Calibration{});
  root["prior"] = config::ToYaml(sensor::PriorStdDevs{});
  root["planner"] = config::ToYaml(PlannerOptions{});
  root["simulation"] = config::ToYaml(sim::SimulationOptions{});
  root["estimator"] = config::ToYaml(estimation::EstimatorOptions{}, sensor::SensorMode::kStereo);
  return root;
}

}  // namespace

void AddDefaultsCommand(CLI::App& app, const Context&) {
  auto section = std::make_shared<std::string>();
  CLI::App* cmd = app.add_subcommand(
      "defaults", "Print the built-in default of every configuration field, as YAML");
  cmd->add_option("section", *section,
                  "Only this section: random_trajectory, observability, rig, prior, planner, "
                  "simulation or estimator");
  cmd->callback([section] {
    const YAML::Node all = Defaults();
    if (section->empty()) {
      std::printf("%s\n", yaml::Emit(all).c_str());
      return;
    }
    if (!all[*section]) {
      throw Error("oat defaults: section '" + *section +
                  "': expected random_trajectory, observability, rig, prior, planner, "
                  "simulation or estimator");
    }
    YAML::Node one;
    one[*section] = all[*section];
    std::printf("%s\n", yaml::Emit(one).c_str());
  });
}

}  // namespace oat::cli
