#include "oat/config/trajectory_config.h"

#include "oat/common/yaml_archive.h"

namespace oat::config {

MotionLimits ReadMotionLimits(const YAML::Node& node, std::string_view where, MotionLimits limits) {
  return ReadValidated(node, where, limits);
}

YAML::Node ToYaml(const MotionLimits& limits) { return WriteYaml(limits); }

RandomTrajectoryOptions ReadRandomTrajectoryOptions(const YAML::Node& node, std::string_view where,
                                                    RandomTrajectoryOptions o) {
  return ReadValidated(node, where, o);
}

YAML::Node ToYaml(const RandomTrajectoryOptions& o) { return WriteYaml(o); }

}  // namespace oat::config
