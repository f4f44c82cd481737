#pragma once

/// The paper's experiment as data (docs/math.md §11; the paper's §VI): trials × methods ×
/// landmark levels. Per trial, a random feasible trajectory and a perturbed extrinsic guess;
/// every planner starts from that trajectory and plans, for the simulated sensor rig, with
/// that guess as its nominal extrinsics; every method is flown at every landmark level with the
/// same sensor seed within a trial and level. The run list and its shards are deterministic, so a
/// study can be split over machines and merged.
///
///     ExperimentOptions options;         // the paper's protocol, built in
///     options.trials = 2;
///     for (const RunSpec& run : RunList(options)) ...

#include <yaml-cpp/yaml.h>

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "oat/estimation/batch_estimator.h"
#include "oat/estimation/msckf.h"
#include "oat/planning/planner.h"
#include "oat/sim/simulator.h"
#include "oat/trajectory/random_trajectory.h"

namespace oat::experiment {

/// The estimators a study runs on every flight: the MSCKF always (the study's figures are
/// its), the batch estimator too when listed (docs/experiment.md, "Two estimators").
enum class StudyEstimator { kMsckf, kBatch };

}  // namespace oat::experiment

template <>
struct oat::EnumNames<oat::experiment::StudyEstimator> {
  static constexpr std::array<std::pair<experiment::StudyEstimator, std::string_view>, 2> kValues{
      {{experiment::StudyEstimator::kMsckf, "msckf"},
       {experiment::StudyEstimator::kBatch, "batch"}}};
};

namespace oat::experiment {

/// A random trajectory drawn at a matched acceleration cost (the study's `random_matched`
/// control; SampleCostMatchedTrajectory): J* is the knot acceleration cost of `method`'s
/// trajectory on the same trial, or `factor` × the trial's random trajectory's.
struct CostMatch {
  std::string method;   ///< a planned method's name, or empty
  double factor = 0.0;  ///< > 0 when `method` is empty
  CostMatchedOptions sampler;

  /// method, factor and the sampler's tolerance, burn_in, max_approach_steps, in one map.
  template <typename Archive>
  void Serialize(Archive* a) {
    a->Visit("method", &method);
    a->Visit("factor", &factor);
    sampler.Serialize(a);
  }
};

/// A method's `planner:` (MethodSpec::Serialize): `none`, to fly a random trajectory, or a
/// planner's map, read over the planner's defaults and validated.
struct MethodPlanner {
  bool* plan;
  PlannerOptions* planner;
  void ReadOwnYaml(const YAML::Node& node, const std::string& where);
  std::optional<YAML::Node> WriteOwnYaml() const;
};

/// A planner's `observability:` (MethodSpec::Serialize), read over the value it holds (the
/// file's top-level section, when ReadExperimentOptions reads a method) and validated; a
/// method that does not plan has none.
struct MethodObservability {
  const bool* plan;
  ObservabilityOptions* options;
  void ReadOwnYaml(const YAML::Node& node, const std::string& where);
  std::optional<YAML::Node> WriteOwnYaml() const;
};

/// One compared method: the trial's random trajectory itself, a planner run from it, or a
/// random trajectory at a matched cost.
struct MethodSpec {
  std::string name;    ///< file-safe id: [a-z0-9_]+, unique
  std::string label;   ///< for tables and figures
  bool paper = false;  ///< one of the paper's four (random, MMA, deterministic, stochastic)
  bool plan = true;    ///< false: fly the random trajectory unchanged
  PlannerOptions planner;
  /// The rig this planner plans for, when it is not the simulated one (for example, to
  /// plan for a mis-specified IMU). Its nominal extrinsics are replaced by the trial's
  /// initial guess, as the simulated rig's are (ExperimentOptions::PlannerRig).
  std::optional<sensor::Calibration> rig;
  /// > 0: the planner's accel_budget is this factor × the knot acceleration cost of the
  /// trial's random trajectory (the start of every plan), so that a sweep of budgets runs
  /// from random's own cost upwards on every trial.
  double budget_factor = 0.0;
  /// For plan = false: fly a cost-matched random trajectory instead of the trial's.
  std::optional<CostMatch> match;
  /// The landmark levels this method flies at, a subset of the study's (empty: all).
  std::vector<int> landmark_levels;

