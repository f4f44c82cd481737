#include "oat/trajectory/sampling.h"

#include <gtest/gtest.h>

#include <sstream>

#include "oat/trajectory/test_trajectories.h"

namespace oat {
namespace {

int CountLines(const std::string& text) { return std::count(text.begin(), text.end(), '\n'); }

TEST(SamplingTest, SamplesTheWholeRangeAtTheRate) {
  const FlatTrajectory<double> traj = oat::testing::WigglyTrajectory();  // 5.5 s
  const auto samples = SampleTrajectory(traj, 10.0);
  ASSERT_EQ(samples.size(), 56u);
  EXPECT_DOUBLE_EQ(samples.front().t, traj.t0());
  EXPECT_DOUBLE_EQ(samples.back().t, traj.t_end());
  for (size_t i = 1; i < samples.size(); ++i) {
    EXPECT_NEAR(samples[i].t - samples[i - 1].t, 0.1, 1e-12);
    EXPECT_GE(samples[i].state.q_WI.dot(samples[i - 1].state.q_WI), 0.0);  // continuous sign
    // Each sample is the state at its time.
    EXPECT_LT((samples[i].state.p_WI - traj.StateAt(samples[i].t).p_WI).norm(), 1e-15);
  }
}

TEST(SamplingTest, CsvAndTumHaveTheDocumentedColumns) {
  const auto samples = SampleTrajectory(oat::testing::WigglyTrajectory(), 20.0);
  const std::string csv = SamplesToCsv(samples);
  EXPECT_EQ(CountLines(csv), static_cast<int>(samples.size()) + 1);
  std::istringstream csv_lines(csv);
  std::string header, row;
  std::getline(csv_lines, header);
  std::getline(csv_lines, row);
  EXPECT_EQ(std::count(header.begin(), header.end(), ','), 23);
  EXPECT_EQ(std::count(row.begin(), row.end(), ','), 23);
  EXPECT_EQ(header.substr(0, 8), "t,px,py,");

  const std::string tum = SamplesToTum(samples);
  std::istringstream tum_lines(tum);
  std::getline(tum_lines, header);
  EXPECT_EQ(header, "# t px py pz qx qy qz qw");
  std::getline(tum_lines, row);
  std::istringstream fields(row);
  double values[8];
  for (double& v : values) ASSERT_TRUE(fields >> v);
  EXPECT_DOUBLE_EQ(values[0], samples[0].t);
  EXPECT_DOUBLE_EQ(values[7], samples[0].state.q_WI.w());  // qw last
}

TEST(SamplingTest, RejectsBadRates) {
  const FlatTrajectory<double> traj = oat::testing::WigglyTrajectory();
  EXPECT_THROW(SampleTrajectory(traj, 0.0), Error);
  EXPECT_THROW(SampleTrajectory(traj, -5.0), Error);
  EXPECT_THROW(SampleTrajectory(traj, std::numeric_limits<double>::quiet_NaN()), Error);
  EXPECT_THROW(SampleTrajectory(traj, 1e12), Error);
}

TEST(SamplingTest, SamplesAtGivenTimesInTheirOrder) {
  const FlatTrajectory<double> traj = oat::testing::WigglyTrajectory();
  const auto grid = SampleTrajectory(traj, 10.0);
  std::vector<double> times;
  for (const TrajectorySample& s : grid) times.push_back(s.t);
  const auto at = SampleTrajectoryAt(traj, times);
  ASSERT_EQ(at.size(), grid.size());
  for (size_t i = 0; i < grid.size(); ++i) {
    EXPECT_EQ(at[i].t, grid[i].t);
    EXPECT_EQ(at[i].state.p_WI, grid[i].state.p_WI);
    EXPECT_EQ(at[i].state.q_WI.coeffs(), grid[i].state.q_WI.coeffs());
  }
  // Any order, repeats allowed; each sample is the state at its time, signs continuous.
  const auto shuffled = SampleTrajectoryAt(traj, {4.0, 0.3, 0.3, traj.t_end(), traj.t0()});
  ASSERT_EQ(shuffled.size(), 5u);
  for (size_t i = 0; i < shuffled.size(); ++i) {
    EXPECT_LT((shuffled[i].state.p_WI - traj.StateAt(shuffled[i].t).p_WI).norm(), 1e-15);
    if (i > 0) {
      EXPECT_GE(shuffled[i].state.q_WI.dot(shuffled[i - 1].state.q_WI), 0.0);
    }
  }
  EXPECT_TRUE(SampleTrajectoryAt(traj, {}).empty());
}

TEST(SamplingTest, RejectsTimesOutsideTheTrajectory) {
  const FlatTrajectory<double> traj = oat::testing::WigglyTrajectory();
  const auto message = [&](std::vector<double> times) {
    try {
      SampleTrajectoryAt(traj, times);
    } catch (const Error& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  ASSERT_EQ(traj.t0(), 0.25);
  EXPECT_EQ(message({0.25, 6.0}),
            "times[1] = 6: must be in the trajectory's [t0, t_end] = [0.25, 5.75] s");
  EXPECT_EQ(message({0.2}).substr(0, 15), "times[0] = 0.2:");
  EXPECT_EQ(message({std::numeric_limits<double>::quiet_NaN()}).substr(0, 14), "times[0] = nan");
}

}  // namespace
}  // namespace oat
