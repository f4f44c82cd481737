#pragma once

/// YAML <-> Options for the observability module (same conventions as
/// trajectory_config.h: start from defaults, override the keys present, reject unknown
/// keys, emit every field).
///
///     observability:
///       method: deterministic        # or stochastic
///       order: 2                     # Lie derivative order r
///       window: 0.2                  # H [s]
///       selection: [p_IC]            # tangent blocks the metric acts on
///       metric: {kind: trace, marginal: false, log_det_epsilon: 1e-9,
///                marginal_regularization: 1e-10}
///       weight_by_measurement_noise: false
///     rig:                           # the sensor rig, as in a dataset's calibration.yaml
///       imu: {rate: 400, gyro_noise_density: 3.39e-4, ...}
///       camera: {rate: 10, ...}
///       pose_sensor: {position_noise: 0.01, orientation_noise: 0.01}
///       extrinsics:
///         initial: {p_IC: [0, 0, 0], q_IC: [0, 0, 0, 1]}   # the nominal T_IC
///         prior_std_p_IC: 0.05
///         prior_std_q_IC: 0.0174533
///     prior: {position: 1e-3, orientation: 1e-3, velocity: 1e-3, gyro_bias: 1e-2,
///             accel_bias: 0.1}           # the IMU state's, as the estimator's

#include <yaml-cpp/yaml.h>

#include <string_view>

#include "oat/objective/trajectory_objective.h"

namespace oat::config {

ObservabilityOptions ReadObservabilityOptions(const YAML::Node& node, std::string_view where,
                                              ObservabilityOptions defaults = {});
YAML::Node ToYaml(const ObservabilityOptions& options);

/// The sensor rig from a map of calibration.yaml's sections (imu, camera, pose_sensor,
/// extrinsics), each optional, over `defaults`; validated.
sensor::Calibration ReadRig(const YAML::Node& node, std::string_view where,
                            sensor::Calibration defaults = {});
YAML::Node RigToYaml(const sensor::Calibration& rig);

/// The IMU-state prior (position, orientation, velocity, gyro_bias, accel_bias).
sensor::PriorStdDevs ReadPrior(const YAML::Node& node, std::string_view where,
                               sensor::PriorStdDevs defaults = {});
YAML::Node ToYaml(const sensor::PriorStdDevs& prior);

/// Reads the optional `observability:`, `rig:` and `prior:` sections of a config file's
/// root map into *options, *rig and *prior (the caller checks the root's keys).
void ReadObservabilitySections(const YAML::Node& root, std::string_view where,
                               ObservabilityOptions* options, sensor::Calibration* rig,
                               sensor::PriorStdDevs* prior);

}  // namespace oat::config
