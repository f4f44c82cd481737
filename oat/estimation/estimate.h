#pragma once

/// What the estimators start from and what they report (docs/math.md §10).
///
/// Tangent order of every 22-dof covariance here (right perturbations, docs/architecture.md §3):
///
///     δ = [δp_WI, δθ_WI, δv_W, δb_g, δb_a, δp_IC, δθ_IC, δt_d],   q ⊞ δθ = q ⊗ Exp(δθ),
///
/// the order of oat/model/visual_inertial_model.h with the camera–IMU time offset t_d last
/// (docs/math.md §1, §10).

#include <yaml-cpp/yaml.h>

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <optional>
#include <string>
#include <vector>

#include "oat/sensor/calibration.h"
#include "oat/sensor/dataset.h"
#include "oat/sensor/measurements.h"

namespace oat::estimation {

/// Dimension of the reported error state and offsets of its blocks.
inline constexpr int kEstimateDim = 22;
inline constexpr int kOffsetP = 0, kOffsetTheta = 3, kOffsetV = 6, kOffsetBg = 9, kOffsetBa = 12,
                     kOffsetPic = 15, kOffsetThetaIc = 18, kOffsetTimeOffset = 21;

using EstimateCovariance = Eigen::Matrix<double, kEstimateDim, kEstimateDim>;

/// One estimate, reported at each camera (or pose-sensor) time after its update.
struct EstimateSample {
  double t = 0.0;
  Eigen::Vector3d p_WI = Eigen::Vector3d::Zero();
  Eigen::Quaterniond q_WI = Eigen::Quaterniond::Identity();
  Eigen::Vector3d v_W = Eigen::Vector3d::Zero();
  Eigen::Vector3d b_g = Eigen::Vector3d::Zero();
  Eigen::Vector3d b_a = Eigen::Vector3d::Zero();
  Eigen::Vector3d p_IC = Eigen::Vector3d::Zero();
  Eigen::Quaterniond q_IC = Eigen::Quaterniond::Identity();
  /// The camera–IMU time offset [s]: a frame stamped t was taken at IMU time t + t_d
  /// (Kalibr's timeshift_cam_imu; docs/math.md §10). Not calibrated, it is the rig's fixed
  /// value (0 without one).
  double t_d = 0.0;
  /// Marginal covariance in the tangent order above. With the extrinsics not calibrated
  /// (fixed T_IC) its p_IC and θ_IC rows and columns are zero; with the time offset not
  /// calibrated (fixed t_d), its t_d row and column.
  EstimateCovariance covariance = EstimateCovariance::Zero();
};

/// The IMU part of a filter state: pose, velocity and biases (the filter's mean, and the
/// state it starts from).
struct ImuState {
  Eigen::Vector3d p_WI = Eigen::Vector3d::Zero();
  Eigen::Quaterniond q_WI = Eigen::Quaterniond::Identity();
  Eigen::Vector3d v_W = Eigen::Vector3d::Zero();
  Eigen::Vector3d b_g = Eigen::Vector3d::Zero();
  Eigen::Vector3d b_a = Eigen::Vector3d::Zero();
};

/// The state an estimator starts from, at time t. Its covariance comes from the options'
/// prior (IMU) and the calibration's prior_std_p_IC / prior_std_q_IC (T_IC).
struct InitialState {
  double t = 0.0;
  ImuState imu;
  sensor::RigidTransform T_IC;  ///< the camera in I
};

/// The ground truth at time t: p_WI, v_W, a_W, ω_I and the biases interpolated linearly
/// between the bracketing samples, q_WI by slerp. Throws Error if `ground_truth` is empty or
/// t lies outside [first.t, last.t].
sensor::GroundTruthSample InterpolateGroundTruth(
    const std::vector<sensor::GroundTruthSample>& ground_truth, double t);

/// docs/math.md §10: the IMU state at the ground truth at the first exteroceptive time (the
/// first feature frame in stereo mode, the first pose in pose mode), biases zero, T_IC at
/// calibration.T_IC_initial. Throws Error if the dataset has no ground truth, no
/// exteroceptive measurement, or its first one is outside the ground truth's time range.
InitialState InitialStateFromGroundTruth(const sensor::Dataset& dataset);

/// A calibration's result as a rig (docs/file_formats.md, "The calibrated rig").
struct CalibratedRig {
  /// The estimator's rig with the estimate's T_IC as its best guess (T_IC_initial and
  /// T_IC_true, as an imported rig) and its largest σ per axis as prior_std_p_IC / _q_IC.
  sensor::Calibration rig;
  double t = 0.0;                                        ///< the estimate's time [s]
  Eigen::Vector3d sigma_p_IC = Eigen::Vector3d::Zero();  ///< [m] per axis
  Eigen::Vector3d sigma_q_IC = Eigen::Vector3d::Zero();  ///< [rad] per axis
  /// [s] where the estimator calibrated t_d (then the rig's timeshift_cam_imu is t̂_d and its
  /// timeshift_prior_std this σ); absent where t_d was held at the rig's value.
  std::optional<double> sigma_t_d;
  Eigen::Matrix<double, 6, 6> covariance = Eigen::Matrix<double, 6, 6>::Zero();  ///< of T_IC, SI
};

/// The calibrated rig of `estimate` (an estimator's last) for `rig` (the one it estimated
/// with), with the estimated time offset where t_d was calibrated. Throws Error if the
/// estimate's T_IC, t_d or their covariance is not finite.
CalibratedRig Calibrate(const sensor::Calibration& rig, const EstimateSample& estimate);

/// Its file: calibration.yaml's layout (what --rig reads), with `metadata:` holding
/// `generator`, `t`, `sigma_p_IC`, `sigma_q_IC`, (`sigma_t_d`,) `covariance_T_IC` and the
/// keys of `origin` (the dataset, the estimator).
std::string CalibratedRigText(const CalibratedRig& calibrated, const YAML::Node& origin);

}  // namespace oat::estimation
