#include "oat/config/estimation_config.h"

#include "oat/common/error.h"
#include "oat/common/yaml.h"
#include "oat/common/yaml_archive.h"

namespace oat::config {

estimation::MsckfOptions ReadMsckfOptions(const YAML::Node& node, std::string_view where,
                                          estimation::MsckfOptions o) {
  return ReadValidated(node, where, o);
}

YAML::Node ToYaml(const estimation::MsckfOptions& o) { return WriteYaml(o); }

estimation::EstimatorOptions ReadEstimatorOptions(const YAML::Node& node,
                                                  std::string_view where_view) {
  const std::string where(where_view);
  // The MSCKF's keys are read (and unknown ones refused) without the pose EKF's section.
  YAML::Node msckf = YAML::Clone(node);
  const bool has_pose = node.IsMap() && node["pose_ekf"];
  if (has_pose) msckf.remove("pose_ekf");
  estimation::EstimatorOptions o;
  o.msckf = ReadMsckfOptions(msckf, where);
  // One run uses one filter, so the fields both filters have are given once.
  o.pose_ekf.calibrate_extrinsics = o.msckf.calibrate_extrinsics;
  o.pose_ekf.prior = o.msckf.prior;
  o.pose_ekf.propagation = o.msckf.propagation;
  if (has_pose) ReadYaml(node["pose_ekf"], yaml::Field(where, "pose_ekf"), &o.pose_ekf);
  try {
    o.Validate();
  } catch (const Error& e) {
    throw Error(yaml::Field(where, e.what()));
  }
  return o;
}

YAML::Node ToYaml(const estimation::EstimatorOptions& o, sensor::SensorMode mode) {
  // The shared fields as the filter that runs has them (ReadEstimatorOptions gives both).
  estimation::MsckfOptions shared = o.msckf;
  if (mode == sensor::SensorMode::kPose) {
    shared.calibrate_extrinsics = o.pose_ekf.calibrate_extrinsics;
    shared.prior = o.pose_ekf.prior;
    shared.propagation = o.pose_ekf.propagation;
  }
  YAML::Node node = WriteYaml(shared);
  YAML::Node pose = WriteYaml(o.pose_ekf);
  for (const char* key : {"calibrate_extrinsics", "prior", "propagation"}) pose.remove(key);
  node["pose_ekf"] = pose;
  return node;
}

}  // namespace oat::config
