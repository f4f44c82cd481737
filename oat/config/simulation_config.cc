#include "oat/config/simulation_config.h"

#include "oat/common/error.h"
#include "oat/common/yaml.h"

namespace oat::config {

sim::SimulationOptions ReadSimulationOptions(const YAML::Node& node, std::string_view where_view,
                                             sim::SimulationOptions o) {
  const std::string where(where_view);
  yaml::CheckKeys(node, where,
                  {"model_file", "sensor", "seed", "landmarks_per_frame", "min_depth", "max_depth",
                   "max_spawn_attempts", "initial_gyro_bias", "initial_accel_bias", "imu", "camera",
                   "pose_sensor", "extrinsics", "controller"});
  const auto field = [&](const char* key) { return yaml::Field(where, key); };
  if (node["model_file"]) o.model_file = yaml::ReadString(node["model_file"], field("model_file"));
  if (node["sensor"]) {
    o.calibration.mode =
        sensor::ParseSensorMode(yaml::ReadString(node["sensor"], field("sensor")), field("sensor"));
  }
  if (node["seed"]) o.seed = yaml::ReadUint64(node["seed"], field("seed"));
  if (node["landmarks_per_frame"]) {
    o.camera.landmarks_per_frame =
        yaml::ReadInt(node["landmarks_per_frame"], field("landmarks_per_frame"));
  }
  if (node["min_depth"])
    o.camera.min_depth = yaml::ReadDouble(node["min_depth"], field("min_depth"));
  if (node["max_depth"])
    o.camera.max_depth = yaml::ReadDouble(node["max_depth"], field("max_depth"));
  if (node["max_spawn_attempts"]) {
    o.camera.max_spawn_attempts =
        yaml::ReadInt(node["max_spawn_attempts"], field("max_spawn_attempts"));
  }
  if (node["initial_gyro_bias"]) {
    o.initial_gyro_bias =
        yaml::ReadVector(node["initial_gyro_bias"], field("initial_gyro_bias"), 3);
  }
  if (node["initial_accel_bias"]) {
    o.initial_accel_bias =
        yaml::ReadVector(node["initial_accel_bias"], field("initial_accel_bias"), 3);
  }
  // The initial guess is drawn from the seed unless the file gives it.
  const bool has_initial =
      node["extrinsics"] && node["extrinsics"].IsMap() && node["extrinsics"]["initial"];
  sensor::ReadCalibrationSections(node, where, false, &o.calibration);
  if (has_initial) o.initial_extrinsics = o.calibration.T_IC_initial;
  if (const YAML::Node c = node["controller"]) {
    const std::string at = field("controller");
    yaml::CheckKeys(c, at,
                    {"position_gain", "velocity_gain", "attitude_gain", "angular_rate_gain",
                     "drag_compensation"});
    const auto gain = [&](const char* key, Eigen::Vector3d* v) {
      if (c[key]) *v = yaml::ReadVector(c[key], yaml::Field(at, key), 3);
    };
    gain("position_gain", &o.controller.position_gain);
    gain("velocity_gain", &o.controller.velocity_gain);
    gain("attitude_gain", &o.controller.attitude_gain);
    gain("angular_rate_gain", &o.controller.angular_rate_gain);
    if (c["drag_compensation"]) {
      o.controller.drag_compensation =
          yaml::ReadBool(c["drag_compensation"], yaml::Field(at, "drag_compensation"));
    }
  }
  try {
    o.Validate();
  } catch (const Error& e) {
    throw Error(yaml::Field(where, e.what()));
  }
  return o;
}

YAML::Node ToYaml(const sim::SimulationOptions& o) {
  YAML::Node node;
  node["model_file"] = o.model_file;
  node["sensor"] = sensor::SensorModeName(o.calibration.mode);
  node["seed"] = o.seed;
  node["landmarks_per_frame"] = o.camera.landmarks_per_frame;
  node["min_depth"] = yaml::Number(o.camera.min_depth);
  node["max_depth"] = yaml::Number(o.camera.max_depth);
  node["max_spawn_attempts"] = o.camera.max_spawn_attempts;
  node["initial_gyro_bias"] = yaml::VectorNode(o.initial_gyro_bias);
  node["initial_accel_bias"] = yaml::VectorNode(o.initial_accel_bias);
  sensor::Calibration calibration = o.calibration;
  if (o.initial_extrinsics) calibration.T_IC_initial = *o.initial_extrinsics;
  YAML::Node sections = sensor::CalibrationSectionsToYaml(calibration);
  if (!o.initial_extrinsics) sections["extrinsics"].remove("initial");
  for (const char* key : {"imu", "camera", "pose_sensor", "extrinsics"}) node[key] = sections[key];
  YAML::Node c;
  c["position_gain"] = yaml::VectorNode(o.controller.position_gain);
  c["velocity_gain"] = yaml::VectorNode(o.controller.velocity_gain);
  c["attitude_gain"] = yaml::VectorNode(o.controller.attitude_gain);
  c["angular_rate_gain"] = yaml::VectorNode(o.controller.angular_rate_gain);
  c["drag_compensation"] = o.controller.drag_compensation;
  node["controller"] = c;
  return node;
}

}  // namespace oat::config
