// The MSCKF's camera–IMU time offset t_d (issue 32; docs/math.md §10, state.h): a known t_d
// applied, and t_d estimated online (Li & Mourikis 2014).

#include <gtest/gtest.h>

#include <Eigen/Cholesky>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>
#include <string_view>
#include <vector>

#include "oat/common/constants.h"
#include "oat/common/error.h"
#include "oat/common/random.h"
#include "oat/common/so3.h"
#include "oat/common/test_errors.h"
#include "oat/common/test_jacobian.h"
#include "oat/estimation/chi_squared.h"
#include "oat/estimation/evaluation.h"
#include "oat/estimation/msckf.h"
#include "oat/estimation/propagator.h"
#include "oat/estimation/state.h"
#include "oat/estimation/test_datasets.h"
#include "oat/estimation/test_estimates.h"

namespace oat::estimation {
namespace {

using testing::ExpectBitIdentical;
using testing::MakeSyntheticDataset;
using testing::SyntheticOptions;

bool TimeOffsetTextContains(const std::string& text, const std::string& part) {
  return text.find(part) != std::string::npos;
}

// ---- the clone's t_d Jacobian ----

/// The IMU state of `initial` propagated to t with every sample of `dataset` (a fresh
/// propagator, since propagation drops the samples it has passed).
State PropagatedTo(const sensor::Dataset& dataset, const InitialState& initial,
                   const TimeOffsetSetup& time_offset, double t) {
  State state(initial, {}, 0.05, 0.02, true, time_offset);
  Propagator propagator(dataset.calibration, {}, true);
  for (const sensor::ImuSample& s : dataset.imu) propagator.AddImu(s);
  propagator.PropagateTo(t, &state);
  return state;
}

TEST(MsckfTimeOffsetTest, TheClonesTimeOffsetJacobianIsTheDerivativeOfThePropagatedPose) {
  // A clone at t + t̂_d stands for the pose at t + t_d: its error is δ_pose + J δt_d with
  // J = [v_W; ω_I], ω_I = gyro − b̂_g (right perturbation). Oracle: central differences of
  // the pose propagated (RK4, the filter's own propagation) to τ ± h, as a tangent at the
  // pose at τ: [p(τ + h) − p(τ); Log(q(τ)⁻¹ ⊗ q(τ + h))]. Noisy IMU, non-zero biases, and τ
  // between two samples (two cases) and on one.
  SyntheticOptions o;
  o.duration = 1.0;
  o.initial_gyro_bias = {0.01, -0.02, 0.015};
  o.initial_accel_bias = {0.05, 0.1, -0.08};
  const sensor::Dataset d = MakeSyntheticDataset(o);
  InitialState initial = InitialStateFromGroundTruth(d);
  initial.imu.b_g = {0.004, -0.01, 0.02};  // an estimate, not the truth
  const TimeOffsetSetup td{0.0, true, 0.01};
  for (const double tau : {0.40125, 0.6008, 0.6}) {
    const bool on_sample = tau == 0.6;
    const State at = PropagatedTo(d, initial, td, tau);
    Propagator gyro(d.calibration, {}, true);
    for (const sensor::ImuSample& s : d.imu) gyro.AddImu(s);
    Eigen::Matrix<double, 6, 1> J;
    J << at.imu.v_W, gyro.GyroAt(tau) - at.imu.b_g;
    const auto pose_offset = [&](const Eigen::Matrix<double, 1, 1>& h) {
      const State s = PropagatedTo(d, initial, td, tau + h[0]);
      Eigen::Matrix<double, 6, 1> delta;
      delta << s.imu.p_WI - at.imu.p_WI,
          QuaternionLog<double>(at.imu.q_WI.conjugate() * s.imu.q_WI);
      return delta;
    };
    // The derivative of the RK4 result by its end time is v and ω to O(Δt⁴); a step h =
    // 1e-5 s stays inside the sample interval (2.5 ms) around τ. On a sample the gyro,
    // linear between samples, has a kink, and the central difference of θ is off by
    // h |Δω̇| / 4 (measured 1.3e-5 at h = 1e-5 with the noisy gyro's Δω̇): h = 1e-7 there.
    EXPECT_TRUE(oat::testing::CheckJacobian(
        pose_offset, Eigen::Matrix<double, 1, 1>::Zero(), J,
        on_sample ? oat::testing::JacobianTolerance{.absolute = 1e-6, .relative = 0.0}
                  : oat::testing::JacobianTolerance{.absolute = 1e-8, .relative = 1e-6},
        {.step = on_sample ? 1e-7 : 1e-5}))
        << "τ = " << tau;
  }
  // The filter clones with that J: its first frame, at the initial time (so P_pose,td = 0),
  // leaves P_clone,td = J σ_td² with v and ω = gyro − b̂_g there.
  sensor::Dataset rig = d;
  rig.calibration.timeshift_prior_std = 0.002;
  MsckfOptions options;
  options.calibrate_time_offset = true;
  Msckf filter(rig.calibration, options, initial);
  for (const sensor::ImuSample& s : d.imu) filter.AddImu(s);
  filter.AddFrame(d.frames[0]);
  const State& state = filter.state();
  ASSERT_EQ(state.num_clones(), 1);
  Propagator gyro(d.calibration, {}, true);
  for (const sensor::ImuSample& s : d.imu) gyro.AddImu(s);
  Eigen::Matrix<double, 6, 1> J;
  J << initial.imu.v_W, gyro.GyroAt(d.frames[0].t) - initial.imu.b_g;
  const Eigen::VectorXd column =
      state.P.block(state.clone_offset(0), state.time_offset_offset(), 6, 1) / (0.002 * 0.002);
  EXPECT_LT((column - J).norm(), 1e-12 * J.norm()) << column.transpose() << " / " << J.transpose();
}

TEST(MsckfTimeOffsetTest, CloningWithTheTimeOffsetIsTheLinearMapOfTheAugmentedState) {
  // The new clone is x_c = A x, A = [I₆ on the IMU pose | J on t_d]: its covariance rows and
  // block are A P and A P Aᵀ. Oracle: the dense A applied to a generic P (all of the state's
  // blocks correlated), with and without the extrinsic block, two clones deep.
  for (const bool extrinsic : {true, false}) {
    State s(InitialState{}, {}, 0.05, 0.02, extrinsic, {0.003, true, 0.01});
    s.imu.v_W = {1.1, -0.4, 0.3};
    Random rng(7);
    for (int clone = 0; clone < 2; ++clone) {
      const int n = s.dim();
      Eigen::MatrixXd M(n, n);
      for (int i = 0; i < n; ++i)
        for (int j = 0; j < n; ++j) M(i, j) = rng.Gaussian();
      s.P = 1e-3 * M * M.transpose() + 1e-4 * Eigen::MatrixXd::Identity(n, n);
      s.Symmetrize();  // as the filter keeps it
      const Eigen::MatrixXd P = s.P;
      const Eigen::Vector3d omega(0.3, -1.2, 0.7);
      Eigen::MatrixXd A = Eigen::MatrixXd::Zero(n + 6, n);
      A.topRows(n).setIdentity();
      A.block(n, 0, 6, 6).setIdentity();
      A.block(n, s.time_offset_offset(), 3, 1) = s.imu.v_W;
      A.block(n + 3, s.time_offset_offset(), 3, 1) = omega;
      s.AugmentClone(clone, omega);
      const Eigen::MatrixXd expected = A * P * A.transpose();
      EXPECT_LT((s.P - expected).cwiseAbs().maxCoeff(), 1e-15) << "extrinsic " << extrinsic;
      EXPECT_EQ(s.P, s.P.transpose());
    }
    EXPECT_EQ(s.time_offset_offset(), extrinsic ? 21 : 15);
    EXPECT_EQ(s.clone_offset(0), extrinsic ? 22 : 16);
    // The marginal covariance puts t_d at 21 in either layout; Correct moves it additively.
    const EstimateSample e = s.Estimate();
    EXPECT_EQ(e.t_d, 0.003);
    EXPECT_EQ(e.covariance(kOffsetTimeOffset, kOffsetTimeOffset),
              s.P(s.time_offset_offset(), s.time_offset_offset()));
    EXPECT_EQ(e.covariance(kOffsetTimeOffset, kOffsetV + 1),
              s.P(s.time_offset_offset(), kOffsetV + 1));
    Eigen::VectorXd dx = Eigen::VectorXd::Zero(s.dim());
    dx[s.time_offset_offset()] = 0.002;
    s.Correct(dx);
    EXPECT_DOUBLE_EQ(s.t_d, 0.005);
    // Marginalising the oldest clone keeps t_d's rows: its variance and its correlation with
    // the remaining clone.
    const double var = s.P(s.time_offset_offset(), s.time_offset_offset());
    const double cross = s.P(s.time_offset_offset(), s.clone_offset(1));
    s.MarginalizeOldestClone();
    EXPECT_EQ(s.P(s.time_offset_offset(), s.time_offset_offset()), var);
    EXPECT_EQ(s.P(s.time_offset_offset(), s.clone_offset(0)), cross);
  }
}

TEST(MsckfTimeOffsetTest, ABadTimeOffsetIsAnErrorNamingTheRigsField) {
  EXPECT_TRUE(TimeOffsetTextContains(oat::testing::ErrorOf([] {
                                       State(InitialState{}, {}, 0.05, 0.02, true, {NAN, false});
                                     }),
                                     "camera.timeshift_cam_imu = nan"));
  EXPECT_TRUE(TimeOffsetTextContains(oat::testing::ErrorOf([] {
                                       State(InitialState{}, {}, 0.05, 0.02, true, {5.0, false});
                                     }),
                                     "camera.timeshift_cam_imu = 5"));
  EXPECT_TRUE(
      TimeOffsetTextContains(oat::testing::ErrorOf([] {
                               State(InitialState{}, {}, 0.05, 0.02, true, {0.0, true, 0.0});
                             }),
                             "camera.timeshift_prior_std = 0"));
  // Through the rig, the filter refuses it before any work (the rig's validation).
  SyntheticOptions o;
  o.duration = 0.5;
  o.landmarks_per_frame = 10;
  sensor::Dataset d = MakeSyntheticDataset(o);
  MsckfOptions options;
  options.calibrate_time_offset = true;
  for (const double bad : {static_cast<double>(NAN), 2.0, -1e9}) {
    d.calibration.timeshift_cam_imu = bad;
    EXPECT_TRUE(TimeOffsetTextContains(
        oat::testing::ErrorOf([&] { RunMsckf(d, options, InitialStateFromGroundTruth(d)); }),
        "timeshift_cam_imu"))
        << bad;
  }
  d.calibration.timeshift_cam_imu = 0.0;
  d.calibration.timeshift_prior_std = NAN;
  EXPECT_TRUE(TimeOffsetTextContains(
      oat::testing::ErrorOf([&] { RunMsckf(d, options, InitialStateFromGroundTruth(d)); }),
      "timeshift_prior_std"));
}

// ---- a known t_d, applied ----

TEST(MsckfTimeOffsetTest, AZeroTimeOffsetOrNoneGivesTheSameBits) {
  // With t_d = 0 the frame stamped t is processed at t + 0 = t exactly: an explicit
  // timeshift_cam_imu = 0 and an explicit calibrate_time_offset = false change nothing.
  // (Before issue 32 the filter took every stamp for the IMU's time; the known-offset test
  // below checks the applied offset against those semantics.)
  SyntheticOptions o;
  o.duration = 2.0;
  o.landmarks_per_frame = 30;
  const sensor::Dataset d = MakeSyntheticDataset(o);
  const InitialState initial = InitialStateFromGroundTruth(d);
  const std::vector<EstimateSample> absent = RunMsckf(d, {}, initial);
  sensor::Dataset zero = d;
  zero.calibration.timeshift_cam_imu = 0.0;
  MsckfOptions off;
  off.calibrate_time_offset = false;
  ExpectBitIdentical(RunMsckf(zero, off, initial), absent);
  ASSERT_EQ(absent.size(), d.frames.size());
  for (std::size_t i = 0; i < absent.size(); ++i) {
    EXPECT_EQ(absent[i].t, d.frames[i].t);
    EXPECT_EQ(absent[i].t_d, 0.0);
    EXPECT_TRUE(absent[i].covariance.row(kOffsetTimeOffset).isZero());
    EXPECT_TRUE(absent[i].covariance.col(kOffsetTimeOffset).isZero());
  }
}

TEST(MsckfTimeOffsetTest, AKnownTimeOffsetIsTheStampsShiftedByIt) {
  // The old semantics as the oracle: the filter takes a stamp for the IMU's time. A rig with
  // timeshift_cam_imu = t_d must then give the bits of the same frames re-stamped t + t_d by
  // hand on a rig without one — t_d itself aside, reported as the applied value with a zero
  // covariance row. Both signs of t_d; with t_d < 0 the first frame's capture time is
  // before the initial state's and it is skipped.
  for (const double t_d : {0.005, -0.004}) {
    SyntheticOptions o;
    o.duration = 2.0;
    o.landmarks_per_frame = 30;
    o.time_offset = t_d;
    const sensor::Dataset d = MakeSyntheticDataset(o);
    const InitialState initial = InitialStateFromGroundTruth(d);
    sensor::Dataset known = d;
    known.calibration.timeshift_cam_imu = t_d;
    sensor::Dataset shifted = d;
    for (sensor::FeatureFrame& f : shifted.frames) f.t += t_d;
    MsckfSummary summary_known, summary_shifted;
    const std::vector<EstimateSample> a = RunMsckf(known, {}, initial, &summary_known);
    const std::vector<EstimateSample> b = RunMsckf(shifted, {}, initial, &summary_shifted);
    ExpectBitIdentical(a, b, /*except_time_offset=*/true);
    EXPECT_EQ(summary_known.measurements_skipped, t_d < 0.0 ? 1 : 0);
    EXPECT_EQ(summary_known.measurements_skipped, summary_shifted.measurements_skipped);
    ASSERT_FALSE(a.empty());
    for (const EstimateSample& e : a) {
      EXPECT_EQ(e.t_d, t_d);
      EXPECT_TRUE(e.covariance.row(kOffsetTimeOffset).isZero());
    }
  }
}

TEST(MsckfTimeOffsetTest, AFrameTheOffsetCarriesPastTheLastImuSampleIsSkipped) {
  // Frames up to the last IMU sample, a rig that says t_d = 10 ms: the last frame's capture
  // time is past the recording, so it is skipped (not extrapolated to a time the ground
  // truth does not reach), warned about, and every estimate can be evaluated.
  SyntheticOptions o;
  o.duration = 1.0;
  o.landmarks_per_frame = 20;
  sensor::Dataset d = MakeSyntheticDataset(o);
  ASSERT_EQ(d.frames.back().t, d.imu.back().t);
  d.calibration.timeshift_cam_imu = 0.01;
  MsckfSummary summary;
  const std::vector<EstimateSample> e = RunMsckf(d, {}, InitialStateFromGroundTruth(d), &summary);
  EXPECT_EQ(summary.measurements_skipped, 1);
  EXPECT_EQ(e.size(), d.frames.size() - 1);
  EXPECT_LE(e.back().t, d.imu.back().t);
  bool warned = false;
  for (const std::string& w : summary.warnings) {
    warned = warned || TimeOffsetTextContains(w, "is after the last IMU sample");
  }
  EXPECT_TRUE(warned);
  EXPECT_NO_THROW(EvaluateEstimates(e, d));
}

TEST(MsckfTimeOffsetTest, FramesWaitUntilTheImuReachesTheirCaptureTime) {
  // A frame stamped t, with t_d = 50 ms, needs the IMU up to t + 50 ms: fed in stamp order
  // (Run), it waits in the queue, and is processed exactly as when every IMU sample came
  // first.
  SyntheticOptions o;
  o.duration = 1.5;
  o.landmarks_per_frame = 20;
  o.time_offset = 0.05;
  sensor::Dataset d = MakeSyntheticDataset(o);
  d.calibration.timeshift_cam_imu = 0.05;
  const InitialState initial = InitialStateFromGroundTruth(d);
  MsckfSummary summary;
  const std::vector<EstimateSample> merged = RunMsckf(d, {}, initial, &summary);
  EXPECT_EQ(summary.extrapolations, 0);
  Msckf filter(d.calibration, {}, initial);
  for (const sensor::ImuSample& s : d.imu) filter.AddImu(s);
  for (const sensor::FeatureFrame& f : d.frames) filter.AddFrame(f);
  filter.Finish();
  ExpectBitIdentical(filter.estimates(), merged);
  // Frame by frame in stamp order: the last frame (true time ≤ the IMU's end) is processed
  // only once the IMU reaches its stamp + 50 ms.
  Msckf streaming(d.calibration, {}, initial);
  std::size_t next_imu = 0;
  for (const sensor::FeatureFrame& f : d.frames) {
    while (next_imu < d.imu.size() && d.imu[next_imu].t <= f.t) streaming.AddImu(d.imu[next_imu++]);
    streaming.AddFrame(f);
    for (const EstimateSample& e : streaming.estimates()) EXPECT_LE(e.t, d.imu[next_imu - 1].t);
  }
  EXPECT_LT(streaming.estimates().size(), d.frames.size());
  while (next_imu < d.imu.size()) streaming.AddImu(d.imu[next_imu++]);
  streaming.Finish();
  ExpectBitIdentical(streaming.estimates(), merged);
}

// ---- t_d estimated ----

/// One run's outcome, for the comparisons below.
struct TimeOffsetRun {
  double p_IC_error = 0.0;  ///< final ‖p̂_IC − p_IC‖ [m]
  double q_IC_error = 0.0;  ///< final q_IC angle [rad]
  double nees_ic = 0.0;     ///< final NEES of T_IC (6 dof)
  double t_d = 0.0;         ///< final t̂_d [s]
  double sigma_t_d = 0.0;   ///< its σ [s]
  long skipped = 0;
};

/// How a Monte Carlo run treats the dataset's true offset.
enum class Treatment { kEstimated, kApplied, kIgnored };

/// A run of the Monte Carlo protocol of msckf_test.cc (initial state and biases drawn from
/// the prior, T_IC guess from its prior) on a dataset with true offset `true_t_d`. Estimated:
/// the rig's guess is t_d + N(0, guess_std²) with that σ as its prior. Applied: the rig's
/// value is the truth. Ignored: the rig has none.
TimeOffsetRun RunTimeOffsetMonteCarlo(std::uint64_t seed, double true_t_d, Treatment treatment,
                                      double duration, int landmarks, double guess_std = 0.005) {
  SyntheticOptions o;
  o.duration = duration;
  o.landmarks_per_frame = landmarks;
  o.seed = seed;
  o.time_offset = true_t_d;
  MsckfOptions options;
  Random rng(DeriveSeed(seed, "bias"));
  o.initial_gyro_bias = options.prior.gyro_bias * rng.Gaussian<3>();
  o.initial_accel_bias = options.prior.accel_bias * rng.Gaussian<3>();
  sensor::Dataset d = MakeSyntheticDataset(o);
  if (treatment == Treatment::kEstimated) {
    options.calibrate_time_offset = true;
    Random guess(DeriveSeed(seed, "time offset guess"));
    d.calibration.timeshift_cam_imu = true_t_d + guess_std * guess.Gaussian();
    d.calibration.timeshift_prior_std = guess_std;
  } else if (treatment == Treatment::kApplied) {
    d.calibration.timeshift_cam_imu = true_t_d;
  }
  MsckfSummary summary;
  const std::vector<EstimateSample> estimates =
      RunMsckf(d, options, testing::PerturbedInitialState(d, options.prior, seed), &summary);
  const Evaluation ev = EvaluateEstimates(estimates, d);
  TimeOffsetRun r;
  r.p_IC_error = ev.summary.final_p_IC_error_norm;
  r.q_IC_error = ev.summary.final_q_IC_error;
  r.nees_ic = ev.samples.back().nees_extrinsics;
  r.t_d = estimates.back().t_d;
  r.sigma_t_d = std::sqrt(estimates.back().covariance(kOffsetTimeOffset, kOffsetTimeOffset));
  r.skipped = summary.measurements_skipped;
  return r;
}

double Median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  const std::size_t n = v.size();
  return n % 2 == 1 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

TEST(MsckfTimeOffsetTest, RecoversAFiveMillisecondOffsetWithinItsSigma) {
  // 6 s of noisy data (IMU and 1 px), 100 landmarks, T_IC guessed with σ 5 cm / 1° per axis,
  // a true t_d of 5 ms and a rig that says 0 ± 10 ms (the default prior). Bounds: |error| <
  // 3σ and σ < 1 ms, seeds 1–3.
  for (const std::uint64_t seed : {1, 2, 3}) {
    SyntheticOptions o;
    o.landmarks_per_frame = 100;
    o.seed = seed;
    o.time_offset = 0.005;
    const sensor::Dataset d = MakeSyntheticDataset(o);
    MsckfOptions options;
    options.calibrate_time_offset = true;
    MsckfSummary summary;
    const std::vector<EstimateSample> estimates =
        RunMsckf(d, options, InitialStateFromGroundTruth(d), &summary);
    ASSERT_EQ(estimates.size(), d.frames.size());
    const EstimateSample& last = estimates.back();
    const double sigma = std::sqrt(last.covariance(kOffsetTimeOffset, kOffsetTimeOffset));
    const Evaluation ev = EvaluateEstimates(estimates, d);
    std::printf(
        "t_d = 5 ms from 0 ± 10 ms, seed %d: t̂_d %.4f ms, error %.4f ms, σ %.4f ms; p_IC error "
        "%.2f mm, q_IC %.4f°; %s\n",
        static_cast<int>(seed), 1e3 * last.t_d, 1e3 * (last.t_d - 0.005), 1e3 * sigma,
        1e3 * ev.summary.final_p_IC_error_norm, ev.summary.final_q_IC_error / kDegree,
        summary.BriefReport().c_str());
    EXPECT_LT(std::abs(last.t_d - 0.005), 3.0 * sigma) << "seed " << seed;
    EXPECT_LT(sigma, 1e-3) << "seed " << seed;
    EXPECT_LT(ev.summary.final_p_IC_error_norm, 0.01) << "seed " << seed;
    EXPECT_EQ(summary.updates_rejected, 0);
    EXPECT_EQ(summary.measurements_skipped, 0);
    // The estimates' times are the frames' capture times on the IMU's clock.
    for (std::size_t i = 0; i < estimates.size(); ++i) {
      const double t = d.frames[i].t + (i == 0 ? 0.0 : estimates[i - 1].t_d);
      EXPECT_EQ(estimates[i].t, t) << i;
    }
  }
}

/// The NEES Monte Carlo of t_d (1 dof) and T_IC (6 dof): M runs, 3 s, 20 landmarks, true
/// t_d 5 ms, the rig's guess drawn from its 5 ms prior.
void ExpectConsistentTimeOffsetOver(int runs, std::uint64_t first_seed) {
  double nees_td = 0.0, nees_ic = 0.0;
  for (int run = 0; run < runs; ++run) {
    const TimeOffsetRun r =
        RunTimeOffsetMonteCarlo(first_seed + run, 0.005, Treatment::kEstimated, 3.0, 20);
    const double e = (r.t_d - 0.005) / r.sigma_t_d;
    nees_td += e * e / runs;
    nees_ic += r.nees_ic / runs;
  }
  const NeesBand band1 = AverageNeesBand(runs, 1), band6 = AverageNeesBand(runs, 6);
  std::printf(
      "t_d Monte Carlo, %d runs: final NEES of t_d %.2f (band [%.2f, %.2f]), of T_IC %.2f (band "
      "[%.2f, %.2f])\n",
      runs, nees_td, band1.lower, band1.upper, nees_ic, band6.lower, band6.upper);
  EXPECT_TRUE(band1.Contains(nees_td)) << nees_td;
  EXPECT_TRUE(band6.Contains(nees_ic)) << nees_ic;
}

TEST(MsckfTimeOffsetTest, TheTimeOffsetAndTheExtrinsicsAreConsistentOverFiftyMonteCarloRuns) {
  ExpectConsistentTimeOffsetOver(50, 900);
}

TEST(MsckfTimeOffsetTest, EstimatingTheOffsetRecoversTheExtrinsicsThatIgnoringItLoses) {
  // Same seeds, 3 s, 20 landmarks: final T_IC errors on a t_d = 0 dataset (the reference),
  // on a t_d = 5 ms dataset with t_d estimated, with the 5 ms applied as known, and with it
  // ignored. Bounds on the medians over 20 runs: estimated and applied within 1.5× the
  // reference + 1 mm, ignored at least 2× the reference.
  const int runs = 20;
  std::vector<double> reference, estimated, applied, ignored;
  std::vector<double> q_reference, q_estimated, q_applied, q_ignored;
  for (int run = 0; run < runs; ++run) {
    const std::uint64_t seed = 900 + run;
    const TimeOffsetRun r0 = RunTimeOffsetMonteCarlo(seed, 0.0, Treatment::kIgnored, 3.0, 20);
    const TimeOffsetRun re = RunTimeOffsetMonteCarlo(seed, 0.005, Treatment::kEstimated, 3.0, 20);
    const TimeOffsetRun ra = RunTimeOffsetMonteCarlo(seed, 0.005, Treatment::kApplied, 3.0, 20);
    const TimeOffsetRun ri = RunTimeOffsetMonteCarlo(seed, 0.005, Treatment::kIgnored, 3.0, 20);
    reference.push_back(r0.p_IC_error);
    estimated.push_back(re.p_IC_error);
    applied.push_back(ra.p_IC_error);
    ignored.push_back(ri.p_IC_error);
    q_reference.push_back(r0.q_IC_error);
    q_estimated.push_back(re.q_IC_error);
    q_applied.push_back(ra.q_IC_error);
    q_ignored.push_back(ri.q_IC_error);
  }
  const double m0 = Median(reference), me = Median(estimated), ma = Median(applied),
               mi = Median(ignored);
  std::printf(
      "median final |p_IC error| over %d runs: t_d = 0 %.1f mm; t_d = 5 ms estimated %.1f mm, "
      "applied %.1f mm, ignored %.1f mm; q_IC %.3f° / %.3f° / %.3f° / %.3f°\n",
      runs, 1e3 * m0, 1e3 * me, 1e3 * ma, 1e3 * mi, Median(q_reference) / kDegree,
      Median(q_estimated) / kDegree, Median(q_applied) / kDegree, Median(q_ignored) / kDegree);
  EXPECT_LT(me, 1.5 * m0 + 1e-3);
  EXPECT_LT(ma, 1.5 * m0 + 1e-3);
  EXPECT_GT(mi, 2.0 * m0);
  EXPECT_LT(Median(q_estimated), 1.5 * Median(q_reference) + 0.01 * kDegree);
  EXPECT_LT(Median(q_applied), 1.5 * Median(q_reference) + 0.01 * kDegree);
}

/// A driver's updater that moves t̂_d as scripted (what an update may do), for the driver's
/// time rules alone.
struct ScriptedTimeOffsetOptions {
  PriorStdDevs prior;
  bool calibrate_extrinsics = false;
  PropagatorOptions propagation;
  std::vector<double> t_d_after;  ///< t̂_d after the k-th measurement's update
  bool CalibratesTimeOffset() const { return true; }
  void Validate() const {}
};

class ScriptedTimeOffsetUpdater {
 public:
  using Options = ScriptedTimeOffsetOptions;
  using Measurement = sensor::PoseMeasurement;
  using Summary = FilterSummary;
  static constexpr std::string_view kFilterName = "scripted";
  static constexpr std::string_view kMeasurementName = "measurement";

