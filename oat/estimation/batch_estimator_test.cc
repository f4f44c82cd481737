#include "oat/estimation/batch_estimator.h"

#include <ceres/gradient_checker.h>
#include <ceres/manifold_test_utils.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <memory>
#include <vector>

#include "oat/common/constants.h"
#include "oat/common/random.h"
#include "oat/common/so3.h"
#include "oat/common/test_errors.h"
#include "oat/estimation/batch_residuals.h"
#include "oat/estimation/chi_squared.h"
#include "oat/estimation/estimator.h"
#include "oat/estimation/evaluation.h"
#include "oat/estimation/feature_model.h"
#include "oat/estimation/msckf.h"
#include "oat/estimation/test_datasets.h"

namespace oat::estimation {
namespace {

using oat::testing::ErrorOf;
using testing::MakeSyntheticDataset;
using testing::SyntheticOptions;

bool Contains(const std::string& text, const std::string& part) {
  return text.find(part) != std::string::npos;
}

/// A random pose block: p ~ N(0, 1) m, q uniform-ish.
std::vector<double> RandomPose(Random* rng) {
  const Eigen::Vector3d p = rng->Gaussian<3>();
  const Eigen::Quaterniond q = QuaternionExp(Eigen::Vector3d(rng->Gaussian<3>()));
  return {p.x(), p.y(), p.z(), q.x(), q.y(), q.z(), q.w()};
}

std::vector<double> RandomVector(Random* rng, int n, double scale) {
  std::vector<double> x(static_cast<size_t>(n));
  for (double& v : x) v = scale * rng->Gaussian();
  return x;
}

/// ceres::GradientChecker: the cost function's (automatic) Jacobians in the tangent spaces
/// against central differences. Each block's largest difference must be below 1e-6 of its
/// largest entry (the checker's own per-entry relative test fails on entries that are zero
/// up to rounding, 1e-13 against 1e-11).
void ExpectGradientsMatch(const ceres::CostFunction& cost,
                          const std::vector<const ceres::Manifold*>& manifolds,
                          const std::vector<std::vector<double>>& blocks, const char* name) {
  ceres::NumericDiffOptions numeric;
  numeric.relative_step_size = 1e-6;
  const ceres::GradientChecker checker(&cost, &manifolds, numeric);
  std::vector<const double*> parameters;
  for (const std::vector<double>& b : blocks) parameters.push_back(b.data());
  ceres::GradientChecker::ProbeResults results;
  checker.Probe(parameters.data(), 1e-6, &results);
  ASSERT_TRUE(results.return_value) << name;
  ASSERT_EQ(results.local_jacobians.size(), blocks.size());
  double worst = 0.0;
  for (size_t b = 0; b < blocks.size(); ++b) {
    const ceres::Matrix& J = results.local_jacobians[b];
    const ceres::Matrix& N = results.local_numeric_jacobians[b];
    const double scale = std::max(J.cwiseAbs().maxCoeff(), 1e-12);
    const double error = (J - N).cwiseAbs().maxCoeff() / scale;
    worst = std::max(worst, error);
    EXPECT_LT(error, 1e-6) << name << ", block " << b << "\n" << J << "\n" << N;
    EXPECT_GT(J.cwiseAbs().maxCoeff(), 0.0) << name << ", block " << b;
  }
  std::printf("%s: largest Jacobian difference %.1e of the block's largest entry\n", name, worst);
}

TEST(BatchResidualsTest, TheRightPerturbedPoseManifoldIsAManifold) {
  using namespace ceres;  // the matchers of EXPECT_THAT_MANIFOLD_INVARIANTS_HOLD
  const batch::PoseManifold manifold;
  Random rng(3);
  for (int trial = 0; trial < 3; ++trial) {
    const std::vector<double> a = RandomPose(&rng), b = RandomPose(&rng);
    const Vector x = Eigen::Map<const Vector>(a.data(), 7);
    const Vector y = Eigen::Map<const Vector>(b.data(), 7);
    const Vector delta = 0.3 * Vector(rng.Gaussian<6>());
    EXPECT_THAT_MANIFOLD_INVARIANTS_HOLD(manifold, x, delta, y, 1e-9);
  }
  // And its perturbation is the right one: Plus(q, δ) = q ⊗ Exp(δ).
  const std::vector<double> a = RandomPose(&rng);
  const double delta[6] = {0, 0, 0, 0.1, -0.2, 0.3};
  double out[7];
  manifold.Plus(a.data(), delta, out);
  const Eigen::Quaterniond expected = Eigen::Map<const Eigen::Quaterniond>(a.data() + 3) *
                                      QuaternionExp(Eigen::Vector3d(0.1, -0.2, 0.3));
  EXPECT_LT(
      RotationAngle(Eigen::Quaterniond(Eigen::Map<const Eigen::Quaterniond>(out + 3)), expected),
      1e-14);
}

TEST(BatchResidualsTest, EveryResidualsJacobianMatchesCentralDifferences) {
  const batch::PoseManifold pose_manifold;
  Random rng(11);
  SyntheticOptions o;
  o.duration = 1.0;
  o.landmarks_per_frame = 4;
  const sensor::Dataset d = MakeSyntheticDataset(o);
  const ImuPreintegration preintegration = PreintegrateInterval(
      d.imu, 0.2, 0.3, Eigen::Vector3d(0.01, 0, 0), Eigen::Vector3d(0, 0.1, 0), d.calibration, {});
  {
    const std::unique_ptr<ceres::CostFunction> cost(batch::ImuFactor::Create(preintegration));
    for (int trial = 0; trial < 3; ++trial) {
      ExpectGradientsMatch(*cost, {&pose_manifold, nullptr, &pose_manifold, nullptr},
                           {RandomPose(&rng), RandomVector(&rng, 9, 0.1), RandomPose(&rng),
                            RandomVector(&rng, 9, 0.1)},
                           "IMU factor");
    }
  }
  {
    const std::unique_ptr<ceres::CostFunction> cost(
        batch::BiasRandomWalkFactor::Create(0.1, 3.88e-5, 6e-3));
    ExpectGradientsMatch(*cost, {nullptr, nullptr},
                         {RandomVector(&rng, 9, 0.1), RandomVector(&rng, 9, 0.1)},
                         "bias random walk");
  }
  Eigen::Matrix2d W;  // a distorted lens's whitening (feature_model.h)
  W << 1.2, 0.15, -0.1, 0.8;
  for (const int camera : {0, 1, 2}) {  // 2: the left camera with a 2 × 2 whitening
    const std::unique_ptr<ceres::CostFunction> cost(batch::ReprojectionFactor::Create(
        d.calibration.camera, d.calibration.baseline, camera % 2, Eigen::Vector2d(300, 200), 1.0,
        camera == 2 ? std::optional<Eigen::Matrix2d>(W) : std::nullopt));
    // The vehicle at the origin, the camera looking along the IMU's x, a landmark ahead.
    const std::vector<double> pose{0.1, -0.2, 0.05, 0, 0, 0.0998, 0.995};
    const sensor::RigidTransform T = testing::TrueExtrinsics();
    const std::vector<double> extrinsic{T.p.x(), T.p.y(), T.p.z(), T.q.x(),
                                        T.q.y(), T.q.z(), T.q.w()};
    ExpectGradientsMatch(*cost, {&pose_manifold, &pose_manifold, nullptr},
                         {pose, extrinsic, {5.0, 1.0, 0.5}},
                         camera == 0   ? "reprojection, left"
                         : camera == 1 ? "reprojection, right"
                                       : "reprojection, whitened");
  }
  {
    // Within 0.5 rad of the prior's mean, where a prior is evaluated (Log is discontinuous
    // at π, which a random pair of rotations may approach).
    const Eigen::Quaterniond q0 = QuaternionExp(Eigen::Vector3d(0.1, 0.2, 0.3));
    const std::unique_ptr<ceres::CostFunction> cost(
        batch::PosePriorFactor::Create(Eigen::Vector3d(1, 2, 3), q0, 0.01, 0.02));
    const Eigen::Quaterniond q = q0 * QuaternionExp(Eigen::Vector3d(0.3, -0.2, 0.25));
    ExpectGradientsMatch(*cost, {&pose_manifold}, {{1.1, 2.2, 2.9, q.x(), q.y(), q.z(), q.w()}},
                         "pose prior");
  }
  {
    const std::unique_ptr<ceres::CostFunction> cost(batch::SpeedBiasPriorFactor::Create(
        Eigen::Matrix<double, 9, 1>::Constant(0.1), Eigen::Matrix<double, 9, 1>::Constant(0.2)));
    ExpectGradientsMatch(*cost, {nullptr}, {RandomVector(&rng, 9, 0.1)}, "speed-bias prior");
  }
}

TEST(BatchResidualsTest, TheTimeShiftedResidualsJacobiansMatchCentralDifferences) {
  // At t_d = 4 ms, a moving vehicle (v ≠ 0) turning at ~3 rad/s with a gyro bias: the t_d
  // and speed-and-bias Jacobians are not zero, and are checked with the others.
  const batch::PoseManifold pose_manifold;
  const sensor::Calibration rig;
  const std::vector<double> pose{0.1, -0.2, 0.05, 0, 0, 0.0998, 0.995};
  const std::vector<double> sb{1.5, -0.8, 0.4, 0.02, -0.01, 0.03, 0.1, 0.2, -0.1};
  const sensor::RigidTransform T = testing::TrueExtrinsics();
  const std::vector<double> extrinsic{T.p.x(), T.p.y(), T.p.z(), T.q.x(),
                                      T.q.y(), T.q.z(), T.q.w()};
  Eigen::Matrix2d W;
  W << 1.2, 0.15, -0.1, 0.8;
  for (const int camera : {0, 1, 2}) {
    const batch::ReprojectionFactor at_capture(
        rig.camera, rig.baseline, camera % 2, Eigen::Vector2d(300, 200), 1.0,
        camera == 2 ? std::optional<Eigen::Matrix2d>(W) : std::nullopt);
    const std::unique_ptr<ceres::CostFunction> cost(
        batch::TimeShiftedReprojectionFactor::Create(at_capture, Eigen::Vector3d(0.5, -2.5, 1.5)));
    ExpectGradientsMatch(*cost, {&pose_manifold, nullptr, &pose_manifold, nullptr, nullptr},
                         {pose, sb, extrinsic, {5.0, 1.0, 0.5}, {0.004}},
                         camera == 0   ? "time-shifted reprojection, left"
                         : camera == 1 ? "time-shifted reprojection, right"
                                       : "time-shifted reprojection, whitened");
  }
  const std::unique_ptr<ceres::CostFunction> prior(
      batch::TimeOffsetPriorFactor::Create(0.002, 0.01));
  ExpectGradientsMatch(*prior, {nullptr}, {{0.0051}}, "time-offset prior");
  // Its value, by hand: (t_d − t_d0) / σ.
  const batch::TimeOffsetPriorFactor factor(0.002, 0.01);
  const double t_d = 0.0051;
  double r = 0.0;
  ASSERT_TRUE(factor(&t_d, &r));
  EXPECT_NEAR(r, 0.31, 1e-14);
}

TEST(BatchResidualsTest, AtZeroTimeOffsetTheShiftedReprojectionIsTheUnshiftedOne) {
  const sensor::Calibration rig;
  const std::vector<double> pose{0.1, -0.2, 0.05, 0, 0, 0.0998, 0.995};
  const std::vector<double> sb{1.5, -0.8, 0.4, 0.02, -0.01, 0.03, 0.1, 0.2, -0.1};
  const sensor::RigidTransform T = testing::TrueExtrinsics();
  const std::vector<double> extrinsic{T.p.x(), T.p.y(), T.p.z(), T.q.x(),
                                      T.q.y(), T.q.z(), T.q.w()};
  const double landmark[3] = {5.0, 1.0, 0.5}, zero = 0.0;
  for (const int camera : {0, 1}) {
    const batch::ReprojectionFactor plain(rig.camera, rig.baseline, camera,
                                          Eigen::Vector2d(300, 200), 1.0);
    const batch::TimeShiftedReprojectionFactor shifted(plain, Eigen::Vector3d(0.5, -2.5, 1.5));
    double a[2], b[2];
    ASSERT_TRUE(plain(pose.data(), extrinsic.data(), landmark, a));
    ASSERT_TRUE(shifted(pose.data(), sb.data(), extrinsic.data(), landmark, &zero, b));
    EXPECT_EQ(a[0], b[0]);
    EXPECT_EQ(a[1], b[1]);
  }
}

/// The largest time-shifted and the RMS unshifted reprojection residual [px, σ = 1] over a
/// noise-free dataset whose frames are taken t_d after their stamps, each at the truth of
/// its stamp (state, T_IC, landmarks) with the time-shifted factor given the true t_d.
std::pair<double, double> ResidualsAtTheTruth(double t_d) {
  SyntheticOptions o;
  o.duration = 3.0;
  o.landmarks_per_frame = 20;
  o.imu_noise = o.pixel_noise = false;
  o.time_offset = t_d;
  const sensor::Dataset d = MakeSyntheticDataset(o);
  const sensor::Calibration& rig = d.calibration;
  const sensor::RigidTransform& T = rig.T_IC_true;
  const std::vector<double> extrinsic{T.p.x(), T.p.y(), T.p.z(), T.q.x(),
                                      T.q.y(), T.q.z(), T.q.w()};
  double worst_shifted = 0.0, sum_sq_plain = 0.0;
  long count = 0;
  for (const sensor::FeatureFrame& f : d.frames) {
    const sensor::GroundTruthSample g = InterpolateGroundTruth(d.ground_truth, f.t);
    const std::vector<double> pose{g.p_WI.x(), g.p_WI.y(), g.p_WI.z(), g.q_WI.x(),
                                   g.q_WI.y(), g.q_WI.z(), g.q_WI.w()};
    const std::vector<double> sb{g.v_W.x(), g.v_W.y(), g.v_W.z(), g.b_g.x(), g.b_g.y(),
                                 g.b_g.z(), g.b_a.x(), g.b_a.y(), g.b_a.z()};
    const Eigen::Vector3d omega_m = GyroAt(d.imu, f.t);
    for (const sensor::FeatureObservation& z : f.observations) {
      EXPECT_EQ(d.landmarks[z.landmark_id].id, z.landmark_id);
      const Eigen::Vector3d& p_W = d.landmarks[z.landmark_id].p_W;
      const batch::ReprojectionFactor plain(rig.camera, rig.baseline, z.camera, z.pixel, 1.0);
      const batch::TimeShiftedReprojectionFactor shifted(plain, omega_m);
      double a[2] = {0.0, 0.0}, b[2] = {0.0, 0.0};
      EXPECT_TRUE(plain(pose.data(), extrinsic.data(), p_W.data(), a));
      EXPECT_TRUE(shifted(pose.data(), sb.data(), extrinsic.data(), p_W.data(), &t_d, b));
      worst_shifted = std::max(worst_shifted, Eigen::Vector2d(b[0], b[1]).norm());
      sum_sq_plain += a[0] * a[0] + a[1] * a[1];
      ++count;
    }
  }
  return {worst_shifted, std::sqrt(sum_sq_plain / static_cast<double>(count))};
}

TEST(BatchResidualsTest, TheTimeShiftedResidualVanishesAtTheTruthOfTheCaptureTime) {
  // The oracle is the synthetic dataset's own projection at the true capture time t_k + t_d
  // (test_datasets.cc, from the trajectory's exact state there). At the truth of the stamp,
  // the time-shifted residual is left with its neglected terms, ½ a_W t_d² and ½ ω̇ t_d²
  // (batch_residuals.h): below 0.1 px at 5 ms, and second order, a quarter at half the
  // offset; the unshifted one is off by the image motion over t_d, first order.
  const auto [shifted_5, plain_5] = ResidualsAtTheTruth(0.005);
  const auto [shifted_2, plain_2] = ResidualsAtTheTruth(0.0025);
  std::printf(
      "at the truth, t_d = 5 ms: time-shifted residual at most %.4f px, unshifted RMS %.2f px; "
      "2.5 ms: %.4f px, %.2f px\n",
      shifted_5, plain_5, shifted_2, plain_2);
  EXPECT_LT(shifted_5, 0.1);
  EXPECT_LT(shifted_2, 0.3 * shifted_5);
  EXPECT_GT(plain_5, 1.0);
  EXPECT_GT(plain_5, 30.0 * shifted_5);
}

TEST(BatchResidualsTest, TheImuFactorIsZeroAtThePredictedState) {
  // Its residual vanishes where the preintegration's own prediction puts state j, for
  // biases away from the linearisation point too (the prediction uses the same correction).
  SyntheticOptions o;
  o.duration = 1.0;
  o.landmarks_per_frame = 4;
  const sensor::Dataset d = MakeSyntheticDataset(o);
  const ImuPreintegration p = PreintegrateInterval(d.imu, 0.2, 0.3, Eigen::Vector3d::Zero(),
                                                   Eigen::Vector3d::Zero(), d.calibration, {});
  const ImuState x_i{Eigen::Vector3d(1, 2, 3), QuaternionExp(Eigen::Vector3d(0.1, -0.3, 0.2)),
                     Eigen::Vector3d(0.5, -0.1, 0.2), Eigen::Vector3d(0.002, 0, -0.001),
                     Eigen::Vector3d(0.02, 0.01, 0)};
  const ImuState x_j = p.Predict(x_i);
  const auto pose = [](const ImuState& x) {
    return std::vector<double>{x.p_WI.x(), x.p_WI.y(), x.p_WI.z(), x.q_WI.x(),
                               x.q_WI.y(), x.q_WI.z(), x.q_WI.w()};
  };
  const auto sb = [](const ImuState& x) {
    return std::vector<double>{x.v_W.x(), x.v_W.y(), x.v_W.z(), x.b_g.x(), x.b_g.y(),
                               x.b_g.z(), x.b_a.x(), x.b_a.y(), x.b_a.z()};
  };
  const batch::ImuFactor factor(p);
  const std::vector<double> a = pose(x_i), b = sb(x_i), c = pose(x_j), e = sb(x_j);
  double r[9];
  ASSERT_TRUE(factor(a.data(), b.data(), c.data(), e.data(), r));
  const Eigen::Map<Eigen::Matrix<double, 9, 1>> residual(r);
  EXPECT_LT(residual.norm(), 1e-6);
}

sensor::Dataset NoiseFreeDataset(double imu_rate) {
  SyntheticOptions o;
  o.duration = 3.0;
  o.landmarks_per_frame = 40;
  o.imu_rate = imu_rate;
  o.imu_noise = o.pixel_noise = false;
  o.perturb_extrinsics = true;  // T_IC starts 5 cm / 1° per axis (σ) off
  return MakeSyntheticDataset(o);
}

TEST(BatchEstimatorTest, NoiseFreeDataConvergesToTheTruthFromEitherInitialisation) {
  // Exact IMU samples and pixels, T_IC_initial off by the prior's draw. The T_IC prior (σ 5 cm,
  // 1°) would pull the optimum towards T_IC_initial by ~(σ_posterior/σ_prior)² of the offset
  // (1e-5 m: p_IC is seen through the IMU's noise), so here it is made uninformative (σ 10 m,
  // 1 rad), and the pixels are weighted as exact (σ 1e-3 px). What is left is the
  // preintegration's model of the inputs, linear between samples (preintegration_test.cc),
  // O(Δt²): 1e-6 m on p_IC at the rig's 400 Hz (6 s flights: 9.96e-7 m), 4e-8 m at 2 kHz.
  // The 1e-6 m bound is checked at 2 kHz from the IMU integration; 400 Hz, from the MSCKF's
  // estimates, is held to 3e-6 m. (3 s flights: the sanitizer pass runs this too.)
  for (const auto& [rate, init] : {std::pair{2000.0, BatchInitialisation::kImu},
                                   std::pair{400.0, BatchInitialisation::kMsckf}}) {
    sensor::Dataset d = NoiseFreeDataset(rate);
    d.calibration.prior_std_p_IC = 10.0;
    d.calibration.prior_std_q_IC = 1.0;
    const InitialState initial = InitialStateFromGroundTruth(d);
    const std::vector<EstimateSample> msckf = RunMsckf(d, {}, initial);
    {
      BatchOptions options;
      options.initialisation = init;
      options.pixel_noise_scale = 1e-3;
      BatchSummary summary;
      const std::vector<EstimateSample> estimates = RunBatch(d, options, initial, &summary, &msckf);
      ASSERT_EQ(estimates.size(), d.frames.size());
      EXPECT_TRUE(summary.converged) << summary.Status();
      const Evaluation ev = EvaluateEstimates(estimates, d);
      std::printf(
          "noise-free, IMU at %.0f Hz, from %s: p_IC error %.2e m, q_IC error %.2e rad, final "
          "position error %.2e m; %d iterations\n",
          rate, std::string(EnumName(init)).c_str(), ev.summary.final_p_IC_error_norm,
          ev.summary.final_q_IC_error, ev.summary.final_position_error, summary.iterations);
      const double bound = rate == 2000.0 ? 1e-6 : 3e-6;
      EXPECT_LT(ev.summary.final_p_IC_error_norm, bound) << rate;
      EXPECT_LT(ev.summary.final_q_IC_error, bound) << rate;
      EXPECT_LT(ev.summary.final_position_error, 10 * bound) << rate;
      // Rejected: tracks of one stereo pair alone (no parallax), at the ends of the flight.
      EXPECT_LT(summary.landmarks_rejected, summary.landmarks / 5);
    }
  }
}

TEST(BatchEstimatorTest, AThirtyHertzCameraBetweenTwoHundredHertzImuSamplesConverges) {
  // Issue 30: frames at k/30 s, two of every three between IMU samples, so the
  // preintegration intervals start and end inside IMU sample intervals. Noisy data (IMU
  // noise, 1 px), 3 s, 40 landmarks, T_IC from its 5 cm / 1° draw: the solve converges,
  // T_IC to within 1 cm and a fifth of its initial error, with a pixel cost consistent
  // with σ = 1 px (final cost near half the number of pixel coordinates). (Seed 2: 4.7 mm
  // from 49 mm, the same cost ratio.) No covariance: it is not what this checks.
  for (const std::uint64_t seed : {1}) {
    SyntheticOptions o;
    o.duration = 3.0;
    o.landmarks_per_frame = 40;
    o.camera_rate = 30.0;
    o.imu_rate = 200.0;
    o.seed = seed;
    const sensor::Dataset d = MakeSyntheticDataset(o);
    BatchOptions options;
    options.covariance = false;
    BatchSummary summary;
    const std::vector<EstimateSample> estimates =
        RunBatch(d, options, InitialStateFromGroundTruth(d), &summary);
    ASSERT_EQ(estimates.size(), d.frames.size());
    EXPECT_TRUE(summary.converged) << summary.Status();
    const double p_error = (estimates.back().p_IC - d.calibration.T_IC_true.p).norm();
    const double q_error = RotationAngle(estimates.back().q_IC, d.calibration.T_IC_true.q);
    const double initial = (d.calibration.T_IC_initial.p - d.calibration.T_IC_true.p).norm();
    std::printf(
        "30 Hz camera, 200 Hz IMU, seed %d: p_IC error %.2f mm (from %.1f mm), q_IC error "
        "%.3f°; %s\n",
        static_cast<int>(seed), 1e3 * p_error, 1e3 * initial, q_error / kDegree,
        summary.BriefReport().c_str());
    EXPECT_LT(p_error, 0.01);
    EXPECT_LT(p_error, 0.2 * initial);
    EXPECT_LT(q_error, 0.1 * kDegree);
    const double pixels = 2.0 * 2.0 * 40.0 * static_cast<double>(d.frames.size());
    EXPECT_LT(summary.final_cost, 0.6 * pixels);
  }
}

TEST(BatchEstimatorTest, BothInitialisationsReachTheSameOptimumOnNoisyData) {
  SyntheticOptions o;
  o.landmarks_per_frame = 40;
  o.seed = 5;
  const sensor::Dataset d = MakeSyntheticDataset(o);
  const InitialState initial = InitialStateFromGroundTruth(d);
  const std::vector<EstimateSample> msckf = RunMsckf(d, {}, initial);
  BatchOptions options;
  BatchSummary from_imu, from_msckf;
  const std::vector<EstimateSample> a = RunBatch(d, options, initial, &from_imu);
  options.initialisation = BatchInitialisation::kMsckf;
  const std::vector<EstimateSample> b = RunBatch(d, options, initial, &from_msckf, &msckf);
  std::printf("imu: %s\nmsckf: %s\n", from_imu.BriefReport().c_str(),
              from_msckf.BriefReport().c_str());
  EXPECT_TRUE(from_imu.converged);
  EXPECT_TRUE(from_msckf.converged);
  // (The MSCKF's start is not the cheaper one: its filtered states jump at each update, which
  // the IMU factors between them price highly.)
  EXPECT_NEAR(from_imu.final_cost, from_msckf.final_cost, 1e-6 * from_imu.final_cost);
  EXPECT_LT((a.back().p_IC - b.back().p_IC).norm(), 1e-6);
}

TEST(BatchEstimatorTest, IsConsistentAndNoWorseThanTheMsckfOverTwentyMonteCarloRuns) {
  // The MSCKF's Monte Carlo (msckf_test.cc), on 3 s flights (the sanitizer pass runs it): 20
  // runs, 40 landmarks, the initial state drawn from the prior and the true initial biases
  // from the bias prior. The NEES of T_IC
  // (6 dof) from the batch's marginal covariance, averaged over the runs, inside the 95 %
  // band [4.58, 7.61]; and the batch's median |p_IC error| no larger than the MSCKF's on the
  // same data (the batch optimum uses every measurement at once).
  const int runs = 20;
  double nees = 0.0, pose_nees = 0.0;
  std::vector<double> batch_errors, msckf_errors;
  for (int run = 0; run < runs; ++run) {
    SyntheticOptions o;
    o.duration = 3.0;
    o.landmarks_per_frame = 40;
    o.seed = 100 + run;
    const BatchOptions options;
    Random rng(DeriveSeed(o.seed, "bias"));
    o.initial_gyro_bias = options.prior.gyro_bias * rng.Gaussian<3>();
    o.initial_accel_bias = options.prior.accel_bias * rng.Gaussian<3>();
    const sensor::Dataset d = MakeSyntheticDataset(o);
    const InitialState initial = testing::PerturbedInitialState(d, options.prior, o.seed);
    BatchSummary summary;
    const Evaluation batch = EvaluateEstimates(RunBatch(d, options, initial, &summary), d);
    const Evaluation msckf = EvaluateEstimates(RunMsckf(d, {}, initial), d);
    ASSERT_TRUE(summary.converged) << "run " << run << ": " << summary.Status();
    ASSERT_TRUE(batch.samples.back().has_nees_extrinsics);
    nees += batch.samples.back().nees_extrinsics / runs;
    pose_nees += batch.samples.back().nees_pose / runs;
    batch_errors.push_back(batch.summary.final_p_IC_error_norm);
    msckf_errors.push_back(msckf.summary.final_p_IC_error_norm);
  }
  const auto median = [](std::vector<double> v) {
    std::sort(v.begin(), v.end());
    return 0.5 * (v[v.size() / 2 - 1] + v[v.size() / 2]);
  };
  const NeesBand band = AverageNeesBand(runs, 6);
  std::printf(
      "batch over %d runs: NEES of T_IC %.2f, of the final pose %.2f (band [%.2f, %.2f]); "
      "median |p_IC error| batch %.2f mm, MSCKF %.2f mm\n",
      runs, nees, pose_nees, band.lower, band.upper, 1e3 * median(batch_errors),
      1e3 * median(msckf_errors));
  EXPECT_TRUE(band.Contains(nees)) << nees;
  EXPECT_TRUE(band.Contains(pose_nees)) << pose_nees;
  EXPECT_LE(median(batch_errors), median(msckf_errors));
}

// ---- The camera–IMU time offset t_d (issue 32)

TEST(BatchEstimatorTest, AZeroTimeOffsetGivenOrAbsentGivesTheSameBits) {
  // Held at exactly 0, t_d leaves the problem: timeshift_cam_imu = 0 and
  // calibrate_time_offset = false give the estimates of a rig and options without them.
  SyntheticOptions o;
  o.duration = 2.0;
  const sensor::Dataset d = MakeSyntheticDataset(o);
  ASSERT_FALSE(d.calibration.timeshift_cam_imu.has_value());
  const InitialState initial = InitialStateFromGroundTruth(d);
  const std::vector<EstimateSample> absent = RunBatch(d, {}, initial);
  sensor::Dataset copy = d, zero = d;
  zero.calibration.timeshift_cam_imu = 0.0;
  BatchOptions off;
  off.calibrate_time_offset = false;
  for (const auto& [dataset, options] :
       {std::pair{&zero, BatchOptions{}}, std::pair{&copy, off}, std::pair{&zero, off}}) {
    const std::vector<EstimateSample> given = RunBatch(*dataset, options, initial);
    ASSERT_EQ(given.size(), absent.size());
    for (size_t k = 0; k < given.size(); ++k) {
      EXPECT_EQ(given[k].p_WI, absent[k].p_WI);
      EXPECT_EQ(given[k].q_WI.coeffs(), absent[k].q_WI.coeffs());
      EXPECT_EQ(given[k].v_W, absent[k].v_W);
      EXPECT_EQ(given[k].b_g, absent[k].b_g);
      EXPECT_EQ(given[k].b_a, absent[k].b_a);
      EXPECT_EQ(given[k].p_IC, absent[k].p_IC);
      EXPECT_EQ(given[k].q_IC.coeffs(), absent[k].q_IC.coeffs());
      EXPECT_EQ(given[k].t_d, 0.0);
      // ceres::Covariance's last bits depend on the process's history (SuiteSparseQR's
      // blocking follows the allocator: the same run differs in its last bits after other
      // tests, under valgrind even on main before issue 32), so the covariance is held to
      // rounding, the estimates to the bit.
      EXPECT_LE((given[k].covariance - absent[k].covariance).norm(),
                1e-12 * absent[k].covariance.norm());
    }
  }
  for (const EstimateSample& e : absent) {
    EXPECT_EQ(e.t_d, 0.0);
    EXPECT_EQ(e.covariance.row(kOffsetTimeOffset).norm(), 0.0);
  }
}

/// The Monte Carlo set-up of IsConsistentAndNoWorseThanTheMsckfOverTwentyMonteCarloRuns (3 s,
/// 40 landmarks, noisy, T_IC from its prior's draw, the initial state and biases drawn from
/// the prior) with a true time offset `t_d` [s].
struct TimeOffsetCase {
  sensor::Dataset dataset;
  InitialState initial;
};

TimeOffsetCase MakeTimeOffsetCase(std::uint64_t seed, double t_d, double duration = 3.0) {
  SyntheticOptions o;
  o.duration = duration;
  o.landmarks_per_frame = 40;
  o.seed = seed;
  o.time_offset = t_d;
  const BatchOptions options;
  Random rng(DeriveSeed(o.seed, "bias"));
  o.initial_gyro_bias = options.prior.gyro_bias * rng.Gaussian<3>();
  o.initial_accel_bias = options.prior.accel_bias * rng.Gaussian<3>();
  TimeOffsetCase c{MakeSyntheticDataset(o), {}};
  c.initial = testing::PerturbedInitialState(c.dataset, options.prior, o.seed);
  return c;
}

TEST(BatchEstimatorTest, AKnownFiveMillisecondOffsetIsRecoveredWithinThreeSigma) {
  // Frames stamped 5 ms before they were taken, the rig's guess 0 (σ 10 ms), T_IC from its
  // prior's draw: t_d is found within 3σ, σ a small fraction of the offset, and the same in
  // every row, with its cross-covariances filled and the covariance symmetric.
  const double truth = 0.005;
  const TimeOffsetCase c = MakeTimeOffsetCase(1, truth);
  ASSERT_FALSE(c.dataset.calibration.timeshift_cam_imu.has_value());
  BatchOptions options;
  options.calibrate_time_offset = true;
  BatchSummary summary;
  const std::vector<EstimateSample> estimates = RunBatch(c.dataset, options, c.initial, &summary);
  ASSERT_TRUE(summary.converged) << summary.Status();
  ASSERT_EQ(summary.covariance, BatchCovariance::kComputed);
  const EstimateSample& last = estimates.back();
  const double sigma = std::sqrt(last.covariance(kOffsetTimeOffset, kOffsetTimeOffset));
  std::printf("t_d = 5 ms: estimated %.4f ms, σ %.4f ms (%.1f σ off); %s\n", 1e3 * last.t_d,
              1e3 * sigma, std::abs(last.t_d - truth) / sigma, summary.BriefReport().c_str());
  EXPECT_LT(std::abs(last.t_d - truth), 3.0 * sigma);
  EXPECT_LT(sigma, 0.1 * truth);
  EXPECT_GT(sigma, 0.0);
  for (const EstimateSample& e : estimates) {
    EXPECT_EQ(e.t_d, last.t_d);
    EXPECT_EQ(e.covariance(kOffsetTimeOffset, kOffsetTimeOffset), sigma * sigma);
    EXPECT_EQ(e.covariance, e.covariance.transpose());
    // Correlated with the pose, the speed and biases and T_IC.
    EXPECT_GT((e.covariance.block<6, 1>(kOffsetP, kOffsetTimeOffset).norm()), 0.0);
    EXPECT_GT((e.covariance.block<9, 1>(kOffsetV, kOffsetTimeOffset).norm()), 0.0);
    EXPECT_GT((e.covariance.block<6, 1>(kOffsetPic, kOffsetTimeOffset).norm()), 0.0);
    // A covariance: positive definite.
    EXPECT_EQ(Eigen::LLT<EstimateCovariance>(e.covariance).info(), Eigen::Success);
  }
}

TEST(BatchEstimatorTest, TheTimeOffsetIsConsistentAndT_ICIsAsGoodAsWithoutOne) {
  // Monte Carlo runs (MakeTimeOffsetCase, 2 s flights, seeds 200 …) with t_d = 5 ms,
  // estimated from the guess 0: the NEES of t_d (1 dof) averaged over 20 runs inside the 95 %
  // band. On the first 10 seeds, three more batches (no covariance, to save time):
  //   zero      no offset in the data, t_d held at 0 (the batch without t_d);
  //   ignored   5 ms, t_d held at 0;
  //   known     5 ms, t_d held at the true 5 ms (timeshift_cam_imu).
  // The median final p_IC and q_IC errors estimated and known within 1.5 times zero's,
  // ignored at least 2.5 times.
  const int runs = 20, compared = 10;
  const double truth = 0.005, duration = 2.0;
  double nees = 0.0;
  std::vector<double> p_zero, p_estimated, p_ignored, p_known;
  std::vector<double> q_zero, q_estimated, q_ignored, q_known;
  BatchOptions estimate;
  estimate.calibrate_time_offset = true;
  const auto final_errors = [](const sensor::Dataset& d, const std::vector<EstimateSample>& e,
                               std::vector<double>* p, std::vector<double>* q) {
    // (Not EvaluateEstimates, which refuses the zero covariance of covariance: false.)
    p->push_back((e.back().p_IC - d.calibration.T_IC_true.p).norm());
    q->push_back(RotationAngle(e.back().q_IC, d.calibration.T_IC_true.q));
  };
  for (int run = 0; run < runs; ++run) {
    const std::uint64_t seed = 200 + static_cast<std::uint64_t>(run);
    TimeOffsetCase shifted = MakeTimeOffsetCase(seed, truth, duration);
    BatchSummary summary;
    const std::vector<EstimateSample> estimated =
        RunBatch(shifted.dataset, estimate, shifted.initial, &summary);
    ASSERT_TRUE(summary.converged) << "run " << run << ": " << summary.Status();
    const EstimateSample& last = estimated.back();
    nees += (last.t_d - truth) * (last.t_d - truth) /
            last.covariance(kOffsetTimeOffset, kOffsetTimeOffset) / runs;
    if (run >= compared) continue;
    final_errors(shifted.dataset, estimated, &p_estimated, &q_estimated);
    BatchOptions held;
    held.covariance = false;
    const TimeOffsetCase zero = MakeTimeOffsetCase(seed, 0.0, duration);
    final_errors(zero.dataset, RunBatch(zero.dataset, held, zero.initial), &p_zero, &q_zero);
    final_errors(shifted.dataset, RunBatch(shifted.dataset, held, shifted.initial), &p_ignored,
                 &q_ignored);
    shifted.dataset.calibration.timeshift_cam_imu = truth;
    held.covariance = run == 0;  // once, for its t_d row and column
    const std::vector<EstimateSample> known = RunBatch(shifted.dataset, held, shifted.initial);
    for (const EstimateSample& e : known) {
      EXPECT_EQ(e.t_d, truth);  // held, and reported with a zero row and column
      EXPECT_EQ(e.covariance.row(kOffsetTimeOffset).norm(), 0.0);
      EXPECT_EQ(e.covariance.col(kOffsetTimeOffset).norm(), 0.0);
      if (run == 0) {
        EXPECT_GT(e.covariance(kOffsetPic, kOffsetPic), 0.0);
      }
    }
    final_errors(shifted.dataset, known, &p_known, &q_known);
  }
  const auto median = [](std::vector<double> v) {
    std::sort(v.begin(), v.end());
    return 0.5 * (v[v.size() / 2 - 1] + v[v.size() / 2]);
  };
  const NeesBand band = AverageNeesBand(runs, 1);
  std::printf(
      "t_d = 5 ms, %.0f s flights: NEES of t_d over %d runs %.2f (band [%.2f, %.2f]); over %d: "
      "median |p_IC error| zero %.2f mm, estimated %.2f mm, ignored %.2f mm, known %.2f mm; "
      "median q_IC error zero %.4f°, estimated %.4f°, ignored %.4f°, known %.4f°\n",
      duration, runs, nees, band.lower, band.upper, compared, 1e3 * median(p_zero),
      1e3 * median(p_estimated), 1e3 * median(p_ignored), 1e3 * median(p_known),
      median(q_zero) / kDegree, median(q_estimated) / kDegree, median(q_ignored) / kDegree,
      median(q_known) / kDegree);
  EXPECT_TRUE(band.Contains(nees)) << nees;
  EXPECT_LT(median(p_estimated), 1.5 * median(p_zero));
  EXPECT_LT(median(p_known), 1.5 * median(p_zero));
  EXPECT_GT(median(p_ignored), 2.5 * median(p_zero));
  EXPECT_LT(median(q_estimated), 1.5 * median(q_zero));
  EXPECT_LT(median(q_known), 1.5 * median(q_zero));
  EXPECT_GT(median(q_ignored), 2.5 * median(q_zero));
}

TEST(BatchEstimatorTest, FixedExtrinsicsStayAtTheirInitialValue) {
  SyntheticOptions o;
  o.duration = 2.0;
  const sensor::Dataset d = MakeSyntheticDataset(o);
  BatchOptions options;
  options.calibrate_extrinsics = false;
  const std::vector<EstimateSample> estimates =
      RunBatch(d, options, InitialStateFromGroundTruth(d));
  for (const EstimateSample& e : estimates) {
    EXPECT_EQ(e.p_IC, d.calibration.T_IC_initial.p);
    EXPECT_LT(RotationAngle(e.q_IC, d.calibration.T_IC_initial.q), 1e-15);
    EXPECT_EQ((e.covariance.block<6, 21>(15, 0).norm()), 0.0);
    EXPECT_GT(e.covariance(0, 0), 0.0);
  }
}

TEST(BatchEstimatorTest, ANonConvergedSolveIsReportedNotHidden) {
  SyntheticOptions o;
  o.duration = 2.0;
  const sensor::Dataset d = MakeSyntheticDataset(o);
  BatchOptions options;
  options.max_iterations = 1;
  BatchSummary summary;
  const std::vector<EstimateSample> estimates =
      RunBatch(d, options, InitialStateFromGroundTruth(d), &summary);
  EXPECT_FALSE(summary.converged);
  EXPECT_EQ(summary.termination, "NO_CONVERGENCE");
  EXPECT_TRUE(Contains(summary.BriefReport(), "not converged (NO_CONVERGENCE"));
  ASSERT_EQ(summary.warnings.size(), 1u);
  EXPECT_TRUE(Contains(summary.warnings[0], "did not converge in"));
  // Through RunEstimator, the warning reaches the run's warnings (and the CLI's stderr).
  EstimatorOptions through;
  through.estimator = EstimatorKind::kBatch;
  through.batch.max_iterations = 1;
  const EstimatorRun run = RunEstimator(d, through);
  EXPECT_FALSE(run.batch.converged);
  EXPECT_TRUE(std::any_of(run.warnings.begin(), run.warnings.end(),
                          [](const std::string& w) { return Contains(w, "did not converge"); }));
}

TEST(BatchEstimatorTest, BadInputsAreErrorsThatNameThem) {
  SyntheticOptions o;
  o.duration = 1.0;
  const sensor::Dataset d = MakeSyntheticDataset(o);
  const InitialState initial = InitialStateFromGroundTruth(d);
  BatchOptions options;
  options.max_iterations = 0;
  EXPECT_TRUE(Contains(ErrorOf([&] { RunBatch(d, options, initial); }),
                       "max_iterations = 0: must be in [1, 10000]"));
  options = {};
  options.prior.velocity = -1;
  EXPECT_TRUE(Contains(ErrorOf([&] { RunBatch(d, options, initial); }), "prior.velocity = -1"));
  options = {};
  options.initialisation = BatchInitialisation::kMsckf;
  EXPECT_TRUE(Contains(ErrorOf([&] { RunBatch(d, options, initial); }), "no MSCKF estimates"));
  SyntheticOptions po = o;
  po.mode = sensor::SensorMode::kPose;
  const sensor::Dataset pose = MakeSyntheticDataset(po);
  EXPECT_TRUE(Contains(ErrorOf([&] { RunBatch(pose, {}, InitialStateFromGroundTruth(pose)); }),
                       "needs a stereo dataset"));
  sensor::Dataset one = d;
  one.frames.resize(1);
  EXPECT_TRUE(
      Contains(ErrorOf([&] { RunBatch(one, {}, initial); }), "at least two feature frames"));
  sensor::Dataset bad = d;
  bad.frames[3].observations[0].camera = 2;
  EXPECT_TRUE(Contains(ErrorOf([&] { RunBatch(bad, {}, initial); }), "camera = 2: must be 0 or 1"));
  bad = d;
  bad.imu.clear();
  EXPECT_TRUE(Contains(ErrorOf([&] { RunBatch(bad, {}, initial); }), "needs IMU samples"));
}

TEST(BatchEstimatorTest, TheSameInputGivesTheSameBits) {
  SyntheticOptions o;
  o.duration = 2.0;
  const sensor::Dataset d = MakeSyntheticDataset(o);
  const InitialState initial = InitialStateFromGroundTruth(d);
  const std::vector<EstimateSample> a = RunBatch(d, {}, initial);
  const std::vector<EstimateSample> b = RunBatch(d, {}, initial);
  ASSERT_EQ(a.size(), b.size());
  for (size_t k = 0; k < a.size(); ++k) {
    EXPECT_EQ(a[k].p_WI, b[k].p_WI);
    EXPECT_EQ(a[k].p_IC, b[k].p_IC);
    EXPECT_EQ(a[k].covariance, b[k].covariance);
  }
}

// Issue 28: the problem's size is bounded before any work, with a message naming the
// frames or the observations and how to get under the bound.
TEST(BatchEstimatorTest, TheProblemSizeIsBoundedBeforeAnyWork) {
  SyntheticOptions o;
  o.duration = 1.0;
  const sensor::Dataset d = MakeSyntheticDataset(o);
  const InitialState initial = InitialStateFromGroundTruth(d);
  sensor::Dataset many = d;
  many.frames.clear();
  for (int k = 0; k <= kMaxBatchFrames; ++k) {
    sensor::FeatureFrame f = d.frames[0];
    f.t = d.frames[0].t + 1e-3 * k;
    many.frames.push_back(f);
  }
  EXPECT_TRUE(Contains(ErrorOf([&] { RunBatch(many, {}, initial); }),
                       "the batch estimator: 1001 feature frames (camera.rate = 10 Hz over 1 s); "
                       "the limit is 1000"));
  sensor::Dataset dense = d;
  dense.frames.resize(2);
  for (sensor::FeatureFrame& f : dense.frames) {
    const sensor::FeatureObservation o0 = f.observations[0];
    f.observations.assign(60000, o0);
  }
  const std::string dense_error = ErrorOf([&] { RunBatch(dense, {}, initial); });
  EXPECT_TRUE(Contains(dense_error,
                       "the batch estimator: 120000 feature observations (2 frames, 60000 "
                       "landmarks per frame); the limit is 100000"))
      << dense_error;
}

// A covariance that ceres::Covariance refuses is a status, not an exception: the estimates
// are returned (and written, and evaluated) with σ NaN. Pixels weighted 1e12 times their
// due make the Jacobian's columns span 1e15, past SuiteSparseQR's rank tolerance.
TEST(BatchEstimatorTest, ARankDeficientCovarianceIsReportedWithTheEstimatesKept) {
  SyntheticOptions o;
  o.duration = 2.0;
  const sensor::Dataset d = MakeSyntheticDataset(o);
  BatchOptions options;
  options.pixel_noise_scale = 1e-12;
  options.max_iterations = 5;
  BatchSummary summary;
  const std::vector<EstimateSample> estimates =
      RunBatch(d, options, InitialStateFromGroundTruth(d), &summary);
  ASSERT_EQ(summary.covariance, BatchCovariance::kRankDeficient) << summary.BriefReport();
  EXPECT_TRUE(Contains(summary.Status(), "covariance rank deficient (σ NaN)"));
  EXPECT_TRUE(std::any_of(summary.warnings.begin(), summary.warnings.end(), [](const auto& w) {
    return Contains(w, "the batch covariance is rank deficient");
  }));
  ASSERT_EQ(estimates.size(), static_cast<size_t>(summary.frames));
  for (const EstimateSample& e : estimates) {
    EXPECT_TRUE(e.p_WI.allFinite());
    EXPECT_TRUE(e.covariance.array().isNaN().all());
  }
  const Evaluation evaluation = EvaluateEstimates(estimates, d);
  EXPECT_TRUE(std::isnan(evaluation.summary.mean_nees_pose));
  EXPECT_FALSE(evaluation.samples.back().has_nees_extrinsics);
  // Kept, and usable: the solve's estimates (5 iterations of a badly weighted problem) end
  // within a metre of the truth on this 2 s flight.
  EXPECT_LT(evaluation.summary.final_position_error, 1.0);
}

}  // namespace
}  // namespace oat::estimation
