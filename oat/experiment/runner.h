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
/// Trajectories are planned once per (trial, method); with more than one job each plan runs
/// in a worker process of its own (Ipopt's MUMPS is not thread-safe; plan_worker.h), so the
/// results are the same bit for bit with any number of jobs.

#include <yaml-cpp/yaml.h>

#include <functional>
#include <string>
#include <vector>

#include "oat/experiment/experiment_file.h"
#include "oat/experiment/metrics.h"
#include "oat/experiment/protocol.h"

namespace oat::experiment {

struct ExperimentSummary {
  int runs = 0;     ///< in this shard
  int skipped = 0;  ///< finished before (resumed)
  int failed = 0;
  /// "<run's status file>: <error>" of each failed run, in run-list order.
  std::vector<std::string> failures;
  int plans = 0;           ///< trajectories planned now
  double wall_time = 0.0;  ///< [s]
};

/// Called after every finished task (a plan or a run) with (done, total) of this call.
using ProgressCallback = std::function<void(int done, int total)>;

/// What the run record at `record_path` (an experiment.run.yaml) records, against the study
/// whose ResolvedConfiguration emits as `resolved_text`: no study (missing, unreadable, or
/// without `config:`), this study, or another one.
enum class RecordedStudy { kNone, kThis, kOther };
RecordedStudy ReadRecordedStudy(const std::string& record_path, const std::string& resolved_text);

/// The report's files, written as one set with report.md first (WriteReport).
const std::vector<std::string>& ReportFileNames();

/// Throws Error naming the entry unless `directory` is absent, empty or an experiment's: it
/// holds nothing but what an experiment writes (experiment.run.yaml, the report's files,
/// statistics.csv and .md, figures/, trajectories/, runs/, and their temporaries), so that
/// `-o` naming a folder of the user's, or a dataset, is refused before anything in it is
/// touched.
void CheckExperimentDirectory(const std::string& directory);

/// The digest of a study, from its ResolvedConfiguration emitted as `resolved_text`: every
/// run's status file records it as `study:` and every trajectory file as `metadata.study`,
/// so that resume and merge check each file against the study (docs/experiment.md).
std::string StudyDigest(const std::string& resolved_text);

/// Throws Error naming `path` unless the study file `file` (a run's status or a trajectory,
/// parsed from `path`) records the study `digest`. A file without a digest (made by an OAT
/// before digests) is accepted only if the directory's record matched (`record_matched`).
void CheckStudyFile(const std::string& path, const YAML::Node& file, const std::string& digest,
                    bool record_matched);

/// Throws Error naming the CSV unless the CSV beside the study file `file` (parsed from
/// `path`, `X.yaml` → `X.csv`) is the one it records: a run's status records `csv_digest`, a
/// trajectory `metadata.samples_digest` (files written before issue 28 record none, and pass).
void CheckStudyCsv(const std::string& path, const YAML::Node& file);

/// Runs the shard's runs not finished yet, then writes the report of every finished run
/// in `directory`. First it takes the directory's lock (DirectoryLock: a second process on
/// it gets Error), then records the study in DIR/experiment.run.yaml (with `command_line`),
/// or, if the directory holds a study already, checks that it is this one and throws Error
/// otherwise, before anything is written; every run and trajectory file found is checked
/// against the study by the digest it records, so a missing or damaged record cannot let
/// another study's results in. More jobs than 4 per core are not used. Failures of single runs (a
/// planner error, a diverged estimator) are recorded as failed runs, not thrown; bad
/// options throw Error before anything runs.
ExperimentSummary RunExperiment(const ExperimentOptions& options, const std::string& directory,
                                const Shard& shard, const std::string& command_line,
                                const ProgressCallback& progress = {});

/// Reads the status files of every run of `options` found in `directory` (missing runs are
/// listed as missing, not failed).
std::vector<RunStatus> CollectRuns(const ExperimentOptions& options, const std::string& directory,
                                   int* missing = nullptr);

/// Writes methods.csv, summary.csv, table.md and report.md from the finished runs in
/// `directory`; returns the table.
std::vector<TableRow> WriteReport(const ExperimentOptions& options, const std::string& directory);

/// Merges the shard directories `sources` of the study `options` into `output`: every
/// source must record this study (its experiment.run.yaml, ResolvedConfiguration), and every
/// run and trajectory file in a source or already in `output` must record its digest
/// (CheckStudyFile), else Error names it before anything is written. Runs and trajectories
/// are copied as units (a status or trajectory file with the CSV of the same name; nothing
/// else, no temporary or journal); two copies of one unit must agree, except that a finished
/// run is kept over a failed one and two finished copies of a run may differ in their run
/// time only. The record (with `command_line`) is written first, so that a merge that fails
/// part-way leaves a partial directory of this study, which a second merge or a resume
/// completes; then the units, each CSV before its status file; then the report.
void MergeExperiments(const ExperimentOptions& options, const std::vector<std::string>& sources,
                      const std::string& output, const std::string& command_line);

/// summary.csv's columns, in order: RunStatus's Column fields (records.h).
const std::vector<std::string>& SummaryCsvColumns();

/// methods.csv's columns, in order: MethodRow's.
const std::vector<std::string>& MethodsCsvColumns();

}  // namespace oat::experiment
