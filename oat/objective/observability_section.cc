#include "oat/objective/observability_section.h"

#include "oat/common/error.h"
#include "oat/common/yaml.h"
#include "oat/common/yaml_archive.h"

namespace oat {

ObservabilityOptions ReadObservabilityOptions(const YAML::Node& node, std::string_view where,
                                              ObservabilityOptions o) {
  for (const char* moved : {"imu_rate", "camera_rate", "imu_noise", "prior",
                            "measurement_position_sigma", "measurement_orientation_sigma"}) {
    if (node.IsMap() && node[moved]) {
      throw Error(yaml::Field(where, moved) +
                  ": the sensor rig's figures are no longer observability options; give them "
                  "in the rig: (imu, camera, pose_sensor, extrinsics) and prior: sections");
    }
  }
  // Removed in issue 29: every objective used the closed form whatever it said.
  if (node.IsMap() && node["lie_method"]) {
    throw Error(yaml::Field(where, "lie_method") +
                ": removed: the objective always uses the model's closed-form Lie derivatives "
                "(docs/math.md §2), so the option changed nothing; delete the key");
  }
  return ReadValidated(node, where, o);
}

void ReadObservabilitySections(const YAML::Node& root, std::string_view where,
                               ObservabilityOptions* options, sensor::Calibration* rig,
                               sensor::PriorStdDevs* prior) {
  if (root["nominal_extrinsics"]) {
    throw Error(yaml::Field(where, "nominal_extrinsics") +
                ": the nominal extrinsics are the rig's; give them as rig: {extrinsics: "
                "{initial: {p_IC: [...], q_IC: [...]}}}");
  }
  if (root["observability"]) {
    *options = ReadObservabilityOptions(root["observability"], yaml::Field(where, "observability"),
                                        *options);
  }
  if (root["rig"]) *rig = ReadValidated(root["rig"], yaml::Field(where, "rig"), *rig);
  if (root["prior"]) *prior = ReadValidated(root["prior"], yaml::Field(where, "prior"), *prior);
}

}  // namespace oat
