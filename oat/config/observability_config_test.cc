#include "oat/config/observability_config.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "oat/common/yaml.h"

namespace oat::config {
namespace {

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
  o.imu_noise.gyro = 1e-3;
  o.prior.p_IC = 0.1;
  o.lie_method = LieMethod::kGeneric;
  const std::string text = yaml::Emit(ToYaml(o));
  const ObservabilityOptions back = ReadObservabilityOptions(yaml::Parse(text, "t"), "o");
  EXPECT_EQ(yaml::Emit(ToYaml(back)), text);
  EXPECT_EQ(back.selection, o.selection);
  EXPECT_EQ(back.metric.kind, MetricKind::kLogDet);
  EXPECT_EQ(back.lie_method, LieMethod::kGeneric);
  EXPECT_EQ(back.prior.p_IC, 0.1);
}

TEST(ObservabilityConfigTest, ExtrinsicsAreNormalised) {
  const Extrinsics e =
      ReadExtrinsics(yaml::Parse("p_IC: [0.1, 0, 0]\nq_IC: [0, 0, 0, 2]", "t"), "nominal");
  EXPECT_EQ(e.p_IC, Eigen::Vector3d(0.1, 0, 0));
  EXPECT_NEAR(e.q_IC.w(), 1.0, 1e-15);
  EXPECT_THROW(ReadExtrinsics(yaml::Parse("q_IC: [0, 0, 0, 0]", "t"), "nominal"), Error);
}

TEST(ObservabilityConfigTest, BadConfigNamesTheField) {
  EXPECT_THAT(ObservabilityErrorOf("methd: stochastic"),
              HasSubstr("observability.methd: unknown key"));
  EXPECT_THAT(ObservabilityErrorOf("method: random"), HasSubstr("observability.method = 'random'"));
  EXPECT_THAT(ObservabilityErrorOf("metric: {kind: max_eig}"), HasSubstr("max_eig"));
  EXPECT_THAT(ObservabilityErrorOf("selection: [p_CI]"), HasSubstr("unknown block 'p_CI'"));
  EXPECT_THAT(ObservabilityErrorOf("order: 7"), HasSubstr("order = 7"));
  EXPECT_THAT(ObservabilityErrorOf("window: .nan"), HasSubstr("observability.window = '.nan'"));
  EXPECT_THAT(ObservabilityErrorOf("prior: {p_IC: -1}\nmethod: stochastic"),
              HasSubstr("prior.p_IC = -1"));
  EXPECT_THAT(ObservabilityErrorOf("metric: {marginal: maybe}"),
              HasSubstr("metric.marginal = 'maybe'"));
}

}  // namespace
}  // namespace oat::config
