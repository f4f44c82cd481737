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
  yaml::CheckKeys(node, where,
                  {"method", "order", "window", "lie_method", "selection", "metric", "imu_rate",
                   "camera_rate", "imu_noise", "prior", "weight_by_measurement_noise",
                   "measurement_position_sigma", "measurement_orientation_sigma"});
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
  ReadDouble(node, where, "imu_rate", &o.imu_rate);
  ReadDouble(node, where, "camera_rate", &o.camera_rate);
  if (node["imu_noise"]) {
    const YAML::Node n = node["imu_noise"];
    const std::string w = field("imu_noise");
    yaml::CheckKeys(n, w, {"gyro", "accel", "gyro_bias", "accel_bias"});
    ReadDouble(n, w, "gyro", &o.imu_noise.gyro);
    ReadDouble(n, w, "accel", &o.imu_noise.accel);
    ReadDouble(n, w, "gyro_bias", &o.imu_noise.gyro_bias);
    ReadDouble(n, w, "accel_bias", &o.imu_noise.accel_bias);
  }
  if (node["prior"]) {
    const YAML::Node p = node["prior"];
    const std::string w = field("prior");
    yaml::CheckKeys(
        p, w, {"position", "orientation", "velocity", "gyro_bias", "accel_bias", "p_IC", "q_IC"});
    ReadDouble(p, w, "position", &o.prior.position);
    ReadDouble(p, w, "orientation", &o.prior.orientation);
    ReadDouble(p, w, "velocity", &o.prior.velocity);
    ReadDouble(p, w, "gyro_bias", &o.prior.gyro_bias);
    ReadDouble(p, w, "accel_bias", &o.prior.accel_bias);
    ReadDouble(p, w, "p_IC", &o.prior.p_IC);
    ReadDouble(p, w, "q_IC", &o.prior.q_IC);
  }
  if (node["weight_by_measurement_noise"]) {
    o.weight_by_measurement_noise =
        yaml::ReadBool(node["weight_by_measurement_noise"], field("weight_by_measurement_noise"));
  }
  ReadDouble(node, where, "measurement_position_sigma", &o.measurement_position_sigma);
  ReadDouble(node, where, "measurement_orientation_sigma", &o.measurement_orientation_sigma);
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
  node["imu_rate"] = yaml::Number(o.imu_rate);
  node["camera_rate"] = yaml::Number(o.camera_rate);
  YAML::Node noise;
  noise["gyro"] = yaml::Number(o.imu_noise.gyro);
  noise["accel"] = yaml::Number(o.imu_noise.accel);
  noise["gyro_bias"] = yaml::Number(o.imu_noise.gyro_bias);
  noise["accel_bias"] = yaml::Number(o.imu_noise.accel_bias);
  node["imu_noise"] = noise;
  YAML::Node prior;
  prior["position"] = yaml::Number(o.prior.position);
  prior["orientation"] = yaml::Number(o.prior.orientation);
  prior["velocity"] = yaml::Number(o.prior.velocity);
  prior["gyro_bias"] = yaml::Number(o.prior.gyro_bias);
  prior["accel_bias"] = yaml::Number(o.prior.accel_bias);
  prior["p_IC"] = yaml::Number(o.prior.p_IC);
  prior["q_IC"] = yaml::Number(o.prior.q_IC);
  node["prior"] = prior;
  node["weight_by_measurement_noise"] = o.weight_by_measurement_noise;
  node["measurement_position_sigma"] = yaml::Number(o.measurement_position_sigma);
  node["measurement_orientation_sigma"] = yaml::Number(o.measurement_orientation_sigma);
  return node;
}

Extrinsics ReadExtrinsics(const YAML::Node& node, std::string_view where, Extrinsics e) {
  yaml::CheckKeys(node, where, {"p_IC", "q_IC"});
  if (node["p_IC"]) e.p_IC = yaml::ReadVector(node["p_IC"], yaml::Field(where, "p_IC"), 3);
  if (node["q_IC"]) {
    const Eigen::Vector4d q = yaml::ReadVector(node["q_IC"], yaml::Field(where, "q_IC"), 4);
    if (!(q.norm() > 1e-9)) {
      throw Error(yaml::Field(where, "q_IC") + ": must be a non-zero quaternion (x, y, z, w)");
    }
    e.q_IC = Eigen::Quaterniond(q.normalized());
  }
  return e;
}

void ReadObservabilitySections(const YAML::Node& root, std::string_view where,
                               ObservabilityOptions* options, Extrinsics* nominal) {
  if (root["observability"]) {
    *options = ReadObservabilityOptions(root["observability"], yaml::Field(where, "observability"),
                                        *options);
  }
  if (root["nominal_extrinsics"]) {
    *nominal = ReadExtrinsics(root["nominal_extrinsics"], yaml::Field(where, "nominal_extrinsics"),
                              *nominal);
  }
}

YAML::Node ToYaml(const Extrinsics& e) { return sensor::ExtrinsicsToYaml({e.p_IC, e.q_IC}); }

}  // namespace oat::config
