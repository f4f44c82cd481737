#include "oat/config/estimation_config.h"

#include "oat/common/error.h"
#include "oat/common/yaml.h"
#include "oat/config/observability_config.h"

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
  if (const YAML::Node p = node["prior"])
    o.prior = ReadPrior(p, yaml::Field(where, "prior"), o.prior);
  if (const YAML::Node p = node["propagation"]) {
    const std::string at = yaml::Field(where, "propagation");
    yaml::CheckKeys(p, at, {"max_imu_gap_periods", "gap_noise_inflation", "noise_scale"});
    number(p, at, "max_imu_gap_periods", &o.propagation.max_imu_gap_periods);
    number(p, at, "gap_noise_inflation", &o.propagation.gap_noise_inflation);
    number(p, at, "noise_scale", &o.propagation.noise_scale);
  }
  if (const YAML::Node u = node["update"]) {
    const std::string at = yaml::Field(where, "update");
    yaml::CheckKeys(u, at, {"chi2_confidence", "chi2_multiplier", "min_track_clones"});
    number(u, at, "chi2_confidence", &o.update.chi2_confidence);
    number(u, at, "chi2_multiplier", &o.update.chi2_multiplier);
    integer(u, at, "min_track_clones", &o.update.min_track_clones);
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
  node["prior"] = ToYaml(o.prior);
  YAML::Node g;
  g["max_imu_gap_periods"] = yaml::Number(o.propagation.max_imu_gap_periods);
  g["gap_noise_inflation"] = yaml::Number(o.propagation.gap_noise_inflation);
  g["noise_scale"] = yaml::Number(o.propagation.noise_scale);
  node["propagation"] = g;
  YAML::Node u;
  u["chi2_confidence"] = yaml::Number(o.update.chi2_confidence);
  u["chi2_multiplier"] = yaml::Number(o.update.chi2_multiplier);
  u["min_track_clones"] = o.update.min_track_clones;
  node["update"] = u;
  return node;
}

}  // namespace oat::config
