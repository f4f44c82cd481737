#pragma once

// Synthetic sensor datasets for the estimation tests and benchmark, independent of any
// simulator: an analytic flat-output trajectory (oat/trajectory), an ideal or noisy
// 400 Hz IMU sampled from it, a fixed landmark cloud on a sphere of radius 6 m around the
// flight volume (so every landmark is 5–7 m from the vehicle), and 10 Hz stereo frames
// observing exactly N landmarks visible in both cameras, keeping tracks alive while they
// stay visible (like oat/sim's camera), or pose-sensor readings. Frame k is at k /
// camera_rate, on an IMU sample or between two (then the trajectory's exact state there,
// with a ground-truth row of its own, as oat/sim writes).

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cstdint>

#include "oat/estimation/estimate.h"
#include "oat/estimation/state.h"
#include "oat/sensor/dataset.h"

namespace oat::estimation::testing {

/// The true extrinsic: the camera 10 cm ahead of the IMU, its z along the IMU's x
/// (q_IC (x, y, z, w) = (−0.5, 0.5, −0.5, 0.5)).
inline sensor::RigidTransform TrueExtrinsics() {
  return {Eigen::Vector3d(0.1, 0.0, 0.0), Eigen::Quaterniond(0.5, -0.5, 0.5, -0.5)};
}

struct SyntheticOptions {
  double duration = 6.0;  ///< [s], at most the trajectory's
  sensor::SensorMode mode = sensor::SensorMode::kStereo;
  int landmarks_per_frame = 40;
  /// [Hz] the IMU's (the calibration's default: 400 Hz).
  double imu_rate = 400.0;
  /// [Hz] the camera's or pose sensor's (the calibration's default: 10 Hz).
  double camera_rate = 10.0;
  bool imu_noise = true;    ///< white noise and bias random walks of the calibration
  bool pixel_noise = true;  ///< σ = calibration.pixel_noise
  bool pose_noise = true;   ///< σ of the calibration's pose sensor
  Eigen::Vector3d initial_gyro_bias = Eigen::Vector3d::Zero();
  Eigen::Vector3d initial_accel_bias = Eigen::Vector3d::Zero();
  /// T_IC_initial = T_IC_true ⊞ N(0, prior σ²) (docs/math.md §10); else the truth.
  bool perturb_extrinsics = true;
  /// The camera–IMU time offset t_d [s]: frame k, stamped k / camera_rate, is taken (its
  /// pixels or pose computed) at the true time k / camera_rate + t_d; frames whose true
  /// time falls outside the IMU's range are left out. Non-zero, the dataset's frame_truth
  /// records it per frame (as oat/sim's camera_truth.csv).
  double time_offset = 0.0;
  /// The rolling shutter's line time t_r [s] (0: a global shutter): a pixel in row r is
  /// computed from the pose at the frame's true time + r t_r, r the noise-free pixel's own
  /// row (a fixed point, as oat/sim's camera). Non-zero, it is the calibration's
  /// camera.line_time, and frames whose last row falls past the trajectory are left out.
  double line_time = 0.0;
  int num_landmarks = 6000;
  double sphere_radius = 6.0;
  std::uint64_t seed = 1;
};

/// The dataset of the header comment: the trajectory ExcitingTrajectory (test_datasets.cc:
/// position oscillations of ±1 m in x, y and ±0.4 m in z at 2–3.75 rad/s, yaw ±0.8 rad, so
/// the vehicle tilts by up to ~25° and turns at up to ~1.5 rad/s; order 5, knots 0.4 s
/// apart), sampled at the calibration's rates.
sensor::Dataset MakeSyntheticDataset(const SyntheticOptions& options);

/// The initial state drawn from the prior around the truth (for consistency tests):
/// p, θ, v of the ground truth ⊞ N(0, prior²); biases zero (the truth's are drawn by the
/// dataset); T_IC from the calibration's (already perturbed) initial guess.
InitialState PerturbedInitialState(const sensor::Dataset& dataset, const PriorStdDevs& prior,
                                   std::uint64_t seed);

}  // namespace oat::estimation::testing
