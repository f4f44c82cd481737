#include "oat/trajectory/random_trajectory.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

namespace oat {
namespace {

using ::testing::HasSubstr;

TEST(RandomTrajectoryTest, SatisfiesEveryConstraintItClaims) {
  RandomTrajectoryOptions options;
  for (std::uint64_t seed = 0; seed < 40; ++seed) {
    options.seed = seed;
    const RandomTrajectory r = GenerateRandomTrajectory(options);
    const ConstraintReport report =
        CheckMotionConstraints(r.trajectory, options.limits, options.start, r.end);
    EXPECT_TRUE(report.Satisfied()) << "seed " << seed << ": " << report.worst;
    EXPECT_EQ(r.trajectory.num_control_points(), 15);
    EXPECT_EQ(r.trajectory.order(), 5);
    EXPECT_DOUBLE_EQ(r.trajectory.knot_spacing(), 0.5);
    EXPECT_EQ(r.start, options.start);
    for (int i = 0; i < 4; ++i) {
      EXPECT_GE(r.end(i), options.end_min(i));
      EXPECT_LE(r.end(i), options.end_max(i));
    }
  }
}

// The convex-hull property turns the control-point bounds into bounds on the continuous
// trajectory: check it by dense sampling of the spline's derivatives.
TEST(RandomTrajectoryTest, DenseSamplingRespectsVelocityAndAccelerationBounds) {
  RandomTrajectoryOptions options;
  for (std::uint64_t seed = 100; seed < 110; ++seed) {
    options.seed = seed;
    const RandomTrajectory r = GenerateRandomTrajectory(options);
    const auto& spline = r.trajectory.spline();
    for (int i = 0; i <= 2000; ++i) {
      const double t = spline.t0() + i / 2000.0 * spline.duration();
      const Eigen::Vector4d v = spline.Evaluate(t, 1), a = spline.Evaluate(t, 2);
      for (int axis = 0; axis < 4; ++axis) {
        EXPECT_LE(std::abs(v(axis)), options.limits.v_max(axis) + 1e-9);
        EXPECT_LE(std::abs(a(axis)), options.limits.a_max(axis) + 1e-9);
      }
      EXPECT_GT(r.trajectory.StateAt(t).thrust, 0.0);
    }
    // Starts and ends at rest at the start and end points.
    EXPECT_LT((spline.Evaluate(spline.t0()) - r.start).norm(), 1e-12);
    EXPECT_LT((spline.Evaluate(spline.t_end()) - r.end).norm(), 1e-12);
    EXPECT_LT(spline.Evaluate(spline.t0(), 1).norm(), 1e-12);
  }
}

TEST(RandomTrajectoryTest, SameSeedSameTrajectoryDifferentSeedDifferent) {
  RandomTrajectoryOptions options;
  options.seed = 7;
  const auto a = GenerateRandomTrajectory(options);
  const auto b = GenerateRandomTrajectory(options);
  EXPECT_EQ(a.trajectory.control_points(), b.trajectory.control_points());  // bit for bit
  options.seed = 8;
  const auto c = GenerateRandomTrajectory(options);
  EXPECT_NE(a.trajectory.control_points(), c.trajectory.control_points());
}

TEST(RandomTrajectoryTest, TrajectoriesAreNotJustTheStraightPath) {
  RandomTrajectoryOptions options;
  double largest_scale = 0.0;
  for (std::uint64_t seed = 0; seed < 20; ++seed) {
    options.seed = seed;
    largest_scale = std::max(largest_scale, GenerateRandomTrajectory(options).excursion_scale);
  }
  EXPECT_GT(largest_scale, 0.3);
}

TEST(RandomTrajectoryTest, UnreachableEndIsAClearError) {
  RandomTrajectoryOptions options;
  options.limits.v_max = Eigen::Vector4d::Constant(0.01);
  try {
    GenerateRandomTrajectory(options);
    FAIL() << "expected an error";
  } catch (const Error& e) {
    EXPECT_THAT(e.what(), HasSubstr("v_max"));
    EXPECT_THAT(e.what(), HasSubstr("reachable"));
  }
}

TEST(RandomTrajectoryTest, InvalidOptionsNameTheField) {
  const auto message = [](const RandomTrajectoryOptions& o) {
    try {
      o.Validate();
    } catch (const Error& e) {
      return std::string(e.what());
    }
    ADD_FAILURE() << "expected an error";
    return std::string();
  };
  RandomTrajectoryOptions o;
  o.num_control_points = 7;
  EXPECT_THAT(message(o), HasSubstr("num_control_points = 7"));
  o = {};
  o.knot_spacing = -1;
  EXPECT_THAT(message(o), HasSubstr("knot_spacing = -1"));
  o = {};
  o.end_min(2) = 5.0;
  EXPECT_THAT(message(o), HasSubstr("end_min[z] = 5"));
  o = {};
  o.limits.a_max(3) = std::numeric_limits<double>::quiet_NaN();
  EXPECT_THAT(message(o), HasSubstr("limits.a_max[yaw] = nan"));
  o = {};
  o.limits.a_max(2) = 10.0;
  EXPECT_THAT(message(o), HasSubstr("limits.a_max[z] = 10"));
  o = {};
  o.max_attempts = 2000000000;
  EXPECT_THAT(message(o), HasSubstr("max_attempts = 2000000000"));
  o = {};
  o.order = 1;
  EXPECT_THROW(GenerateRandomTrajectory(o), Error);
}

}  // namespace
}  // namespace oat
