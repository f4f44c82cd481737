#pragma once

/// YAML <-> Options for the observability module (same conventions as
/// trajectory_config.h: start from defaults, override the keys present, reject unknown
/// keys, emit every field).
///
///     observability:
///       method: deterministic        # or stochastic
///       order: 2                     # Lie derivative order r
///       window: 0.2                  # H [s]
///       lie_method: auto             # auto | generic | closed_form
///       selection: [p_IC]            # tangent blocks the metric acts on
///       metric: {kind: trace, marginal: false, log_det_epsilon: 1e-9,
///                marginal_regularization: 1e-10}
///       imu_rate: 400                # [Hz], stochastic only
///       camera_rate: 10              # [Hz], stochastic only
///       imu_noise: {gyro: 3.39e-4, accel: 4e-3, gyro_bias: 3.88e-5, accel_bias: 6e-3}
///       prior: {position: 1e-3, orientation: 1e-3, velocity: 1e-3, gyro_bias: 1e-2,
///               accel_bias: 0.1, p_IC: 0.05, q_IC: 0.01745}
///       weight_by_measurement_noise: false
///       measurement_position_sigma: 0.01
///       measurement_orientation_sigma: 0.01
///     nominal_extrinsics:
///       p_IC: [0, 0, 0]              # [m]
///       q_IC: [0, 0, 0, 1]           # x, y, z, w (normalised on reading)

#include <yaml-cpp/yaml.h>

#include <string_view>

#include "oat/observability/trajectory_objective.h"

namespace oat::config {

ObservabilityOptions ReadObservabilityOptions(const YAML::Node& node, std::string_view where,
                                              ObservabilityOptions defaults = {});
YAML::Node ToYaml(const ObservabilityOptions& options);

Extrinsics ReadExtrinsics(const YAML::Node& node, std::string_view where, Extrinsics defaults = {});
YAML::Node ToYaml(const Extrinsics& extrinsics);

/// Reads the optional `observability:` and `nominal_extrinsics:` sections of a config
/// file's root map into *options and *nominal (the caller checks the root's keys).
void ReadObservabilitySections(const YAML::Node& root, std::string_view where,
                               ObservabilityOptions* options, Extrinsics* nominal);

std::string_view LieMethodName(LieMethod method);
LieMethod ParseLieMethod(std::string_view text, std::string_view field);

}  // namespace oat::config
