#include "oat/estimation/evaluation.h"

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>

#include "oat/common/error.h"
#include "oat/common/file_io.h"
#include "oat/common/so3.h"

namespace oat::estimation {
namespace {

/// Ground truth moving along x at 1 m/s and turning about z at 0.5 rad/s, sampled at 10 Hz.
std::vector<sensor::GroundTruthSample> HandMadeTruth() {
  std::vector<sensor::GroundTruthSample> truth;
  for (int i = 0; i <= 20; ++i) {
    sensor::GroundTruthSample g;
    g.t = 0.1 * i;
    g.p_WI = Eigen::Vector3d(g.t, 0.0, 2.0);
    g.v_W = Eigen::Vector3d(1.0, 0.0, 0.0);
    g.q_WI = Eigen::Quaterniond(Eigen::AngleAxisd(0.5 * g.t, Eigen::Vector3d::UnitZ()));
    truth.push_back(g);
  }
  return truth;
}

sensor::RigidTransform TrueExtrinsic() {
  return {Eigen::Vector3d(0.1, 0.0, 0.0), Eigen::Quaterniond(0.5, -0.5, 0.5, -0.5)};
}

/// Estimates exactly at the truth (between its samples), with covariance diag(σ²).
std::vector<EstimateSample> EstimatesAtTheTruth(double sigma) {
  std::vector<EstimateSample> out;
  for (int i = 0; i < 10; ++i) {
    EstimateSample e;
    e.t = 0.05 + 0.2 * i;
    e.p_WI = Eigen::Vector3d(e.t, 0.0, 2.0);
    e.q_WI = Eigen::Quaterniond(Eigen::AngleAxisd(0.5 * e.t, Eigen::Vector3d::UnitZ()));
    e.v_W = Eigen::Vector3d(1.0, 0.0, 0.0);
    e.p_IC = TrueExtrinsic().p;
    e.q_IC = TrueExtrinsic().q;
    e.covariance = sigma * sigma * EstimateCovariance::Identity();
    out.push_back(e);
  }
  return out;
}

TEST(EvaluationTest, InterpolatesTheTruthLinearlyAndBySlerp) {
  const sensor::GroundTruthSample g = InterpolateGroundTruth(HandMadeTruth(), 0.125);
  EXPECT_NEAR((g.p_WI - Eigen::Vector3d(0.125, 0, 2)).norm(), 0.0, 1e-15);
  EXPECT_NEAR(RotationAngle(
                  g.q_WI, Eigen::Quaterniond(Eigen::AngleAxisd(0.0625, Eigen::Vector3d::UnitZ()))),
              0.0, 1e-12);
  EXPECT_THROW(InterpolateGroundTruth(HandMadeTruth(), 2.5), Error);
  EXPECT_THROW(InterpolateGroundTruth({}, 0.0), Error);
}

TEST(EvaluationTest, AnEstimateAtTheTruthHasZeroErrors) {
  const Evaluation ev =
      EvaluateEstimates(EstimatesAtTheTruth(0.01), HandMadeTruth(), TrueExtrinsic());
  ASSERT_EQ(ev.samples.size(), 10u);
  for (const ErrorSample& x : ev.samples) {
    EXPECT_LT(x.position_error.norm(), 1e-14);
    EXPECT_LT(x.orientation_error, 1e-7);
    EXPECT_LT(x.nees_pose, 1e-10);
    EXPECT_TRUE(x.has_nees_extrinsics);
  }
}

TEST(EvaluationTest, AConstantOffsetIsReportedAsThatOffset) {
  std::vector<EstimateSample> estimates = EstimatesAtTheTruth(0.01);
  const Eigen::Vector3d offset(0.03, -0.04, 0.12);
  const Eigen::Vector3d pic_offset(0.002, 0.0, -0.001);
  for (EstimateSample& e : estimates) {
    e.p_WI += offset;
    e.p_IC += pic_offset;
  }
  const Evaluation ev = EvaluateEstimates(estimates, HandMadeTruth(), TrueExtrinsic());
  for (const ErrorSample& x : ev.samples) {
    EXPECT_LT((x.position_error - offset).norm(), 1e-14);
    EXPECT_LT((x.p_IC_error - pic_offset).norm(), 1e-15);
    EXPECT_NEAR(x.p_IC_error_norm, pic_offset.norm(), 1e-15);
  }
  EXPECT_NEAR(ev.summary.rms_position_error, offset.norm(), 1e-14);
  EXPECT_NEAR(ev.summary.final_position_error, offset.norm(), 1e-14);
  EXPECT_NEAR(ev.summary.sum_squared_p_IC_error, 10 * pic_offset.squaredNorm(), 1e-15);
}

TEST(EvaluationTest, AKnownRotationGivesItsAngle) {
  std::vector<EstimateSample> estimates = EstimatesAtTheTruth(0.01);
  const double angle = 0.07;
  const Eigen::Vector3d axis = Eigen::Vector3d(1, -2, 0.5).normalized();
  for (EstimateSample& e : estimates) {
    e.q_WI = e.q_WI * Eigen::Quaterniond(Eigen::AngleAxisd(angle, axis));
    e.q_IC = Eigen::Quaterniond(Eigen::AngleAxisd(2 * angle, axis)) * e.q_IC;
  }
  const Evaluation ev = EvaluateEstimates(estimates, HandMadeTruth(), TrueExtrinsic());
  for (const ErrorSample& x : ev.samples) {
    EXPECT_NEAR(x.orientation_error, angle, 1e-12);
    EXPECT_NEAR(x.q_IC_error, 2 * angle, 1e-12);
  }
  EXPECT_NEAR(ev.summary.final_q_IC_error, 2 * angle, 1e-12);
}

TEST(EvaluationTest, NeesOfAKnownErrorIsTheClosedForm) {
  // Diagonal covariance: NEES = Σ δ_i² / σ_i². The estimate is off by δ_p in position and
  // by Exp(−δ_θ) in orientation (truth = estimate ⊞ δ), so δ = (−offset, δ_θ).
  std::vector<EstimateSample> estimates = EstimatesAtTheTruth(0.01);
  const Eigen::Vector3d dp(0.01, -0.02, 0.005), dtheta(0.003, 0.001, -0.002);
  Eigen::Matrix<double, 6, 1> sigma;
  sigma << 0.01, 0.02, 0.03, 0.001, 0.002, 0.004;
  for (EstimateSample& e : estimates) {
    e.p_WI -= dp;
    e.q_WI = e.q_WI * QuaternionExp<double>(Eigen::Vector3d(-dtheta));
    e.covariance.block<6, 6>(0, 0) = sigma.array().square().matrix().asDiagonal();
  }
  double expected = 0.0;
  for (int i = 0; i < 3; ++i) {
    expected += dp[i] * dp[i] / (sigma[i] * sigma[i]) +
                dtheta[i] * dtheta[i] / (sigma[3 + i] * sigma[3 + i]);
  }
  const Evaluation ev = EvaluateEstimates(estimates, HandMadeTruth(), TrueExtrinsic());
  for (const ErrorSample& x : ev.samples) EXPECT_NEAR(x.nees_pose, expected, 1e-9 * expected);
  EXPECT_NEAR(ev.summary.mean_nees_pose, expected, 1e-9 * expected);

  // A full covariance: NEES = δᵀ P⁻¹ δ against Gauss–Jordan elimination written out here.
  Eigen::Matrix<double, 6, 6> A;
  A << 4, 1, 0, 0, 1, 0,  //
      1, 5, 1, 0, 0, 0,   //
      0, 1, 6, 1, 0, 0,   //
      0, 0, 1, 7, 1, 0,   //
      1, 0, 0, 1, 8, 1,   //
      0, 0, 0, 0, 1, 9;
  const Eigen::Matrix<double, 6, 6> P = 1e-4 * A;
  Eigen::Matrix<double, 6, 1> d;
  d << 0.01, -0.02, 0.005, 0.003, 0.001, -0.002;
  double nees = 0.0;
  ASSERT_TRUE(Nees(d, P, &nees));
  double M[6][7];
  for (int i = 0; i < 6; ++i) {
    for (int j = 0; j < 6; ++j) M[i][j] = P(i, j);
    M[i][6] = d[i];
  }
  for (int k = 0; k < 6; ++k) {  // P is diagonally dominant: no pivoting needed
    for (int i = 0; i < 6; ++i) {
      if (i == k) continue;
      const double f = M[i][k] / M[k][k];
      for (int j = k; j < 7; ++j) M[i][j] -= f * M[k][j];
    }
  }
  double expected_full = 0.0;
  for (int i = 0; i < 6; ++i) expected_full += d[i] * M[i][6] / M[i][i];
  EXPECT_NEAR(nees, expected_full, 1e-10 * expected_full);
  EXPECT_FALSE(Nees(d, Eigen::Matrix<double, 6, 6>::Zero(), &nees));
}

// Issue 32: the time offset's error is against the camera's truth (camera_truth.csv's
// time_offset over t_true, linear between frames), its NEES 1-dof where t_d was estimated.
TEST(EvaluationTest, TheTimeOffsetIsComparedWithTheCamerasTruthAtTheEstimatesTime) {
  std::vector<sensor::FrameTruth> frames;
  for (int k = 0; k <= 20; ++k) {
    sensor::FrameTruth f;
    f.t_true = 0.1 * k;
    f.time_offset = 0.005 + 0.001 * f.t_true;  // a drifting clock
    f.t = f.t_true - f.time_offset;
    frames.push_back(f);
  }
  EXPECT_DOUBLE_EQ(TrueTimeOffset(frames, 1.05), 0.005 + 0.001 * 1.05);
  EXPECT_DOUBLE_EQ(TrueTimeOffset(frames, -1.0), 0.005);  // held before the first frame
  EXPECT_DOUBLE_EQ(TrueTimeOffset(frames, 9.0), 0.007);   // and after the last
  EXPECT_EQ(TrueTimeOffset({}, 1.0), 0.0);                // no camera truth: no offset
  std::vector<EstimateSample> estimates = EstimatesAtTheTruth(0.01);
  for (EstimateSample& e : estimates) {
    e.t_d = TrueTimeOffset(frames, e.t) + 2e-3;
    e.covariance(kOffsetTimeOffset, kOffsetTimeOffset) = 1e-6;  // σ = 1 ms
  }
  const Evaluation ev = EvaluateEstimates(estimates, HandMadeTruth(), TrueExtrinsic(), frames);
  for (const ErrorSample& x : ev.samples) {
    EXPECT_NEAR(x.t_d_error, 2e-3, 1e-15);
    ASSERT_TRUE(x.has_nees_t_d);
    EXPECT_NEAR(x.nees_t_d, 4.0, 1e-9);
  }
  EXPECT_NEAR(ev.summary.final_t_d_error, 2e-3, 1e-15);
  EXPECT_NEAR(ev.summary.mean_nees_t_d, 4.0, 1e-9);
  EXPECT_NE(ev.summary.BriefReport().find("final t_d error 2 ms, mean NEES t_d 4"),
            std::string::npos)
      << ev.summary.BriefReport();
  // Held fixed (variance 0): an error, no NEES, and the report says nothing of t_d.
  for (EstimateSample& e : estimates) e.covariance(kOffsetTimeOffset, kOffsetTimeOffset) = 0.0;
  const Evaluation fixed = EvaluateEstimates(estimates, HandMadeTruth(), TrueExtrinsic(), frames);
  EXPECT_FALSE(fixed.samples.back().has_nees_t_d);
  EXPECT_NEAR(fixed.summary.final_t_d_error, 2e-3, 1e-15);
  EXPECT_TRUE(std::isnan(fixed.summary.mean_nees_t_d));
  EXPECT_EQ(fixed.summary.BriefReport().find("t_d"), std::string::npos);
}

TEST(EvaluationTest, EstimatesOutsideTheTruthAreAnError) {
  std::vector<EstimateSample> estimates = EstimatesAtTheTruth(0.01);
  estimates.back().t = 3.0;
  EXPECT_THROW(EvaluateEstimates(estimates, HandMadeTruth(), TrueExtrinsic()), Error);
  sensor::Dataset no_truth;
  EXPECT_THROW(EvaluateEstimates(EstimatesAtTheTruth(0.01), no_truth), Error);
}

TEST(EvaluationTest, ErrorsCsvHasOneRowPerEstimate) {
  const Evaluation ev =
      EvaluateEstimates(EstimatesAtTheTruth(0.01), HandMadeTruth(), TrueExtrinsic());
  const std::string csv = ErrorsToCsv(ev);
  EXPECT_EQ(
      csv.substr(0, csv.find('\n')),
      "t,ex,ey,ez,e_theta,evx,evy,evz,epicx,epicy,epicz,epic,e_theta_ic,nees_pose,nees_ic,etd,"
      "nees_td");
  EXPECT_EQ(std::count(csv.begin(), csv.end(), '\n'), 11);
  const std::string path =
      (std::filesystem::temp_directory_path() / "oat_estimation_test_errors.csv").string();
  WriteErrors(path, ev);
  EXPECT_EQ(ReadFile(path), csv);
  std::filesystem::remove(path);
}

}  // namespace
}  // namespace oat::estimation
