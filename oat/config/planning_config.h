#pragma once

/// YAML <-> Options for the planners (conventions of trajectory_config.h).
///
///     planner:
///       method: deterministic          # deterministic | stochastic | mma
///       acceleration_weight: 0         # J_accel weight added to the observability cost
///       acceleration_axis_weights: [1, 1, 1, 1]   # diagonal of W3
///       fix_yaw: false
///       limits: {v_max: [...], a_max: [...], epsilon: [...]}
///       solver: {tolerance: 1e-6, acceptable_tolerance: 1e-4, constraint_tolerance: 1e-8,
///                max_iterations: 300, max_cpu_time: 60, lbfgs_memory: 6,
///                exact_hessian_if_quadratic: true, scale_objective: true, print_level: 0}
///     observability: {...}             # observability_config.h (metric and selection)
///     nominal_extrinsics: {...}

#include <yaml-cpp/yaml.h>

#include <string_view>

#include "oat/planning/planner.h"

namespace oat::config {

/// Reads the `planner:` map; `options.observability` is left to the caller.
PlannerOptions ReadPlannerOptions(const YAML::Node& node, std::string_view where,
                                  PlannerOptions defaults = {});
/// The `planner:` map (without observability).
YAML::Node ToYaml(const PlannerOptions& options);

}  // namespace oat::config
