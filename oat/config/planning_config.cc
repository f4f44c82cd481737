#include "oat/config/planning_config.h"

#include "oat/common/yaml_archive.h"

namespace oat::config {

PlannerOptions ReadPlannerOptions(const YAML::Node& node, std::string_view where,
                                  PlannerOptions o) {
  return ReadValidated(node, where, o);
}

YAML::Node ToYaml(const PlannerOptions& o) { return WriteYaml(o); }

}  // namespace oat::config
