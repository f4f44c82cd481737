#include "oat/config/observability_config.h"

#include "oat/common/error.h"
#include "oat/common/yaml.h"
#include "oat/sensor/dataset.h"

namespace oat::config {
namespace {

void ReadDouble(const YAML::Node& node, std::string_view where, const char* key, double* value) {
  if (node[key]) *value = yaml::ReadDouble(node[key], yaml::Field(where, key));
}

}  // namespace

std::string_view LieMethodName(LieMethod method) {
  switch (method) {
    case LieMethod::kAuto:
      return "auto";
    case LieMethod::kGeneric:
      return "generic";
    case LieMethod::kClosedForm:
      return "closed_form";
  }
  return "auto";
}

LieMethod ParseLieMethod(std::string_view text, std::string_view field) {
  if (text == "auto") return LieMethod::kAuto;
  if (text == "generic") return LieMethod::kGeneric;
  if (text == "closed_form") return LieMethod::kClosedForm;
  throw Error(std::string(field) + " = '" + std::string(text) +
              "': expected auto, generic or closed_form");
}

ObservabilityOptions ReadObservabilityOptions(const YAML::Node& node, std::string_view where,
                                              ObservabilityOptions o) {
  for (const char* moved : {"imu_rate", "camera_rate", "imu_noise", "prior",
                            "measurement_position_sigma", "measurement_orientation_sigma"}) {
    if (node[moved]) {
      throw Error(yaml::Field(where, moved) +
                  ": the sensor rig's figures are no longer observability options; give them "
                  "in the rig: (imu, camera, pose_sensor, extrinsics) and prior: sections");
    }
  }
  yaml::CheckKeys(node, where,
                  {"method", "order", "window", "lie_method", "selection", "metric",
                   "weight_by_measurement_noise"});
  const auto field = [&](const char* key) { return yaml::Field(where, key); };
  if (node["method"]) {
    o.method =
        ParseInformationMethod(yaml::ReadString(node["method"], field("method")), field("method"));
  }
  if (node["order"]) o.order = yaml::ReadInt(node["order"], field("order"));
  ReadDouble(node, where, "window", &o.window);
  if (node["lie_method"]) {
    o.lie_method = ParseLieMethod(yaml::ReadString(node["lie_method"], field("lie_method")),
                                  field("lie_method"));
  }
  if (node["selection"]) {
    const YAML::Node s = node["selection"];
    if (!s.IsSequence()) throw Error(field("selection") + ": expected a list of block names");
    o.selection.clear();
    for (size_t i = 0; i < s.size(); ++i) {
      o.selection.push_back(
          yaml::ReadString(s[i], field("selection") + "[" + std::to_string(i) + "]"));
    }
  }
  if (node["metric"]) {
    const YAML::Node m = node["metric"];
    const std::string w = field("metric");
    yaml::CheckKeys(m, w, {"kind", "marginal", "log_det_epsilon", "marginal_regularization"});
    if (m["kind"]) {
      o.metric.kind = ParseMetricKind(yaml::ReadString(m["kind"], yaml::Field(w, "kind")),
                                      yaml::Field(w, "kind"));
    }
    if (m["marginal"])
      o.metric.marginal = yaml::ReadBool(m["marginal"], yaml::Field(w, "marginal"));
    ReadDouble(m, w, "log_det_epsilon", &o.metric.log_det_epsilon);
    ReadDouble(m, w, "marginal_regularization", &o.metric.marginal_regularization);
  }
  if (node["weight_by_measurement_noise"]) {
    o.weight_by_measurement_noise =
        yaml::ReadBool(node["weight_by_measurement_noise"], field("weight_by_measurement_noise"));
  }
  std::string error;
  if (!o.IsValid(&error)) throw Error(yaml::Field(where, error));
  return o;
}

YAML::Node ToYaml(const ObservabilityOptions& o) {
  YAML::Node node;
  node["method"] = std::string(InformationMethodName(o.method));
  node["order"] = o.order;
  node["window"] = yaml::Number(o.window);
  node["lie_method"] = std::string(LieMethodName(o.lie_method));
  YAML::Node selection(YAML::NodeType::Sequence);
  for (const std::string& s : o.selection) selection.push_back(s);
  selection.SetStyle(YAML::EmitterStyle::Flow);
  node["selection"] = selection;
  YAML::Node metric;
  metric["kind"] = std::string(MetricKindName(o.metric.kind));
  metric["marginal"] = o.metric.marginal;
  metric["log_det_epsilon"] = yaml::Number(o.metric.log_det_epsilon);
  metric["marginal_regularization"] = yaml::Number(o.metric.marginal_regularization);
  node["metric"] = metric;
  node["weight_by_measurement_noise"] = o.weight_by_measurement_noise;
  return node;
}

sensor::Calibration ReadRig(const YAML::Node& node, std::string_view where,
                            sensor::Calibration rig) {
  const std::string at(where);
  yaml::CheckKeys(node, at, {"imu", "camera", "pose_sensor", "extrinsics"});
  sensor::ReadCalibrationSections(node, at, false, &rig);
  try {
    rig.Validate();
  } catch (const Error& e) {
    throw Error(yaml::Field(at, e.what()));
  }
  return rig;
}

YAML::Node RigToYaml(const sensor::Calibration& rig) {
  return sensor::CalibrationSectionsToYaml(rig);
}

sensor::PriorStdDevs ReadPrior(const YAML::Node& node, std::string_view where,
                               sensor::PriorStdDevs p) {
  yaml::CheckKeys(node, where, {"position", "orientation", "velocity", "gyro_bias", "accel_bias"});
  ReadDouble(node, where, "position", &p.position);
  ReadDouble(node, where, "orientation", &p.orientation);
  ReadDouble(node, where, "velocity", &p.velocity);
  ReadDouble(node, where, "gyro_bias", &p.gyro_bias);
  ReadDouble(node, where, "accel_bias", &p.accel_bias);
  p.Validate(std::string(where));
  return p;
}

YAML::Node ToYaml(const sensor::PriorStdDevs& p) {
  YAML::Node node;
  node["position"] = yaml::Number(p.position);
  node["orientation"] = yaml::Number(p.orientation);
  node["velocity"] = yaml::Number(p.velocity);
  node["gyro_bias"] = yaml::Number(p.gyro_bias);
  node["accel_bias"] = yaml::Number(p.accel_bias);
  return node;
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
  if (root["rig"]) *rig = ReadRig(root["rig"], yaml::Field(where, "rig"), *rig);
  if (root["prior"]) *prior = ReadPrior(root["prior"], yaml::Field(where, "prior"), *prior);
}

}  // namespace oat::config
