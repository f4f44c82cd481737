#include "oat/trajectory/trajectory_io.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <filesystem>

#include "oat/common/file_io.h"
#include "oat/trajectory/random_trajectory.h"

namespace oat {
namespace {

using ::testing::HasSubstr;

std::string ParseError(const std::string& text) {
  try {
    ParseTrajectoryYaml(text, "t.yaml");
  } catch (const Error& e) {
    return e.what();
  }
  ADD_FAILURE() << "expected an error for:\n" << text;
  return "";
}

const char* const kValid =
    "order: 2\nknot_spacing: 0.5\nt0: 0\ncontrol_points:\n  - [0, 0, 1, 0]\n  - [1, 0, 1, 0]\n";

TEST(TrajectoryIoTest, YamlRoundTripIsExact) {
  RandomTrajectoryOptions options;
  options.seed = 3;
  options.t0 = 0.1;  // not exactly representable
  const FlatTrajectory<double> traj = GenerateRandomTrajectory(options).trajectory;
  const std::string path =
      (std::filesystem::temp_directory_path() / "oat_trajectory_io_test.yaml").string();
  YAML::Node metadata;
  metadata["generator"] = "random";
  WriteTrajectoryFile(path, traj, metadata);
  const FlatTrajectory<double> back = ReadTrajectoryFile(path);
  EXPECT_EQ(back.order(), traj.order());
  EXPECT_EQ(back.t0(), traj.t0());
  EXPECT_EQ(back.knot_spacing(), traj.knot_spacing());
  EXPECT_EQ(back.control_points(), traj.control_points());  // bit for bit
  EXPECT_THAT(ReadFile(path), HasSubstr("generator: random"));
  std::filesystem::remove(path);
}

TEST(TrajectoryIoTest, ParsesAMinimalFile) {
  const FlatTrajectory<double> traj = ParseTrajectoryYaml(kValid, "t.yaml");
  EXPECT_EQ(traj.num_control_points(), 2);
  EXPECT_DOUBLE_EQ(traj.t_end(), 0.5);
}

TEST(TrajectoryIoTest, BadFilesGiveErrorsNamingTheField) {
  EXPECT_THAT(ParseError(std::string(kValid) + "extra: 1\n"), HasSubstr("t.yaml: extra: unknown"));
  EXPECT_THAT(ParseError("knot_spacing: 0.5\nt0: 0\ncontrol_points: []\n"),
              HasSubstr("t.yaml: order: missing"));
  EXPECT_THAT(ParseError("order: five\nknot_spacing: 0.5\nt0: 0\ncontrol_points: []\n"),
              HasSubstr("order = 'five'"));
  EXPECT_THAT(ParseError("order: 2\nknot_spacing: .nan\nt0: 0\ncontrol_points: []\n"),
              HasSubstr("knot_spacing = '.nan'"));
  EXPECT_THAT(ParseError("order: 2\nknot_spacing: 0.5\nt0: 0\ncontrol_points:\n  - [0, 0, 1]\n"),
              HasSubstr("control_points[0]: expected 4 numbers"));
  EXPECT_THAT(ParseError("order: 2\nknot_spacing: 0.5\nt0: 0\ncontrol_points:\n  - [0, 0, 1, x]\n"),
              HasSubstr("control_points[0][3] = 'x'"));
  EXPECT_THAT(ParseError("order: 5\nknot_spacing: 0.5\nt0: 0\ncontrol_points:\n  - [0, 0, 1, 0]\n"),
              HasSubstr("needs at least 5 control points"));
  EXPECT_THAT(ParseError(std::string("format: other\n") + kValid), HasSubstr("format = 'other'"));
  EXPECT_THAT(ParseError("order: 2\nknot_spacing: -0.5\nt0: 0\ncontrol_points: []\n"),
              HasSubstr("knot_spacing = -0.5"));
  EXPECT_THAT(ParseError("[1, 2"), HasSubstr("t.yaml: line"));
  EXPECT_THAT(ParseError(std::string(kValid) + "order: 3\n"), HasSubstr("order: duplicate key"));
}

TEST(TrajectoryIoTest, MissingFileNamesThePath) {
  try {
    ReadTrajectoryFile("/nonexistent/traj.yaml");
    FAIL();
  } catch (const Error& e) {
    EXPECT_THAT(e.what(), HasSubstr("/nonexistent/traj.yaml"));
  }
}

}  // namespace
}  // namespace oat
