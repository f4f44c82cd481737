#include "oat/model/imu_error_dynamics.h"

#include <gtest/gtest.h>

#include "oat/common/jet.h"
#include "oat/common/so3.h"

namespace oat {
namespace {

using Dynamics = ImuErrorDynamics<double>;
using Mat15 = Eigen::Matrix<double, 15, 15>;

Dynamics TestDynamics() {
  const Eigen::Matrix3d R =
      QuaternionExp<double>(Eigen::Vector3d(0.3, -0.5, 0.7)).toRotationMatrix();
  return Dynamics(R, Eigen::Vector3d(0.4, -1.1, 0.25), Eigen::Vector3d(0.6, 0.2, 9.4));
}

// F as the header writes it, block by block, from R, ω̂ and â directly.
TEST(ImuErrorDynamics, DenseHasTheFiveBlocksOfTheHeader) {
  const Eigen::Matrix3d R =
      QuaternionExp<double>(Eigen::Vector3d(0.3, -0.5, 0.7)).toRotationMatrix();
  const Eigen::Vector3d w(0.4, -1.1, 0.25), a(0.6, 0.2, 9.4);
  const Mat15 F = Dynamics(R, w, a).Dense();
  Mat15 expected = Mat15::Zero();
  expected.block<3, 3>(0, 6).setIdentity();
  expected.block<3, 3>(3, 3) = -Skew<double>(w);
  expected.block<3, 3>(3, 9) = -Eigen::Matrix3d::Identity();
  expected.block<3, 3>(6, 3) = -R * Skew<double>(a);
  expected.block<3, 3>(6, 12) = -R;
  EXPECT_EQ(F, expected);
  Eigen::Matrix<double, 15, 12> G = Eigen::Matrix<double, 15, 12>::Zero();
  Dynamics(R, w, a).FillNoiseJacobian(&G);
  // G Q_c Gᵀ is diagonal and attitude-free, as ImuNoiseIntensity says.
  sensor::ImuNoise noise;
  Eigen::Matrix<double, 12, 1> q;
  q << Eigen::Vector3d::Constant(noise.gyro_noise_density * noise.gyro_noise_density),
      Eigen::Vector3d::Constant(noise.accel_noise_density * noise.accel_noise_density),
      Eigen::Vector3d::Constant(noise.gyro_random_walk * noise.gyro_random_walk),
      Eigen::Vector3d::Constant(noise.accel_random_walk * noise.accel_random_walk);
  const Mat15 GQG = G * q.asDiagonal() * G.transpose();
  const Eigen::Matrix<double, 15, 1> intensity = ImuNoiseIntensity(noise);
  EXPECT_LT((GQG - Mat15(intensity.asDiagonal())).norm(), 1e-15 * GQG.norm());
}

// The structured Euler step is the product with the dense (I + ΔtF) on a Φ whose rows b_g,
// b_a and columns p are those of the identity, and whose θ rows vanish in the v and b_a
// columns (as in any product of such steps from I).
TEST(ImuErrorDynamics, EulerStepIsTheDenseProduct) {
  const Dynamics F = TestDynamics();
  const double dt = 2.5e-3;
  Eigen::Matrix<double, 9, 15> Phi = Eigen::Matrix<double, 9, 15>::Random();
  Phi.leftCols<3>().setZero();
  Phi.topLeftCorner<3, 3>().setIdentity();
  Phi.block<3, 3>(3, 6).setZero();   // θ rows, v columns
  Phi.block<3, 3>(3, 12).setZero();  // θ rows, b_a columns
  Phi.block<3, 3>(6, 6).setIdentity();
  Mat15 full = Mat15::Identity();
  full.topRows<9>() = Phi;
  const Mat15 expected = (Mat15::Identity() + dt * F.Dense()) * full;
  F.EulerStep(dt, &Phi);
  EXPECT_LT((Phi - expected.topRows<9>()).norm(), 1e-14 * expected.norm());
  EXPECT_TRUE(expected.bottomRows<6>().isApprox(Mat15::Identity().bottomRows<6>()));
}

// The transpose step is the adjoint of the Euler step: ⟨Λ, step(Φ)⟩ = ⟨stepᵀ(Λ), Φ⟩ over the
// moving rows, for Φ with zero rows b_g, b_a (a tangent of the product).
TEST(ImuErrorDynamics, EulerStepTransposeIsTheAdjoint) {
  const Dynamics F = TestDynamics();
  const double dt = 2.5e-3;
  const Eigen::Matrix<double, 9, 15> Lambda = Eigen::Matrix<double, 9, 15>::Random();
  Mat15 lambda_full = Mat15::Zero();
  lambda_full.topRows<9>() = Lambda;
  const Mat15 expected = (Mat15::Identity() + dt * F.Dense()).transpose() * lambda_full;
  Eigen::Matrix<double, 9, 15> result = Lambda;
  F.EulerStepTranspose(dt, &result);
  EXPECT_LT((result - expected.topRows<9>()).norm(), 1e-14 * expected.norm());
}

// ⟨Ā, F⟩ with jets: its derivative along ω̂, â and R matches central differences.
TEST(ImuErrorDynamics, InnerProductDerivativeMatchesCentralDifferences) {
  const Eigen::Matrix3d A_tt = Eigen::Matrix3d::Random(), A_vt = Eigen::Matrix3d::Random(),
                        A_vb = Eigen::Matrix3d::Random();
  const Eigen::Vector3d theta(0.3, -0.5, 0.7), w(0.4, -1.1, 0.25), a(0.6, 0.2, 9.4);
  // Parameters x = (θ, ω̂, â), R = Exp(θ).
  using J = Jet<double, 9>;
  const auto value = [&](const Eigen::Matrix<double, 9, 1>& x) {
    const Eigen::Matrix3d R = QuaternionExp<double>(x.head<3>()).toRotationMatrix();
    return Dynamics(R, x.segment<3>(3), x.tail<3>())
        .InnerProductWithVaryingBlocks(A_tt, A_vt, A_vb);
  };
  Eigen::Matrix<double, 9, 1> x;
  x << theta, w, a;
  Eigen::Matrix<J, 3, 1> theta_j, w_j, a_j;
  for (int i = 0; i < 3; ++i) {
    theta_j(i) = J::Variable(theta(i), i, 9);
    w_j(i) = J::Variable(w(i), 3 + i, 9);
    a_j(i) = J::Variable(a(i), 6 + i, 9);
  }
  const Eigen::Matrix<J, 3, 3> R_j = QuaternionExp<J>(theta_j).toRotationMatrix();
  const J psi = ImuErrorDynamics<J>(R_j, w_j, a_j).InnerProductWithVaryingBlocks(A_tt, A_vt, A_vb);
  EXPECT_NEAR(psi.a, value(x), 1e-13);
  for (int i = 0; i < 9; ++i) {
    const double h = 1e-5;
    Eigen::Matrix<double, 9, 1> xp = x, xm = x;
    xp(i) += h;
    xm(i) -= h;
    const double numeric = (value(xp) - value(xm)) / (2.0 * h);
    EXPECT_NEAR(psi.derivative(i), numeric, 1e-7 * (1.0 + std::abs(numeric))) << i;
  }
}

}  // namespace
}  // namespace oat
