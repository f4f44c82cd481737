#include "oat/estimation/preintegration.h"

#include <gtest/gtest.h>

#include <Eigen/Cholesky>
#include <cstdio>

#include "oat/common/error.h"
#include "oat/common/random.h"
#include "oat/common/so3.h"
#include "oat/common/test_errors.h"
#include "oat/estimation/estimate.h"
#include "oat/estimation/test_datasets.h"

namespace oat::estimation {
namespace {

using oat::testing::ErrorOf;
using testing::MakeSyntheticDataset;
using testing::SyntheticOptions;

sensor::Dataset NoisyDataset() {
  SyntheticOptions o;
  o.duration = 2.0;
  o.landmarks_per_frame = 4;
  o.initial_gyro_bias = Eigen::Vector3d(0.01, -0.02, 0.015);
  o.initial_accel_bias = Eigen::Vector3d(0.1, 0.05, -0.08);
  return MakeSyntheticDataset(o);
}

/// The state at t_j by the propagator's mean (Rk4Step) over the same samples and pieces.
ImuState DirectRk4(const std::vector<sensor::ImuSample>& imu, double t_i, double t_j, ImuState x,
                   double period) {
  for (size_t k = 0; k + 1 < imu.size(); ++k) {
    const double from = std::max(imu[k].t, t_i), to = std::min(imu[k + 1].t, t_j);
    if (!(to > from)) continue;
    const int steps = std::max(1, static_cast<int>(std::ceil((to - from) / period - 1e-6)));
    for (int s = 0; s < steps; ++s) {
      const double s0 = from + (to - from) * s / steps;
      const double s1 = s + 1 == steps ? to : from + (to - from) * (s + 1) / steps;
      x = Rk4Step(x, InputAt(imu[k], imu[k + 1], s0), InputAt(imu[k], imu[k + 1], s1), s1 - s0);
    }
  }
  return x;
}

TEST(PreintegrationTest, PredictsWhatDirectRk4IntegrationOfTheSamplesGives) {
  // Oracle: the propagator's RK4 in the world frame, with gravity, from the same state. The
  // preintegration integrates in the body frame of i without gravity and adds it in closed
  // form, so the two agree to rounding when the biases are the linearisation biases. Over
  // 0.1 s (one frame interval), 0.5 s and 1.3 s (with intervals cut mid-sample).
  const sensor::Dataset d = NoisyDataset();
  const sensor::GroundTruthSample g = InterpolateGroundTruth(d.ground_truth, 0.3);
  ImuState x_i{g.p_WI, g.q_WI, g.v_W, Eigen::Vector3d(0.01, -0.02, 0.015),
               Eigen::Vector3d(0.1, 0.05, -0.08)};
  for (const double length : {0.1, 0.5, 1.3}) {
    const double t_i = 0.3 + 0.0007, t_j = t_i + length;
    const ImuPreintegration p =
        PreintegrateInterval(d.imu, t_i, t_j, x_i.b_g, x_i.b_a, d.calibration, {});
    EXPECT_NEAR(p.dt(), length, 1e-12);
    const ImuState predicted = p.Predict(x_i);
    const ImuState direct = DirectRk4(d.imu, t_i, t_j, x_i, 1.0 / d.calibration.imu_rate);
    const double ep = (predicted.p_WI - direct.p_WI).norm();
    const double ev = (predicted.v_W - direct.v_W).norm();
    const double eq = RotationAngle(predicted.q_WI, direct.q_WI);
    std::printf("preintegration over %.1f s against RK4: |dp| %.2e m, |dv| %.2e m/s, %.2e rad\n",
                length, ep, ev, eq);
    EXPECT_LT(ep, 1e-9);
    EXPECT_LT(ev, 1e-9);
    EXPECT_LT(eq, 1e-10);
  }
}

TEST(PreintegrationTest, NoiseFreeSamplesPredictTheGroundTruth) {
  // A second oracle, independent of any integrator: the analytic trajectory's ground truth.
  // The samples are exact, so only the discretisation remains: the inputs are taken linear
  // between 400 Hz samples, which misses ω̈ Δt²/12 on average (about 1e-5 rad/s here, so
  // ~1e-6 rad over 0.1 s; the MSCKF's propagator shares it). Bounds over one 0.1 s frame
  // interval: 1e-6 m, 1e-5 m/s, 5e-6 rad (measured up to 3e-7 m, 4e-6 m/s, 3e-6 rad).
  SyntheticOptions o;
  o.duration = 2.0;
  o.landmarks_per_frame = 4;
  o.imu_noise = false;
  const sensor::Dataset d = MakeSyntheticDataset(o);
  for (const double t_i : {0.2, 0.9, 1.5}) {
    const double t_j = t_i + 0.1;
    const sensor::GroundTruthSample a = InterpolateGroundTruth(d.ground_truth, t_i);
    const sensor::GroundTruthSample b = InterpolateGroundTruth(d.ground_truth, t_j);
    const ImuState x_j =
        PreintegrateInterval(d.imu, t_i, t_j, Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero(),
                             d.calibration, {})
            .Predict({a.p_WI, a.q_WI, a.v_W, Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero()});
    EXPECT_LT((x_j.p_WI - b.p_WI).norm(), 1e-6) << t_i;
    std::printf("t = %.1f s: ground-truth errors %.1e m, %.1e m/s, %.1e rad\n", t_i,
                (x_j.p_WI - b.p_WI).norm(), (x_j.v_W - b.v_W).norm(),
                RotationAngle(x_j.q_WI, b.q_WI));
    EXPECT_LT((x_j.v_W - b.v_W).norm(), 1e-5) << t_i;
    EXPECT_LT(RotationAngle(x_j.q_WI, b.q_WI), 5e-6) << t_i;
  }
}

TEST(PreintegrationTest, BiasJacobiansMatchCentralDifferencesOfReintegration) {
  // d(ΔR, Δv, Δp)/d(b_g, b_a) against central differences of integrating again at b ± h e_k
  // (h = 1e-5). The Jacobians are second order in the piece length, so 40 pieces leave
  // ~1/40² of the largest entry: tolerance 1e-3 of it.
  const sensor::Dataset d = NoisyDataset();
  const Eigen::Vector3d bg(0.01, -0.02, 0.015), ba(0.1, 0.05, -0.08);
  const double t_i = 0.4, t_j = 0.5;
  const auto integrate = [&](const Eigen::Vector3d& g, const Eigen::Vector3d& a) {
    return PreintegrateInterval(d.imu, t_i, t_j, g, a, d.calibration, {});
  };
  const ImuPreintegration p = integrate(bg, ba);
  Eigen::Matrix<double, 9, 6> numeric, analytic;
  analytic << p.dR_dbg(), Eigen::Matrix3d::Zero(), p.dv_dbg(), p.dv_dba(), p.dp_dbg(), p.dp_dba();
  const double h = 1e-5;
  for (int k = 0; k < 6; ++k) {
    Eigen::Matrix<double, 6, 1> e = Eigen::Matrix<double, 6, 1>::Zero();
    e[k] = h;
    const ImuPreintegration plus = integrate(bg + e.head<3>(), ba + e.tail<3>());
    const ImuPreintegration minus = integrate(bg - e.head<3>(), ba - e.tail<3>());
    numeric.block<3, 1>(0, k) =
        (QuaternionLog(Eigen::Quaterniond(p.delta_q().conjugate() * plus.delta_q())) -
         QuaternionLog(Eigen::Quaterniond(p.delta_q().conjugate() * minus.delta_q()))) /
        (2 * h);
    numeric.block<3, 1>(3, k) = (plus.delta_v() - minus.delta_v()) / (2 * h);
    numeric.block<3, 1>(6, k) = (plus.delta_p() - minus.delta_p()) / (2 * h);
  }
  const double scale = numeric.cwiseAbs().maxCoeff();
  EXPECT_GT(scale, 1e-3);
  EXPECT_LT((numeric - analytic).cwiseAbs().maxCoeff(), 1e-3 * scale) << numeric << "\n"
                                                                      << analytic;
  // And the first-order correction predicts the reintegrated Δp to second order.
  const Eigen::Vector3d dbg(2e-3, -1e-3, 1e-3), dba(2e-2, 1e-2, -1e-2);
  const ImuPreintegration moved = integrate(bg + dbg, ba + dba);
  const Eigen::Vector3d corrected = p.delta_p() + p.dp_dbg() * dbg + p.dp_dba() * dba;
  EXPECT_LT((corrected - moved.delta_p()).norm(), 1e-2 * (moved.delta_p() - p.delta_p()).norm());
}

TEST(PreintegrationTest, CovarianceMatchesAMonteCarloOfNoisySamples) {
  // 400 draws of white noise (σ_g, σ_a of the rig, variance σ²/Δt per sample) added to one
  // set of samples over 0.1 s: the sample covariance of [δθ, δv, δp] = [Log(ΔR̄ᵀ ΔR), Δv −
  // Δv̄, Δp − Δp̄] against the propagated one, on the diagonal within 20 % (the 95 % range
  // of a variance estimate from 400 draws is about ±14 %).
  const sensor::Dataset d = NoisyDataset();
  const double t_i = 0.4, t_j = 0.5;
  const Eigen::Vector3d zero = Eigen::Vector3d::Zero();
  const ImuPreintegration mean =
      PreintegrateInterval(d.imu, t_i, t_j, zero, zero, d.calibration, {});
  const double dt = 1.0 / d.calibration.imu_rate;
  const double sg = d.calibration.imu_noise.gyro_noise_density / std::sqrt(dt);
  const double sa = d.calibration.imu_noise.accel_noise_density / std::sqrt(dt);
  Random rng(7);
  const int draws = 400;
  Matrix9d sum = Matrix9d::Zero();
  for (int m = 0; m < draws; ++m) {
    std::vector<sensor::ImuSample> noisy = d.imu;
    for (sensor::ImuSample& s : noisy) {
      s.gyro += sg * rng.Gaussian<3>();
      s.accel += sa * rng.Gaussian<3>();
    }
    const ImuPreintegration p =
        PreintegrateInterval(noisy, t_i, t_j, zero, zero, d.calibration, {});
    Eigen::Matrix<double, 9, 1> e;
    e << QuaternionLog(Eigen::Quaterniond(mean.delta_q().conjugate() * p.delta_q())),
        p.delta_v() - mean.delta_v(), p.delta_p() - mean.delta_p();
    sum += e * e.transpose();
  }
  const Eigen::Matrix<double, 9, 1> sampled = (sum / draws).diagonal();
  const Eigen::Matrix<double, 9, 1> propagated = mean.covariance().diagonal();
  for (int k = 0; k < 9; ++k) {
    EXPECT_NEAR(sampled[k] / propagated[k], 1.0, 0.2) << "coordinate " << k;
  }
  // The couplings too (the diagonal cannot see the sign of δθ -> δv, δp): whitened by the
  // propagated covariance, P = L Lᵀ, the sample covariance L⁻¹ S L⁻ᵀ is the identity up to
  // sampling (off-diagonal correlations of 400 draws have σ 0.05): every entry within 0.25.
  const Eigen::LLT<Matrix9d> llt(mean.covariance());
  ASSERT_EQ(llt.info(), Eigen::Success);
  const Matrix9d L_inv = llt.matrixL().solve(Matrix9d::Identity());
  const Matrix9d whitened = L_inv * (sum / draws) * L_inv.transpose();
  EXPECT_LT((whitened - Matrix9d::Identity()).cwiseAbs().maxCoeff(), 0.25) << whitened;
}

TEST(PreintegrationTest, RightJacobianMatchesFiniteDifferencesOfExp) {
  // Exp(φ + δ) ≈ Exp(φ) Exp(J_r(φ) δ): central differences of Log(Exp(φ)⁻¹ Exp(φ + h e_k)).
  for (const Eigen::Vector3d& phi : {Eigen::Vector3d(0.3, -0.2, 0.5),
                                     Eigen::Vector3d(1e-6, 2e-6, 0), Eigen::Vector3d(2, 1, -1)}) {
    Eigen::Matrix3d numeric;
    const double h = 1e-6;
    for (int k = 0; k < 3; ++k) {
      const Eigen::Vector3d e = Eigen::Vector3d::Unit(k) * h;
      const Eigen::Quaterniond q = QuaternionExp(phi);
      numeric.col(k) = (QuaternionLog(Eigen::Quaterniond(q.conjugate() *
                                                         QuaternionExp(Eigen::Vector3d(phi + e)))) -
                        QuaternionLog(Eigen::Quaterniond(
                            q.conjugate() * QuaternionExp(Eigen::Vector3d(phi - e))))) /
                       (2 * h);
    }
    EXPECT_LT((numeric - RightJacobian(phi)).cwiseAbs().maxCoeff(), 1e-8) << phi.transpose();
  }
}

TEST(PreintegrationTest, GapsAreInflatedOrRefused) {
  sensor::Dataset d = NoisyDataset();
  // Remove 20 samples (50 ms) inside [0.4, 0.6].
  std::vector<sensor::ImuSample> gappy;
  for (const sensor::ImuSample& s : d.imu) {
    if (s.t < 0.45 || s.t > 0.5) gappy.push_back(s);
  }
  const Eigen::Vector3d zero = Eigen::Vector3d::Zero();
  PreintegrationStats stats;
  const ImuPreintegration inflated =
      PreintegrateInterval(gappy, 0.4, 0.6, zero, zero, d.calibration, {}, &stats);
  const ImuPreintegration plain =
      PreintegrateInterval(d.imu, 0.4, 0.6, zero, zero, d.calibration, {});
  EXPECT_EQ(stats.gaps, 1);
  EXPECT_NEAR(stats.longest_gap, 0.055, 1e-9);  // samples 0.4475 -> 0.5025 s
  EXPECT_GT(inflated.covariance().trace(), 2.0 * plain.covariance().trace());
  PropagatorOptions strict;
  strict.gap_policy = ImuGapPolicy::kError;
  EXPECT_NE(ErrorOf([&] {
              PreintegrateInterval(gappy, 0.4, 0.6, zero, zero, d.calibration, strict);
            }).find("IMU gap"),
            std::string::npos);
  EXPECT_NE(ErrorOf([&] {
              PreintegrateInterval(d.imu, 0.5, 0.5, zero, zero, d.calibration, {});
            }).find("is empty"),
            std::string::npos);
}

}  // namespace
}  // namespace oat::estimation
