#pragma once

/// YAML <-> ExperimentOptions, the file `oat experiment CONFIG` reads (configs/paper.yaml is
/// the paper's protocol, every key documented there):
///
///     experiment: {trials: 6, seed: 0, landmarks: [4, 40, 400], jobs: 0, sample_rate: 50}
///     observability: {...}        # defaults for every planner (observability_config.h)
///     methods:                    # optional; default: the paper's four + two marginal
///       - {name: random, label: Random, paper: true, planner: none}
///       - name: deterministic_marginal
///         label: Deterministic (marginal p_IC)
///         planner: {method: deterministic, ...}      # planning_config.h
///         observability: {metric: {marginal: true}}  # over the defaults above
///     random_trajectory: {...}    # trajectory_config.h (its seed is set per trial)
///     simulation: {...}           # simulation_config.h (seed, landmarks set per run)
///     estimator: {...}            # estimation_config.h

#include <yaml-cpp/yaml.h>

#include <string>

#include "oat/experiment/protocol.h"

namespace oat::config {

/// Reads a whole experiment file's root map.
experiment::ExperimentOptions ReadExperimentOptions(const YAML::Node& root,
                                                    const std::string& where);

/// The study an experiment directory records (its experiment.run.yaml's `config:`): what
/// `oat experiment merge` merges. Throws Error naming the record if it is missing or
/// unreadable.
experiment::ExperimentOptions ReadRecordedExperiment(const std::string& directory);

}  // namespace oat::config