  /// One field list for an experiment file's `methods:` entry and the study's resolved
  /// configuration (experiment_file.h reads and writes it, Validate checks it); methods.csv
  /// is MethodRow's (records.h).
  template <typename Archive>
  void Serialize(Archive* a) {
    a->Visit("name", &name);
    a->Visit("label", &label);
    a->Visit("paper", &paper);
    a->Visit("landmarks", &landmark_levels);
    MethodPlanner method_planner{&plan, &planner};
    a->Visit("planner", &method_planner);
    MethodObservability observability{&plan, &planner.observability};
    a->Visit("observability", &observability);
    a->Visit("rig", &rig);
    a->Visit("budget_factor", &budget_factor);
    a->Visit("match", &match);
  }
};

/// The paper's four methods plus the deterministic and stochastic planners on the marginal
/// (Schur-complement) information of p_IC, which OAT adds (docs/experiment.md says why).
std::vector<MethodSpec> DefaultMethods();

struct ExperimentOptions {
  int trials = 6;                                ///< the paper's six
  std::uint64_t seed = 0;                        ///< every stream of the study derives from it
  std::vector<int> landmark_levels{4, 40, 400};  ///< low, medium, high quality
  std::vector<MethodSpec> methods = DefaultMethods();
  /// The random trajectory of each trial; its seed is replaced by TrajectorySeed(trial).
  RandomTrajectoryOptions random_trajectory;
  /// Vehicle and sensors; seed, landmarks and the initial extrinsics are set per run.
  sim::SimulationOptions simulation;
  estimation::MsckfOptions estimator;
  /// experiment.estimators: [msckf] or [msckf, batch].
  std::vector<StudyEstimator> estimators{StudyEstimator::kMsckf};
  /// The batch estimator's options (`batch:`), with the fields it shares with the MSCKF
  /// (calibrate_extrinsics, pixel_noise_scale, prior, propagation) defaulting to
  /// `estimator:`'s (estimation::SharedBatchOptions, oat/estimation/estimator.h).
  estimation::BatchOptions batch;
  /// The file's top-level `observability:`, the defaults of every planner, and the options
  /// with which every trajectory's metrics are recorded (TrajectoryMetrics).
  ObservabilityOptions observability;
  double sample_rate = 50.0;  ///< [Hz] of the sampled trajectory files the figures read
  int jobs = 0;               ///< worker threads; 0: one per core

  /// Every field but `methods`, whose defaults come from the file's top-level
  /// `observability:` and `simulation:` (oat/experiment/experiment_file.h reads them;
  /// ResolvedConfiguration writes them).
  template <typename Archive>
  void Serialize(Archive* a) {
    a->Group("experiment", [this](auto* g) {
      g->Visit("trials", &trials);
      g->Visit("seed", &seed);
      g->Visit("landmarks", &landmark_levels);
      g->Visit("jobs", &jobs);
      g->Visit("sample_rate", &sample_rate);
      g->Visit("estimators", &estimators);
    });
    a->Visit("random_trajectory", &random_trajectory);
    a->Visit("simulation", &simulation);
    a->Visit("estimator", &estimator);
    a->Visit("batch", &batch);
  }
  /// Whether `batch` is in `estimators`.
  bool RunsBatch() const;
  /// Throws Error naming the first invalid field.
  void Validate() const;

  std::uint64_t TrajectorySeed(int trial) const;
  std::uint64_t ExtrinsicsSeed(int trial) const;
  /// The same for every method within a trial and landmark level.
  std::uint64_t SensorSeed(int trial, int landmarks) const;
  /// The cost-matched sampler's chain of `method` in `trial`.
  std::uint64_t MatchSeed(int trial, int method) const;
  /// The index of the method whose trajectory `method` needs first (its CostMatch::method),
  /// or −1.
  int Dependency(int method) const;
  /// T_IC_true perturbed by the prior σ: the planners' nominal and the estimator's start.
  sensor::RigidTransform InitialExtrinsics(int trial) const;
  /// The rig method `method` plans for in `trial`: the simulated sensors' rig (or the
  /// method's own, MethodSpec::rig) with the trial's initial guess as its nominal T_IC.
  /// The planners' IMU-state prior is the estimator's (estimator.prior).
  sensor::Calibration PlannerRig(int method, int trial) const;
};

struct RunSpec {
  int trial = 0;
  int method = 0;  ///< index into ExperimentOptions::methods
  int landmarks = 0;
};

/// Every run, ordered by trial, method, landmark level (each method at its own levels).
std::vector<RunSpec> RunList(const ExperimentOptions& options);

/// A shard "I/N" (1 ≤ I ≤ N): the runs of the (trial, method) pairs p with p mod N = I − 1,
/// numbering pairs in run-list order; a cost-matched method counts as the pair of the
/// method it matches, so that it finds that trajectory in its own shard. Whole pairs go to
/// one shard, so every trajectory is planned exactly once across the shards.
struct Shard {
  int index = 1;
  int count = 1;
  static Shard Parse(const std::string& text, const std::string& field);
  std::string ToString() const { return std::to_string(index) + "/" + std::to_string(count); }
};
std::vector<RunSpec> ShardRuns(const ExperimentOptions& options, const Shard& shard);

/// File names inside an experiment directory.
std::string TrajectoryPath(const ExperimentOptions& options, int trial, int method);  // .yaml
std::string RunStem(const ExperimentOptions& options, const RunSpec& run);  // runs/trial_T/M_lmN

}  // namespace oat::experiment
