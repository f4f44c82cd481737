#include "oat/config/estimation_config.h"

#include "oat/common/error.h"
#include "oat/common/yaml.h"

namespace oat::config {

estimation::MsckfOptions ReadMsckfOptions(const YAML::Node& node, std::string_view where_view,
                                          estimation::MsckfOptions o) {
  const std::string where(where_view);
  yaml::CheckKeys(node, where,
                  {"calibrate_extrinsics", "max_clones", "first_estimates_jacobians",
                   "pixel_noise_scale", "prior", "propagation", "update"});
  const auto boolean = [](const YAML::Node& n, const std::string& at, const char* key, bool* v) {
    if (n[key]) *v = yaml::ReadBool(n[key], yaml::Field(at, key));
  };
  const auto number = [](const YAML::Node& n, const std::string& at, const char* key, double* v) {
    if (n[key]) *v = yaml::ReadDouble(n[key], yaml::Field(at, key));
  };
  const auto integer = [](const YAML::Node& n, const std::string& at, const char* key, int* v) {
    if (n[key]) *v = yaml::ReadInt(n[key], yaml::Field(at, key));
  };
  boolean(node, where, "calibrate_extrinsics", &o.calibrate_extrinsics);
  integer(node, where, "max_clones", &o.max_clones);
  boolean(node, where, "first_estimates_jacobians", &o.first_estimates_jacobians);
  number(node, where, "pixel_noise_scale", &o.pixel_noise_scale);
  if (const YAML::Node p = node["prior"]) {
    const std::string at = yaml::Field(where, "prior");
    yaml::CheckKeys(p, at, {"position", "orientation", "velocity", "gyro_bias", "accel_bias"});
    number(p, at, "position", &o.prior.position);
    number(p, at, "orientation", &o.prior.orientation);
    number(p, at, "velocity", &o.prior.velocity);
    number(p, at, "gyro_bias", &o.prior.gyro_bias);
    number(p, at, "accel_bias", &o.prior.accel_bias);
  }
  if (const YAML::Node p = node["propagation"]) {
    const std::string at = yaml::Field(where, "propagation");
    yaml::CheckKeys(p, at,
                    {"max_imu_gap_periods", "gap_policy", "gap_noise_inflation", "noise_scale"});
    number(p, at, "max_imu_gap_periods", &o.propagation.max_imu_gap_periods);
    if (p["gap_policy"]) {
      const std::string field = yaml::Field(at, "gap_policy");
      o.propagation.gap_policy =
          estimation::ParseImuGapPolicy(yaml::ReadString(p["gap_policy"], field), field);
    }
    number(p, at, "gap_noise_inflation", &o.propagation.gap_noise_inflation);
    number(p, at, "noise_scale", &o.propagation.noise_scale);
  }
  if (const YAML::Node u = node["update"]) {
    const std::string at = yaml::Field(where, "update");
    yaml::CheckKeys(
        u, at,
        {"chi2_confidence", "chi2_multiplier", "min_track_clones", "compression", "triangulation"});
    number(u, at, "chi2_confidence", &o.update.chi2_confidence);
    number(u, at, "chi2_multiplier", &o.update.chi2_multiplier);
    integer(u, at, "min_track_clones", &o.update.min_track_clones);
    if (u["compression"]) {
      const std::string field = yaml::Field(at, "compression");
      o.update.compression =
          estimation::ParseUpdateCompression(yaml::ReadString(u["compression"], field), field);
    }
    if (const YAML::Node t = u["triangulation"]) {
      const std::string tat = yaml::Field(at, "triangulation");
      estimation::TriangulationOptions& tri = o.update.triangulation;
      yaml::CheckKeys(t, tat,
                      {"max_iterations", "max_condition", "min_depth", "max_depth",
                       "max_rms_reprojection_error"});
      integer(t, tat, "max_iterations", &tri.max_iterations);
      number(t, tat, "max_condition", &tri.max_condition);
      number(t, tat, "min_depth", &tri.min_depth);
      number(t, tat, "max_depth", &tri.max_depth);
      number(t, tat, "max_rms_reprojection_error", &tri.max_rms_reprojection_error);
    }
  }
  try {
    o.Validate();
  } catch (const Error& e) {
    throw Error(yaml::Field(where, e.what()));
  }
  return o;
}

YAML::Node ToYaml(const estimation::MsckfOptions& o) {
  YAML::Node node;
  node["calibrate_extrinsics"] = o.calibrate_extrinsics;
  node["max_clones"] = o.max_clones;
  node["first_estimates_jacobians"] = o.first_estimates_jacobians;
  node["pixel_noise_scale"] = yaml::Number(o.pixel_noise_scale);
  YAML::Node p;
  p["position"] = yaml::Number(o.prior.position);
  p["orientation"] = yaml::Number(o.prior.orientation);
  p["velocity"] = yaml::Number(o.prior.velocity);
  p["gyro_bias"] = yaml::Number(o.prior.gyro_bias);
  p["accel_bias"] = yaml::Number(o.prior.accel_bias);
  node["prior"] = p;
  YAML::Node g;
  g["max_imu_gap_periods"] = yaml::Number(o.propagation.max_imu_gap_periods);
  g["gap_policy"] = estimation::ImuGapPolicyName(o.propagation.gap_policy);
  g["gap_noise_inflation"] = yaml::Number(o.propagation.gap_noise_inflation);
  g["noise_scale"] = yaml::Number(o.propagation.noise_scale);
  node["propagation"] = g;
  YAML::Node u;
  u["chi2_confidence"] = yaml::Number(o.update.chi2_confidence);
  u["chi2_multiplier"] = yaml::Number(o.update.chi2_multiplier);
  u["min_track_clones"] = o.update.min_track_clones;
  u["compression"] = estimation::UpdateCompressionName(o.update.compression);
  const estimation::TriangulationOptions& tri = o.update.triangulation;
  YAML::Node t;
  t["max_iterations"] = tri.max_iterations;
  t["max_condition"] = yaml::Number(tri.max_condition);
  t["min_depth"] = yaml::Number(tri.min_depth);
  t["max_depth"] = yaml::Number(tri.max_depth);
  t["max_rms_reprojection_error"] = yaml::Number(tri.max_rms_reprojection_error);
  u["triangulation"] = t;
  node["update"] = u;
  return node;
}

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
  if (has_pose) {
    const YAML::Node pose = node["pose_ekf"];
    const std::string at = yaml::Field(where, "pose_ekf");
    yaml::CheckKeys(pose, at, {"chi2_gate", "chi2_confidence", "noise_scale"});
    if (pose["chi2_gate"]) {
      o.pose_ekf.chi2_gate = yaml::ReadBool(pose["chi2_gate"], yaml::Field(at, "chi2_gate"));
    }
    if (pose["chi2_confidence"]) {
      o.pose_ekf.chi2_confidence =
          yaml::ReadDouble(pose["chi2_confidence"], yaml::Field(at, "chi2_confidence"));
    }
    if (pose["noise_scale"]) {
      o.pose_ekf.noise_scale =
          yaml::ReadDouble(pose["noise_scale"], yaml::Field(at, "noise_scale"));
    }
  }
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
  YAML::Node node = ToYaml(shared);
  YAML::Node pose;
  pose["chi2_gate"] = o.pose_ekf.chi2_gate;
  pose["chi2_confidence"] = yaml::Number(o.pose_ekf.chi2_confidence);
  pose["noise_scale"] = yaml::Number(o.pose_ekf.noise_scale);
  node["pose_ekf"] = pose;
  return node;
}

}  // namespace oat::config
