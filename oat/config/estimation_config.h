#pragma once

/// YAML <-> the estimators' options, from their field lists (oat/common/archive.h;
/// `oat defaults estimator` prints every field with its default):
///
///     estimator:
///       calibrate_extrinsics: true       # T_IC in the filter state
///       max_clones: 11
///       first_estimates_jacobians: true
///       pixel_noise_scale: 1             # assumed σ_px = calibration's × this
///       prior: {position: 1e-3, orientation: 1e-3, velocity: 1e-3, gyro_bias: 1e-2,
///               accel_bias: 0.1}
///       propagation: {max_imu_gap_periods: 5, gap_policy: propagate,
///                     gap_noise_inflation: 10, noise_scale: 1}
///       update: {chi2_confidence: 0.95, chi2_multiplier: 1, min_track_clones: 2,
///                compression: normal_equations,
///                triangulation: {max_iterations: 10, max_condition: 1e4, min_depth: 0.1,
///                                max_depth: 100, max_rms_reprojection_error: 4}}
///       pose_ekf: {chi2_gate: true, chi2_confidence: 0.999, noise_scale: 1}
///       batch: {initialisation: imu, robust_loss: none, loss_scale: 3,
///               linear_solver: sparse_schur, max_iterations: 100,
///               function_tolerance: 1e-12, gradient_tolerance: 1e-12,
///               parameter_tolerance: 1e-12, threads: 1, covariance: true,
///               triangulation: {…}}
///
/// The `pose_ekf` and `batch` sections belong to EstimatorOptions only (`oat estimate`). Each
/// may hold any field of PoseEkfOptions / BatchOptions but those they share with the MSCKF
/// (calibrate_extrinsics, prior, propagation, and the batch's pixel_noise_scale): these are
/// given once, by the keys above, since one run uses one estimator, and are written there
/// only; in a sub-section they are an error.

#include <yaml-cpp/yaml.h>

#include <string_view>

#include "oat/estimation/estimator.h"
#include "oat/estimation/msckf.h"
#include "oat/sensor/calibration.h"

namespace oat::config {

estimation::MsckfOptions ReadMsckfOptions(const YAML::Node& node, std::string_view where,
                                          estimation::MsckfOptions defaults = {});
YAML::Node ToYaml(const estimation::MsckfOptions& options);

/// The fields the batch estimator shares with the MSCKF, which default to the MSCKF's.
inline constexpr const char* kBatchSharedKeys[] = {"calibrate_extrinsics", "pixel_noise_scale",
                                                   "prior", "propagation"};
/// The fields the pose EKF shares with the MSCKF, likewise.
inline constexpr const char* kPoseEkfSharedKeys[] = {"calibrate_extrinsics", "prior",
                                                     "propagation"};
/// `batch` with those fields set from `msckf`.
estimation::BatchOptions SharedBatchOptions(const estimation::MsckfOptions& msckf,
                                            estimation::BatchOptions batch = {});

/// The estimator section above, pose_ekf and batch included (validated as EstimatorOptions;
/// the choice of estimator, EstimatorOptions::estimator, is the caller's).
estimation::EstimatorOptions ReadEstimatorOptions(const YAML::Node& node, std::string_view where);
/// The estimator section of a run of the `mode` filter: every field it uses (the shared ones
/// from that filter's options) and the other filter's own, so that ReadEstimatorOptions
/// reads it back to the same run.
YAML::Node ToYaml(const estimation::EstimatorOptions& options, sensor::SensorMode mode);

}  // namespace oat::config
