#include "oat/experiment/protocol.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <set>
#include <string_view>

#include "oat/common/error.h"
#include "oat/common/limits.h"
#include "oat/common/random.h"
#include "oat/common/yaml_archive.h"
#include "oat/objective/observability_section.h"

namespace oat::experiment {
namespace {

/// `text` with control characters written as C escapes (\n, \t, \x01), for a message.
std::string Escaped(const std::string& text) {
  std::string out;
  for (const char c : text) {
    const auto byte = static_cast<unsigned char>(c);
    if (c == '\n') {
      out += "\\n";
    } else if (c == '\t') {
      out += "\\t";
    } else if (byte < 0x20 || byte == 0x7f) {
      char hex[8];
      std::snprintf(hex, sizeof hex, "\\x%02x", byte);
      out += hex;
    } else {
      out += c;
    }
  }
  return out;
}

/// Throws Error naming `field` unless `label` can stand in methods.csv, the report's tables
/// and the figures' legends: not empty, and none of the characters that split a CSV row or a
/// Markdown table cell, end a line, or start matplotlib's mathtext.
void CheckLabel(const std::string& field, const std::string& label) {
  if (label.empty()) throw Error(field + " = '': must not be empty");
  for (const char c : label) {
    const auto byte = static_cast<unsigned char>(c);
    if (byte < 0x20 || byte == 0x7f ||
        std::string_view(",|\"$\\").find(c) != std::string_view::npos) {
      throw Error(field + " = '" + Escaped(label) +
                  "': must not hold a control character (newline, tab ...) or any of , | \" $ "
                  "\\ (they break methods.csv, the report's tables or the figures)");
    }
  }
}

/// Throws Error naming `field` unless the observability window `window` [s] fits the study's
/// flight of `flight` s (at least one window, at most limits::kMaxWindows of them) and, for
/// the stochastic metrics every run records, spans a whole number of periods of the rig's
/// IMU at `imu_rate` [Hz].
void CheckStudyWindow(const std::string& field, double window, double flight, double imu_rate) {
  if (!(window <= flight)) {
    ThrowFieldError(field, window,
                    "longer than the study's flight of " + ToString(flight) +
                        " s (random_trajectory: num_control_points, order, knot_spacing): the "
                        "metrics need at least one window");
  }
  limits::CheckWorkSize(field, ToString(window), flight / window,
                        "windows over the study's " + ToString(flight) + " s flight",
                        limits::kMaxWindows);
  const double steps = window * imu_rate;
  if (std::abs(steps - std::round(steps)) > 1e-6 || std::round(steps) < 1) {
    ThrowFieldError(field, window,
                    "must span a whole number of IMU periods (window x imu.rate = " +
                        ToString(steps) + " at imu.rate = " + ToString(imu_rate) +
                        " Hz): the stochastic metrics every run records need it");
  }
}

}  // namespace

void MethodPlanner::ReadOwnYaml(const YAML::Node& node, const std::string& where) {
  if (node.IsScalar() && node.Scalar() == "none") {
    *plan = false;
    return;
  }
  *plan = true;
  *planner = ReadValidated(node, where, *planner);
}

std::optional<YAML::Node> MethodPlanner::WriteOwnYaml() const {
  return *plan ? WriteYaml(*planner) : YAML::Node("none");
}

void MethodObservability::ReadOwnYaml(const YAML::Node& node, const std::string& where) {
  if (!*plan) {
    throw Error(where +
                ": only a planner has observability options (this method's planner "
                "is none)");
  }
  *options = ReadObservabilityOptions(node, where, *options);
}

std::optional<YAML::Node> MethodObservability::WriteOwnYaml() const {
  if (!*plan) return std::nullopt;
  return WriteYaml(*options);
}

std::vector<MethodSpec> DefaultMethods() {
  std::vector<MethodSpec> methods;
  const auto method = [&](const char* name, const char* label, bool plan, PlannerMethod planner) {
    MethodSpec m;
    m.name = name;
    m.label = label;
    m.paper = true;
    m.plan = plan;
    m.planner.method = planner;
    methods.push_back(m);
    return m;
  };
  method("random", "Random", false, PlannerMethod::kDeterministic);
  method("mma", "Min. Max. Accel.", true, PlannerMethod::kMinimumAcceleration);
  const MethodSpec deterministic =
      method("deterministic", "Deterministic", true, PlannerMethod::kDeterministic);
  const MethodSpec stochastic =
      method("stochastic", "Stochastic", true, PlannerMethod::kStochastic);
  // OAT's two beside the paper's: the same planners on the marginal information of p_IC.
  for (const MethodSpec& paper : {deterministic, stochastic}) {
    MethodSpec marginal = paper;
    marginal.name = paper.name + "_marginal";
    marginal.label = paper.label + " (marginal p_IC)";
    marginal.paper = false;
    marginal.planner.observability.metric.marginal = true;
    methods.push_back(marginal);
  }
  return methods;
}

bool ExperimentOptions::RunsBatch() const {
  return std::find(estimators.begin(), estimators.end(), StudyEstimator::kBatch) !=
         estimators.end();
}

void ExperimentOptions::Validate() const {
  if (trials < 1) ThrowFieldError("experiment.trials", trials, "must be >= 1");
  if (simulation.calibration.mode != sensor::SensorMode::kStereo) {
    // Refused before anything flies: every run is estimated by the MSCKF (and the batch).
    throw Error(
        "rig.sensor (simulation.sensor) = " + sensor::SensorModeName(simulation.calibration.mode) +
        ": a study flies the stereo camera, which its estimators read; pose-sensor "
        "flights are for oat simulate --sensor pose and oat estimate");
  }
  if (landmark_levels.empty()) throw Error("experiment.landmarks: must list at least one level");
  std::set<int> levels;
  for (const int n : landmark_levels) {
    if (n < 1) ThrowFieldError("experiment.landmarks", n, "every level must be >= 1");
    if (!levels.insert(n).second) ThrowFieldError("experiment.landmarks", n, "listed twice");
  }
  if (methods.empty()) throw Error("methods: must list at least one method");
  std::set<std::string> names;
  for (size_t i = 0; i < methods.size(); ++i) {
    const MethodSpec& m = methods[i];
    const std::string field = "methods[" + std::to_string(i) + "]";
    if (m.name.empty() || !std::all_of(m.name.begin(), m.name.end(), [](char c) {
          return (c >= 'a' && c <= 'z') || (c >= '0' && c <= '9') || c == '_';
        })) {
      throw Error(field + ".name = '" + m.name + "': use lower-case letters, digits and _");
    }
    if (!names.insert(m.name).second) throw Error(field + ".name = '" + m.name + "': listed twice");
    CheckLabel(field + ".label", m.label);
    const auto nested = [&](const char* what, const auto& options) {
      try {
        options.Validate();
      } catch (const Error& e) {
        throw Error(field + "." + what + "." + e.what());
      }
    };
    if (m.plan) nested("planner", m.planner);
    if (!(m.budget_factor == 0.0 || (m.budget_factor >= 1e-6 && m.budget_factor <= 1e6))) {
      ThrowFieldError(field + ".budget_factor", m.budget_factor,
                      "must be 0 (no budget) or in [1e-6, 1e6]");
    }
    if (m.budget_factor > 0.0) {
      if (!m.plan || m.planner.method == PlannerMethod::kMinimumAcceleration) {
        ThrowFieldError(field + ".budget_factor", m.budget_factor,
                        "a budget needs an observability planner (deterministic or stochastic)");
      }
      if (m.planner.accel_budget > 0.0) {
        throw Error(field + ": give budget_factor or planner.accel_budget, not both");
      }
    }
    for (const int level : m.landmark_levels) {
      if (levels.count(level) == 0) {
        ThrowFieldError(field + ".landmarks", level, "must be one of experiment.landmarks");
      }
    }
    if (std::set<int>(m.landmark_levels.begin(), m.landmark_levels.end()).size() !=
        m.landmark_levels.size()) {
      throw Error(field + ".landmarks: a level is listed twice");
    }
    if (m.match) {
      if (m.plan) throw Error(field + ".match: only a random method (planner: none) is matched");
      const CostMatch& c = *m.match;
      if (!(c.factor == 0.0 || (c.factor >= 1e-6 && c.factor <= 1e6))) {
        ThrowFieldError(field + ".match.factor", c.factor, "must be in [1e-6, 1e6] (or absent)");
      }
      if (!c.method.empty() == (c.factor > 0.0)) {
        throw Error(field + ".match: give exactly one of method (a planner's name) and factor > 0");
      }
      if (!c.method.empty()) {
        const int target = Dependency(static_cast<int>(i));
        if (target < 0 || !methods[static_cast<size_t>(target)].plan) {
          throw Error(field + ".match.method = '" + c.method +
                      "': must name a planned method of this study");
        }
      }
      CostMatchedOptions sampler = c.sampler;
      sampler.target_cost = 1.0;  // set per trial
      nested("match", sampler);
    }
    if (m.rig) {
      if (!m.plan) throw Error(field + ".rig: only a planner plans for a rig");
      nested("rig", *m.rig);
    }
  }
  try {
    random_trajectory.Validate();
  } catch (const Error& e) {
    throw Error(std::string("random_trajectory.") + e.what());
  }
  simulation.Validate();
  // Every trajectory of the study has the random trajectory's layout (a plan keeps it).
  const double flight = (random_trajectory.num_control_points - random_trajectory.order + 1) *
                        random_trajectory.knot_spacing;
  for (size_t i = 0; i < methods.size(); ++i) {
    const MethodSpec& m = methods[i];
    const double imu_rate = (m.rig ? *m.rig : simulation.calibration).imu_rate;
    CheckStudyWindow("observability.window", observability.window, flight, imu_rate);
    if (m.plan) {
      CheckStudyWindow("methods[" + std::to_string(i) + "].planner.observability.window",
                       m.planner.observability.window, flight, imu_rate);
    }
  }
  estimator.Validate();
  if (estimators.empty() || estimators.front() != StudyEstimator::kMsckf ||
      (estimators.size() > 1 && estimators[1] != StudyEstimator::kBatch) || estimators.size() > 2) {
    throw Error(
        "experiment.estimators: must be [msckf] or [msckf, batch] (the study's figures are the "
        "MSCKF's; the batch estimator runs beside it)");
  }
  try {
    batch.Validate();
  } catch (const Error& e) {
    throw Error(std::string("batch.") + e.what());
  }
  if (RunsBatch() && !batch.covariance) {
    throw Error(
        "batch.covariance = false: a study evaluates the batch estimates, which needs their "
        "covariance (NEES, final σ); leave it on");
  }
  CheckPositive("experiment.sample_rate", sample_rate);
  // Every run samples its trajectory at sample_rate: bounded here, before any run allocates
  // them (SampleTrajectory's own bound would stop only the first run, after its flight).
  const double study_flight = (random_trajectory.num_control_points - random_trajectory.order + 1) *
                              random_trajectory.knot_spacing;
  limits::CheckWorkSize("experiment.sample_rate", ToString(sample_rate),
                        std::floor(study_flight * sample_rate) + 1.0,
                        "samples over the study's " + ToString(study_flight) + " s flight",
                        limits::kMaxTrajectorySamples, limits::kBytesPerSample);
  if (jobs < 0 || jobs > limits::kMaxJobs) {
    ThrowFieldError("experiment.jobs", jobs,
                    "must be in [0, " + std::to_string(limits::kMaxJobs) +
                        "] (0: one per core; more than " + std::to_string(limits::kJobsPerCore) +
                        " per core are not used)");
  }
  size_t levels_flown = 0;
  for (const MethodSpec& m : methods) {
    levels_flown += m.landmark_levels.empty() ? landmark_levels.size() : m.landmark_levels.size();
  }
  limits::CheckWorkSize("experiment.trials", std::to_string(trials),
                        static_cast<double>(trials) * static_cast<double>(levels_flown),
                        "runs (trials x methods x landmark levels)", limits::kMaxRuns);
}

std::uint64_t ExperimentOptions::TrajectorySeed(int trial) const {
  return DeriveSeed(seed, "trial/" + std::to_string(trial) + "/trajectory");
}
std::uint64_t ExperimentOptions::ExtrinsicsSeed(int trial) const {
  return DeriveSeed(seed, "trial/" + std::to_string(trial) + "/extrinsics");
}
std::uint64_t ExperimentOptions::MatchSeed(int trial, int method) const {
  return DeriveSeed(seed, "trial/" + std::to_string(trial) + "/matched/" +
                              methods.at(static_cast<size_t>(method)).name);
}

int ExperimentOptions::Dependency(int method) const {
  const MethodSpec& m = methods.at(static_cast<size_t>(method));
  if (!m.match || m.match->method.empty()) return -1;
  for (size_t i = 0; i < methods.size(); ++i) {
    if (methods[i].name == m.match->method) return static_cast<int>(i);
  }
  return -1;
}

std::uint64_t ExperimentOptions::SensorSeed(int trial, int landmarks) const {
  return DeriveSeed(seed,
                    "trial/" + std::to_string(trial) + "/sensors/" + std::to_string(landmarks));
}

sensor::RigidTransform ExperimentOptions::InitialExtrinsics(int trial) const {
  const sensor::Calibration& c = simulation.calibration;
  return sim::PerturbExtrinsics(c.T_IC_true, c.prior_std_p_IC, c.prior_std_q_IC,
                                ExtrinsicsSeed(trial));
}

sensor::Calibration ExperimentOptions::PlannerRig(int method, int trial) const {
  const MethodSpec& m = methods.at(static_cast<size_t>(method));
  sensor::Calibration rig = m.rig ? *m.rig : simulation.calibration;
  rig.T_IC_initial = InitialExtrinsics(trial);
  return rig;
}

std::vector<RunSpec> RunList(const ExperimentOptions& options) {
  std::vector<RunSpec> runs;
  for (int trial = 0; trial < options.trials; ++trial) {
    for (int method = 0; method < static_cast<int>(options.methods.size()); ++method) {
      const std::vector<int>& own = options.methods[static_cast<size_t>(method)].landmark_levels;
      for (const int landmarks : options.landmark_levels) {
        if (own.empty() || std::find(own.begin(), own.end(), landmarks) != own.end())
          runs.push_back({trial, method, landmarks});
      }
    }
  }
  return runs;
}

Shard Shard::Parse(const std::string& text, const std::string& field) {
  Shard shard;
  const size_t slash = text.find('/');
  try {
    if (slash == std::string::npos) throw std::invalid_argument("");
    size_t used = 0;
    shard.index = std::stoi(text.substr(0, slash), &used);
    if (used != slash) throw std::invalid_argument("");
    shard.count = std::stoi(text.substr(slash + 1), &used);
    if (used != text.size() - slash - 1) throw std::invalid_argument("");
  } catch (const std::exception&) {
    throw Error(field + " = '" + text + "': expected I/N, e.g. 2/4");
  }
  if (shard.count < 1 || shard.index < 1 || shard.index > shard.count) {
    throw Error(field + " = '" + text + "': need 1 <= I <= N");
  }
  return shard;
}

std::vector<RunSpec> ShardRuns(const ExperimentOptions& options, const Shard& shard) {
  std::vector<RunSpec> runs;
  const int methods = static_cast<int>(options.methods.size());
  for (const RunSpec& run : RunList(options)) {
    const int dependency = options.Dependency(run.method);
    const int pair = run.trial * methods + (dependency >= 0 ? dependency : run.method);
    if (pair % shard.count == shard.index - 1) runs.push_back(run);
  }
  return runs;
}

std::string TrajectoryPath(const ExperimentOptions& options, int trial, int method) {
  return "trajectories/trial_" + std::to_string(trial) + "/" +
         options.methods[static_cast<size_t>(method)].name + ".yaml";
}

std::string RunStem(const ExperimentOptions& options, const RunSpec& run) {
  return "runs/trial_" + std::to_string(run.trial) + "/" +
         options.methods[static_cast<size_t>(run.method)].name + "_lm" +
         std::to_string(run.landmarks);
}

}  // namespace oat::experiment
