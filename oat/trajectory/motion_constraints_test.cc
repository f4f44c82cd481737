#include "oat/trajectory/motion_constraints.h"

#include <gtest/gtest.h>

namespace oat {
namespace {

// A hand-built order-3 trajectory on 8 control points, 0.5 s apart, resting at the start
// (0, 0, 1, 0) for the first 3 points and at the end (1, 0, 1, 0) for the last 3, with
// a linear ramp in x between: velocity control points 0.5 / 0.5 = 1 m/s at most,
// acceleration control points 0.5 / 0.25 = 2 m/s² at most.
Eigen::Matrix4Xd RampControlPoints() {
  Eigen::Matrix4Xd c(4, 8);
  const double x[] = {0, 0, 0, 0.5, 1.0, 1.0, 1.0, 1.0};
  for (int i = 0; i < 8; ++i) c.col(i) << x[i], 0, 1, 0;
  return c;
}

const Eigen::Vector4d kStart(0, 0, 1, 0), kEnd(1, 0, 1, 0);

MotionLimits Limits(double v, double a, double eps) {
  MotionLimits limits;
  limits.v_max.setConstant(v);
  limits.a_max.setConstant(a);
  limits.epsilon.setConstant(eps);
  return limits;
}

TEST(MotionConstraintsTest, FeasibleRampHasKnownMargins) {
  const FlatTrajectory<double> traj(3, 0.0, 0.5, RampControlPoints());
  const ConstraintReport r = CheckMotionConstraints(traj, Limits(1.5, 3.0, 0.1), kStart, kEnd);
  EXPECT_NEAR(r.velocity, 1.0 - 1.5, 1e-12);
  EXPECT_NEAR(r.acceleration, 2.0 - 3.0, 1e-12);
  EXPECT_NEAR(r.start, -0.1, 1e-12);
  EXPECT_NEAR(r.end, -0.1, 1e-12);
  EXPECT_TRUE(r.Satisfied());
}

TEST(MotionConstraintsTest, EachFamilyReportsItsViolationAndLocation) {
  const FlatTrajectory<double> traj(3, 0.0, 0.5, RampControlPoints());
  ConstraintReport r = CheckMotionConstraints(traj, Limits(0.8, 3.0, 0.1), kStart, kEnd);
  EXPECT_NEAR(r.velocity, 0.2, 1e-12);
  EXPECT_EQ(r.worst, "velocity[x] at control point 3");
  r = CheckMotionConstraints(traj, Limits(1.5, 1.5, 0.1), kStart, kEnd);
  EXPECT_NEAR(r.acceleration, 0.5, 1e-12);
  EXPECT_FALSE(r.Satisfied());
  // Move the start target: the first k = 3 control points are 0.3 away.
  r = CheckMotionConstraints(traj, Limits(1.5, 3.0, 0.1), Eigen::Vector4d(0, 0.3, 1, 0), kEnd);
  EXPECT_NEAR(r.start, 0.2, 1e-12);
  EXPECT_EQ(r.worst.substr(0, 8), "start[y]");
  // The end box covers exactly the last k = 3 points: moving point 4 (not among them)
  // changes nothing, moving point 5 violates it.
  Eigen::Matrix4Xd c = RampControlPoints();
  c(kYaw, 4) = 0.5;
  EXPECT_NEAR(CheckMotionConstraints(FlatTrajectory<double>(3, 0, 0.5, c), Limits(5.0, 10.0, 0.1),
                                     kStart, kEnd)
                  .end,
              -0.1, 1e-12);
  c = RampControlPoints();
  c(kYaw, 5) = 0.5;
  r = CheckMotionConstraints(FlatTrajectory<double>(3, 0, 0.5, c), Limits(5.0, 10.0, 0.1), kStart,
                             kEnd);
  EXPECT_NEAR(r.end, 0.4, 1e-12);
  EXPECT_EQ(r.worst, "end[yaw] at control point 5");
}

TEST(MotionConstraintsTest, InvalidLimitsNameTheField) {
  const auto error = [](const MotionLimits& limits) {
    try {
      limits.Validate();
    } catch (const Error& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  MotionLimits limits;
  limits.v_max(1) = 0.0;
  EXPECT_EQ(error(limits).substr(0, 12), "v_max[y] = 0");
  limits = {};
  limits.epsilon(3) = -1.0;
  EXPECT_EQ(error(limits).substr(0, 16), "epsilon[yaw] = -");
  EXPECT_EQ(error(MotionLimits{}), "no error");
}

}  // namespace
}  // namespace oat
