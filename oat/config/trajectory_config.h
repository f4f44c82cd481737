#pragma once

/// YAML <-> Options for the trajectory module. Readers start from the given defaults and
/// override only the keys present; unknown keys, wrong types and invalid values are
/// errors naming the field. Writers emit every field, so the output is the fully resolved
/// configuration of a run.
///
///     random_trajectory:          # RandomTrajectoryOptions
///       seed: 0
///       order: 5
///       num_control_points: 15
///       knot_spacing: 0.5
///       t0: 0
///       start: [0, 0, 2, 0]
///       end_min: [-3, -3, 1, -1.5]
///       end_max: [3, 3, 3, 1.5]
///       excursion: [1, 1, 0.5, 0.5]
///       shrink: 0.85
///       max_attempts: 100
///       limits: {v_max: [...], a_max: [...], epsilon: [...]}

#include <yaml-cpp/yaml.h>

#include <string_view>

#include "oat/trajectory/motion_constraints.h"
#include "oat/trajectory/random_trajectory.h"

namespace oat::config {

MotionLimits ReadMotionLimits(const YAML::Node& node, std::string_view where,
                              MotionLimits defaults = {});
YAML::Node ToYaml(const MotionLimits& limits);

RandomTrajectoryOptions ReadRandomTrajectoryOptions(const YAML::Node& node, std::string_view where,
                                                    RandomTrajectoryOptions defaults = {});
YAML::Node ToYaml(const RandomTrajectoryOptions& options);

}  // namespace oat::config
