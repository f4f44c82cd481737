#pragma once

/// An experiment file, read and written in one place: the file `oat experiment CONFIG` reads
/// (configs/paper.yaml is the paper's protocol, every key documented there):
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

namespace oat::experiment {

/// Reads a whole experiment file's root map, validated once (ExperimentOptions::Validate);
/// errors name the field with `where` ("study.yaml: methods[2].planner.method = 'x': …").
ExperimentOptions ReadExperimentOptions(const YAML::Node& root, const std::string& where);

/// The study's fully resolved configuration, every field of every section and method,
/// without `experiment.jobs` (how many threads ran it changes no result): what
/// DIR/experiment.run.yaml records, what every shard of one study shares and what resume
/// and merge compare.
YAML::Node ResolvedConfiguration(const ExperimentOptions& options);

/// The study an experiment directory records (its experiment.run.yaml's `config:`, a
/// ResolvedConfiguration): what `oat experiment merge` merges. Throws Error naming the
/// record if it is missing or unreadable.
ExperimentOptions ReadRecordedExperiment(const std::string& directory);

}  // namespace oat::experiment
