// Fuzzes the configuration readers (docs/file_formats.md, "Configuration files"): the input is
// a YAML file, read as a whole experiment configuration and, section by section, by each
// command's reader (random_trajectory, observability with rig and prior, planner,
// simulation, estimator), as `oat experiment`, `oat optimize`, `oat simulate` and
// `oat estimate` read their --config files. The seed corpus is configs/*.yaml and small
// variations.

#include "fuzz/fuzz_target.h"
#include "oat/common/yaml.h"
#include "oat/common/yaml_archive.h"
#include "oat/estimation/estimator.h"
#include "oat/experiment/experiment_file.h"
#include "oat/objective/observability_section.h"
#include "oat/planning/planner.h"
#include "oat/sim/simulator.h"
#include "oat/trajectory/random_trajectory.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  YAML::Node root;
  try {
    root = oat::yaml::Parse(oat::fuzz::Text(data, size), "fuzz.yaml");
  } catch (const oat::Error&) {
    return 0;
  }
  using namespace oat;
  oat::fuzz::Refusable([&] { experiment::ReadExperimentOptions(root, "fuzz.yaml:"); });
  if (!root.IsMap()) return 0;
  const auto section = [&](const char* key, auto read) {
    if (root[key]) oat::fuzz::Refusable([&] { read(root[key], std::string("fuzz.yaml: ") + key); });
  };
  section("random_trajectory", [](const YAML::Node& n, const std::string& w) {
    ReadValidated(n, w, RandomTrajectoryOptions{});
  });
  section("observability",
          [](const YAML::Node& n, const std::string& w) { ReadObservabilityOptions(n, w); });
  section("rig", [](const YAML::Node& n, const std::string& w) {
    ReadValidated(n, w, sensor::Calibration{});
  });
  section("prior", [](const YAML::Node& n, const std::string& w) {
    ReadValidated(n, w, sensor::PriorStdDevs{});
  });
  section("planner",
          [](const YAML::Node& n, const std::string& w) { ReadValidated(n, w, PlannerOptions{}); });
  section("simulation", [](const YAML::Node& n, const std::string& w) {
    ReadValidated(n, w, sim::SimulationOptions{});
  });
  section("estimator", [](const YAML::Node& n, const std::string& w) {
    estimation::ReadEstimatorOptions(n, w);
  });
  oat::fuzz::Refusable([&] {
    oat::ObservabilityOptions options;
    oat::sensor::Calibration rig;
    oat::sensor::PriorStdDevs prior;
    ReadObservabilitySections(root, "fuzz.yaml:", &options, &rig, &prior);
  });
  return 0;
}
