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
///       pose_ekf: {chi2_gate: false, chi2_confidence: 0.999, noise_scale: 1}
///
/// The `pose_ekf` section belongs to EstimatorOptions only (`oat estimate`). It may hold any
/// field of PoseEkfOptions; those both filters have (calibrate_extrinsics, prior,
/// propagation) default to the keys above, since one run uses one filter, and are written
/// there only.

#include <yaml-cpp/yaml.h>

#include <string_view>

#include "oat/estimation/estimator.h"
#include "oat/estimation/msckf.h"
#include "oat/sensor/calibration.h"

namespace oat::config {

estimation::MsckfOptions ReadMsckfOptions(const YAML::Node& node, std::string_view where,
                                          estimation::MsckfOptions defaults = {});
YAML::Node ToYaml(const estimation::MsckfOptions& options);

/// The estimator section above, pose_ekf included (validated as EstimatorOptions).
estimation::EstimatorOptions ReadEstimatorOptions(const YAML::Node& node, std::string_view where);
/// The estimator section of a run of the `mode` filter: every field it uses (the shared ones
/// from that filter's options) and the other filter's own, so that ReadEstimatorOptions
/// reads it back to the same run.
YAML::Node ToYaml(const estimation::EstimatorOptions& options, sensor::SensorMode mode);

}  // namespace oat::config
