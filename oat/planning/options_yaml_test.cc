#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "oat/common/yaml.h"
#include "oat/common/yaml_archive.h"
#include "oat/planning/planner.h"

namespace oat {
namespace {

// The section's reader and writer: its field list's (oat/common/yaml_archive.h).
PlannerOptions ReadPlannerOptions(const YAML::Node& node, std::string_view where,
                                  PlannerOptions defaults = {}) {
  return ReadValidated(node, where, defaults);
}
YAML::Node ToYaml(const PlannerOptions& options) { return WriteYaml(options); }

using ::testing::HasSubstr;

TEST(PlanningConfigTest, ResolvedOptionsRoundTrip) {
  PlannerOptions o;
  o.method = PlannerMethod::kMinimumAcceleration;
  o.acceleration_weight = 0.25;
  o.fix_yaw = true;
  o.solver.max_iterations = 42;
  o.limits.v_max << 1, 2, 3, 4;
  const std::string text = yaml::Emit(ToYaml(o));
  const PlannerOptions back = ReadPlannerOptions(yaml::Parse(text, "t"), "planner");
  EXPECT_EQ(yaml::Emit(ToYaml(back)), text);
  EXPECT_EQ(back.method, PlannerMethod::kMinimumAcceleration);
  EXPECT_EQ(back.solver.max_iterations, 42);
  EXPECT_TRUE(back.fix_yaw);
}

TEST(PlanningConfigTest, BadConfigNamesTheField) {
  const auto error = [](const std::string& text) {
    try {
      ReadPlannerOptions(yaml::Parse(text, "t"), "planner");
    } catch (const Error& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  EXPECT_THAT(error("method: fastest"), HasSubstr("planner.method = 'fastest'"));
  EXPECT_THAT(error("solver: {tolerence: 1}"), HasSubstr("planner.solver.tolerence: unknown key"));
  EXPECT_THAT(error("solver: {tolerance: -1}"), HasSubstr("solver.tolerance = -1"));
  EXPECT_THAT(error("acceleration_weight: .inf"), HasSubstr("acceleration_weight = '.inf'"));
  EXPECT_THAT(error("fix_yaw: 3"), HasSubstr("planner.fix_yaw = '3'"));
}

}  // namespace
}  // namespace oat
