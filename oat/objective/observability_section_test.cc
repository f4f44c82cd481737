#include "oat/objective/observability_section.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "oat/common/yaml.h"
#include "oat/common/yaml_archive.h"

namespace oat {
namespace {

// The section's reader and writer: its field list's (oat/common/yaml_archive.h).
sensor::Calibration ReadRig(const YAML::Node& node, std::string_view where,
                            sensor::Calibration defaults = {}) {
  return ReadValidated(node, where, defaults);
}
sensor::PriorStdDevs ReadPrior(const YAML::Node& node, std::string_view where,
                               sensor::PriorStdDevs defaults = {}) {
  return ReadValidated(node, where, defaults);
}
YAML::Node RigToYaml(const sensor::Calibration& rig) { return WriteYaml(rig); }
template <typename T>
YAML::Node ToYaml(const T& options) {
  return WriteYaml(options);
}

using ::testing::HasSubstr;

std::string ObservabilityErrorOf(const std::string& text) {
  try {
    ReadObservabilityOptions(yaml::Parse(text, "cfg"), "observability");
  } catch (const Error& e) {
    return e.what();
  }
  ADD_FAILURE() << "expected an error for " << text;
  return "";
}

TEST(ObservabilityConfigTest, ResolvedOptionsRoundTrip) {
  ObservabilityOptions o;
  o.method = InformationMethod::kStochastic;
  o.order = 3;
  o.selection = {"p_IC", "q_IC"};
  o.metric.kind = MetricKind::kLogDet;
  o.metric.marginal = true;
  o.weight_by_measurement_noise = true;
  const std::string text = yaml::Emit(ToYaml(o));
  const ObservabilityOptions back = ReadObservabilityOptions(yaml::Parse(text, "t"), "o");
  EXPECT_EQ(yaml::Emit(ToYaml(back)), text);
  EXPECT_EQ(back.selection, o.selection);
  EXPECT_EQ(back.metric.kind, MetricKind::kLogDet);
  EXPECT_TRUE(back.weight_by_measurement_noise);
}

TEST(ObservabilityConfigTest, RigAndPriorSectionsRoundTrip) {
  const YAML::Node root = yaml::Parse(
      "rig:\n"
      "  imu: {rate: 200, gyro_noise_density: 1e-3}\n"
      "  extrinsics: {initial: {p_IC: [0.1, 0, 0], q_IC: [-0.5, 0.5, -0.5, 0.5]}}\n"
      "prior: {velocity: 0.5}\n",
      "t");
  ObservabilityOptions options;
  sensor::Calibration rig;
  sensor::PriorStdDevs prior;
  ReadObservabilitySections(root, "t:", &options, &rig, &prior);
  EXPECT_EQ(rig.imu_rate, 200.0);
  EXPECT_EQ(rig.imu_noise.gyro_noise_density, 1e-3);
  EXPECT_EQ(rig.imu_noise.accel_noise_density, sensor::ImuNoise{}.accel_noise_density);
  EXPECT_EQ(rig.T_IC_initial.p, Eigen::Vector3d(0.1, 0, 0));
  EXPECT_EQ(prior.velocity, 0.5);
  EXPECT_EQ(prior.position, sensor::PriorStdDevs{}.position);
  // What is written reads back to the same text.
  const std::string text = yaml::Emit(RigToYaml(rig)) + yaml::Emit(ToYaml(prior));
  const sensor::Calibration rig_back = ReadRig(yaml::Parse(yaml::Emit(RigToYaml(rig)), "t"), "r");
  const sensor::PriorStdDevs prior_back =
      ReadPrior(yaml::Parse(yaml::Emit(ToYaml(prior)), "t"), "p");
  EXPECT_EQ(yaml::Emit(RigToYaml(rig_back)) + yaml::Emit(ToYaml(prior_back)), text);
}

TEST(ObservabilityConfigTest, MovedKeysSayWhereTheyWent) {
  ObservabilityOptions options;
  sensor::Calibration rig;
  sensor::PriorStdDevs prior;
  const auto error = [&](const std::string& text) {
    try {
      ReadObservabilitySections(yaml::Parse(text, "t"), "cfg:", &options, &rig, &prior);
    } catch (const Error& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  EXPECT_THAT(error("nominal_extrinsics: {p_IC: [0, 0, 0]}"), HasSubstr("rig: {extrinsics:"));
  EXPECT_THAT(error("observability: {imu_noise: {gyro: 1}}"), HasSubstr("observability.imu_noise"));
  EXPECT_THAT(error("observability: {imu_noise: {gyro: 1}}"), HasSubstr("rig:"));
  EXPECT_THAT(error("rig: {imu: {rate: -4}}"), HasSubstr("imu.rate = -4"));
  // Removed, not moved: the objective ignored it (issue 29).
  EXPECT_THAT(error("observability: {lie_method: auto}"),
              HasSubstr("cfg: observability.lie_method: removed"));
  EXPECT_THAT(error("rig: {imu_noise: {}}"), HasSubstr("rig.imu_noise: unknown key"));
  EXPECT_THAT(error("prior: {velocity: 0}"), HasSubstr("prior.velocity = 0"));
  // Found by fuzz/config_fuzzer: a scalar where the section's map belongs escaped as
  // YAML::BadSubscript (an "internal error"), not a message naming the section.
  EXPECT_THAT(error("observability: 5"), HasSubstr("cfg: observability"));
  EXPECT_THAT(error("observability: [1, 2]"), HasSubstr("cfg: observability"));
}

TEST(ObservabilityConfigTest, BadConfigNamesTheField) {
  EXPECT_THAT(ObservabilityErrorOf("methd: stochastic"),
              HasSubstr("observability.methd: unknown key"));
  EXPECT_THAT(ObservabilityErrorOf("method: random"), HasSubstr("observability.method = 'random'"));
  EXPECT_THAT(ObservabilityErrorOf("metric: {kind: max_eig}"), HasSubstr("max_eig"));
  EXPECT_THAT(ObservabilityErrorOf("selection: [p_CI]"), HasSubstr("unknown block 'p_CI'"));
  EXPECT_THAT(ObservabilityErrorOf("order: 7"), HasSubstr("order = 7"));
  EXPECT_THAT(ObservabilityErrorOf("window: .nan"), HasSubstr("observability.window = '.nan'"));
  EXPECT_THAT(ObservabilityErrorOf("metric: {marginal: maybe}"),
              HasSubstr("metric.marginal = 'maybe'"));
}

}  // namespace
}  // namespace oat
