#pragma once

/// YAML <-> SimulationOptions (conventions of trajectory_config.h: every key optional,
/// unknown keys are errors naming the field):
///
///     simulation:
///       model_file: ""               # MJCF; empty for the built-in hummingbird
///       sensor: stereo               # stereo | pose
///       seed: 0                      # every random stream of the run derives from it
///       landmarks_per_frame: 400     # N, exactly this many per camera and frame
///       min_depth: 5                 # spawned landmarks' depth range [m]
///       max_depth: 7
///       max_spawn_attempts: 1000
///       initial_gyro_bias: [0, 0, 0]
///       initial_accel_bias: [0, 0, 0]
///       imu: {rate: 400, gyro_noise_density: 3.39e-4, gyro_random_walk: 3.88e-5,
///             accel_noise_density: 4e-3, accel_random_walk: 6e-3}
///       camera: {rate: 10, width: 752, height: 480,
///                intrinsics: [458.654, 457.296, 367.215, 248.375],
///                baseline: 0.11, pixel_noise: 1}
///       pose_sensor: {position_noise: 0.01, orientation_noise: 0.01}
///       extrinsics: {true: {p_IC: [0.1, 0, 0], q_IC: [-0.5, 0.5, -0.5, 0.5]},
///                    initial: {...},          # optional; drawn from the seed if absent
///                    prior_std_p_IC: 0.05, prior_std_q_IC: 0.0174533}
///       controller: {position_gain: [4, 4, 4], velocity_gain: [2.7, 2.7, 2.7],
///                    attitude_gain: [2, 3, 0.15], angular_rate_gain: [0.4, 0.52, 0.18],
///                    drag_compensation: true}

#include <yaml-cpp/yaml.h>

#include <string_view>

#include "oat/sim/simulator.h"

namespace oat::config {

sim::SimulationOptions ReadSimulationOptions(const YAML::Node& node, std::string_view where,
                                             sim::SimulationOptions defaults = {});
YAML::Node ToYaml(const sim::SimulationOptions& options);

}  // namespace oat::config
