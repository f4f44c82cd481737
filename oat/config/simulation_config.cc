#include "oat/config/simulation_config.h"

#include "oat/common/yaml_archive.h"

namespace oat::config {

sim::SimulationOptions ReadSimulationOptions(const YAML::Node& node, std::string_view where,
                                             sim::SimulationOptions o) {
  return ReadValidated(node, where, o);
}

YAML::Node ToYaml(const sim::SimulationOptions& o) { return WriteYaml(o); }

}  // namespace oat::config
