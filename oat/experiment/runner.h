#pragma once

/// Runs an experiment (protocol.h) into a directory, and writes its summary, Table I and
/// report. The directory layout is documented in docs/experiment.md:
///
///     DIR/trajectories/trial_T/<method>.yaml, .csv     planned (or random) trajectory, samples
///     DIR/runs/trial_T/<method>_lm<N>.csv              p_IC and q_IC error and σ over time
///     DIR/runs/trial_T/<method>_lm<N>.yaml             the run's status, figures and settings
///     DIR/methods.csv, summary.csv, table.md, report.md
///
/// A run's .yaml is written last, atomically, so a run with an "ok" status file is finished:
/// a restarted experiment skips it, and a killed one leaves no half-written file.
/// Trajectories are planned once per (trial, method); planning is serialised (Ipopt's
/// MUMPS is not thread-safe) while the other workers fly and estimate.

#include <yaml-cpp/yaml.h>

#include <functional>
#include <string>
#include <vector>

#include "oat/experiment/metrics.h"
#include "oat/experiment/protocol.h"

namespace oat::experiment {

struct ExperimentSummary {
  int runs = 0;     ///< in this shard
  int skipped = 0;  ///< finished before (resumed)
  int failed = 0;
  int plans = 0;           ///< trajectories planned now
  double wall_time = 0.0;  ///< [s]
};

/// Called after every finished task (a plan or a run) with (done, total) of this call.
using ProgressCallback = std::function<void(int done, int total)>;

/// Runs the shard's runs not finished yet, then writes the report of every finished run
/// in `directory`. `resolved_config` (the whole study's configuration) is stored in each
/// run's status. Failures of single runs (a planner error, a diverged estimator) are
/// recorded as failed runs, not thrown; bad options throw Error before anything runs.
ExperimentSummary RunExperiment(const ExperimentOptions& options, const std::string& directory,
                                const Shard& shard, const YAML::Node& resolved_config,
                                const ProgressCallback& progress = {});

/// Reads the status files of every run of `options` found in `directory` (missing runs are
/// listed as missing, not failed).
std::vector<RunRow> CollectRuns(const ExperimentOptions& options, const std::string& directory,
                                int* missing = nullptr);

/// Writes methods.csv, summary.csv, table.md and report.md from the finished runs in
/// `directory`; returns the table.
std::vector<TableRow> WriteReport(const ExperimentOptions& options, const std::string& directory);

/// Copies the run and trajectory files of each source directory into `output` (refusing
/// conflicting copies of the same run) and writes the report there.
void MergeExperiments(const ExperimentOptions& options, const std::vector<std::string>& sources,
                      const std::string& output);

/// summary.csv's header row.
std::string SummaryCsvHeader();

}  // namespace oat::experiment
