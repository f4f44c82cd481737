// The observability objective on the landmark model (model: landmarks; docs/math.md §13): the
// predicted σ of a hovering vehicle against a Kalman filter that carries the landmarks as
// states (its gradients are among ObjectiveGradientTest's cases).

#include <gtest/gtest.h>

#include <Eigen/Cholesky>
#include <Eigen/LU>

#include "oat/model/imu_error_dynamics.h"
#include "oat/model/visual_inertial_model.h"
#include "oat/objective/test_objective.h"
#include "oat/objective/trajectory_objective.h"
#include "oat/trajectory/random_trajectory.h"

namespace oat {
namespace {

using testing::TestRig;

FlatTrajectory<double> ShortTrajectory() {
  RandomTrajectoryOptions options;
  options.seed = 3;
  options.num_control_points = 10;
  return GenerateRandomTrajectory(options).trajectory;
}

// A hovering vehicle: the interval filter on the landmark model against a discrete Kalman
// filter on the same model that carries the representative landmarks as states (prior σ_ℓ),
// updates them with their pixels at every camera frame, propagates the IMU error state at
// every IMU step, and drops (marginalises) them at the end of each window.
TEST(LandmarkPrediction, HoverMatchesAKalmanFilterWithLandmarkStates) {
  const sensor::Calibration rig = TestRig();
  const sensor::PriorStdDevs prior;
  Eigen::Matrix4Xd c(4, 15);
  for (int i = 0; i < c.cols(); ++i) c.col(i) << 0.3, -0.2, 2.0, 0.4;
  const FlatTrajectory<double> hover(5, 0.25, 0.5, c);
  ObservabilityOptions options = PredictionOptions({});
  options.model = ObservationModel::kLandmarks;
  options.landmarks.per_frame = 40;
  // A prior of metres, not the default 100 m, keeps the covariance-form filter well
  // conditioned (σ_ℓ² against the IMU state's 1e-6).
  options.landmarks.prior_std = 5.0;
  options.landmarks.track_length = 0.0;  // each landmark lives one window, as in the filter below
  options.selection = {"p_IC", "q_IC", "v_W"};
  const ObservabilityObjective objective(options, rig, prior, hover);
  const Eigen::VectorXd predicted = PredictedStdDevs(objective.Report(c));

  const LandmarkInformation landmarks(rig, options.landmarks, 0);
  const LandmarkSet& set = landmarks.landmarks();
  const int M = static_cast<int>(set.p_C.size());
  const int n = 21 + 3 * M;
  const FlatState<double> x = hover.StateAt(1.0);
  const LandmarkWindowState<double> state{x.R_WI, x.v_W, x.omega_I, x.a_m};
  std::vector<Eigen::MatrixXd> H(M);
  for (int j = 0; j < M; ++j) {
    const Eigen::MatrixXd O = LandmarkObservabilityMatrix<double>(
        state, set.p_C[j], rig.T_IC_initial, rig.camera, rig.baseline, 0);
    H[j] = Eigen::MatrixXd::Zero(4, n);
    H[j].leftCols(21) = O.leftCols(21);
    H[j].middleCols(21 + 3 * j, 3) = O.rightCols(3);
  }
  Eigen::Matrix<double, 23, 1> z = Eigen::Matrix<double, 23, 1>::Zero();
  z.segment<4>(VisualInertialModel::kQ) = x.q_WI.coeffs();
  z.segment<4>(VisualInertialModel::kQic) = rig.T_IC_initial.q.coeffs();
  Eigen::Matrix<double, 6, 1> u;
  u << x.omega_I, x.a_m;
  Eigen::Matrix<double, 21, 21> F;
  Eigen::Matrix<double, 21, 12> G;
  VisualInertialModel{}.ErrorStateJacobians(z, u, &F, &G);
  const double dt = 1.0 / rig.imu_rate;
  Eigen::MatrixXd Phi = Eigen::MatrixXd::Identity(n, n);
  Phi.topLeftCorner(21, 21) += dt * F;
  Eigen::MatrixXd Q = Eigen::MatrixXd::Zero(n, n);
  Q.diagonal().head<15>() = dt * ImuNoiseIntensity(rig.imu_noise);

  const int steps_per_window = static_cast<int>(std::round(options.window * rig.imu_rate));
  const int steps_per_frame = static_cast<int>(std::round(rig.imu_rate / rig.camera_rate));
  const double sigma_l = options.landmarks.prior_std;
  Eigen::MatrixXd Phi_window = Eigen::MatrixXd::Identity(n, n);
  for (int k = 0; k < steps_per_window; ++k) Phi_window = (Phi * Phi_window).eval();
  // `interval`: the interval filter's timing (the window's noise H Φ S Φᵀ injected at its
  // start, each frame's Jacobian carried back to the start by Φ(τ)); otherwise the plain
  // filter (noise at every IMU step, each frame updated when it is taken).
  const auto kalman = [&](bool interval) {
    Eigen::MatrixXd P = Eigen::MatrixXd::Zero(n, n);
    P.topLeftCorner(21, 21) = prior.WithExtrinsics(rig).array().square().matrix().asDiagonal();
    for (int w = 0; w < objective.num_windows(); ++w) {
      P.rightCols(3 * M).setZero();
      P.bottomRows(3 * M).setZero();
      // Landmark j stands for w_j landmarks: w_j Ĩ(W, σ_ℓ⁻²) = Ĩ(w_j W, w_j σ_ℓ⁻²), so its
      // pixels have variance σ²/w_j and its prior σ_ℓ²/w_j.
      for (int j = 0; j < M; ++j) {
        P.block(21 + 3 * j, 21 + 3 * j, 3, 3)
            .diagonal()
            .setConstant(sigma_l * sigma_l / set.weight[j]);
      }
      if (interval) {
        P += options.window / dt * Phi_window * Q * Phi_window.transpose();
      }
      Eigen::MatrixXd Phi_tau = Eigen::MatrixXd::Identity(n, n);  // Φ(τ) since the start
      for (int k = 0; k < steps_per_window; ++k) {
        if (k % steps_per_frame == 0) {
          for (int j = 0; j < M; ++j) {
            const Eigen::MatrixXd Hj = interval ? Eigen::MatrixXd(H[j] * Phi_tau) : H[j];
            const double r = rig.pixel_noise * rig.pixel_noise / set.weight[j];
            const Eigen::MatrixXd S = Hj * P * Hj.transpose() + r * Eigen::MatrixXd::Identity(4, 4);
            const Eigen::MatrixXd K = P * Hj.transpose() * S.inverse();
            const Eigen::MatrixXd A = Eigen::MatrixXd::Identity(n, n) - K * Hj;
            P = (A * P * A.transpose() + r * K * K.transpose()).eval();  // Joseph form
          }
        }
        Phi_tau = (Phi * Phi_tau).eval();
        if (!interval) P = (Phi * P * Phi.transpose() + Q).eval();
      }
      if (interval) P = (Phi_window * P * Phi_window.transpose()).eval();
    }
    Eigen::VectorXd sigma(9);
    sigma << P.diagonal().segment<3>(15).cwiseSqrt(), P.diagonal().segment<3>(18).cwiseSqrt(),
        P.diagonal().segment<3>(6).cwiseSqrt();
    return sigma;
  };
  // The same recursion in covariance form, with the landmarks as states instead of Schur
  // complements and exact transitions instead of Lie series: equal to rounding.
  const Eigen::VectorXd same_timing = kalman(true);
  // The plain filter: the interval filter's one approximation here is the noise timing (at
  // the start of each window, not spread over it). The extrinsics agree to 2e-5; the
  // velocity, which the noise drives directly, is 1–4 % optimistic (measured).
  const Eigen::VectorXd plain = kalman(false);
  std::cout << "predicted / Kalman σ (p_IC, θ_IC, v): same timing "
            << (predicted.array() / same_timing.array()).transpose() << "; plain "
            << (predicted.array() / plain.array()).transpose() << "\n";
  for (int i = 0; i < 9; ++i) {
    // Measured: within 1e-6 (extrinsics) and 7e-4 (velocity: the Lie series against the
    // exact Φ(τ) over a window).
    EXPECT_NEAR(predicted(i) / same_timing(i), 1.0, i < 6 ? 1e-5 : 1e-3)
        << "coordinate " << i << ": predicted " << predicted(i) << ", Kalman " << same_timing(i);
    EXPECT_NEAR(predicted(i) / plain(i), 1.0, i < 6 ? 1e-4 : 0.05)
        << "coordinate " << i << ": predicted " << predicted(i) << ", Kalman " << plain(i);
    EXPECT_LE(predicted(i), plain(i) * 1.001) << "coordinate " << i;
  }
  // And the landmarks matter: ten times as many shrink σ(θ_IC) (p_IC is barely seen while
  // hovering, without rotation).
  options.landmarks.per_frame = 400;
  const Eigen::VectorXd more =
      PredictedStdDevs(ObservabilityObjective(options, rig, prior, hover).Report(c));
  EXPECT_LT(more(3), 0.8 * predicted(3));
}

// The interval filter counts frames: tracks of 0.25 s and 0.3 s both see the camera at
// τ = 0, 0.1, 0.2 s, so the window starts the same share of landmarks (2 frames of 3) and the
// predictions are equal; a 0.4 s track (4 frames) predicts less σ than a 0.2 s one (2 frames).
TEST(LandmarkPrediction, TracksCountCameraFrames) {
  const FlatTrajectory<double> traj = ShortTrajectory();
  ObservabilityOptions options = PredictionOptions({});
  options.model = ObservationModel::kLandmarks;
  options.landmarks.per_frame = 40;
  const auto sigma = [&](double track) {
    options.landmarks.track_length = track;
    return Eigen::VectorXd(PredictedStdDevs(
        ObservabilityObjective(options, TestRig(), {}, traj).Report(traj.control_points())));
  };
  const Eigen::VectorXd a = sigma(0.25), b = sigma(0.3);
  EXPECT_LE((a - b).norm(), 1e-12 * a.norm()) << a.transpose() << " / " << b.transpose();
  EXPECT_LT(sigma(0.4).norm(), sigma(0.2).norm());
  EXPECT_EQ(sigma(0.0), sigma(0.2));  // 0: one window
}

TEST(LandmarkPrediction, BadOptionsNameTheField) {
  const FlatTrajectory<double> traj = ShortTrajectory();
  ObservabilityOptions options;
  options.model = ObservationModel::kLandmarks;
  sensor::Calibration rig = TestRig();
  rig.pixel_noise = 0.0;
  try {
    ObservabilityObjective(options, rig, {}, traj);
    FAIL() << "accepted a zero pixel noise";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("camera.pixel_noise"), std::string::npos) << e.what();
  }
  options.landmarks.min_depth = 8.0;
  try {
    ObservabilityObjective(options, TestRig(), {}, traj);
    FAIL() << "accepted max_depth < min_depth";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("landmarks.max_depth"), std::string::npos) << e.what();
  }
  options.landmarks = {};
  const ObservabilityObjective objective(options, TestRig(), {}, traj);
  EXPECT_THROW(objective.EvaluateReference(traj.control_points()), Error);
}

}  // namespace
}  // namespace oat
