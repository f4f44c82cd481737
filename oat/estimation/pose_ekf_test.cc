#include "oat/estimation/pose_ekf.h"

#include <gtest/gtest.h>

#include <cstdio>
#include <numbers>
#include <string>

#include "oat/common/constants.h"
#include "oat/common/error.h"
#include "oat/common/random.h"
#include "oat/common/so3.h"
#include "oat/common/test_errors.h"
#include "oat/estimation/chi_squared.h"
#include "oat/estimation/evaluation.h"
#include "oat/estimation/test_datasets.h"
#include "oat/estimation/test_manifold.h"

namespace oat::estimation {
namespace {

using testing::kStep;
using testing::MakeSyntheticDataset;
using testing::SyntheticOptions;
using Vector21d = Eigen::Matrix<double, kEstimateDim, 1>;

using oat::testing::ErrorOf;

TEST(PoseEkfTest, PoseMeasurementJacobianMatchesCentralDifferences) {
  const ImuState x = testing::ExampleImuState();
  sensor::RigidTransform T_IC = testing::TrueExtrinsics();
  T_IC.p += Eigen::Vector3d(0.02, -0.03, 0.01);
  // A measurement off the prediction by ~0.1 rad, so that J_l⁻¹ matters.
  sensor::PoseMeasurement z;
  z.p_WC = x.p_WI + x.q_WI * T_IC.p + Eigen::Vector3d(0.05, -0.02, 0.03);
  z.q_WC = x.q_WI * T_IC.q * QuaternionExp<double>(Eigen::Vector3d(0.06, -0.08, 0.04));
  Eigen::Matrix<double, 6, 1> r;
  Eigen::Matrix<double, 6, kEstimateDim> H;
  PoseResidual(x, T_IC, z, &r, &H);
  const auto residual = [&](const Vector21d& d) {
    const ImuState y = testing::BoxPlus(x, d.head<kImuDim>());
    sensor::RigidTransform T = T_IC;
    T.p += d.segment<3>(kOffsetPic);
    T.q = T.q * QuaternionExp<double>(Eigen::Vector3d(d.segment<3>(kOffsetThetaIc)));
    Eigen::Matrix<double, 6, 1> out;
    PoseResidual(y, T, z, &out, nullptr);
    return out;
  };
  Eigen::Matrix<double, 6, kEstimateDim> numeric;
  for (int i = 0; i < kEstimateDim; ++i) {
    const Vector21d e = kStep * Vector21d::Unit(i);
    numeric.col(i) = -(residual(e) - residual(-e)) / (2 * kStep);  // r(x ⊞ δ) ≈ r − H δ
  }
  EXPECT_LT((H - numeric).cwiseAbs().maxCoeff(), 1e-8) << "H\n" << H << "\nnumeric\n" << numeric;
  EXPECT_LT((r - residual(Vector21d::Zero())).norm(), 1e-15);
}

TEST(PoseEkfTest, InverseLeftJacobianInvertsTheLeftJacobian) {
  // Closed form J_l(φ) = I + (1 − cos θ)/θ² [φ]× + (θ − sin θ)/θ³ [φ]×².
  for (const Eigen::Vector3d& phi :
       {Eigen::Vector3d(0.3, -0.2, 0.5), Eigen::Vector3d(1e-8, 0, 2e-8),
        Eigen::Vector3d(2e-6, -1e-6, 3e-7), Eigen::Vector3d(1.5, 1.0, -2.0)}) {
    const double t = phi.norm();
    const Eigen::Matrix3d W = Skew(phi);
    // (Below θ = 1e-4 the closed form cancels; its series I + W/2 + W²/6 is exact there.)
    const Eigen::Matrix3d J_l =
        t < 1e-4 ? Eigen::Matrix3d(Eigen::Matrix3d::Identity() + W / 2 + W * W / 6)
                 : Eigen::Matrix3d(Eigen::Matrix3d::Identity() + (1 - std::cos(t)) / (t * t) * W +
                                   (t - std::sin(t)) / (t * t * t) * W * W);
    EXPECT_LT((InverseLeftJacobian(phi) * J_l - Eigen::Matrix3d::Identity()).norm(), 1e-12);
  }
}

TEST(PoseEkfTest, ConvergesTheExtrinsicsFromAPerturbedStart) {
  // 6 s of the exciting trajectory, pose noise 1 cm / 0.01 rad at 10 Hz, noisy IMU, T_IC
  // drawn with σ 5 cm / 1°. Bounds: final ‖e_pIC‖ < 1.5 cm, e_qIC < 0.5°, both at least
  // 4× smaller than at the start (measured in the printout).
  for (const std::uint64_t seed : {1, 2, 3}) {
    SyntheticOptions o;
    o.mode = sensor::SensorMode::kPose;
    o.seed = seed;
    const sensor::Dataset d = MakeSyntheticDataset(o);
    PoseEkfSummary summary;
    const std::vector<EstimateSample> estimates =
        RunPoseEkf(d, {}, InitialStateFromGroundTruth(d), &summary);
    ASSERT_EQ(estimates.size(), d.poses.size());
    const Evaluation ev = EvaluateEstimates(estimates, d);
    const double initial_p = (d.calibration.T_IC_initial.p - d.calibration.T_IC_true.p).norm();
    const double initial_q = RotationAngle(d.calibration.T_IC_initial.q, d.calibration.T_IC_true.q);
    std::printf(
        "pose EKF, seed %d: p_IC error %.2f mm (from %.1f mm), q_IC error %.3f° (from "
        "%.2f°), final NEES pose %.2f, T_IC %.2f; %s\n",
        static_cast<int>(seed), 1e3 * ev.summary.final_p_IC_error_norm, 1e3 * initial_p,
        ev.summary.final_q_IC_error / kDegree, initial_q / kDegree, ev.samples.back().nees_pose,
        ev.samples.back().nees_extrinsics, summary.BriefReport().c_str());
    EXPECT_LT(ev.summary.final_p_IC_error_norm, 0.015);
    EXPECT_LT(ev.summary.final_q_IC_error, 0.5 * kDegree);
    EXPECT_LT(ev.summary.final_p_IC_error_norm, 0.25 * initial_p);
    EXPECT_LT(ev.summary.final_q_IC_error, 0.25 * initial_q);
    EXPECT_EQ(summary.updates, static_cast<long>(d.poses.size()));
  }
}

TEST(PoseEkfTest, IsConsistentOverTwentyMonteCarloRuns) {
  // As the MSCKF's test: the final-time NEES of pose and T_IC averaged over 20 runs lies
  // in [4.58, 7.61].
  const int runs = 20;
  double pose = 0.0, extrinsics = 0.0;
  for (int run = 0; run < runs; ++run) {
    SyntheticOptions o;
    o.mode = sensor::SensorMode::kPose;
    o.seed = 300 + run;
    const PoseEkfOptions options;
    Random rng(DeriveSeed(o.seed, "bias"));
    o.initial_gyro_bias = options.prior.gyro_bias * rng.Gaussian<3>();
    o.initial_accel_bias = options.prior.accel_bias * rng.Gaussian<3>();
    const sensor::Dataset d = MakeSyntheticDataset(o);
    const Evaluation ev = EvaluateEstimates(
        RunPoseEkf(d, options, testing::PerturbedInitialState(d, options.prior, o.seed)), d);
    pose += ev.samples.back().nees_pose / runs;
    extrinsics += ev.samples.back().nees_extrinsics / runs;
  }
  const NeesBand band = AverageNeesBand(runs, 6);
  std::printf(
      "pose EKF NEES over %d runs at the final time: pose %.2f, T_IC %.2f (band [%.2f, "
      "%.2f])\n",
      runs, pose, extrinsics, band.lower, band.upper);
  EXPECT_TRUE(band.Contains(pose)) << pose;
  EXPECT_TRUE(band.Contains(extrinsics)) << extrinsics;
}

TEST(PoseEkfTest, AThirtyHertzPoseSensorWithATwoHundredHertzImuIsConsistent) {
  // Issue 30: poses at k/30 s, two of every three between IMU samples. The Monte Carlo
  // above on 3 s flights: final-time NEES over 20 runs inside [4.58, 7.61].
  const int runs = 20;
  double pose = 0.0, extrinsics = 0.0;
  for (int run = 0; run < runs; ++run) {
    SyntheticOptions o;
    o.mode = sensor::SensorMode::kPose;
    o.duration = 3.0;
    o.camera_rate = 30.0;
    o.imu_rate = 200.0;
    o.seed = 800 + run;
    const PoseEkfOptions options;
    Random rng(DeriveSeed(o.seed, "bias"));
    o.initial_gyro_bias = options.prior.gyro_bias * rng.Gaussian<3>();
    o.initial_accel_bias = options.prior.accel_bias * rng.Gaussian<3>();
    const sensor::Dataset d = MakeSyntheticDataset(o);
    ASSERT_EQ(d.poses.size(), 91u);
    const Evaluation ev = EvaluateEstimates(
        RunPoseEkf(d, options, testing::PerturbedInitialState(d, options.prior, o.seed)), d);
    pose += ev.samples.back().nees_pose / runs;
    extrinsics += ev.samples.back().nees_extrinsics / runs;
  }
  const NeesBand band = AverageNeesBand(runs, 6);
  std::printf(
      "pose EKF, 30 Hz / 200 Hz, NEES over %d runs at the final time: pose %.2f, T_IC %.2f\n", runs,
      pose, extrinsics);
  EXPECT_TRUE(band.Contains(pose)) << pose;
  EXPECT_TRUE(band.Contains(extrinsics)) << extrinsics;
}

TEST(PoseEkfTest, TheDefaultGateRejectsAnOutlierPoseAndTheEstimateStaysRight) {
  SyntheticOptions o;
  o.mode = sensor::SensorMode::kPose;
  o.duration = 2.0;
  sensor::Dataset d = MakeSyntheticDataset(o);
  const sensor::Dataset clean = d;
  d.poses[12].p_WC += Eigen::Vector3d(50.0, 0.0, 0.0);  // issue 28: one pose 50 m off
  PoseEkfOptions ungated;
  ungated.chi2_gate = false;
  PoseEkfSummary with, without, reference;
  const Evaluation gated_run =
      EvaluateEstimates(RunPoseEkf(d, {}, InitialStateFromGroundTruth(d), &with), d);
  const Evaluation ungated_run =
      EvaluateEstimates(RunPoseEkf(d, ungated, InitialStateFromGroundTruth(d), &without), d);
  const Evaluation clean_run = EvaluateEstimates(
      RunPoseEkf(clean, {}, InitialStateFromGroundTruth(clean), &reference), clean);
  EXPECT_TRUE(PoseEkfOptions().chi2_gate);
  EXPECT_EQ(with.rejected_chi2, 1);
  EXPECT_EQ(with.updates, static_cast<long>(d.poses.size()) - 1);
  EXPECT_EQ(reference.rejected_chi2, 0);
  // The outlier left out, the estimate ends where the clean data's does (within a σ of
  // the pose noise), not metres off.
  EXPECT_LT(gated_run.summary.final_position_error, clean_run.summary.final_position_error + 0.01);
  EXPECT_LT(gated_run.summary.final_position_error, 0.05);
  // Turned off, every pose is used and the outlier drags the estimate away.
  EXPECT_EQ(without.rejected_chi2, 0);
  EXPECT_EQ(without.updates, static_cast<long>(d.poses.size()));
  EXPECT_GT(ungated_run.summary.final_position_error, 0.5);
}

TEST(PoseEkfTest, BadPoseMeasurementsAreErrors) {
  SyntheticOptions o;
  o.mode = sensor::SensorMode::kPose;
  o.duration = 1.0;
  const sensor::Dataset clean = MakeSyntheticDataset(o);
  const InitialState initial = InitialStateFromGroundTruth(clean);
  {
    sensor::Dataset d = clean;
    d.poses[4].p_WC.y() = std::numeric_limits<double>::quiet_NaN();
    const std::string m = ErrorOf([&] { RunPoseEkf(d, {}, initial); });
    EXPECT_NE(m.find("pose 4"), std::string::npos) << m;
    EXPECT_NE(m.find("p_WC.y = nan"), std::string::npos) << m;
  }
  {
    sensor::Dataset d = clean;
    std::swap(d.poses[3], d.poses[4]);
    EXPECT_NE(ErrorOf([&] { RunPoseEkf(d, {}, initial); }).find("out of order"), std::string::npos);
  }
  {
    sensor::Dataset d = clean;
    d.poses[2].q_WC.coeffs() *= 1.1;
    EXPECT_NE(ErrorOf([&] { RunPoseEkf(d, {}, initial); }).find("q_WC norm"), std::string::npos);
  }
  {
    sensor::Dataset d = clean;
    d.calibration.mode = sensor::SensorMode::kStereo;
    EXPECT_NE(ErrorOf([&] { RunPoseEkf(d, {}, initial); }).find("RunMsckf"), std::string::npos);
  }
}

}  // namespace
}  // namespace oat::estimation
