#include "oat/estimation/msckf.h"

#include <gtest/gtest.h>

#include <Eigen/Cholesky>
#include <cstdio>
#include <filesystem>
#include <numbers>
#include <string>

#include "oat/common/constants.h"
#include "oat/common/error.h"
#include "oat/common/random.h"
#include "oat/common/so3.h"
#include "oat/common/test_errors.h"
#include "oat/estimation/chi_squared.h"
#include "oat/estimation/estimator.h"
#include "oat/estimation/evaluation.h"
#include "oat/estimation/test_datasets.h"

namespace oat::estimation {
namespace {

using testing::MakeSyntheticDataset;
using testing::SyntheticOptions;

using oat::testing::ErrorOf;

bool Contains(const std::string& text, const std::string& part) {
  return text.find(part) != std::string::npos;
}

/// Every estimate finite, every covariance symmetric and positive semidefinite.
void ExpectFiniteAndPsd(const std::vector<EstimateSample>& estimates) {
  for (const EstimateSample& e : estimates) {
    ASSERT_TRUE(e.p_WI.allFinite() && e.q_WI.coeffs().allFinite() && e.v_W.allFinite() &&
                e.b_g.allFinite() && e.b_a.allFinite() && e.p_IC.allFinite() &&
                e.q_IC.coeffs().allFinite() && e.covariance.allFinite())
        << "t = " << e.t;
    EXPECT_EQ(e.covariance, e.covariance.transpose()) << "t = " << e.t;
    // PSD to rounding: P + 1e-12 max(diag P) I has a Cholesky factor.
    Eigen::MatrixXd P = e.covariance;
    P.diagonal().array() += 1e-12 * P.diagonal().maxCoeff();
    EXPECT_EQ(Eigen::LLT<Eigen::MatrixXd>(P).info(), Eigen::Success) << "t = " << e.t;
  }
}

TEST(MsckfTest, StaysAtTheTruthWithNoiseFreeDataAndTrueExtrinsics) {
  // Zero IMU and pixel noise in the data, T_IC_initial = T_IC_true; the filter still
  // assumes the nominal noise. Then only RK4 and linearisation errors remain, and the
  // estimate must not wander: tolerances 2 mm, 0.01°, 5 mm/s, 0.5 mm and 0.01° over the
  // whole run (measured: 0.1 mm, 0.001°, 0.02 mm).
  SyntheticOptions o;
  o.landmarks_per_frame = 100;
  o.imu_noise = o.pixel_noise = o.perturb_extrinsics = false;
  const sensor::Dataset d = MakeSyntheticDataset(o);
  for (const bool fej : {true, false}) {
    MsckfOptions options;
    options.first_estimates_jacobians = fej;
    MsckfSummary summary;
    // The progress hook (issue 30): once per frame, its time and the last frame's.
    std::vector<double> seen;
    const std::vector<EstimateSample> estimates = RunMsckf(
        d, options, InitialStateFromGroundTruth(d), &summary, [&seen, &d](double t, double t_end) {
          EXPECT_EQ(t_end, d.frames.back().t);
          seen.push_back(t);
        });
    ASSERT_EQ(seen.size(), d.frames.size());
    for (size_t i = 0; i < seen.size(); ++i) EXPECT_EQ(seen[i], d.frames[i].t);
    ASSERT_EQ(estimates.size(), d.frames.size());
    EXPECT_EQ(summary.measurements_processed, static_cast<long>(d.frames.size()));
    EXPECT_GT(summary.features_updated, 500);
    EXPECT_EQ(summary.features_rejected_chi2, 0);
    const Evaluation ev = EvaluateEstimates(estimates, d);
    double max_p = 0, max_q = 0, max_v = 0, max_pic = 0, max_qic = 0;
    for (const ErrorSample& x : ev.samples) {
      max_p = std::max(max_p, x.position_error.norm());
      max_q = std::max(max_q, x.orientation_error);
      max_v = std::max(max_v, x.velocity_error.norm());
      max_pic = std::max(max_pic, x.p_IC_error_norm);
      max_qic = std::max(max_qic, x.q_IC_error);
    }
    std::printf(
        "noise-free, FEJ %s: max errors p %.2e m, θ %.2e°, v %.2e m/s, p_IC %.2e m, "
        "q_IC %.2e°\n",
        fej ? "on" : "off", max_p, max_q / kDegree, max_v, max_pic, max_qic / kDegree);
    EXPECT_LT(max_p, 2e-3);
    EXPECT_LT(max_q, 0.01 * kDegree);
    EXPECT_LT(max_v, 5e-3);
    EXPECT_LT(max_pic, 5e-4);
    EXPECT_LT(max_qic, 0.01 * kDegree);
    ExpectFiniteAndPsd(estimates);
  }
}

TEST(MsckfTest, ConvergesTheExtrinsicsFromAPerturbedStartAt400Landmarks) {
  // Noisy IMU and 1 px pixels, T_IC_initial drawn with σ 5 cm / 1° per axis, 6 s of the
  // exciting trajectory at 400 landmarks per frame. Bounds: final ‖e_pIC‖ < 1 cm and
  // e_qIC < 0.1° (measured, seeds 1–3: 4.2, 4.0, 3.1 mm and 0.009°, 0.027°, 0.012° from
  // 18, 4.9, 6.5 cm and 2.8°, 1.2°, 2.0°).
  for (const std::uint64_t seed : {1, 2, 3}) {
    SyntheticOptions o;
    o.landmarks_per_frame = 400;
    o.seed = seed;
    const sensor::Dataset d = MakeSyntheticDataset(o);
    MsckfSummary summary;
    const std::vector<EstimateSample> estimates =
        RunMsckf(d, {}, InitialStateFromGroundTruth(d), &summary);
    const Evaluation ev = EvaluateEstimates(estimates, d);
    const double initial_p = (d.calibration.T_IC_initial.p - d.calibration.T_IC_true.p).norm();
    const double initial_q = RotationAngle(d.calibration.T_IC_initial.q, d.calibration.T_IC_true.q);
    std::printf(
        "400 landmarks, seed %d: p_IC error %.2f mm (from %.1f mm), q_IC error %.4f° (from "
        "%.2f°), final position error %.1f mm; %s\n",
        static_cast<int>(seed), 1e3 * ev.summary.final_p_IC_error_norm, 1e3 * initial_p,
        ev.summary.final_q_IC_error / kDegree, initial_q / kDegree,
        1e3 * ev.summary.final_position_error, summary.BriefReport().c_str());
    EXPECT_LT(ev.summary.final_p_IC_error_norm, 0.01) << "seed " << seed;
    EXPECT_LT(ev.summary.final_q_IC_error, 0.1 * kDegree) << "seed " << seed;
    EXPECT_LT(ev.summary.final_p_IC_error_norm, 0.2 * initial_p) << "seed " << seed;
    // The reported uncertainty shrank with it: σ(p_IC) per axis below 3 mm.
    const EstimateCovariance& P = estimates.back().covariance;
    EXPECT_LT((P.block<3, 3>(kOffsetPic, kOffsetPic).diagonal().maxCoeff()), 9e-6);
    EXPECT_EQ(summary.updates_rejected, 0);
  }
}

TEST(MsckfTest, IsConsistentOverTwentyMonteCarloRuns) {
  // 20 runs with different noise seeds and T_IC draws (40 landmarks, 6 s). Each run starts
  // from the truth ⊞ a draw from the IMU prior, and its true initial biases are drawn
  // from the bias prior, so the prior is honest. Statistic: the NEES of the 6-dof IMU
  // pose and of the 6-dof T_IC at the final estimate, averaged over the M = 20 runs; a
  // consistent filter has it inside the 95 % band [χ²_{0.025}(120), χ²_{0.975}(120)] / 20
  // = [4.58, 7.61] (chi_squared.h).
  const int runs = 20;
  double pose = 0.0, extrinsics = 0.0, pose_time = 0.0, extrinsics_time = 0.0;
  for (int run = 0; run < runs; ++run) {
    SyntheticOptions o;
    o.landmarks_per_frame = 40;
    o.seed = 100 + run;
    const MsckfOptions options;
    Random rng(DeriveSeed(o.seed, "bias"));
    o.initial_gyro_bias = options.prior.gyro_bias * rng.Gaussian<3>();
    o.initial_accel_bias = options.prior.accel_bias * rng.Gaussian<3>();
    const sensor::Dataset d = MakeSyntheticDataset(o);
    const std::vector<EstimateSample> estimates =
        RunMsckf(d, options, testing::PerturbedInitialState(d, options.prior, o.seed));
    const Evaluation ev = EvaluateEstimates(estimates, d);
    ASSERT_TRUE(ev.samples.back().has_nees_extrinsics);
    pose += ev.samples.back().nees_pose / runs;
    extrinsics += ev.samples.back().nees_extrinsics / runs;
    pose_time += ev.summary.mean_nees_pose / runs;
    extrinsics_time += ev.summary.mean_nees_extrinsics / runs;
  }
  const NeesBand band = AverageNeesBand(runs, 6);
  std::printf(
      "NEES over %d runs at the final time: pose %.2f, T_IC %.2f (band [%.2f, %.2f]); "
      "averaged over time too: pose %.2f, T_IC %.2f\n",
      runs, pose, extrinsics, band.lower, band.upper, pose_time, extrinsics_time);
  EXPECT_TRUE(band.Contains(pose)) << pose;
  EXPECT_TRUE(band.Contains(extrinsics)) << extrinsics;
}

TEST(MsckfTest, AThirtyHertzCameraBetweenTwoHundredHertzImuSamplesStaysAtTheTruth) {
  // Issue 30: frames at k/30 s, two of every three between IMU samples (5 ms apart), so the
  // filter propagates to times that are no IMU time and clones there. Noise-free data,
  // true extrinsics: the estimate must stay at the truth as at 10 Hz (the bounds of
  // StaysAtTheTruth…), and no worse than with 40 Hz frames, which all fall on IMU samples
  // (measured: see the printout).
  double max_p_on_samples = 0.0;
  for (const double rate : {40.0, 30.0}) {
    SyntheticOptions o;
    o.duration = 3.0;
    o.camera_rate = rate;
    o.imu_rate = 200.0;
    o.landmarks_per_frame = 40;
    o.imu_noise = o.pixel_noise = o.perturb_extrinsics = false;
    const sensor::Dataset d = MakeSyntheticDataset(o);
    ASSERT_EQ(d.frames.size(), static_cast<std::size_t>(3.0 * rate) + 1);
    MsckfSummary summary;
    const std::vector<EstimateSample> estimates =
        RunMsckf(d, {}, InitialStateFromGroundTruth(d), &summary);
    ASSERT_EQ(estimates.size(), d.frames.size());
    for (std::size_t k = 0; k < estimates.size(); ++k) {
      EXPECT_EQ(estimates[k].t, d.frames[k].t);
    }
    EXPECT_EQ(summary.features_rejected_chi2, 0);
    const Evaluation ev = EvaluateEstimates(estimates, d);
    double max_p = 0, max_q = 0, max_pic = 0;
    for (const ErrorSample& x : ev.samples) {
      max_p = std::max(max_p, x.position_error.norm());
      max_q = std::max(max_q, x.orientation_error);
      max_pic = std::max(max_pic, x.p_IC_error_norm);
    }
    std::printf(
        "%.0f Hz camera, 200 Hz IMU, noise-free: max errors p %.2e m, θ %.2e°, p_IC %.2e m\n", rate,
        max_p, max_q / kDegree, max_pic);
    EXPECT_LT(max_p, 2e-3);
    EXPECT_LT(max_q, 0.01 * kDegree);
    EXPECT_LT(max_pic, 5e-4);
    if (rate == 40.0) {
      max_p_on_samples = max_p;
    } else {
      EXPECT_NE(std::fmod(d.frames[1].t * 200.0, 1.0), 0.0);  // between two IMU samples
      EXPECT_LT(max_p, 2.0 * max_p_on_samples);
    }
  }
}

TEST(MsckfTest, AThirtyHertzCameraWithATwoHundredHertzImuIsConsistentAndConverges) {
  // The Monte Carlo of IsConsistentOverTwentyMonteCarloRuns on 3 s flights at 30 Hz frames
  // and a 200 Hz IMU: the final-time NEES averaged over 20 runs inside [4.58, 7.61], and
  // T_IC converged from its 5 cm / 1° draw (median final error below 2 cm).
  const int runs = 20;
  double pose = 0.0, extrinsics = 0.0;
  std::vector<double> errors, initial_errors;
  for (int run = 0; run < runs; ++run) {
    SyntheticOptions o;
    o.duration = 3.0;
    o.camera_rate = 30.0;
    o.imu_rate = 200.0;
    o.landmarks_per_frame = 20;
    o.seed = 700 + run;
    const MsckfOptions options;
    Random rng(DeriveSeed(o.seed, "bias"));
    o.initial_gyro_bias = options.prior.gyro_bias * rng.Gaussian<3>();
    o.initial_accel_bias = options.prior.accel_bias * rng.Gaussian<3>();
    const sensor::Dataset d = MakeSyntheticDataset(o);
    const Evaluation ev = EvaluateEstimates(
        RunMsckf(d, options, testing::PerturbedInitialState(d, options.prior, o.seed)), d);
    ASSERT_TRUE(ev.samples.back().has_nees_extrinsics);
    pose += ev.samples.back().nees_pose / runs;
    extrinsics += ev.samples.back().nees_extrinsics / runs;
    errors.push_back(ev.summary.final_p_IC_error_norm);
    initial_errors.push_back((d.calibration.T_IC_initial.p - d.calibration.T_IC_true.p).norm());
  }
  std::sort(errors.begin(), errors.end());
  std::sort(initial_errors.begin(), initial_errors.end());
  const double median = 0.5 * (errors[runs / 2 - 1] + errors[runs / 2]);
  const double initial = 0.5 * (initial_errors[runs / 2 - 1] + initial_errors[runs / 2]);
  const NeesBand band = AverageNeesBand(runs, 6);
  std::printf(
      "30 Hz / 200 Hz, NEES over %d runs at the final time: pose %.2f, T_IC %.2f (band [%.2f, "
      "%.2f]); median |p_IC error| %.1f mm from %.1f mm\n",
      runs, pose, extrinsics, band.lower, band.upper, 1e3 * median, 1e3 * initial);
  EXPECT_TRUE(band.Contains(pose)) << pose;
  EXPECT_TRUE(band.Contains(extrinsics)) << extrinsics;
  EXPECT_LT(median, 0.02);
  EXPECT_LT(median, 0.5 * initial);
}

TEST(MsckfTest, StaysFiniteAndBoundedAtFourLandmarks) {
  SyntheticOptions o;
  o.landmarks_per_frame = 4;
  const sensor::Dataset d = MakeSyntheticDataset(o);
  MsckfSummary summary;
  const std::vector<EstimateSample> estimates =
      RunMsckf(d, {}, InitialStateFromGroundTruth(d), &summary);
  ASSERT_EQ(estimates.size(), d.frames.size());
  ExpectFiniteAndPsd(estimates);
  const Evaluation ev = EvaluateEstimates(estimates, d);
  double max_p = 0.0, max_q = 0.0;
  for (const ErrorSample& x : ev.samples) {
    max_p = std::max(max_p, x.position_error.norm());
    max_q = std::max(max_q, x.orientation_error);
  }
  std::printf(
      "4 landmarks: max position error %.3f m, max orientation error %.2f°, final p_IC "
      "error %.1f mm (from %.1f mm)\n",
      max_p, max_q / kDegree, 1e3 * ev.summary.final_p_IC_error_norm,
      1e3 * (d.calibration.T_IC_initial.p - d.calibration.T_IC_true.p).norm());
  EXPECT_LT(max_p, 0.5);
  EXPECT_LT(max_q, 3.0 * kDegree);
  EXPECT_LT(ev.summary.final_p_IC_error_norm, 0.1);
  EXPECT_GT(summary.features_updated, 0);
}

TEST(MsckfTest, FixedExtrinsicsStayAtTheirInitialValue) {
  SyntheticOptions o;
  o.landmarks_per_frame = 40;
  o.perturb_extrinsics = false;
  const sensor::Dataset d = MakeSyntheticDataset(o);
  MsckfOptions options;
  options.calibrate_extrinsics = false;
  const std::vector<EstimateSample> estimates =
      RunMsckf(d, options, InitialStateFromGroundTruth(d));
  ASSERT_FALSE(estimates.empty());
  for (const EstimateSample& e : estimates) {
    EXPECT_EQ(e.p_IC, d.calibration.T_IC_true.p);
    EXPECT_TRUE((e.covariance.block<6, 6>(kOffsetPic, kOffsetPic).isZero()));
  }
  const Evaluation ev = EvaluateEstimates(estimates, d);
  EXPECT_FALSE(ev.samples.back().has_nees_extrinsics);
  EXPECT_LT(ev.summary.final_position_error, 0.05);
}

TEST(MsckfTest, StreamingInAnyInterleavingGivesTheSameEstimates) {
  SyntheticOptions o;
  o.duration = 2.0;
  o.landmarks_per_frame = 30;
  const sensor::Dataset d = MakeSyntheticDataset(o);
  const InitialState initial = InitialStateFromGroundTruth(d);
  const std::vector<EstimateSample> merged = RunMsckf(d, {}, initial);
  // All frames first, then all IMU samples: frames wait until the IMU reaches them.
  Msckf filter(d.calibration, {}, initial);
  for (const sensor::FeatureFrame& f : d.frames) filter.AddFrame(f);
  EXPECT_LE(filter.estimates().size(), 1u);  // only the frame at the initial time
  for (const sensor::ImuSample& s : d.imu) filter.AddImu(s);
  filter.Finish();
  ASSERT_EQ(filter.estimates().size(), merged.size());
  for (std::size_t i = 0; i < merged.size(); ++i) {
    EXPECT_EQ(filter.estimates()[i].t, merged[i].t);
    EXPECT_EQ(filter.estimates()[i].p_WI, merged[i].p_WI);
    EXPECT_EQ(filter.estimates()[i].covariance, merged[i].covariance);
  }
}

// ---- bad data ----

sensor::Dataset ShortDataset() {
  SyntheticOptions o;
  o.duration = 1.5;
  o.landmarks_per_frame = 20;
  return MakeSyntheticDataset(o);
}

TEST(MsckfTest, ImuTimestampsOutOfOrderAreAnError) {
  sensor::Dataset d = ShortDataset();
  std::swap(d.imu[100], d.imu[101]);
  const std::string message = ErrorOf([&] { RunMsckf(d, {}, InitialStateFromGroundTruth(d)); });
  EXPECT_TRUE(Contains(message, "out of order")) << message;
  EXPECT_TRUE(Contains(message, "imu sample 101")) << message;
}

TEST(MsckfTest, FrameTimestampsOutOfOrderAreAnError) {
  sensor::Dataset d = ShortDataset();
  std::swap(d.frames[5], d.frames[6]);
  const std::string message = ErrorOf([&] { RunMsckf(d, {}, InitialStateFromGroundTruth(d)); });
  EXPECT_TRUE(Contains(message, "out of order")) << message;
  EXPECT_TRUE(Contains(message, "feature frame 6")) << message;
}

TEST(MsckfTest, NanInAMeasurementIsAnError) {
  {
    sensor::Dataset d = ShortDataset();
    d.frames[7].observations[3].pixel.y() = std::numeric_limits<double>::quiet_NaN();
    const std::string message = ErrorOf([&] { RunMsckf(d, {}, InitialStateFromGroundTruth(d)); });
    EXPECT_TRUE(Contains(message, "feature frame 7")) << message;
    EXPECT_TRUE(Contains(message, "v = nan: must be a finite number")) << message;
  }
  {
    sensor::Dataset d = ShortDataset();
    d.imu[200].accel.z() = std::numeric_limits<double>::infinity();
    const std::string message = ErrorOf([&] { RunMsckf(d, {}, InitialStateFromGroundTruth(d)); });
    EXPECT_TRUE(Contains(message, "imu sample 200")) << message;
    EXPECT_TRUE(Contains(message, "accel.z = inf")) << message;
  }
  {
    sensor::Dataset d = ShortDataset();
    d.imu[50].t = std::numeric_limits<double>::quiet_NaN();
    EXPECT_FALSE(ErrorOf([&] { RunMsckf(d, {}, InitialStateFromGroundTruth(d)); }).empty());
  }
  {
    sensor::Dataset d = ShortDataset();
    d.frames[2].observations[0].camera = 2;
    const std::string message = ErrorOf([&] { RunMsckf(d, {}, InitialStateFromGroundTruth(d)); });
    EXPECT_TRUE(Contains(message, "camera = 2: must be 0 or 1")) << message;
  }
}

TEST(MsckfTest, AMissingDatasetFileIsTheReadersError) {
  const std::filesystem::path dir =
      std::filesystem::temp_directory_path() / "oat_estimation_test_missing";
  std::filesystem::remove_all(dir);
  sensor::WriteDataset(dir.string(), ShortDataset());
  std::filesystem::remove(dir / "imu.csv");
  const std::string message = ErrorOf([&] {
    const sensor::Dataset d = sensor::ReadDataset(dir.string());
    RunMsckf(d, {}, InitialStateFromGroundTruth(d));
  });
  EXPECT_TRUE(Contains(message, "imu.csv")) << message;
  std::filesystem::remove_all(dir);
  // A dataset without IMU data, or of the wrong sensor, is refused by RunMsckf itself.
  sensor::Dataset d = ShortDataset();
  const InitialState initial = InitialStateFromGroundTruth(d);
  d.imu.clear();
  EXPECT_TRUE(Contains(ErrorOf([&] { RunMsckf(d, {}, initial); }), "no IMU samples"));
  d.calibration.mode = sensor::SensorMode::kPose;
  EXPECT_TRUE(Contains(ErrorOf([&] { RunMsckf(d, {}, initial); }), "RunPoseEkf"));
}

TEST(MsckfTest, AnImuGapIsPropagatedWithInflatedNoiseAndReported) {
  // No IMU samples strictly between t = 0.8 and 0.95 s: a 150 ms gap, 60 periods > 5. The default
  // policy propagates across it, inflates the noise and records it; the estimate stays finite and
  // close, and its uncertainty is larger than without the gap.
  const sensor::Dataset clean = ShortDataset();
  sensor::Dataset d = clean;
  std::erase_if(d.imu, [](const sensor::ImuSample& s) { return s.t > 0.8 && s.t < 0.95; });
  MsckfSummary summary, clean_summary;
  const std::vector<EstimateSample> with_gap =
      RunMsckf(d, {}, InitialStateFromGroundTruth(d), &summary);
  const std::vector<EstimateSample> without =
      RunMsckf(clean, {}, InitialStateFromGroundTruth(clean), &clean_summary);
  EXPECT_EQ(summary.imu_gaps, 1);
  EXPECT_EQ(clean_summary.imu_gaps, 0);
  EXPECT_NEAR(summary.longest_imu_gap, 0.15, 1e-9);
  ASSERT_FALSE(summary.warnings.empty());
  EXPECT_TRUE(Contains(summary.warnings.front(), "IMU gap")) << summary.warnings.front();
  ASSERT_EQ(with_gap.size(), d.frames.size());
  ExpectFiniteAndPsd(with_gap);
  const Evaluation ev = EvaluateEstimates(with_gap, d);
  EXPECT_LT(ev.summary.rms_position_error, 0.05);
  const std::size_t after = 10;  // the frame at t = 1.0 s, just after the gap
  const auto velocity_variance = [](const EstimateSample& e) {
    return e.covariance.block<3, 3>(kOffsetV, kOffsetV).trace();
  };
  EXPECT_GT(velocity_variance(with_gap[after]), velocity_variance(without[after]));

  MsckfOptions strict;
  strict.propagation.gap_policy = ImuGapPolicy::kError;
  const std::string message = ErrorOf([&] { RunMsckf(d, strict, InitialStateFromGroundTruth(d)); });
  EXPECT_TRUE(Contains(message, "IMU gap")) << message;
}

TEST(MsckfTest, DuplicateObservationsAreDroppedWithAWarning) {
  sensor::Dataset d = ShortDataset();
  d.frames[3].observations.push_back(d.frames[3].observations.front());
  MsckfSummary summary;
  const std::vector<EstimateSample> estimates =
      RunMsckf(d, {}, InitialStateFromGroundTruth(d), &summary);
  EXPECT_EQ(summary.duplicate_observations, 1);
  ASSERT_EQ(summary.warnings.size(), 1u);
  ExpectFiniteAndPsd(estimates);
}

TEST(MsckfTest, FramesBeforeTheInitialTimeAreSkipped) {
  const sensor::Dataset d = ShortDataset();
  InitialState initial = InitialStateFromGroundTruth(d);
  const sensor::GroundTruthSample g = InterpolateGroundTruth(d.ground_truth, d.frames[3].t);
  initial.t = g.t;
  initial.imu.p_WI = g.p_WI;
  initial.imu.q_WI = g.q_WI;
  initial.imu.v_W = g.v_W;
  MsckfSummary summary;
  const std::vector<EstimateSample> estimates = RunMsckf(d, {}, initial, &summary);
  EXPECT_EQ(summary.measurements_skipped, 3);
  ASSERT_EQ(estimates.size(), d.frames.size() - 3);
  EXPECT_EQ(estimates.front().t, d.frames[3].t);
}

TEST(MsckfTest, InitialStateComesFromTheGroundTruthAtTheFirstFrame) {
  sensor::Dataset d = ShortDataset();
  const InitialState x = InitialStateFromGroundTruth(d);
  EXPECT_EQ(x.t, d.frames.front().t);
  EXPECT_LT((x.imu.p_WI - d.ground_truth.front().p_WI).norm(), 1e-15);
  EXPECT_EQ(x.imu.b_g, Eigen::Vector3d::Zero());
  EXPECT_EQ(x.imu.b_a, Eigen::Vector3d::Zero());
  EXPECT_EQ(x.T_IC.p, d.calibration.T_IC_initial.p);
  d.ground_truth.clear();
  EXPECT_TRUE(Contains(ErrorOf([&] { InitialStateFromGroundTruth(d); }), "no ground truth"));
}

TEST(MsckfTest, RunEstimatorPicksTheFilterByTheDatasetsSensor) {
  const sensor::Dataset stereo = ShortDataset();
  const EstimatorRun a = RunEstimator(stereo, {});
  EXPECT_EQ(a.mode, sensor::SensorMode::kStereo);
  EXPECT_EQ(a.estimates.size(), stereo.frames.size());
  EXPECT_TRUE(Contains(a.report, "MSCKF")) << a.report;
  SyntheticOptions o;
  o.mode = sensor::SensorMode::kPose;
  o.duration = 1.0;
  const sensor::Dataset pose = MakeSyntheticDataset(o);
  const EstimatorRun b = RunEstimator(pose, {});
  EXPECT_EQ(b.estimates.size(), pose.poses.size());
  EXPECT_TRUE(Contains(b.report, "pose EKF")) << b.report;
  // A known time offset is not applied to pose data: the run says so. Calibrating one is
  // refused there.
  EXPECT_TRUE(a.warnings.empty());
  sensor::Dataset shifted = pose;
  shifted.calibration.timeshift_cam_imu = 0.01;
  const EstimatorRun c = RunEstimator(shifted, {});
  ASSERT_EQ(c.warnings.size(), 1u);
  EXPECT_TRUE(Contains(c.warnings[0], "camera.timeshift_cam_imu = 0.01 s is not applied to pose"));
  EXPECT_EQ(c.estimates.back().p_IC, b.estimates.back().p_IC);
  EstimatorOptions td;
  td.msckf.calibrate_time_offset = true;
  EXPECT_TRUE(Contains(ErrorOf([&] { RunEstimator(pose, td); }),
                       "calibrate_time_offset = true: the pose EKF does not estimate"));
  EstimatorOptions bad;
  bad.msckf.max_clones = 1;
  EXPECT_TRUE(Contains(ErrorOf([&] { RunEstimator(stereo, bad); }), "msckf.max_clones = 1"));
  EXPECT_EQ(ParseEnum<ImuGapPolicy>("error", "gap_policy"), ImuGapPolicy::kError);
  EXPECT_TRUE(Contains(ErrorOf([&] { ParseEnum<ImuGapPolicy>("skip", "propagation.gap_policy"); }),
                       "propagation.gap_policy = 'skip'"));
  EXPECT_EQ(ParseEnum<UpdateCompression>(EnumName(UpdateCompression::kGivensQr), "c"),
            UpdateCompression::kGivensQr);
}

TEST(MsckfTest, InvalidOptionsNameTheField) {
  const sensor::Dataset d = ShortDataset();
  MsckfOptions options;
  options.max_clones = 1;
  EXPECT_TRUE(Contains(ErrorOf([&] { Msckf(d.calibration, options, InitialState{}); }),
                       "max_clones = 1: must be >= 2"));
  options.max_clones = 1000;  // the window's state 6021 wide: refused, with the reason
  EXPECT_TRUE(Contains(ErrorOf([&] { Msckf(d.calibration, options, InitialState{}); }),
                       "max_clones = 1000: must be at most 100: the state is 21 + 6 max_clones"));
  options.max_clones = MsckfOptions::kMaxClones;
  Msckf(d.calibration, options, InitialState{});
  options = {};
  options.update.chi2_confidence = 1.5;
  EXPECT_TRUE(Contains(ErrorOf([&] { Msckf(d.calibration, options, InitialState{}); }),
                       "update.chi2_confidence = 1.5"));
  options = {};
  options.prior.velocity = -1;
  EXPECT_TRUE(Contains(ErrorOf([&] { Msckf(d.calibration, options, InitialState{}); }),
                       "prior.velocity = -1"));
  sensor::Calibration noiseless = d.calibration;
  noiseless.pixel_noise = 0.0;
  EXPECT_TRUE(
      Contains(ErrorOf([&] { Msckf(noiseless, {}, InitialState{}); }), "camera.pixel_noise = 0"));
}

}  // namespace
}  // namespace oat::estimation
