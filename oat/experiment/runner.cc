#include "oat/experiment/runner.h"

#include <tbb/info.h>
#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <limits>
#include <map>
#include <mutex>

#include "oat/common/column_archive.h"
#include "oat/common/constants.h"
#include "oat/common/error.h"
#include "oat/common/file_io.h"
#include "oat/common/format.h"
#include "oat/common/limits.h"
#include "oat/common/random.h"
#include "oat/common/run_record.h"
#include "oat/common/yaml.h"
#include "oat/common/yaml_archive.h"
#include "oat/estimation/evaluation.h"
#include "oat/planning/plan_worker.h"
#include "oat/trajectory/sampling.h"
#include "oat/trajectory/trajectory_io.h"

namespace oat::experiment {
namespace fs = std::filesystem;
namespace {

constexpr double kMaxPlannedViolation = 1e-6;

std::string Join(const std::string& directory, const std::string& relative) {
  return (fs::path(directory) / relative).string();
}

/// The status file of a finished run, or an undefined node (false in a test).
YAML::Node ReadStatus(const std::string& path) {
  if (!fs::exists(path)) return YAML::Node(YAML::NodeType::Undefined);
  return yaml::ParseFile(path);
}

bool IsOk(const YAML::Node& status) {
  return status && status.IsMap() && status["status"] && status["status"].IsScalar() &&
         status["status"].Scalar() == "ok";
}

/// Whether the status file `status` (at `path`) records a finished run: ok, with figures
/// that read and are finite. A run recorded ok with figures that are not (`metrics: .nan`,
/// written before issue 28) is run again on resume, and then fails with its reason.
bool IsFinished(const YAML::Node& status, const std::string& path) {
  if (!IsOk(status)) return false;
  try {
    CheckStudyCsv(path, status);
  } catch (const Error&) {
    return false;  // its CSV is missing or another's: fly it again
  }
  try {
    ReadRunStatus(path).CheckFigures(path);
  } catch (const Error&) {
    return false;
  }
  return true;
}

/// The trial's trajectory for `method`: read back if a previous call wrote it, else the
/// random trajectory of the trial or a plan from it, written (samples first, then the
/// trajectory file, which marks it complete). The plan is made in a worker process of its
/// own if `plan_in_worker` (other threads may be planning: Ipopt's MUMPS is not
/// thread-safe, plan_worker.h), else in this thread; the result is the same bit for bit.
FlatTrajectory<double> TrialTrajectory(const ExperimentOptions& options, const std::string& dir,
                                       int trial, int method_index, bool plan_in_worker,
                                       const std::string& digest, bool* planned) {
  const std::string path = Join(dir, TrajectoryPath(options, trial, method_index));
  *planned = false;
  if (fs::exists(path)) return ReadTrajectoryFile(path);
  const MethodSpec& method = options.methods[static_cast<size_t>(method_index)];
  RandomTrajectoryOptions random = options.random_trajectory;
  random.seed = options.TrajectorySeed(trial);
  const FlatTrajectory<double> initial = GenerateRandomTrajectory(random).trajectory;
  YAML::Node metadata;
  metadata["generator"] = "oat experiment";
  metadata["trial"] = trial;
  metadata["method"] = method.name;
  metadata["random_trajectory_seed"] = random.seed;
  metadata["study"] = digest;
  FlatTrajectory<double> trajectory = initial;
  if (method.plan) {
    const sensor::Calibration rig = options.PlannerRig(method_index, trial);
    const sensor::RigidTransform& T_IC = rig.T_IC_initial;
    PlannerOptions planner = method.planner;
    if (method.budget_factor > 0.0) {
      planner.accel_budget = method.budget_factor * KnotAccelerationCost(initial);
      metadata["accel_budget"] = yaml::Number(planner.accel_budget);
    }
    PlanResult plan = plan_in_worker
                          ? PlanTrajectoryInWorker(planner, initial, rig, options.estimator.prior)
                          : PlanTrajectory(planner, initial, rig, options.estimator.prior);
    const double violation = plan.constraints.max_violation();
    if (!(violation <= kMaxPlannedViolation)) {
      throw Error(
          "planner " + method.name + " returned a trajectory violating its " +
          (plan.constraints.worst.empty() ? std::string("constraints") : plan.constraints.worst) +
          " by " + ToString(violation) + " (status " +
          std::string(SolverStatusName(plan.solver.status)) + ")");
    }
    metadata["planner"] = std::string(PlannerMethodName(planner.method));
    metadata["plan"] = WriteYaml(plan);  // the keys `oat optimize` writes
    metadata["nominal_extrinsics"] = WriteYaml(T_IC);
    trajectory = std::move(plan.trajectory);
    *planned = true;
  } else if (method.match) {
    // A random draw at the target's cost: from the target's own trajectory, which lies in
    // the cost shell already, or from the trial's random trajectory for a multiple of its cost.
    const CostMatch& match = *method.match;
    CostMatchedOptions sampler = match.sampler;
    sampler.seed = options.MatchSeed(trial, method_index);
    FlatTrajectory<double> from = initial;
    // The target's limits for a planner's cost, the random generator's for a multiple of its.
    MotionLimits limits = options.random_trajectory.limits;
    if (const int target = options.Dependency(method_index); target >= 0) {
      // The target ran before (RunExperiment's second phase, in the same shard): read its
      // trajectory, never plan it again here; a target that failed fails this method too.
      const std::string path = Join(dir, TrajectoryPath(options, trial, target));
      if (!fs::exists(path)) {
        throw Error("the trajectory of " + match.method + ", whose cost it matches, is missing: " +
                    "its plan failed (see its runs in runs/trial_" + std::to_string(trial) + "/)");
      }
      from = ReadTrajectoryFile(path);
      sampler.target_cost = KnotAccelerationCost(from);
      limits = options.methods[static_cast<size_t>(target)].planner.limits;
    } else {
      sampler.target_cost = match.factor * KnotAccelerationCost(initial);
    }
    const CostMatchedTrajectory draw = SampleCostMatchedTrajectory(
        from, initial, initial.control_points().col(0),
        initial.control_points().col(initial.num_control_points() - 1), limits, sampler);
    metadata["matched_to"] =
        match.method.empty() ? ToString(match.factor) + " x random" : match.method;
    metadata["target_cost"] = yaml::Number(sampler.target_cost);
    metadata["cost"] = yaml::Number(draw.cost);
    metadata["approach_steps"] = draw.approach_steps;
    metadata["sampler_seed"] = sampler.seed;
    trajectory = draw.trajectory;
  }
  const std::string csv = path.substr(0, path.size() - 5) + ".csv";
  const std::string samples = SamplesToCsv(SampleTrajectory(trajectory, options.sample_rate));
  WriteFileAtomically(csv, samples);
  metadata["samples_digest"] = StudyDigest(samples);  // the CSV's (CheckStudyCsv)
  WriteTrajectoryFile(path, trajectory, metadata);
  return trajectory;
}

/// The batch estimator on a run's flight, as the run status's `batch:` section: status ok,
/// not_converged (the last iterate's figures, still recorded) or failed (with the error; the
/// run itself stays ok, its MSCKF figures are valid); the final errors and σ of T_IC as the
/// MSCKF's are recorded, with `covariance:` computed or rank_deficient (then no σ); the
/// solve's iterations and times.
BatchRecord RunBatchEstimator(const estimation::BatchOptions& options,
                              const sensor::Dataset& dataset,
                              const estimation::InitialState& initial,
                              const std::vector<estimation::EstimateSample>& msckf) {
  BatchRecord record;
  try {
    estimation::BatchSummary summary;
    const std::vector<estimation::EstimateSample> estimates =
        estimation::RunBatch(dataset, options, initial, &summary, &msckf);
    const estimation::Evaluation evaluation = estimation::EvaluateEstimates(estimates, dataset);
    record.status = summary.converged ? "ok" : "not_converged";
    record.covariance = summary.covariance;
    record.final =
        FinalExtrinsics::Of(evaluation.summary, estimates.back(), options.CalibratesTimeOffset());
    record.iterations = summary.iterations;
    record.solve_s = summary.solve_time;
    record.covariance_s = summary.covariance_time;
    record.report = summary.BriefReport();
  } catch (const Error& e) {
    record = BatchRecord{};
    record.status = "failed";
    record.error = e.what();
  }
  return record;
}

/// Throws Error naming the first of a trajectory's metrics that is not finite, with
/// `why` (TrajectoryMetrics's first error), so that no run is recorded ok with a NaN metric.
void CheckMetricsFinite(const std::vector<double>& metrics, const std::string& why) {
  for (size_t i = 0; i < metrics.size(); ++i) {
    if (std::isfinite(metrics[i])) continue;
    throw Error("metrics." + TrajectoryMetricNames()[i] + " = " + ToString(metrics[i]) +
                ": the trajectory's observability metrics must be finite" +
                (why.empty() ? std::string() : " (" + why + ")"));
  }
}

/// Flies, estimates and evaluates one run; writes its CSV, then its status.
void RunOne(const ExperimentOptions& options, const std::string& dir, const RunSpec& run,
            const FlatTrajectory<double>& trajectory, const std::vector<double>& metrics,
            const std::string& metrics_error, const std::string& method_config,
            const std::string& digest) {
  const auto start = std::chrono::steady_clock::now();
  CheckMetricsFinite(metrics, metrics_error);
  const MethodSpec& method = options.methods[static_cast<size_t>(run.method)];
  const std::string stem = Join(dir, RunStem(options, run));
  RunStatus status;
  status.trial = run.trial;
  status.method = method.name;
  status.landmarks = run.landmarks;
  status.study = digest;
  sim::SimulationOptions sim_options = options.simulation;
  sim_options.seed = options.SensorSeed(run.trial, run.landmarks);
  sim_options.camera.landmarks_per_frame = run.landmarks;
  sim_options.initial_extrinsics = options.InitialExtrinsics(run.trial);
  status.sensor_seed = sim_options.seed;
  status.initial_extrinsics = *sim_options.initial_extrinsics;

  const sim::SimulationResult flight = sim::Simulate(trajectory, sim_options);
  status.camera_effects = flight.camera_effects;
  estimation::MsckfSummary estimator_summary;
  const estimation::InitialState initial = estimation::InitialStateFromGroundTruth(flight.dataset);
  const std::vector<estimation::EstimateSample> estimates =
      estimation::RunMsckf(flight.dataset, options.estimator, initial, &estimator_summary);
  const estimation::Evaluation evaluation =
      estimation::EvaluateEstimates(estimates, flight.dataset);
  if (evaluation.samples.empty()) throw Error("the estimator produced no estimates");
  if (options.RunsBatch()) {
    status.batch = RunBatchEstimator(options.batch, flight.dataset, initial, estimates);
  }

  // The landmark model's prediction for this flight (at its landmark count), beside the
  // filter's own final σ and the error reached (docs/observability.md, "Predicted accuracy"):
  // with t_d where the MSCKF calibrates it.
  PredictedSigma& predicted = status.predicted_sigma.emplace();
  try {
    // The flown sensors (not a method's own planning rig) with the trial's nominal extrinsics.
    sensor::Calibration flown = options.simulation.calibration;
    flown.T_IC_initial = options.InitialExtrinsics(run.trial);
    predicted = PredictedExtrinsicStdDevs(
        options.observability, trajectory, flown, options.estimator.prior, run.landmarks,
        sim_options.camera.min_depth, sim_options.camera.max_depth,
        options.estimator.CalibratesTimeOffset());
  } catch (const Error& e) {
    predicted.error = e.what();
  }

  std::string csv = "t,err_px,err_py,err_pz,sigma_px,sigma_py,sigma_pz,err_q_deg,sigma_q_deg\n";
  std::vector<Eigen::Vector3d> errors;
  for (size_t k = 0; k < evaluation.samples.size(); ++k) {
    const estimation::ErrorSample& e = evaluation.samples[k];
    const auto& P = estimates[k].covariance;
    const Eigen::Vector3d sigma_p = P.block<3, 3>(15, 15).diagonal().cwiseMax(0.0).cwiseSqrt();
    const double sigma_q = std::sqrt(std::max(0.0, P.block<3, 3>(18, 18).trace() / 3.0));
    if (!e.p_IC_error.allFinite() || !sigma_p.allFinite()) {
      throw Error("non-finite extrinsic estimate at t = " + ToString(e.t));
    }
    errors.push_back(e.p_IC_error);
    AppendShortestRow(
        &csv, {e.t, e.p_IC_error.x(), e.p_IC_error.y(), e.p_IC_error.z(), sigma_p.x(), sigma_p.y(),
               sigma_p.z(), e.q_IC_error * kRadToDeg, sigma_q * kRadToDeg});
  }
  WriteFileAtomically(stem + ".csv", csv);

  const estimation::EvaluationSummary& s = evaluation.summary;
  status.status = "ok";
  status.csv_digest = StudyDigest(csv);  // the CSV beside it is this run's (CheckStudyCsv)
  status.acceleration_cost = KnotAccelerationCost(trajectory);
  status.sse_p_IC = SumSquaredError(errors);
  status.final = FinalExtrinsics::Of(s, estimates.back(), options.estimator.CalibratesTimeOffset());
  status.rms_position_error = Finite(s.rms_position_error);
  status.mean_nees_pose = Finite(s.mean_nees_pose);
  status.mean_nees_extrinsics = Finite(s.mean_nees_extrinsics);
  status.mean_nees_t_d = Finite(s.mean_nees_t_d);
  status.metrics = MetricValues::FromVector(metrics);
  status.tracking_rms = Finite(flight.tracking.rms_position_error);
  status.saturated_steps = flight.tracking.saturated_steps;
  status.estimator = estimator_summary.BriefReport();
  status.runtime_s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  WriteFileAtomically(stem + ".yaml", RunStatusText(status, method_config));
}

void WriteFailure(const ExperimentOptions& options, const std::string& dir, const RunSpec& run,
                  const std::string& error, const std::string& digest) {
  RunStatus status;
  status.trial = run.trial;
  status.method = options.methods[static_cast<size_t>(run.method)].name;
  status.landmarks = run.landmarks;
  status.study = digest;
  status.status = "failed";
  status.error = error;
  WriteFileAtomically(Join(dir, RunStem(options, run)) + ".yaml", RunStatusText(status));
}

}  // namespace

const std::vector<std::string>& ReportFileNames() {
  static const std::vector<std::string> names{"report.md", "methods.csv", "summary.csv",
                                              "table.md"};
  return names;
}

void CheckExperimentDirectory(const std::string& directory) {
  static const std::vector<std::string> own{
      "experiment.run.yaml", "report.md",     "methods.csv", "summary.csv",  "table.md",
      "statistics.csv",      "statistics.md", "figures",     "trajectories", "runs"};
  std::error_code ec;
  if (!fs::is_directory(directory, ec)) return;
  for (const fs::directory_entry& entry : fs::directory_iterator(directory, ec)) {
    const std::string name = entry.path().filename().string();
    const bool ours = std::any_of(own.begin(), own.end(), [&](const std::string& o) {
      return name == o || name.rfind(o + ".", 0) == 0;  // the file, or its temporary or journal
    });
    if (!ours) {
      throw Error("directory '" + directory + "' holds '" + name +
                  "', which an experiment does not write: it is not an experiment directory "
                  "(write the study to a new directory)");
    }
  }
}

std::string StudyDigest(const std::string& resolved_text) {
  // FNV-1a, mixed (DeriveSeed): a name for the study, not a security hash.
  char hex[17];
  std::snprintf(hex, sizeof(hex), "%016llx",
                static_cast<unsigned long long>(DeriveSeed(0, resolved_text)));
  return hex;
}

void CheckStudyFile(const std::string& path, const YAML::Node& file, const std::string& digest,
                    bool record_matched) {
  // A run's status records `study:`, a trajectory `metadata: {study:}` (no node is
  // assigned to: yaml-cpp's assignment writes through to the node assigned to).
  const YAML::Node digest_node = [&] {
    if (!file.IsMap()) return YAML::Node();
    if (file["study"]) return file["study"];
    const YAML::Node metadata = file["metadata"];
    return metadata && metadata.IsMap() ? metadata["study"] : YAML::Node();
  }();
  if (digest_node && digest_node.IsScalar()) {
    if (digest_node.Scalar() == digest) return;
    throw Error(path + ": made by a different study (study digest " + digest_node.Scalar() +
                ", this configuration's " + digest +
                "); resume it with its own configuration or use another directory");
  }
  if (record_matched) return;
  throw Error(path +
              ": records no study digest and the directory's experiment.run.yaml is missing or "
              "damaged, so which study made it cannot be told; use another directory");
}

void CheckStudyCsv(const std::string& path, const YAML::Node& file) {
  if (!file.IsMap()) return;
  const YAML::Node digest = [&] {  // (never assigned to: yaml-cpp writes through)
    if (file["csv_digest"]) return file["csv_digest"];
    const YAML::Node metadata = file["metadata"];
    return metadata && metadata.IsMap() ? metadata["samples_digest"] : YAML::Node();
  }();
  if (!digest || !digest.IsScalar()) return;  // written before issue 28
  const std::string csv = path.substr(0, path.size() - 5) + ".csv";
  std::string text;
  try {
    text = ReadFile(csv, static_cast<std::uintmax_t>(limits::kMaxEstimatesFileBytes));
  } catch (const Error& e) {
    throw Error(csv + ": the CSV of " + path + " cannot be read (" + e.what() + ")");
  }
  if (StudyDigest(text) != digest.Scalar()) {
    throw Error(csv + ": not the CSV its " + path + " records (digest " + StudyDigest(text) +
                ", recorded " + digest.Scalar() + "): another run's or another study's");
  }
}

RecordedStudy ReadRecordedStudy(const std::string& record_path, const std::string& resolved_text) {
  if (!fs::exists(record_path)) return RecordedStudy::kNone;
  YAML::Node record;
  try {
    record = yaml::ParseFile(record_path, limits::kMaxRunRecordBytes);
  } catch (const Error&) {
    return RecordedStudy::kNone;
  }
  if (!record.IsMap() || !record["config"]) return RecordedStudy::kNone;
  return yaml::Emit(record["config"]) == resolved_text ? RecordedStudy::kThis
                                                       : RecordedStudy::kOther;
}

ExperimentSummary RunExperiment(const ExperimentOptions& options, const std::string& dir,
                                const Shard& shard, const std::string& command_line,
                                const ProgressCallback& progress) {
  options.Validate();
  // One process per directory: a second one (another study, or the same twice) is refused
  // before it reads or writes anything.
  const DirectoryLock lock(dir);
  const YAML::Node resolved_config = ResolvedConfiguration(options);
  const std::string record = Join(dir, "experiment");
  const std::string resolved_text = yaml::Emit(resolved_config);
  const std::string digest = StudyDigest(resolved_text);
  // A missing or damaged record proves nothing: then every file is checked against the
  // study by its own digest below. A readable record of another study is refused at once.
  const RecordedStudy recorded = ReadRecordedStudy(RunRecordPath(record), resolved_text);
  if (recorded == RecordedStudy::kOther) {
    throw Error(dir + " holds a different experiment (" + RunRecordPath(record) +
                "); resume it with its own configuration or use another directory");
  }
  const bool record_matched = recorded == RecordedStudy::kThis;
  // This study's directory, held: finish an interrupted report write, then remove what killed
  // writes left half-done (their runs have no status file, so they run again), before the
  // files are checked, so that the checks see what the report will read.
  CheckExperimentDirectory(dir);
  RecoverDirectory(lock, dir, {ReportFileNames()}, {"trajectories", "runs"});
  // Every run and trajectory already in the directory must be this study's, whatever the
  // record says (it may be missing or damaged): the report would include them.
  std::map<std::string, bool> finished;  // run stem -> ok
  for (const RunSpec& run : RunList(options)) {
    const std::string stem = RunStem(options, run);
    const std::string path = Join(dir, stem) + ".yaml";
    const YAML::Node status = ReadStatus(path);
    if (!status) continue;
    CheckStudyFile(path, status, digest, record_matched);
    finished[stem] = IsFinished(status, path);
  }
  for (int trial = 0; trial < options.trials; ++trial) {
    for (size_t m = 0; m < options.methods.size(); ++m) {
      const std::string path = Join(dir, TrajectoryPath(options, trial, static_cast<int>(m)));
      if (!fs::exists(path)) continue;
      const YAML::Node file = yaml::ParseFile(path, limits::kMaxTrajectoryFileBytes);
      CheckStudyFile(path, file, digest, record_matched);
      try {
        CheckStudyCsv(path, file);
      } catch (const Error&) {
        // The samples are derived from the trajectory: write them again.
        WriteFileAtomically(
            path.substr(0, path.size() - 5) + ".csv",
            SamplesToCsv(SampleTrajectory(ReadTrajectoryFile(path), options.sample_rate)));
      }
    }
  }

  WriteRunRecord(record, command_line, resolved_config);
  const auto start = std::chrono::steady_clock::now();
  ExperimentSummary summary;
  const std::vector<RunSpec> runs = ShardRuns(options, shard);
  summary.runs = static_cast<int>(runs.size());

  // Group the runs still to do by (trial, method): one trajectory each.
  std::map<std::pair<int, int>, std::vector<RunSpec>> groups;
  for (const RunSpec& run : runs) {
    const auto it = finished.find(RunStem(options, run));
    if (it != finished.end() && it->second) {
      ++summary.skipped;
      continue;
    }
    groups[{run.trial, run.method}].push_back(run);
  }
  std::vector<std::vector<RunSpec>> work;
  int total = 0;
  for (auto& [key, group] : groups) {
    total += static_cast<int>(group.size()) + 1;
    work.push_back(std::move(group));
  }

  // Each method's resolved configuration, as YAML text made here, before the workers start.
  std::vector<std::string> method_configs;
  for (size_t m = 0; m < options.methods.size(); ++m) {
    YAML::Node config;
    if (resolved_config && resolved_config.IsMap()) {
      if (resolved_config["methods"]) config["method"] = YAML::Clone(resolved_config["methods"][m]);
      for (const char* key : {"simulation", "estimator", "batch"}) {
        if (resolved_config[key]) config[key] = YAML::Clone(resolved_config[key]);
      }
    }
    method_configs.push_back(yaml::Emit(config));
  }

  std::mutex progress_mutex;
  std::vector<std::pair<RunSpec, std::string>> failures;
  std::atomic<int> failed{0}, plans{0};
  int done = 0;
  const auto tick = [&] {
    const std::lock_guard<std::mutex> lock(progress_mutex);
    ++done;
    if (progress) progress(done, total);
  };
  const int cores = tbb::info::default_concurrency();
  const int jobs = options.jobs > 0 ? std::min(options.jobs, limits::kJobsPerCore * cores) : cores;
  // One job: nothing runs beside a plan, which is then made in this process.
  const bool plan_in_workers = jobs > 1;
  // A group whose method matches another's cost needs that trajectory: such groups run
  // after all others.
  const auto run_groups = [&](const std::vector<const std::vector<RunSpec>*>& groups_to_run) {
    tbb::parallel_for(
        tbb::blocked_range<size_t>(0, groups_to_run.size(), 1),
        [&](const tbb::blocked_range<size_t>& range) {
          for (size_t g = range.begin(); g != range.end(); ++g) {
            const std::vector<RunSpec>& group = *groups_to_run[g];
            const int trial = group.front().trial, method = group.front().method;
            std::optional<FlatTrajectory<double>> trajectory;
            std::vector<double> metrics;
            std::string plan_error, metrics_error;
            try {
              bool planned = false;
              trajectory =
                  TrialTrajectory(options, dir, trial, method, plan_in_workers, digest, &planned);
              if (planned) ++plans;
              metrics = TrajectoryMetrics(options.observability, *trajectory,
                                          options.PlannerRig(method, trial),
                                          options.estimator.prior, &metrics_error);
            } catch (const std::exception& e) {
              plan_error = std::string("trajectory: ") + e.what();
            }
            tick();
            for (const RunSpec& run : group) {
              try {
                if (!trajectory) throw Error(plan_error);
                RunOne(options, dir, run, *trajectory, metrics, metrics_error,
                       method_configs[static_cast<size_t>(run.method)], digest);
              } catch (const std::exception& e) {
                ++failed;
                WriteFailure(options, dir, run, e.what(), digest);
                const std::lock_guard<std::mutex> lock(progress_mutex);
                failures.emplace_back(run, e.what());
              }
              tick();
            }
          }
        },
        tbb::simple_partitioner());
  };
  std::vector<const std::vector<RunSpec>*> independent, dependent;
  for (const std::vector<RunSpec>& group : work) {
    (options.Dependency(group.front().method) >= 0 ? dependent : independent).push_back(&group);
  }
  tbb::task_arena arena(jobs);
  arena.execute([&] {
    run_groups(independent);
    run_groups(dependent);
  });
  summary.failed = failed;
  std::sort(failures.begin(), failures.end(), [](const auto& a, const auto& b) {
    return std::tie(a.first.trial, a.first.method, a.first.landmarks) <
           std::tie(b.first.trial, b.first.method, b.first.landmarks);
  });
  for (const auto& [run, error] : failures) {
    summary.failures.push_back(Join(dir, RunStem(options, run)) + ".yaml: " + error);
  }
  summary.plans = plans;
  WriteReport(options, dir);
  summary.wall_time =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return summary;
}

std::vector<RunStatus> CollectRuns(const ExperimentOptions& options, const std::string& dir,
                                   int* missing) {
  std::vector<RunStatus> rows;
  int absent = 0;
  for (const RunSpec& run : RunList(options)) {
    const std::string path = Join(dir, RunStem(options, run)) + ".yaml";
    if (!fs::exists(path)) {
      ++absent;
      continue;
    }
    // The report never refuses the directory's own files: a run whose status does not read,
    // or is recorded ok without figures that read and are finite (`metrics: .nan`, written
    // before issue 28), is listed as failed.
    RunStatus row;
    try {
      row = ReadRunStatus(path);
      row.CheckFigures(path);
    } catch (const Error& e) {
      row = RunStatus{};
      row.error = e.what();
    }
    row.trial = run.trial;
    row.method = options.methods[static_cast<size_t>(run.method)].name;
    row.landmarks = run.landmarks;
    rows.push_back(row);
  }
  if (missing != nullptr) *missing = absent;
  return rows;
}

const std::vector<std::string>& SummaryCsvColumns() {
  static const std::vector<std::string> columns = ColumnNames<RunStatus>();
  return columns;
}

const std::vector<std::string>& MethodsCsvColumns() {
  static const std::vector<std::string> columns = ColumnNames<MethodRow>();
  return columns;
}

}  // namespace oat::experiment
