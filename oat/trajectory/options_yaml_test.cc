#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "oat/common/yaml.h"
#include "oat/common/yaml_archive.h"
#include "oat/trajectory/random_trajectory.h"

namespace oat {
namespace {

// The section's reader and writer: its field list's (oat/common/yaml_archive.h).
RandomTrajectoryOptions ReadRandomTrajectoryOptions(const YAML::Node& node, std::string_view where,
                                                    RandomTrajectoryOptions defaults = {}) {
  return ReadValidated(node, where, defaults);
}
template <typename T>
YAML::Node ToYaml(const T& options) {
  return WriteYaml(options);
}

using ::testing::HasSubstr;

std::string TrajectoryErrorOf(const std::string& text) {
  try {
    ReadRandomTrajectoryOptions(yaml::Parse(text, "cfg"), "random_trajectory");
  } catch (const Error& e) {
    return e.what();
  }
  ADD_FAILURE() << "expected an error for " << text;
  return "";
}

TEST(TrajectoryConfigTest, ResolvedOptionsRoundTrip) {
  RandomTrajectoryOptions o;
  o.seed = 12345678901234ull;
  o.knot_spacing = 0.1;
  o.start << 0.1, 0.2, 1.3, 0.4;
  o.limits.a_max << 1, 2, 3, 4;
  const YAML::Node emitted = yaml::Parse(yaml::Emit(ToYaml(o)), "emitted");
  const RandomTrajectoryOptions back = ReadRandomTrajectoryOptions(emitted, "r");
  EXPECT_EQ(back.seed, o.seed);
  EXPECT_EQ(back.knot_spacing, o.knot_spacing);
  EXPECT_EQ(back.start, o.start);
  EXPECT_EQ(back.limits.a_max, o.limits.a_max);
  EXPECT_EQ(back.limits.v_max, o.limits.v_max);
  EXPECT_EQ(back.end_max, o.end_max);
  EXPECT_EQ(yaml::Emit(ToYaml(back)), yaml::Emit(ToYaml(o)));
}

TEST(TrajectoryConfigTest, PartialConfigKeepsDefaults) {
  const RandomTrajectoryOptions o =
      ReadRandomTrajectoryOptions(yaml::Parse("seed: 4\nlimits: {v_max: [1, 1, 1, 1]}", "c"), "r");
  EXPECT_EQ(o.seed, 4u);
  EXPECT_EQ(o.limits.v_max, Eigen::Vector4d::Ones());
  EXPECT_EQ(o.limits.a_max, MotionLimits{}.a_max);
  EXPECT_EQ(o.num_control_points, 15);
}

TEST(TrajectoryConfigTest, BadConfigNamesTheField) {
  EXPECT_THAT(TrajectoryErrorOf("sede: 1"), HasSubstr("random_trajectory.sede: unknown key"));
  EXPECT_THAT(TrajectoryErrorOf("order: 2.5"), HasSubstr("random_trajectory.order = '2.5'"));
  EXPECT_THAT(TrajectoryErrorOf("limits: {v_max: [1, 1, .nan, 1]}"),
              HasSubstr("random_trajectory.limits.v_max[2] = '.nan'"));
  EXPECT_THAT(TrajectoryErrorOf("limits: {a_max: [1, 1, -1, 1]}"),
              HasSubstr("random_trajectory.limits.a_max[z] = -1"));
  EXPECT_THAT(TrajectoryErrorOf("num_control_points: 3"),
              HasSubstr("random_trajectory.num_control_points = 3"));
  EXPECT_THAT(TrajectoryErrorOf("start: [0, 0]"), HasSubstr("random_trajectory.start: expected 4"));
}

}  // namespace
}  // namespace oat
