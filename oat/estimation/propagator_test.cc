#include "oat/estimation/propagator.h"

#include <gtest/gtest.h>

#include "oat/common/constants.h"
#include "oat/common/error.h"
#include "oat/common/so3.h"
#include "oat/common/test_jacobian.h"
#include "oat/estimation/test_manifold.h"
#include "oat/model/imu_error_dynamics.h"

namespace oat::estimation {
namespace {

using testing::BoxMinus;
using testing::BoxPlus;
using testing::ExampleImuState;
using Vector15d = Eigen::Matrix<double, kImuDim, 1>;

/// e^A by scaling and squaring of a 20-term Taylor series (plenty for ‖A‖ ≲ 1, where the
/// terms fall below 1e-19).
Matrix15d Expm(const Matrix15d& A) {
  int squarings = 0;
  Matrix15d X = A;
  while (X.norm() > 0.5) {
    X /= 2.0;
    ++squarings;
  }
  Matrix15d term = Matrix15d::Identity(), sum = Matrix15d::Identity();
  for (int k = 1; k <= 20; ++k) {
    term = (term * X / k).eval();
    sum += term;
  }
  for (int i = 0; i < squarings; ++i) sum = (sum * sum).eval();
  return sum;
}

const ImuInput kU0{{0.4, -0.9, 1.3}, {1.5, -0.7, 10.2}};
const ImuInput kU1{{0.5, -0.8, 1.1}, {1.1, -0.2, 9.6}};
constexpr double kDt = 1.0 / 400.0;

/// Central differences of the RK4 step on the manifold: column i is
/// (f(x ⊞ h e_i) ⊟ f(x ⊞ −h e_i)) / 2h, f(·) = `steps` RK4 steps.
Matrix15d NumericTransition(const ImuState& x, int steps) {
  const auto flow = [&](const ImuState& start) {
    ImuState y = start;
    for (int k = 0; k < steps; ++k) {
      const double s0 = static_cast<double>(k) / steps, s1 = static_cast<double>(k + 1) / steps;
      const ImuInput u0{kU0.gyro + s0 * (kU1.gyro - kU0.gyro),
                        kU0.accel + s0 * (kU1.accel - kU0.accel)};
      const ImuInput u1{kU0.gyro + s1 * (kU1.gyro - kU0.gyro),
                        kU0.accel + s1 * (kU1.accel - kU0.accel)};
      y = Rk4Step(y, u0, u1, kDt);
    }
    return y;
  };
  const ImuState nominal = flow(x);
  return oat::testing::NumericJacobianOnManifold(
      [&](const ImuState& y) { return BoxMinus(flow(y), nominal); }, x, BoxPlus, kImuDim);
}

TEST(PropagatorTest, Rk4IsExactForFreeFallWithConstantRotation) {
  // a_m = b_a (free fall): v = v0 + g t, p = p0 + v0 t + ½ g t², R = R0 Exp(ω̂ t).
  ImuState x = ExampleImuState();
  const Eigen::Vector3d omega(0.3, -1.1, 0.7);
  const ImuInput u{omega + x.b_g, x.b_a};
  const double dt = 0.01;
  const ImuState y = Rk4Step(x, u, u, dt);
  EXPECT_LT((y.v_W - (x.v_W + GravityW() * dt)).norm(), 1e-14);
  EXPECT_LT((y.p_WI - (x.p_WI + x.v_W * dt + 0.5 * GravityW() * dt * dt)).norm(), 1e-14);
  EXPECT_LT(RotationAngle(y.q_WI, x.q_WI * QuaternionExp<double>(Eigen::Vector3d(omega * dt))),
            1e-11);
}

TEST(PropagatorTest, StepTransitionMatchesCentralDifferencesOfRk4Step) {
  const ImuState x = ExampleImuState();
  const ImuState next = Rk4Step(x, kU0, kU1, kDt);
  const Matrix15d Phi = StepTransition(x, x, next, kU0, kU1, kDt);
  const Matrix15d numeric = NumericTransition(x, 1);
  // Φ is exact in its δθ columns and O(Δt³ |u̇|) in the bias columns (the Magnus term of
  // the input's change within the step; these inputs change at 40–80 rad/s² and
  // 200 m/s³, far beyond a real vehicle's). A wrong or missing term would show at O(Δt).
  EXPECT_LT((Phi - numeric).cwiseAbs().maxCoeff(), 5e-7) << "Φ\n"
                                                         << Phi << "\nnumeric\n"
                                                         << numeric;
  // With constant inputs F(t) still turns with R(t): the remaining Magnus term is
  // ~ |ω̂| |â| Δt³ / 12 ≈ 2e-8.
  const ImuState still = Rk4Step(x, kU0, kU0, kDt);
  const Matrix15d Phi_constant = StepTransition(x, x, still, kU0, kU0, kDt);
  const Matrix15d numeric_constant = oat::testing::NumericJacobianOnManifold(
      [&](const ImuState& y) { return BoxMinus(Rk4Step(y, kU0, kU0, kDt), still); }, x, BoxPlus,
      kImuDim);
  EXPECT_LT((Phi_constant - numeric_constant).cwiseAbs().maxCoeff(), 5e-8);
}

TEST(PropagatorTest, AccumulatedTransitionOverAFrameMatchesCentralDifferences) {
  // 40 steps (one camera period), inputs changing linearly over it.
  const int steps = 40;
  ImuState x = ExampleImuState();
  const ImuState start = x;
  Matrix15d Phi = Matrix15d::Identity();
  for (int k = 0; k < steps; ++k) {
    const double s0 = static_cast<double>(k) / steps, s1 = static_cast<double>(k + 1) / steps;
    const ImuInput u0{kU0.gyro + s0 * (kU1.gyro - kU0.gyro),
                      kU0.accel + s0 * (kU1.accel - kU0.accel)};
    const ImuInput u1{kU0.gyro + s1 * (kU1.gyro - kU0.gyro),
                      kU0.accel + s1 * (kU1.accel - kU0.accel)};
    const ImuState next = Rk4Step(x, u0, u1, kDt);
    Phi = StepTransition(x, x, next, u0, u1, kDt) * Phi;
    x = next;
  }
  EXPECT_LT((Phi - NumericTransition(start, steps)).cwiseAbs().maxCoeff(), 2e-6);
}

TEST(PropagatorTest, ContinuousJacobianIsTheDerivativeOfTheTransition) {
  // (Φ(Δt) − Φ(−Δt)) / 2Δt → F as Δt → 0, with Φ from central differences of the flow.
  const ImuState x = ExampleImuState();
  const ImuInput u = kU0;
  const double h = 1e-4;
  const auto flow_jacobian = [&](double dt) {
    const ImuState nominal = Rk4Step(x, u, u, dt);
    return Matrix15d(oat::testing::NumericJacobianOnManifold(
        [&](const ImuState& y) { return BoxMinus(Rk4Step(y, u, u, dt), nominal); }, x, BoxPlus,
        kImuDim));
  };
  const Matrix15d F_numeric = (flow_jacobian(h) - flow_jacobian(-h)) / (2 * h);
  const Matrix15d F =
      ImuErrorDynamics<double>(x.q_WI.toRotationMatrix(), u.gyro - x.b_g, u.accel - x.b_a).Dense();
  EXPECT_LT((F - F_numeric).cwiseAbs().maxCoeff(), 1e-5);
}

TEST(PropagatorTest, FirstEstimatesTransitionKeepsYawAndPositionUnobservable) {
  // The first estimate x_lin differs from the (updated) x; Φ built at x_lin and the new
  // first estimate maps the unobservable directions N(x_lin) onto N(x_next) exactly.
  const ImuState x = ExampleImuState();
  ImuState x_lin = BoxPlus(
      x, (Vector15d() << 0.02, -0.01, 0.03, 0.01, 0.02, -0.015, 0.05, -0.03, 0.02, 0, 0, 0, 0, 0, 0)
             .finished());
  x_lin.b_g = x.b_g;
  x_lin.b_a = x.b_a;
  const ImuState next = Rk4Step(x, kU0, kU1, kDt);
  const Matrix15d Phi = StepTransition(x_lin, x, next, kU0, kU1, kDt);
  const auto nullspace = [](const ImuState& s) {
    Eigen::Matrix<double, kImuDim, 4> N = Eigen::Matrix<double, kImuDim, 4>::Zero();
    N.block<3, 3>(kImuP, 0).setIdentity();
    const Eigen::Vector3d z = Eigen::Vector3d::UnitZ();
    N.block<3, 1>(kImuP, 3) = z.cross(s.p_WI);
    N.block<3, 1>(kImuTheta, 3) = s.q_WI.conjugate() * z;
    N.block<3, 1>(kImuV, 3) = z.cross(s.v_W);
    return N;
  };
  EXPECT_LT((Phi * nullspace(x_lin) - nullspace(next)).cwiseAbs().maxCoeff(), 1e-12);
}

TEST(PropagatorTest, DiscreteNoiseMatchesTheContinuousIntegral) {
  // Q_d ≈ ∫₀^Δt e^{Fτ} Q_c e^{Fτ}ᵀ dτ, by fine Simpson quadrature with the exact exponential.
  sensor::Calibration calibration;
  Propagator propagator(calibration, {}, false);
  const ImuState x = ExampleImuState();
  const Matrix15d F =
      ImuErrorDynamics<double>(x.q_WI.toRotationMatrix(), kU0.gyro - x.b_g, kU0.accel - x.b_a)
          .Dense();
  const double dt = kDt;
  const Matrix15d Phi = Expm(F * dt);
  const Matrix15d Qd = propagator.DiscreteNoise(Phi, dt, 1.0);
  const Matrix15d Qc = propagator.DiscreteNoise(Matrix15d::Identity(), 1.0, 1.0);  // = Q_c
  const int n = 200;
  Matrix15d integral = Matrix15d::Zero();
  for (int i = 0; i <= n; ++i) {
    const double w = (i == 0 || i == n) ? 1 : (i % 2 == 1 ? 4 : 2);
    const Matrix15d E = Expm(F * (dt * i / n));
    integral += w * E * Qc * E.transpose();
  }
  integral *= dt / (3.0 * n);
  EXPECT_LT((Qd - integral).norm(), 1e-4 * integral.norm());
}

TEST(PropagatorTest, PropagatingThroughAnIntermediateTimeChangesNothing) {
  sensor::Calibration calibration;
  Propagator a(calibration, {}, true), b(calibration, {}, true);
  InitialState init;
  init.imu.p_WI = {0, 0, 2};
  init.imu.v_W = {0.5, 0, 0};
  State sa(init, {}, 0.05, 0.02, true), sb = sa;
  for (int i = 0; i <= 8; ++i) {
    const sensor::ImuSample s{i * kDt, {0.1 * i, -0.2, 0.3}, {0.2, 0.1 * i, 9.81}};
    a.AddImu(s);
    b.AddImu(s);
  }
  a.PropagateTo(0.0123, &sa);
  a.PropagateTo(0.02, &sa);
  b.PropagateTo(0.02, &sb);
  EXPECT_EQ(sa.t, 0.02);
  EXPECT_LT((sa.imu.p_WI - sb.imu.p_WI).norm(), 1e-12);
  // Splitting a step changes Φ and Q_d only at O(Δt³).
  EXPECT_LT((sa.P - sb.P).norm(), 1e-7 * sb.P.norm());
}

TEST(PropagatorTest, RejectsOutOfOrderAndNonFiniteSamples) {
  sensor::Calibration calibration;
  Propagator p(calibration, {}, true);
  p.AddImu({0.0, {0, 0, 0}, {0, 0, 9.81}});
  EXPECT_THROW(p.AddImu({0.0, {0, 0, 0}, {0, 0, 9.81}}), Error);
  EXPECT_THROW(p.AddImu({-1.0, {0, 0, 0}, {0, 0, 9.81}}), Error);
  try {
    p.AddImu({0.1, {0, NAN, 0}, {0, 0, 9.81}});
    FAIL() << "no error for NaN";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("gyro.y = nan"), std::string::npos) << e.what();
  }
}

TEST(PropagatorTest, GapIsPropagatedWithInflatedNoiseAndRecorded) {
  sensor::Calibration calibration;
  InitialState init;
  init.imu.p_WI = {0, 0, 2};
  const auto run = [&](bool with_gap, PropagationStats* stats) {
    Propagator p(calibration, {}, true);
    State s(init, {}, 0.05, 0.02, true);
    for (int i = 0; i <= 40; ++i) {
      if (with_gap && i > 10 && i < 30) continue;  // 50 ms without samples
      p.AddImu({i * kDt, {0, 0, 0}, {0, 0, kGravity}});
    }
    p.PropagateTo(0.1, &s);
    *stats = p.stats();
    return s;
  };
  PropagationStats with, without;
  const State a = run(true, &with), b = run(false, &without);
  EXPECT_EQ(with.gaps, 1);
  EXPECT_NEAR(with.longest_gap, 20 * kDt, 1e-12);
  ASSERT_EQ(with.warnings.size(), 1u);
  EXPECT_EQ(without.gaps, 0);
  EXPECT_TRUE(a.IsFinite());
  // At rest the mean is the same; the velocity variance grew by the inflated noise.
  EXPECT_LT((a.imu.p_WI - b.imu.p_WI).norm(), 1e-12);
  EXPECT_GT(
      a.P(kImuV, kImuV),
      b.P(kImuV, kImuV) + 5 * 20 * kDt * std::pow(calibration.imu_noise.accel_noise_density, 2));

  PropagatorOptions strict;
  strict.gap_policy = ImuGapPolicy::kError;
  Propagator p(calibration, strict, true);
  State s(init, {}, 0.05, 0.02, true);
  p.AddImu({0.0, {0, 0, 0}, {0, 0, kGravity}});
  p.AddImu({0.5, {0, 0, 0}, {0, 0, kGravity}});
  EXPECT_THROW(p.PropagateTo(0.4, &s), Error);
}

}  // namespace
}  // namespace oat::estimation
