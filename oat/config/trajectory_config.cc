#include "oat/config/trajectory_config.h"

#include "oat/common/error.h"
#include "oat/common/yaml.h"

namespace oat::config {
namespace {

void ReadVector4(const YAML::Node& node, std::string_view where, const char* key,
                 Eigen::Vector4d* value) {
  if (node[key]) *value = yaml::ReadVector(node[key], yaml::Field(where, key), 4);
}

}  // namespace

MotionLimits ReadMotionLimits(const YAML::Node& node, std::string_view where, MotionLimits limits) {
  yaml::CheckKeys(node, where, {"v_max", "a_max", "epsilon"});
  ReadVector4(node, where, "v_max", &limits.v_max);
  ReadVector4(node, where, "a_max", &limits.a_max);
  ReadVector4(node, where, "epsilon", &limits.epsilon);
  std::string error;
  if (!limits.IsValid(&error)) throw Error(yaml::Field(where, error));
  return limits;
}

YAML::Node ToYaml(const MotionLimits& limits) {
  YAML::Node node;
  node["v_max"] = yaml::VectorNode(limits.v_max);
  node["a_max"] = yaml::VectorNode(limits.a_max);
  node["epsilon"] = yaml::VectorNode(limits.epsilon);
  return node;
}

RandomTrajectoryOptions ReadRandomTrajectoryOptions(const YAML::Node& node, std::string_view where,
                                                    RandomTrajectoryOptions o) {
  yaml::CheckKeys(node, where,
                  {"seed", "order", "num_control_points", "knot_spacing", "t0", "start", "end_min",
                   "end_max", "excursion", "shrink", "max_attempts", "limits"});
  const auto field = [&](const char* key) { return yaml::Field(where, key); };
  if (node["seed"]) o.seed = yaml::ReadUint64(node["seed"], field("seed"));
  if (node["order"]) o.order = yaml::ReadInt(node["order"], field("order"));
  if (node["num_control_points"]) {
    o.num_control_points = yaml::ReadInt(node["num_control_points"], field("num_control_points"));
  }
  if (node["knot_spacing"]) {
    o.knot_spacing = yaml::ReadDouble(node["knot_spacing"], field("knot_spacing"));
  }
  if (node["t0"]) o.t0 = yaml::ReadDouble(node["t0"], field("t0"));
  ReadVector4(node, where, "start", &o.start);
  ReadVector4(node, where, "end_min", &o.end_min);
  ReadVector4(node, where, "end_max", &o.end_max);
  ReadVector4(node, where, "excursion", &o.excursion);
  if (node["shrink"]) o.shrink = yaml::ReadDouble(node["shrink"], field("shrink"));
  if (node["max_attempts"]) {
    o.max_attempts = yaml::ReadInt(node["max_attempts"], field("max_attempts"));
  }
  if (node["limits"]) o.limits = ReadMotionLimits(node["limits"], field("limits"), o.limits);
  std::string error;
  if (!o.IsValid(&error)) throw Error(yaml::Field(where, error));
  return o;
}

YAML::Node ToYaml(const RandomTrajectoryOptions& o) {
  YAML::Node node;
  node["seed"] = o.seed;
  node["order"] = o.order;
  node["num_control_points"] = o.num_control_points;
  node["knot_spacing"] = yaml::Number(o.knot_spacing);
  node["t0"] = yaml::Number(o.t0);
  node["start"] = yaml::VectorNode(o.start);
  node["end_min"] = yaml::VectorNode(o.end_min);
  node["end_max"] = yaml::VectorNode(o.end_max);
  node["excursion"] = yaml::VectorNode(o.excursion);
  node["shrink"] = yaml::Number(o.shrink);
  node["max_attempts"] = o.max_attempts;
  node["limits"] = ToYaml(o.limits);
  return node;
}

}  // namespace oat::config
