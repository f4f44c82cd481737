#pragma once

/// The `observability:` section of a configuration file (`oat defaults observability`
/// prints every field with its default; docs/observability.md):
///
///     observability:
///       method: deterministic        # or stochastic
///       model: pose                  # or landmarks (landmarks: {...})
///       order: 2                     # Lie derivative order r
///       window: 0.2                  # H [s]
///       selection: [p_IC]            # tangent blocks the metric acts on
///       metric: {kind: trace, marginal: false, log_det_epsilon: 1e-9,
///                marginal_regularization: 1e-10}
///       weight_by_measurement_noise: false
///
/// The rig the objective plans for and the IMU-state prior are sections of their own
/// (`rig:`, a dataset's calibration.yaml sections; `prior:`), read by their field lists.

#include <yaml-cpp/yaml.h>

#include <string_view>

#include "oat/objective/trajectory_objective.h"
#include "oat/sensor/calibration.h"

namespace oat {

/// `defaults` with the keys of `node` read over them, validated; errors name the field with
/// `where`. Keys of earlier versions that moved to the rig (imu_rate, camera_rate, imu_noise,
/// prior, measurement_*_sigma) or were removed (lie_method) get an error saying so.
ObservabilityOptions ReadObservabilityOptions(const YAML::Node& node, std::string_view where,
                                              ObservabilityOptions defaults = {});

/// The optional `observability:`, `rig:` and `prior:` sections of a planning configuration
/// (`oat metric --config`, `oat optimize --config`; the caller checks the root's keys), read
/// over *options, *rig and *prior. The nominal extrinsics are the rig's: a root
/// `nominal_extrinsics:` (an earlier version's) gets an error saying where they went.
void ReadObservabilitySections(const YAML::Node& root, std::string_view where,
                               ObservabilityOptions* options, sensor::Calibration* rig,
                               sensor::PriorStdDevs* prior);

}  // namespace oat
