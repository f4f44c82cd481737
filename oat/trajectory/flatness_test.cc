#include "oat/trajectory/flatness.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <random>
#include <unsupported/Eigen/AutoDiff>

#include "oat/common/so3.h"
#include "oat/common/test_jacobian.h"
#include "oat/trajectory/flat_trajectory.h"
#include "oat/trajectory/test_trajectories.h"

namespace oat {
namespace {

// Central differences in time with step ∛ε · (time scale, the 0.5 s knot spacing).
const oat::testing::NumericDiffOptions kTimeStep{.step =
                                                     oat::testing::kCentralDifferenceStep * 0.5};

std::vector<double> InteriorTimes(const FlatTrajectory<double>& traj, int count) {
  std::vector<double> times;
  for (int i = 0; i < count; ++i) {
    times.push_back(traj.t0() + 0.01 + (i + 0.31) / count * (traj.duration() - 0.02));
  }
  return times;
}

class FlatnessOrderTest : public ::testing::TestWithParam<int> {
 protected:
  FlatTrajectory<double> traj_ = oat::testing::WigglyTrajectory(GetParam());
};

TEST_P(FlatnessOrderTest, RotationRateMatchesAngularVelocity) {
  for (const double t : InteriorTimes(traj_, 41)) {
    const FlatState<double> x = traj_.StateAt(t);
    const Eigen::Matrix3d R_dot = oat::testing::NumericDerivative(
                                      [&](double s) { return traj_.StateAt(s).R_WI; }, t, kTimeStep)
                                      .reshaped(3, 3);
    EXPECT_LT((R_dot - x.R_WI * Skew(x.omega_I)).norm(), 1e-7 * (1 + x.omega_I.norm()))
        << "t = " << t;
  }
}

TEST_P(FlatnessOrderTest, SpecificForceReproducesAcceleration) {
  for (const double t : InteriorTimes(traj_, 41)) {
    const FlatState<double> x = traj_.StateAt(t);
    // The acceleration by independent differentiation of the sampled positions.
    const Eigen::Vector3d p_ddot = oat::testing::NumericDerivative(
        [&](double s) { return traj_.StateAt(s).v_W; }, t, kTimeStep);
    EXPECT_LT((x.R_WI * x.a_m + GravityW() - p_ddot).norm(), 1e-7 * (1 + p_ddot.norm()));
    EXPECT_NEAR(x.thrust, x.a_m.norm(), 1e-12);
  }
}

TEST_P(FlatnessOrderTest, AngularAccelerationIsTheDerivativeOfAngularVelocity) {
  for (const double t : InteriorTimes(traj_, 41)) {
    const FlatState<double> x = traj_.StateAt(t);
    const Eigen::Vector3d fd = oat::testing::NumericDerivative(
        [&](double s) { return traj_.StateAt(s).omega_I; }, t, kTimeStep);
    EXPECT_LT((fd - x.alpha_I).norm(), 1e-6 * (1 + fd.norm())) << "t = " << t;
  }
}

TEST_P(FlatnessOrderTest, AttitudeIsARotationAndQuaternionMatches) {
  for (const double t : InteriorTimes(traj_, 17)) {
    const FlatState<double> x = traj_.StateAt(t);
    EXPECT_LT((x.R_WI.transpose() * x.R_WI - Eigen::Matrix3d::Identity()).norm(), 1e-12);
    EXPECT_NEAR(x.R_WI.determinant(), 1.0, 1e-12);
    EXPECT_LT((x.q_WI.toRotationMatrix() - x.R_WI).norm(), 1e-12);
    // The body x axis points along the heading, projected off the thrust axis.
    const double yaw = traj_.FlatOutputsAt(t).yaw;
    EXPECT_NEAR(x.R_WI.col(1).dot(Eigen::Vector3d(std::cos(yaw), std::sin(yaw), 0)), 0, 1e-12);
  }
}

INSTANTIATE_TEST_SUITE_P(SplineOrders, FlatnessOrderTest, ::testing::Values(5, 6, 8));

TEST(FlatnessTest, SkippingAngularAccelerationChangesNothingElse) {
  const FlatTrajectory<double> traj = oat::testing::WigglyTrajectory();
  const FlatOutputDerivatives<double> y = traj.FlatOutputsAt(1.7);
  const FlatState<double> full = FlatnessMap(y);
  const FlatState<double> fast = FlatnessMap(y, AngularAcceleration::kSkip);
  EXPECT_EQ(fast.R_WI, full.R_WI);
  EXPECT_EQ(fast.omega_I, full.omega_I);
  EXPECT_EQ(fast.a_m, full.a_m);
  EXPECT_EQ(fast.alpha_I, Eigen::Vector3d::Zero());
  EXPECT_GT(full.alpha_I.norm(), 0.0);
}

// FlatAttitude's forward half is FlatnessMap's R, ω, c; its reverse half is the gradient of
// ⟨R̄, R⟩ + ⟨ω̄, ω⟩ + c̄ c with respect to (a, jerk, ψ, ψ̇), by central differences of
// FlatnessMap.
TEST(FlatnessTest, AttitudeAdjointMatchesCentralDifferences) {
  const FlatTrajectory<double> traj = oat::testing::WigglyTrajectory();
  std::mt19937 rng(3);
  std::normal_distribution<double> normal;
  for (const double t : {0.3, 1.1, 1.7, 2.6}) {
    const FlatOutputDerivatives<double> y = traj.FlatOutputsAt(t);
    const FlatAttitude attitude(y);
    const FlatState<double> x = FlatnessMap(y, AngularAcceleration::kSkip);
    EXPECT_LT((attitude.R() - x.R_WI).cwiseAbs().maxCoeff(), 1e-15);
    EXPECT_LT((attitude.omega() - x.omega_I).cwiseAbs().maxCoeff(), 1e-14);
    EXPECT_NEAR(attitude.thrust(), x.a_m(2), 1e-14);
    const Eigen::Matrix3d R_bar = Eigen::Matrix3d::NullaryExpr([&] { return normal(rng); });
    const Eigen::Vector3d omega_bar = Eigen::Vector3d::NullaryExpr([&] { return normal(rng); });
    const double c_bar = normal(rng);
    const auto f = [&](const Eigen::Matrix<double, 8, 1>& q) {
      FlatOutputDerivatives<double> yq = y;
      yq.a = q.head<3>();
      yq.j = q.segment<3>(3);
      yq.yaw = q(6);
      yq.yaw_rate = q(7);
      const FlatState<double> xq = FlatnessMap(yq, AngularAcceleration::kSkip);
      return (R_bar.cwiseProduct(xq.R_WI)).sum() + omega_bar.dot(xq.omega_I) + c_bar * xq.a_m(2);
    };
    Eigen::Matrix<double, 8, 1> q0;
    q0 << y.a, y.j, y.yaw, y.yaw_rate;
    const std::array<double, 8> adjoint = attitude.Adjoint(R_bar, omega_bar, c_bar);
    for (int i = 0; i < 8; ++i) {
      const double h = 1e-6;
      Eigen::Matrix<double, 8, 1> plus = q0, minus = q0;
      plus(i) += h;
      minus(i) -= h;
      const double fd = (f(plus) - f(minus)) / (2 * h);
      EXPECT_NEAR(adjoint[static_cast<size_t>(i)], fd, 1e-7 * (1 + std::abs(fd)))
          << "t = " << t << ", input " << i;
    }
  }
  FlatOutputDerivatives<double> falling;
  falling.a = GravityW();
  EXPECT_THROW(FlatAttitude{falling}, Error);
}

TEST(FlatnessTest, HoverIsLevelWithGravityOnTheAccelerometer) {
  FlatOutputDerivatives<double> y;
  y.p = Eigen::Vector3d(1, 2, 3);
  const FlatState<double> x = FlatnessMap(y);
  EXPECT_LT((x.R_WI - Eigen::Matrix3d::Identity()).norm(), 1e-15);
  EXPECT_LT((x.a_m - Eigen::Vector3d(0, 0, 9.81)).norm(), 1e-15);
  EXPECT_LT(x.omega_I.norm(), 1e-15);
  EXPECT_LT(x.alpha_I.norm(), 1e-15);
  EXPECT_NEAR(x.thrust, 9.81, 1e-15);
}

TEST(FlatnessTest, YawAloneRotatesAboutZ) {
  FlatOutputDerivatives<double> y;
  y.yaw = 0.7;
  y.yaw_rate = -0.4;
  y.yaw_acceleration = 0.25;
  const FlatState<double> x = FlatnessMap(y);
  const Eigen::Matrix3d Rz = Eigen::AngleAxisd(0.7, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  EXPECT_LT((x.R_WI - Rz).norm(), 1e-15);
  EXPECT_LT((x.omega_I - Eigen::Vector3d(0, 0, -0.4)).norm(), 1e-15);
  EXPECT_LT((x.alpha_I - Eigen::Vector3d(0, 0, 0.25)).norm(), 1e-15);
}

TEST(FlatnessTest, TiltedYawRateIsExact) {
  // Constant tilt θ about the heading's y axis (accelerating along x_C), yawing at ψ̇:
  // the body turns about z_B at ψ̇ / cos θ at ψ = 0 (closed form of the construction).
  const double theta = 0.5;
  FlatOutputDerivatives<double> y;
  y.a = Eigen::Vector3d(kGravity * std::tan(theta), 0, 0);
  y.yaw_rate = 0.3;
  const FlatState<double> x = FlatnessMap(y);
  EXPECT_NEAR(x.omega_I.z(), 0.3 / std::cos(theta), 1e-12);
  EXPECT_NEAR(x.omega_I.head<2>().norm(), 0.0, 1e-15);
}

TEST(FlatnessTest, FreeFallIsAnErrorNotNaN) {
  FlatOutputDerivatives<double> y;
  y.t = 1.25;
  y.a = GravityW();
  try {
    FlatnessMap(y);
    FAIL() << "expected an error";
  } catch (const Error& e) {
    EXPECT_THAT(e.what(), ::testing::HasSubstr("free fall"));
    EXPECT_THAT(e.what(), ::testing::HasSubstr("t = 1.25"));
  }
}

TEST(FlatnessTest, ThrustAlongHeadingIsAnError) {
  FlatOutputDerivatives<double> y;
  y.a = Eigen::Vector3d(5.0, 0, -kGravity);  // thrust along +x, heading along +x
  EXPECT_THROW(FlatnessMap(y), Error);
}

// Autodiff passes through the spline and the flatness map: the derivatives it carries
// agree with central differences with respect to the control points.
TEST(FlatnessTest, AutodiffThroughTrajectoryMatchesFiniteDifferences) {
  using Ad = Eigen::AutoDiffScalar<Eigen::VectorXd>;
  const FlatTrajectory<double> traj = oat::testing::WigglyTrajectory();
  const int num_params = 4 * traj.num_control_points();
  FlatTrajectory<Ad>::ControlPoints c(4, traj.num_control_points());
  for (int i = 0; i < num_params; ++i) {
    c.data()[i] = Ad(traj.control_points().data()[i], num_params, i);
  }
  const FlatTrajectory<Ad> ad_traj(traj.order(), traj.t0(), traj.knot_spacing(), c);
  const double t = 2.3;
  const FlatState<Ad> x = ad_traj.StateAt(t);
  // Rows: ω_I, α_I, then R_WI column by column.
  Eigen::MatrixXd autodiff(15, num_params);
  for (int a = 0; a < 3; ++a) {
    autodiff.row(a) = x.omega_I(a).derivatives().transpose();
    autodiff.row(3 + a) = x.alpha_I(a).derivatives().transpose();
    for (int b = 0; b < 3; ++b)
      autodiff.row(6 + 3 * b + a) = x.R_WI(a, b).derivatives().transpose();
  }
  const auto state = [&](const Eigen::Matrix4Xd& c) {
    const FlatState<double> s = FlatTrajectory<double>(5, traj.t0(), 0.5, c).StateAt(t);
    Eigen::Matrix<double, 15, 1> out;
    out << s.omega_I, s.alpha_I, s.R_WI.reshaped();
    return out;
  };
  const Eigen::MatrixXd fd = oat::testing::NumericJacobian(state, traj.control_points());
  EXPECT_TRUE(oat::testing::JacobiansAgree(autodiff.topRows(3), fd.topRows(3),
                                           {.absolute = 1e-6, .relative = 1e-6}))
      << "ω_I";
  EXPECT_TRUE(oat::testing::JacobiansAgree(autodiff.middleRows(3, 3), fd.middleRows(3, 3),
                                           {.absolute = 1e-5, .relative = 1e-5}))
      << "α_I";
  EXPECT_TRUE(
      oat::testing::JacobiansAgree(autodiff.bottomRows(9), fd.bottomRows(9), {.absolute = 1e-6}))
      << "R_WI";
  EXPECT_NEAR(x.omega_I(0).value(), traj.StateAt(t).omega_I(0), 1e-12);
}

}  // namespace
}  // namespace oat