  ScriptedTimeOffsetUpdater(const sensor::Calibration&, const Options& options)
      : t_d_after_(options.t_d_after) {}
  bool first_estimates_jacobians() const { return false; }
  void Check(const Measurement&, const std::string&) const {}
  void Update(const Measurement&, State* state, Summary*) { state->t_d = t_d_after_.at(next_++); }

 private:
  std::vector<double> t_d_after_;
  std::size_t next_ = 0;
};

TEST(MsckfTimeOffsetTest, AMeasurementWhoseCaptureTimeFallsBehindTheFilterIsSkipped) {
  // Stamps 0, 1/8, 2/8, 3/8, 4/8 s (exact in binary) with t̂_d from 0; after the second
  // update t̂_d falls to −3/16 s, by more than the 1/8 s spacing, so the third's capture
  // time 2/8 − 3/16 = 1/16 is before the filter's 1/8: skipped and warned about. The
  // fourth's, 3/16, is after: taken. Then t̂_d falls to −5/16, and the fifth's capture time
  // 4/8 − 5/16 = 3/16 equals the filter's: skipped too (no two estimates at one time).
  sensor::Calibration rig;
  rig.mode = sensor::SensorMode::kPose;
  ScriptedTimeOffsetOptions options;
  options.t_d_after = {0.0, -0.1875, -0.3125};
  InitialState initial;
  FilterDriver<ScriptedTimeOffsetUpdater> filter(rig, options, initial);
  for (int i = 0; i <= 100; ++i) {
    sensor::ImuSample s;
    s.t = 0.005 * i;
    s.accel = -GravityW();
    filter.AddImu(s);
  }
  for (const double t : {0.0, 0.125, 0.25, 0.375, 0.5}) {
    sensor::PoseMeasurement z;
    z.t = t;
    filter.AddMeasurement(z);
  }
  filter.Finish();
  const FilterSummary summary = filter.summary();
  ASSERT_EQ(filter.estimates().size(), 3u);
  EXPECT_EQ(filter.estimates()[0].t, 0.0);
  EXPECT_EQ(filter.estimates()[1].t, 0.125);
  EXPECT_EQ(filter.estimates()[2].t, 0.1875);
  EXPECT_EQ(summary.measurements_skipped, 2);
  ASSERT_EQ(summary.warnings.size(), 2u);
  EXPECT_TRUE(TimeOffsetTextContains(summary.warnings[0],
                                     "measurement at t = 0.25: skipped, its capture time t + t_d = "
                                     "0.0625 s is not after the filter's time 0.125 s"))
      << summary.warnings[0];
  EXPECT_TRUE(TimeOffsetTextContains(summary.warnings[1], "capture time t + t_d = 0.1875 s"))
      << summary.warnings[1];
}

TEST(MsckfTimeOffsetTest, AFastCameraWithAFarGuessStaysInTimeOrder) {
  // A 250 Hz camera (4 ms between frames) and a t_d guess 30 ms off with σ 30 ms: the first
  // updates move t̂_d by more than a frame's spacing. The filter never goes back in time:
  // every estimate is after the one before, and a frame left behind is counted and warned
  // about, never processed at a time already passed.
  SyntheticOptions o;
  o.duration = 1.0;
  o.camera_rate = 250.0;
  o.landmarks_per_frame = 20;
  o.time_offset = 0.0;
  sensor::Dataset d = MakeSyntheticDataset(o);
  d.calibration.timeshift_cam_imu = 0.03;
  d.calibration.timeshift_prior_std = 0.03;
  MsckfOptions options;
  options.calibrate_time_offset = true;
  MsckfSummary summary;
  const std::vector<EstimateSample> estimates =
      RunMsckf(d, options, InitialStateFromGroundTruth(d), &summary);
  ASSERT_FALSE(estimates.empty());
  for (std::size_t i = 1; i < estimates.size(); ++i) {
    EXPECT_GT(estimates[i].t, estimates[i - 1].t) << i;
  }
  EXPECT_EQ(estimates.size() + summary.measurements_skipped, d.frames.size());
  long warned = 0;
  for (const std::string& w : summary.warnings) {
    warned += TimeOffsetTextContains(w, "is not after the filter's time") ? 1 : 0;
  }
  EXPECT_EQ(warned, summary.measurements_skipped);
  std::printf("250 Hz, t_d guess 30 ms off: %ld frames skipped, final t̂_d %.2f ms\n",
              summary.measurements_skipped, 1e3 * estimates.back().t_d);
  for (const EstimateSample& e : estimates) ASSERT_TRUE(std::isfinite(e.t_d));
}

}  // namespace
}  // namespace oat::estimation
