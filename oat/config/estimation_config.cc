#include "oat/config/estimation_config.h"

#include "oat/common/yaml_archive.h"

namespace oat::config {

estimation::MsckfOptions ReadMsckfOptions(const YAML::Node& node, std::string_view where,
                                          estimation::MsckfOptions o) {
  return ReadValidated(node, where, o);
}

YAML::Node ToYaml(const estimation::MsckfOptions& o) { return WriteYaml(o); }

estimation::PoseEkfOptions ReadPoseEkfOptions(const YAML::Node& node, std::string_view where,
                                              estimation::PoseEkfOptions o) {
  return ReadValidated(node, where, o);
}

YAML::Node ToYaml(const estimation::PoseEkfOptions& o) { return WriteYaml(o); }

}  // namespace oat::config
