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
///       propagation: {max_imu_gap_periods: 5, gap_policy: propagate, gap_noise_inflation: 10,
///                     noise_scale: 1}
///       update: {chi2_confidence: 0.95, chi2_multiplier: 1, min_track_clones: 2,
///                compression: normal_equations,
///                triangulation: {max_iterations: 10, max_condition: 1e4, min_depth: 0.1,
///                                max_depth: 100, max_rms_reprojection_error: 4}}

#include <yaml-cpp/yaml.h>

#include <string_view>

#include "oat/estimation/msckf.h"
#include "oat/estimation/pose_ekf.h"

namespace oat::config {

estimation::MsckfOptions ReadMsckfOptions(const YAML::Node& node, std::string_view where,
                                          estimation::MsckfOptions defaults = {});
YAML::Node ToYaml(const estimation::MsckfOptions& options);

estimation::PoseEkfOptions ReadPoseEkfOptions(const YAML::Node& node, std::string_view where,
                                              estimation::PoseEkfOptions defaults = {});
YAML::Node ToYaml(const estimation::PoseEkfOptions& options);

}  // namespace oat::config
