// The rolling shutter in the estimators (rolling_shutter: true; docs/math.md §10.7): a
// feature seen at pixel row r is taken at the frame's capture time + r t_r. The batch's
// TimeShiftedReprojectionFactor shifts by t_d + r t_r; the MSCKF moves each clone's pose by
// r t_r with the clone's velocity and body rate (updater.h, WindowPoses).

#include <ceres/gradient_checker.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <memory>
#include <string>
#include <vector>

#include "oat/common/random.h"
#include "oat/common/so3.h"
#include "oat/common/test_errors.h"
#include "oat/common/test_jacobian.h"
#include "oat/common/yaml.h"
#include "oat/estimation/batch_estimator.h"
#include "oat/estimation/batch_residuals.h"
#include "oat/estimation/batch_steps.h"
#include "oat/estimation/chi_squared.h"
#include "oat/estimation/estimator.h"
#include "oat/estimation/evaluation.h"
#include "oat/estimation/msckf.h"
#include "oat/estimation/test_datasets.h"
#include "oat/estimation/test_estimates.h"
#include "oat/estimation/updater.h"

namespace oat::estimation {
namespace {

using oat::testing::ErrorOf;
using testing::ExpectBitIdentical;
using testing::MakeSyntheticDataset;
using testing::SyntheticOptions;

/// The realistic preset's line time (oat/sim's kRealisticLineTime): 14 ms over 480 rows.
constexpr double kPresetLineTime = 29.47e-6;

bool RowTextHas(const std::string& text, const std::string& part) {
  return text.find(part) != std::string::npos;
}

SyntheticOptions RollingShutterData(std::uint64_t seed, double line_time, double duration) {
  SyntheticOptions o;
  o.duration = duration;
  o.landmarks_per_frame = 40;
  o.seed = seed;
  o.line_time = line_time;
  return o;
}

// ---- the synthetic data

TEST(RollingShutterDataTest, EachPixelIsTheProjectionAtItsOwnRowsTime) {
  // Noise-free: re-project each observation from the ground truth interpolated at the
  // frame's time + v t_r (v the pixel's own row): within the interpolation's error, while
  // the frame-time projection is pixels away.
  SyntheticOptions o = RollingShutterData(3, kPresetLineTime, 2.0);
  o.pixel_noise = false;
  o.imu_noise = false;
  o.perturb_extrinsics = false;
  const sensor::Dataset d = MakeSyntheticDataset(o);
  ASSERT_EQ(d.calibration.LineTime(), kPresetLineTime);
  const sensor::RigidTransform T_C0C1 = d.calibration.T_C0C1();
  double worst_row = 0.0, worst_frame = 0.0;
  for (const sensor::FeatureFrame& f : d.frames) {
    for (const sensor::FeatureObservation& z : f.observations) {
      const auto pixel_at = [&](double t) {
        const sensor::GroundTruthSample g = InterpolateGroundTruth(d.ground_truth, t);
        sensor::RigidTransform T_WC =
            sensor::RigidTransform{g.p_WI, g.q_WI} * d.calibration.T_IC_true;
        if (z.camera == 1) T_WC = T_WC * T_C0C1;
        return d.calibration.camera.Project(T_WC.Inverse() * d.landmarks[z.landmark_id].p_W);
      };
      worst_row =
          std::max(worst_row, (pixel_at(f.t + z.pixel.y() * kPresetLineTime) - z.pixel).norm());
      worst_frame = std::max(worst_frame, (pixel_at(f.t) - z.pixel).norm());
    }
  }
  std::printf("rolling-shutter data: worst |pixel − π(row time)| %.4f px, π(frame time) %.2f px\n",
              worst_row, worst_frame);
  EXPECT_LT(worst_row, 0.05);  // the ground truth is interpolated between 400 Hz samples
  EXPECT_GT(worst_frame, 2.0);
}

// ---- the options

TEST(RollingShutterOptionsTest, OnWithoutALineTimeOrOnPoseDataIsAnErrorNamingTheField) {
  const sensor::Dataset global = MakeSyntheticDataset(RollingShutterData(1, 0.0, 1.0));
  MsckfOptions msckf;
  msckf.rolling_shutter = true;
  BatchOptions batch;
  batch.rolling_shutter = true;
  const InitialState initial = InitialStateFromGroundTruth(global);
  for (const std::string& e : {ErrorOf([&] { RunMsckf(global, msckf, initial); }),
                               ErrorOf([&] { RunBatch(global, batch, initial); })}) {
    EXPECT_TRUE(RowTextHas(e, "rolling_shutter = true")) << e;
    EXPECT_TRUE(RowTextHas(e, "camera.line_time = 0")) << e;
  }
  SyntheticOptions pose = RollingShutterData(1, kPresetLineTime, 1.0);
  pose.mode = sensor::SensorMode::kPose;
  const sensor::Dataset poses = MakeSyntheticDataset(pose);
  EstimatorOptions options;
  options.msckf.rolling_shutter = true;
  const std::string e = ErrorOf([&] { RunEstimator(poses, options); });
  EXPECT_TRUE(RowTextHas(e, "rolling_shutter = true")) << e;
  EXPECT_TRUE(RowTextHas(e, "pose dataset")) << e;
}

TEST(RollingShutterOptionsTest, ReadOnceSharedWithTheBatchAndAbsentFromWrittenSections) {
  const EstimatorOptions defaults = ReadEstimatorOptions(yaml::Parse("{}", "t"), "estimator");
  EXPECT_FALSE(defaults.msckf.rolling_shutter.has_value());
  EXPECT_FALSE(defaults.batch.rolling_shutter.has_value());
  EXPECT_FALSE(EstimatorSection(defaults, sensor::SensorMode::kStereo)["rolling_shutter"]);
  const EstimatorOptions on =
      ReadEstimatorOptions(yaml::Parse("{rolling_shutter: true}", "t"), "estimator");
  EXPECT_TRUE(on.msckf.RollingShutter());
  EXPECT_TRUE(on.batch.RollingShutter());
  EXPECT_TRUE(EstimatorSection(on, sensor::SensorMode::kStereo)["rolling_shutter"].as<bool>());
  const std::string e = ErrorOf([] {
    ReadEstimatorOptions(yaml::Parse("{batch: {rolling_shutter: true}}", "t"), "estimator");
  });
  EXPECT_TRUE(RowTextHas(e, "estimator.batch.rolling_shutter")) << e;
}

TEST(RollingShutterOptionsTest, OffOrAbsentGivesTheSameBitsAsBefore) {
  // On rolling-shutter data, rolling_shutter: false is the run without the field, bit for
  // bit, for both estimators (the MSCKF also with t_d estimated, whose clones now carry
  // v̂ and ω̂ unused).
  const sensor::Dataset d = MakeSyntheticDataset(RollingShutterData(2, kPresetLineTime, 2.0));
  const InitialState initial = InitialStateFromGroundTruth(d);
  for (const bool calibrate_td : {false, true}) {
    MsckfOptions absent, off;
    if (calibrate_td) absent.calibrate_time_offset = off.calibrate_time_offset = true;
    off.rolling_shutter = false;
    ExpectBitIdentical(RunMsckf(d, off, initial), RunMsckf(d, absent, initial));
  }
  BatchOptions absent, off;
  off.rolling_shutter = false;
  ExpectBitIdentical(RunBatch(d, off, initial), RunBatch(d, absent, initial));
  // And on, the estimates differ (the option does something).
  MsckfOptions on;
  on.rolling_shutter = true;
  EXPECT_NE(RunMsckf(d, on, initial).back().p_IC, RunMsckf(d, {}, initial).back().p_IC);
}

// ---- the batch's residual

TEST(RollingShutterBatchTest, TheRowShiftedResidualsJacobiansMatchCentralDifferences) {
  const batch::PoseManifold pose_manifold;
  const sensor::Calibration rig;
  const std::vector<double> pose{0.1, -0.2, 0.05, 0, 0, 0.0998, 0.995};
  const std::vector<double> sb{1.5, -0.8, 0.4, 0.02, -0.01, 0.03, 0.1, 0.2, -0.1};
  const sensor::RigidTransform T = testing::TrueExtrinsics();
  const std::vector<double> extrinsic{T.p.x(), T.p.y(), T.p.z(), T.q.x(),
                                      T.q.y(), T.q.z(), T.q.w()};
  const Eigen::Vector3d omega_m(0.5, -2.5, 1.5);
  const double row_shift = 400 * kPresetLineTime;  // row 400: 11.8 ms
  ceres::NumericDiffOptions numeric;
  numeric.relative_step_size = 1e-6;
  const std::vector<const ceres::Manifold*> manifolds{&pose_manifold, nullptr, &pose_manifold,
                                                      nullptr, nullptr};
  for (const int camera : {0, 1}) {
    const batch::ReprojectionFactor at_capture(rig.camera, rig.baseline, camera,
                                               Eigen::Vector2d(300, 200), 1.0);
    const std::unique_ptr<ceres::CostFunction> cost(
        batch::TimeShiftedReprojectionFactor::Create(at_capture, omega_m, row_shift));
    for (const double t_d : {0.0, 0.004}) {
      const std::vector<double> landmark{5.0, 1.0, 0.5}, td{t_d};
      const std::vector<const double*> blocks{pose.data(), sb.data(), extrinsic.data(),
                                              landmark.data(), td.data()};
      const ceres::GradientChecker checker(cost.get(), &manifolds, numeric);
      ceres::GradientChecker::ProbeResults results;
      checker.Probe(blocks.data(), 1e-5, &results);
      for (std::size_t b = 0; b < blocks.size(); ++b) {
        const Eigen::MatrixXd& a = results.local_jacobians[b];
        const Eigen::MatrixXd& n = results.local_numeric_jacobians[b];
        EXPECT_LT((a - n).cwiseAbs().maxCoeff(), 1e-6 * std::max(1.0, a.cwiseAbs().maxCoeff()))
            << "camera " << camera << ", t_d " << t_d << ", block " << b;
      }
      // The shift is t_d + r t_r: the residual of the unshifted factor at t_d + r t_r.
      const std::unique_ptr<ceres::CostFunction> plain(
          batch::TimeShiftedReprojectionFactor::Create(at_capture, omega_m));
      const std::vector<double> total{t_d + row_shift};
      const std::vector<const double*> moved{pose.data(), sb.data(), extrinsic.data(),
                                             landmark.data(), total.data()};
      double r[2], r_plain[2], r_zero[2];
      ASSERT_TRUE(cost->Evaluate(blocks.data(), r, nullptr));
      ASSERT_TRUE(plain->Evaluate(moved.data(), r_plain, nullptr));
      ASSERT_TRUE(plain->Evaluate(blocks.data(), r_zero, nullptr));
      EXPECT_NEAR(r[0], r_plain[0], 1e-9);
      EXPECT_NEAR(r[1], r_plain[1], 1e-9);
      EXPECT_GT(std::hypot(r[0] - r_zero[0], r[1] - r_zero[1]), 1.0);  // pixels, at 2.5 rad/s
    }
  }
}

TEST(RollingShutterBatchTest, TheTimeOffsetBlockIsInTheProblemHeldConstantAtZero) {
  batch::Parameters params(2, 0);
  *params.time_offset() = 0.0;
  BatchOptions on;
  on.rolling_shutter = true;
  {
    batch::BatchProblem problem(on, &params, kPresetLineTime);
    EXPECT_TRUE(problem.has_time_offset());
    EXPECT_EQ(problem.line_time(), kPresetLineTime);
    EXPECT_TRUE(problem.problem().IsParameterBlockConstant(params.time_offset()));
  }
  {
    batch::BatchProblem problem(BatchOptions{}, &params, kPresetLineTime);  // off: unused
    EXPECT_FALSE(problem.has_time_offset());
    EXPECT_EQ(problem.line_time(), 0.0);
  }
}

// ---- the MSCKF's Jacobian

TEST(RollingShutterMsckfTest, TheShiftedObservationsJacobianMatchesCentralDifferences) {
  // Two clones with velocities and body rates (~2.5 rad/s) of their own, first estimates
  // 2 cm / ~1° from the current poses; a landmark seen in both cameras of both, rows 0 to
  // 470 (δ up to 13.9 ms). The oracle moves the clone's pose by δ and projects with
  // PinholeCamera::Project; its central differences on (δp, δθ) of the linearisation pose
  // against H_clone, and the residual at the current pose against b.r.
  const sensor::Dataset d = MakeSyntheticDataset(RollingShutterData(5, kPresetLineTime, 1.0));
  const sensor::Calibration& rig = d.calibration;
  State state(InitialStateFromGroundTruth(d), {}, 0.05, 0.02, true);
  state.T_IC = rig.T_IC_true;
  Random rng(7);
  for (int k = 0; k < 2; ++k) {
    state.imu.p_WI = Eigen::Vector3d(0.3 * k, -0.1, 2.0);
    state.imu.q_WI = QuaternionExp<double>(Eigen::Vector3d(0.05, -0.1 * k, 0.2 + 0.1 * k));
    state.imu.v_W = Eigen::Vector3d(1.5, -0.8 + k, 0.4);
    state.imu_fej = state.imu;
    state.imu_fej.p_WI += 0.02 * rng.Gaussian<3>();
    state.imu_fej.q_WI =
        state.imu_fej.q_WI * QuaternionExp<double>(Eigen::Vector3d(0.02 * rng.Gaussian<3>()));
    state.AugmentClone(static_cast<std::uint64_t>(k), Eigen::Vector3d(0.5, -2.5 + k, 1.5));
  }
  // A point 6 m ahead of the first camera (z_C along x_I).
  const Eigen::Vector3d p_W =
      state.clones[0].p_WI + state.clones[0].q_WI * Eigen::Vector3d(6, 0.4, -0.3);
  FeatureTrack track;
  track.id = 1;
  const double rows[4] = {0.0, 470.0, 120.0, 333.0};
  for (int i = 0; i < 4; ++i) {
    TrackObservation o;
    o.frame = static_cast<std::uint64_t>(i / 2);
    o.camera = i % 2;
    o.pixel = Eigen::Vector2d(320.0 + i, 240.0 - i);
    o.inverse_sigma = 1.0 / (1.0 + 0.5 * i);
    o.row_time = rows[i] * kPresetLineTime;
    track.observations.push_back(o);
  }
  TrackSpan span;
  FindTrackSpan(track, state, &span);
  ASSERT_EQ(span.observations, 4);
  const FeatureCameraModel model{rig.camera, rig.baseline};
  const sensor::RigidTransform T_C0C1 = rig.T_C0C1();
  const auto oracle = [&](const TrackObservation& o, const Clone& c, const Eigen::Vector3d& p,
                          const Eigen::Quaterniond& q) {
    const sensor::RigidTransform T_WI{
        p + c.v_W * o.row_time, q * QuaternionExp<double>(Eigen::Vector3d(c.omega_I * o.row_time))};
    sensor::RigidTransform T_WC = T_WI * state.T_IC;
    if (o.camera == 1) T_WC = T_WC * T_C0C1;
    return Eigen::Vector2d(o.inverse_sigma * rig.camera.Project(T_WC.Inverse() * p_W));
  };
  for (const bool fej : {false, true}) {
    FeatureSystem system;
    ASSERT_TRUE(FeatureJacobian(model, WindowPoses(state, fej), track, span, p_W, &system));
    ASSERT_EQ(system.blocks.size(), 4u);
    for (int i = 0; i < 4; ++i) {
      const TrackObservation& o = track.observations[static_cast<std::size_t>(i)];
      const Clone& c = state.clones[static_cast<std::size_t>(i / 2)];
      const Eigen::Vector3d p_lin = fej ? c.p_WI_fej : c.p_WI;
      const Eigen::Quaterniond q_lin = fej ? c.q_WI_fej : c.q_WI;
      const Eigen::MatrixXd numeric = oat::testing::NumericJacobianOnManifold(
          [&](const std::pair<Eigen::Vector3d, Eigen::Quaterniond>& x) {
            return oracle(o, c, x.first, x.second);
          },
          std::pair{p_lin, q_lin},
          [](const std::pair<Eigen::Vector3d, Eigen::Quaterniond>& x, const Eigen::VectorXd& dx) {
            return std::pair{Eigen::Vector3d(x.first + dx.head<3>()),
                             Eigen::Quaterniond(
                                 x.second * QuaternionExp<double>(Eigen::Vector3d(dx.tail<3>())))};
          },
          6);
      const Eigen::MatrixXd analytic = system.blocks[static_cast<std::size_t>(i)].H_clone;
      EXPECT_LT((analytic - numeric).cwiseAbs().maxCoeff(), 1e-6 * numeric.cwiseAbs().maxCoeff())
          << "observation " << i << ", fej " << fej << "\n"
          << analytic << "\n"
          << numeric;
      const Eigen::Vector2d r = o.inverse_sigma * o.pixel - oracle(o, c, c.p_WI, c.q_WI);
      EXPECT_LT((system.blocks[static_cast<std::size_t>(i)].r - r).norm(), 1e-9) << i;
    }
  }
  // The Jacobian without the Exp(−ω̂δ) factor is measurably wrong (the test can fail).
  FeatureSystem system;
  ASSERT_TRUE(FeatureJacobian(model, WindowPoses(state, false), track, span, p_W, &system));
  FeatureTrack plain = track;
  for (TrackObservation& o : plain.observations) o.row_time = 0.0;
  FeatureSystem at_clone;
  ASSERT_TRUE(FeatureJacobian(model, WindowPoses(state, false), plain, span, p_W, &at_clone));
  EXPECT_GT((system.blocks[1].H_clone - at_clone.blocks[1].H_clone).cwiseAbs().maxCoeff(), 1.0);
}

// ---- accuracy on rolling-shutter data

struct RowErrors {
  std::vector<double> global, on, off;
};

double RowMedian(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  const std::size_t n = v.size();
  return n % 2 == 1 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

/// Final |p_IC error| of `run` on a global-shutter dataset and on the same seed's
/// rolling-shutter one (t_r = kPresetLineTime) with the option on and off.
template <typename Run>
RowErrors CompareRowShutterOverSeeds(int seeds, std::uint64_t first, double duration,
                                     const Run& run) {
  RowErrors e;
  for (int s = 0; s < seeds; ++s) {
    const std::uint64_t seed = first + static_cast<std::uint64_t>(s);
    const sensor::Dataset global = MakeSyntheticDataset(RollingShutterData(seed, 0.0, duration));
    const sensor::Dataset rolling =
        MakeSyntheticDataset(RollingShutterData(seed, kPresetLineTime, duration));
    const auto error = [](const sensor::Dataset& d, const std::vector<EstimateSample>& x) {
      return (x.back().p_IC - d.calibration.T_IC_true.p).norm();
    };
    e.global.push_back(error(global, run(global, false)));
    e.on.push_back(error(rolling, run(rolling, true)));
    e.off.push_back(error(rolling, run(rolling, false)));
  }
  return e;
}

void ReportRowShutterErrors(const char* who, const RowErrors& e) {
  std::printf(
      "%s, %zu seeds: median final |p_IC error| global shutter %.2f mm, rolling on %.2f "
      "mm, off %.2f mm\n",
      who, e.global.size(), 1e3 * RowMedian(e.global), 1e3 * RowMedian(e.on),
      1e3 * RowMedian(e.off));
  // The batch's 3 s flights leave it 1.6x its global-shutter error (the model's second
  // order, WhatIsLeftIsSecondOrderInTheLineTime); unmodelled it is 7-35x worse.
  EXPECT_LT(RowMedian(e.on), 2.0 * RowMedian(e.global)) << who;
  EXPECT_GT(RowMedian(e.off), 4.0 * RowMedian(e.on)) << who;
}

TEST(RollingShutterAccuracyTest, WhatIsLeftIsSecondOrderInTheLineTime) {
  // Noise-free data (IMU and pixels; T_IC's guess from its prior): the final |p_IC error|
  // beyond the global shutter's, e(t_r) − e(0), is what the model leaves (½ ω̇ δ² and
  // ½ a δ², the rates held over δ = r t_r). Second order, it falls by 4 when t_r halves; a
  // first-order error in the model (or none modelled) would fall by 2 only. Bound: < 0.35.
  const auto excess = [](bool batch) {
    std::vector<double> e;
    for (const double line_time : {0.0, 10e-6, 20e-6}) {
      SyntheticOptions o = RollingShutterData(31, line_time, 3.0);
      o.pixel_noise = false;
      o.imu_noise = false;
      const sensor::Dataset d = MakeSyntheticDataset(o);
      const InitialState initial = InitialStateFromGroundTruth(d);
      std::vector<EstimateSample> x;
      if (batch) {
        BatchOptions b;
        b.covariance = false;
        if (line_time > 0.0) b.rolling_shutter = true;
        x = RunBatch(d, b, initial);
      } else {
        MsckfOptions m;
        if (line_time > 0.0) m.rolling_shutter = true;
        x = RunMsckf(d, m, initial);
      }
      e.push_back((x.back().p_IC - d.calibration.T_IC_true.p).norm());
    }
    std::printf(
        "%s, noise-free: final |p_IC error| %.3f mm global, %.3f mm at 10 µs/row, "
        "%.3f mm at 20 µs/row\n",
        batch ? "batch" : "MSCKF", 1e3 * e[0], 1e3 * e[1], 1e3 * e[2]);
    return std::pair{e[1] - e[0], e[2] - e[0]};
  };
  for (const bool batch : {false, true}) {
    const auto [half, full] = excess(batch);
    EXPECT_GT(full, 1e-3) << batch;  // measurable: 2.4-2.6 mm
    EXPECT_LT(half, 0.35 * full) << batch;
  }
}

TEST(RollingShutterAccuracyTest, TheMsckfsExtrinsicIsAsGoodAsAGlobalShuttersWithTheOptionOn) {
  ReportRowShutterErrors(
      "MSCKF", CompareRowShutterOverSeeds(6, 30, 6.0, [](const sensor::Dataset& d, bool on) {
        MsckfOptions o;
        if (on) o.rolling_shutter = true;
        return RunMsckf(d, o, InitialStateFromGroundTruth(d));
      }));
}

TEST(RollingShutterAccuracyTest, TheBatchsExtrinsicIsAsGoodAsAGlobalShuttersWithTheOptionOn) {
  ReportRowShutterErrors(
      "batch", CompareRowShutterOverSeeds(6, 30, 3.0, [](const sensor::Dataset& d, bool on) {
        BatchOptions o;
        o.covariance = false;
        if (on) o.rolling_shutter = true;
        return RunBatch(d, o, InitialStateFromGroundTruth(d));
      }));
}

TEST(RollingShutterAccuracyTest, BothEstimatorsExtrinsicsAreConsistentOverTwentyRuns) {
  // The Monte Carlo protocol of msckf_test.cc (3 s, 20 landmarks, noisy; the initial state
  // and biases drawn from the prior, T_IC's guess from its prior) on rolling-shutter data,
  // modelled: the final NEES of T_IC (6 dof) averaged over 20 runs inside its 95 % band,
  // for the MSCKF and the batch (its covariance at the solution).
  const int runs = 20;
  double nees_msckf = 0.0, nees_batch = 0.0;
  for (int run = 0; run < runs; ++run) {
    const std::uint64_t seed = 700 + static_cast<std::uint64_t>(run);
    SyntheticOptions o = RollingShutterData(seed, kPresetLineTime, 3.0);
    o.landmarks_per_frame = 20;
    MsckfOptions options;
    options.rolling_shutter = true;
    Random rng(DeriveSeed(seed, "bias"));
    o.initial_gyro_bias = options.prior.gyro_bias * rng.Gaussian<3>();
    o.initial_accel_bias = options.prior.accel_bias * rng.Gaussian<3>();
    const sensor::Dataset d = MakeSyntheticDataset(o);
    const InitialState initial = testing::PerturbedInitialState(d, options.prior, seed);
    const Evaluation msckf = EvaluateEstimates(RunMsckf(d, options, initial), d);
    const Evaluation batch =
        EvaluateEstimates(RunBatch(d, SharedBatchOptions(options), initial), d);
    ASSERT_TRUE(msckf.samples.back().has_nees_extrinsics);
    ASSERT_TRUE(batch.samples.back().has_nees_extrinsics);
    nees_msckf += msckf.samples.back().nees_extrinsics / runs;
    nees_batch += batch.samples.back().nees_extrinsics / runs;
  }
  const NeesBand band = AverageNeesBand(runs, 6);
  std::printf(
      "rolling shutter modelled, %d runs: final NEES of T_IC, MSCKF %.2f, batch %.2f (band "
      "[%.2f, %.2f])\n",
      runs, nees_msckf, nees_batch, band.lower, band.upper);
  EXPECT_TRUE(band.Contains(nees_msckf)) << nees_msckf;
  EXPECT_TRUE(band.Contains(nees_batch)) << nees_batch;
}

}  // namespace
}  // namespace oat::estimation
