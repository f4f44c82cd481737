#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <set>
#include <sstream>

#include "oat/common/error.h"
#include "oat/common/file_io.h"
#include "oat/common/test_errors.h"
#include "oat/common/yaml.h"
#include "oat/common/yaml_archive.h"
#include "oat/experiment/metrics.h"
#include "oat/experiment/protocol.h"
#include "oat/experiment/runner.h"
#include "oat/objective/trajectory_objective.h"
#include "oat/trajectory/trajectory_io.h"

namespace oat::experiment {
namespace {

namespace fs = std::filesystem;
using oat::testing::ErrorOf;
using ::testing::HasSubstr;

// p(t) = (t², 0, 0) on knots 0.5 s apart: every finite-difference acceleration is exactly 2,
// so J = 4 per interior knot. A cubic spline reproduces the quadratic exactly.
TEST(Metrics, KnotAccelerationCostOfAParabolaIsClosedForm) {
  const int order = 4;
  const double dt = 0.5;
  const int n = 10;
  // The control points of t² for a uniform cubic B-spline: c_i = τ_i² − dt²/3 with τ_i the
  // Greville abscissae (i − 1) dt relative to t0 (Marsden's identity).
  Eigen::Matrix4Xd c = Eigen::Matrix4Xd::Zero(4, n);
  for (int i = 0; i < n; ++i) {
    const double tau = (i - 1) * dt;
    c(0, i) = tau * tau - dt * dt / 3.0;
    c(2, i) = 2.0;
  }
  const FlatTrajectory<double> trajectory(order, 0.0, dt, c);
  for (const double t : {0.0, 0.7, 2.3}) {
    ASSERT_NEAR(trajectory.spline().Evaluate(t)(0), t * t, 1e-12) << t;
  }
  const int knots = n - order + 1;  // segments
  EXPECT_NEAR(KnotAccelerationCost(trajectory), 4.0 * (knots - 1), 1e-9);
  // A straight constant-velocity line costs nothing.
  Eigen::Matrix4Xd line = Eigen::Matrix4Xd::Zero(4, n);
  for (int i = 0; i < n; ++i) line(1, i) = 0.3 * i;
  EXPECT_NEAR(KnotAccelerationCost(FlatTrajectory<double>(order, 0.0, dt, line)), 0.0, 1e-20);
}

TEST(Metrics, SumOfSquaredErrorAndTableFollowThePaper) {
  EXPECT_DOUBLE_EQ(SumSquaredError({{0.01, 0.02, 0.02}, {0.0, 0.03, 0.04}}), 9e-4 + 25e-4);
  // Two methods, two trials, one level. Mean costs: a = 2, b = 8 -> reference 8.
  std::vector<RunStatus> rows;
  const auto row = [](int trial, const char* method, double cost, double sse) {
    RunStatus r;
    r.trial = trial;
    r.method = method;
    r.landmarks = 40;
    r.status = "ok";
    r.acceleration_cost = cost;
    r.sse_p_IC = sse;
    return r;
  };
  rows.push_back(row(0, "a", 1.0, 0.5));
  rows.push_back(row(1, "a", 3.0, 1.5));
  rows.push_back(row(0, "b", 6.0, 0.1));
  rows.push_back(row(1, "b", 10.0, 0.3));
  RunStatus failed = row(2, "b", 1e9, 1e9);
  failed.status = "failed";
  rows.push_back(failed);
  NormalizeCosts(&rows);
  EXPECT_DOUBLE_EQ(rows[0].normalized_cost.value(), 1.0 / 8.0);
  EXPECT_DOUBLE_EQ(rows[3].normalized_cost.value(), 10.0 / 8.0);
  EXPECT_DOUBLE_EQ(rows[3].cost_x_error.value(), 10.0 / 8.0 * 0.3);
  EXPECT_FALSE(rows[4].normalized_cost.has_value());
  const std::vector<TableRow> table = BuildTable(rows, {{"a", "A"}, {"b", "B"}}, {4, 40});
  ASSERT_EQ(table.size(), 2u);
  EXPECT_DOUBLE_EQ(table[0].normalized_cost, 0.25);  // mean of 1/8 and 3/8
  EXPECT_DOUBLE_EQ(table[1].normalized_cost, 1.0);   // the most expensive method averages 1
  EXPECT_DOUBLE_EQ(table[0].sse[1], 1.0);
  EXPECT_DOUBLE_EQ(table[1].sse[1], 0.2);
  EXPECT_DOUBLE_EQ(table[0].cost_x_error[1], 0.25);
  EXPECT_DOUBLE_EQ(table[1].cost_x_error[1], 0.2);
  EXPECT_TRUE(std::isnan(table[0].sse[0]));  // no run at 4 landmarks
  EXPECT_EQ(table[1].trials[1], 2);
  const std::string md = TableMarkdown(table, {4, 40});
  EXPECT_NE(md.find("| A | **0.250** | – | 1.000 | – | 0.250 |"), std::string::npos) << md;
  EXPECT_NE(md.find("| B | 1.000 | – | **0.200** | – | **0.200** |"), std::string::npos) << md;
}

TEST(Protocol, ShardsPartitionTheRunListByTrialAndMethod) {
  ExperimentOptions options;
  const std::vector<RunSpec> all = RunList(options);
  EXPECT_EQ(all.size(), 6u * 6u * 3u);
  std::set<std::tuple<int, int, int>> seen;
  for (int i = 1; i <= 4; ++i) {
    for (const RunSpec& r : ShardRuns(options, Shard::Parse(std::to_string(i) + "/4", "--shard"))) {
      EXPECT_TRUE(seen.insert({r.trial, r.method, r.landmarks}).second);
      // A (trial, method) pair never straddles shards.
      EXPECT_EQ((r.trial * 6 + r.method) % 4, i - 1);
    }
  }
  EXPECT_EQ(seen.size(), all.size());
  EXPECT_THROW(Shard::Parse("0/4", "--shard"), Error);
  EXPECT_THROW(Shard::Parse("5/4", "--shard"), Error);
  EXPECT_THROW(Shard::Parse("2", "--shard"), Error);
  EXPECT_THROW(Shard::Parse("1/2x", "--shard"), Error);
}

TEST(Protocol, SeedsAreSharedWhereThePaperSharesThem) {
  ExperimentOptions options;
  EXPECT_NE(options.TrajectorySeed(0), options.TrajectorySeed(1));
  EXPECT_NE(options.SensorSeed(0, 40), options.SensorSeed(0, 400));
  EXPECT_NE(options.SensorSeed(0, 40), options.SensorSeed(1, 40));
  EXPECT_EQ(options.InitialExtrinsics(2).p, options.InitialExtrinsics(2).p);
  const double offset =
      (options.InitialExtrinsics(2).p - options.simulation.calibration.T_IC_true.p).norm();
  EXPECT_GT(offset, 0.0);
  EXPECT_LT(offset, 0.5);  // 5 cm per axis
}

// The planners plan for the simulated sensors: change the simulated IMU's noise and the
// stochastic planner's objective changes with it, unless the method names its own rig.
TEST(Protocol, PlannersPlanForTheSimulatedRig) {
  ExperimentOptions options;
  const int stochastic = 3;
  ASSERT_EQ(options.methods[stochastic].planner.method, PlannerMethod::kStochastic);
  RandomTrajectoryOptions random = options.random_trajectory;
  random.seed = options.TrajectorySeed(0);
  const FlatTrajectory<double> trajectory = GenerateRandomTrajectory(random).trajectory;
  ObservabilityOptions observability = options.methods[stochastic].planner.observability;
  observability.method = InformationMethod::kStochastic;
  const auto objective = [&](const ExperimentOptions& o) {
    return ObservabilityObjective(observability, o.PlannerRig(stochastic, 0), o.estimator.prior,
                                  trajectory)
        .Evaluate(trajectory.control_points());
  };
  const double base = objective(options);
  // The nominal extrinsics are the trial's initial guess, not the truth.
  EXPECT_EQ(options.PlannerRig(stochastic, 0).T_IC_initial.p, options.InitialExtrinsics(0).p);
  EXPECT_EQ(options.PlannerRig(stochastic, 0).imu_noise.accel_noise_density,
            options.simulation.calibration.imu_noise.accel_noise_density);

  ExperimentOptions noisy = options;
  noisy.simulation.calibration.imu_noise.accel_noise_density *= 10.0;
  noisy.simulation.calibration.imu_noise.gyro_noise_density *= 10.0;
  const double noisier = objective(noisy);
  EXPECT_LT(noisier, base * (1.0 - 1e-6));

  // A method's own rig overrides the simulated one: back to the original noise.
  noisy.methods[stochastic].rig = options.simulation.calibration;
  EXPECT_EQ(objective(noisy), base);
  // The estimator's prior is the planners' prior too.
  ExperimentOptions loose = options;
  loose.estimator.prior.velocity = 1.0;
  EXPECT_NE(objective(loose), base);
}

TEST(Protocol, BadOptionsNameTheField) {
  ExperimentOptions options;
  options.trials = 0;
  EXPECT_THROW(options.Validate(), Error);
  options = ExperimentOptions();
  options.landmark_levels = {4, 4};
  try {
    options.Validate();
    FAIL();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("experiment.landmarks = 4: listed twice"),
              std::string::npos);
  }
  options = ExperimentOptions();
  options.methods[1].name = "Min Max";
  EXPECT_THROW(options.Validate(), Error);
  options = ExperimentOptions();
  options.methods[2].name = "random";
  EXPECT_THROW(options.Validate(), Error);
}

// A cost-matched method goes to the shard of the method it matches, so that it finds that
// trajectory there; a method's own levels filter the run list.
TEST(Protocol, ShardsKeepACostMatchedMethodWithItsTarget) {
  ExperimentOptions options;
  MethodSpec matched{"random_matched",
                     "Random (matched)",
                     false,
                     false,
                     {},
                     std::nullopt,
                     0.0,
                     CostMatch{"deterministic", 0.0, {}},
                     {400}};
  options.methods.push_back(matched);
  ASSERT_NO_THROW(options.Validate());
  const int m = static_cast<int>(options.methods.size()) - 1;
  EXPECT_EQ(options.Dependency(m), 2);
  EXPECT_EQ(options.Dependency(2), -1);
  const std::vector<RunSpec> all = RunList(options);
  EXPECT_EQ(all.size(), 6u * (6u * 3u + 1u));
  for (const RunSpec& r : all) {
    if (r.method == m) {
      EXPECT_EQ(r.landmarks, 400);
    }
  }
  for (int i = 1; i <= 4; ++i) {
    const std::vector<RunSpec> runs =
        ShardRuns(options, Shard::Parse(std::to_string(i) + "/4", "s"));
    std::set<std::pair<int, int>> pairs;
    for (const RunSpec& r : runs) pairs.insert({r.trial, r.method});
    for (const RunSpec& r : runs) {
      if (r.method == m) {
        EXPECT_TRUE(pairs.count({r.trial, 2})) << "trial " << r.trial;
      }
    }
  }
  EXPECT_NE(options.MatchSeed(0, m), options.MatchSeed(1, m));
}

TEST(Protocol, BudgetsAndCostMatchesAreValidated) {
  const auto error = [](const ExperimentOptions& o) { return ErrorOf([&] { o.Validate(); }); };
  ExperimentOptions o;
  o.methods[1].budget_factor = 2.0;  // mma
  EXPECT_THAT(error(o), HasSubstr("methods[1].budget_factor = 2"));
  o = ExperimentOptions();
  o.methods[2].budget_factor = 2.0;
  o.methods[2].planner.accel_budget = 5.0;
  EXPECT_THAT(error(o), HasSubstr("not both"));
  o = ExperimentOptions();
  o.methods[0].match = CostMatch{"nope", 0.0, {}};
  EXPECT_THAT(error(o), HasSubstr("methods[0].match.method = 'nope'"));
  o.methods[0].match = CostMatch{"deterministic", 2.0, {}};
  EXPECT_THAT(error(o), HasSubstr("exactly one of"));
  o.methods[0].match = CostMatch{"", 2.0, {}};
  o.methods[0].match->sampler.burn_in = -1;
  EXPECT_THAT(error(o), HasSubstr("methods[0].match.burn_in = -1"));
  o = ExperimentOptions();
  o.methods[2].match = CostMatch{"", 2.0, {}};
  EXPECT_THAT(error(o), HasSubstr("only a random method"));
  o = ExperimentOptions();
  o.methods[2].budget_factor = 1e-320;  // a denormal: J / B would overflow
  EXPECT_THAT(error(o), HasSubstr("methods[2].budget_factor = 1e-320"));
  o = ExperimentOptions();
  o.methods[0].match = CostMatch{"", -2.0, {}};
  EXPECT_THAT(error(o), HasSubstr("methods[0].match.factor = -2"));
  o = ExperimentOptions();
  o.methods[0].landmark_levels = {40, 41};
  EXPECT_THAT(error(o), HasSubstr("methods[0].landmarks = 41"));
}

/// One trial, two levels, short trajectories, the random and MMA methods (fast planners).
ExperimentOptions Tiny() {
  ExperimentOptions options;
  options.trials = 1;
  options.landmark_levels = {4, 20};
  options.methods.resize(2);
  options.random_trajectory.num_control_points = 11;  // 3.5 s
  options.jobs = 2;
  return options;
}

TEST(Runner, TinyExperimentWritesEveryFileAndResumes) {
  const fs::path dir = fs::temp_directory_path() / "oat_experiment_test_tiny";
  fs::remove_all(dir);
  const ExperimentOptions options = Tiny();
  int last_done = 0, last_total = 0;
  const ExperimentSummary first =
      RunExperiment(options, dir.string(), {}, "experiment_test", [&](int done, int total) {
        last_done = done;
        last_total = total;
      });
  EXPECT_EQ(first.runs, 4);
  EXPECT_EQ(first.failed, 0);
  EXPECT_EQ(first.plans, 1);  // MMA; the random method is not planned
  EXPECT_EQ(last_done, last_total);
  EXPECT_EQ(last_total, 6);  // 2 trajectories + 4 runs
  for (const char* file : {"methods.csv", "summary.csv", "table.md", "report.md",
                           "trajectories/trial_0/random.yaml", "trajectories/trial_0/mma.csv",
                           "runs/trial_0/mma_lm20.csv", "runs/trial_0/random_lm4.yaml"}) {
    EXPECT_TRUE(fs::exists(dir / file)) << file;
  }
  // A planned trajectory records its plan as `oat optimize` does: PlanResult's one record,
  // every field but the wall time (not in the file, so that a seed gives the same bytes).
  {
    const YAML::Node mma = yaml::ParseFile((dir / "trajectories/trial_0/mma.yaml").string());
    const YAML::Node plan = mma["metadata"]["plan"];
    ASSERT_TRUE(plan.IsMap());
    std::vector<std::string> keys, expected;
    for (const auto& entry : plan) keys.push_back(entry.first.as<std::string>());
    const PlanResult blank{ReadTrajectoryFile((dir / "trajectories/trial_0/mma.yaml").string()),
                           {},
                           0,
                           0,
                           0,
                           0,
                           0,
                           0,
                           {}};
    for (const auto& entry : WriteYaml(blank)) expected.push_back(entry.first.as<std::string>());
    EXPECT_EQ(keys, expected);
    EXPECT_EQ(std::count(expected.begin(), expected.end(), "wall_time"), 0);
    EXPECT_EQ(mma["metadata"]["planner"].as<std::string>(), "mma");
  }
  const std::string summary = ReadFile((dir / "summary.csv").string());
  EXPECT_EQ(std::count(summary.begin(), summary.end(), '\n'), 5);
  EXPECT_EQ(summary.find("failed"), std::string::npos) << summary;
  // Every run records the MSCKF's final σ and the landmark model's prediction, per axis.
  {
    std::istringstream lines(summary);
    std::string header, row;
    std::getline(lines, header);
    std::getline(lines, row);
    const auto split = [](const std::string& text) {
      std::vector<std::string> fields;
      std::stringstream ss(text);
      for (std::string f; std::getline(ss, f, ',');) fields.push_back(f);
      return fields;
    };
    const std::vector<std::string> names = split(header), values = split(row);
    // Neither can exceed the prior: 5 cm and 1 degree.
    for (const auto& [column, bound] :
         std::vector<std::pair<std::string, double>>{{"final_sigma_px", 0.05},
                                                     {"final_sigma_qz_deg", 1.0},
                                                     {"predicted_sigma_py", 0.05},
                                                     {"predicted_sigma_qx_deg", 1.0}}) {
      const auto at = std::find(names.begin(), names.end(), column);
      ASSERT_NE(at, names.end()) << column;
      const size_t i = static_cast<size_t>(at - names.begin());
      ASSERT_LT(i, values.size()) << column;
      const double v = std::stod(values[i]);
      EXPECT_GT(v, 0.0) << column;
      EXPECT_LE(v, bound * (1.0 + 1e-9)) << column;
    }
  }

  // Remove one finished run as a killed run would have left it (no status file): a restart
  // runs just that one and reproduces the same summary.
  fs::remove(dir / "runs/trial_0/mma_lm4.yaml");
  // A write the kill interrupted leaves its temporary: the restart removes it.
  WriteFileAtomically((dir / "runs/trial_0/mma_lm4.csv.tmp.a1B2c3").string(), "t,err");
  const ExperimentSummary second = RunExperiment(options, dir.string(), {}, "experiment_test");
  EXPECT_FALSE(fs::exists(dir / "runs/trial_0/mma_lm4.csv.tmp.a1B2c3"));
  EXPECT_EQ(second.skipped, 3);
  EXPECT_EQ(second.plans, 0);  // the trajectory file was kept
  EXPECT_EQ(ReadFile((dir / "summary.csv").string()), summary);
}

// The library owns the study's identity: a directory that records another study is
// refused before anything is written, and so are shards of different studies and two
// finished copies of one run that differ in more than their run time.
TEST(Runner, ResumeAndMergeRefuseAnotherStudy) {
  const fs::path dir = fs::temp_directory_path() / "oat_experiment_test_identity";
  fs::remove_all(dir);
  ExperimentOptions options = Tiny();
  options.landmark_levels = {4};
  options.methods.resize(1);  // random: no planning, quick
  RunExperiment(options, (dir / "a").string(), {}, "experiment_test");
  const std::string record = ReadFile((dir / "a/experiment.run.yaml").string());
  ExperimentOptions other = options;
  other.seed = 99;
  EXPECT_THAT(ErrorOf([&] { RunExperiment(other, (dir / "a").string(), {}, "t"); }),
              HasSubstr("holds a different experiment"));
  EXPECT_EQ(ReadFile((dir / "a/experiment.run.yaml").string()), record);
  // The job count is not part of the study.
  ExperimentOptions more_jobs = options;
  more_jobs.jobs = 1;
  EXPECT_EQ(RunExperiment(more_jobs, (dir / "a").string(), {}, "t").skipped, 1);

  RunExperiment(other, (dir / "b").string(), {}, "experiment_test");
  EXPECT_THAT(ErrorOf([&] {
                MergeExperiments(options, {(dir / "a").string(), (dir / "b").string()},
                                 (dir / "merged").string(), "t");
              }),
              HasSubstr("records a different experiment"));
  EXPECT_FALSE(fs::exists(dir / "merged"));

  fs::copy(dir / "a", dir / "c", fs::copy_options::recursive);
  const fs::path run = dir / "c/runs/trial_0/random_lm4.yaml";
  std::string status = ReadFile(run.string());
  WriteFileAtomically(run.string(), status + "tampered: 1\n");
  EXPECT_THAT(ErrorOf([&] {
                MergeExperiments(options, {(dir / "a").string(), (dir / "c").string()},
                                 (dir / "merged").string(), "t");
              }),
              HasSubstr("conflicting copies of runs/trial_0/random_lm4.yaml"));
  EXPECT_FALSE(fs::exists(dir / "merged/runs"));
  // A copy that differs in its run time only is the same run.
  const size_t at = status.find("runtime_s:");
  ASSERT_NE(at, std::string::npos);
  status.replace(at, status.find('\n', at) - at, "runtime_s: 123.5");
  WriteFileAtomically(run.string(), status);
  MergeExperiments(options, {(dir / "a").string(), (dir / "c").string()}, (dir / "merged").string(),
                   "t");
  EXPECT_TRUE(fs::exists(dir / "merged/summary.csv"));
  EXPECT_TRUE(fs::exists(dir / "merged/experiment.run.yaml"));
}

TEST(Runner, AFailingPlannerFailsItsRunsOnly) {
  const fs::path dir = fs::temp_directory_path() / "oat_experiment_test_fail";
  fs::remove_all(dir);
  ExperimentOptions options = Tiny();
  options.landmark_levels = {4};
  options.methods[1].planner.limits.v_max = Eigen::Vector4d::Constant(1e-3);  // infeasible
  const ExperimentSummary summary = RunExperiment(options, dir.string(), {}, "experiment_test");
  EXPECT_EQ(summary.failed, 1);
  const std::string status = ReadFile((dir / "runs/trial_0/mma_lm4.yaml").string());
  EXPECT_NE(status.find("status: failed"), std::string::npos);
  EXPECT_NE(status.find("trajectory:"), std::string::npos) << status;
  EXPECT_NE(ReadFile((dir / "summary.csv").string()).find("0,mma,4,failed"), std::string::npos);
}

// A matched method whose target's plan failed fails too, without planning the target again.
TEST(Runner, AMatchedMethodFailsWithItsTarget) {
  const fs::path dir = fs::temp_directory_path() / "oat_experiment_test_matched_fail";
  fs::remove_all(dir);
  ExperimentOptions options = Tiny();
  options.landmark_levels = {4};
  options.methods[1].planner.limits.v_max = Eigen::Vector4d::Constant(1e-3);  // infeasible
  options.methods.push_back({"random_matched",
                             "Random (matched)",
                             false,
                             false,
                             {},
                             std::nullopt,
                             0.0,
                             CostMatch{"mma", 0.0, {}},
                             {}});
  const ExperimentSummary summary = RunExperiment(options, dir.string(), {}, "experiment_test");
  EXPECT_EQ(summary.failed, 2);
  EXPECT_EQ(summary.plans, 0);
  EXPECT_THAT(ReadFile((dir / "runs/trial_0/random_matched_lm4.yaml").string()),
              HasSubstr("the trajectory of mma, whose cost it matches, is missing"));
  EXPECT_FALSE(fs::exists(dir / "trajectories/trial_0/mma.yaml"));
}

}  // namespace
}  // namespace oat::experiment

namespace oat::experiment {
namespace {

TEST(Runner, TheBatchEstimatorRunsBesideTheMsckfWhenListed) {
  // estimators: [msckf, batch] on the tiny study at 20 landmarks: every run status gets a
  // batch section, summary.csv its columns, report.md the comparison table; the study of the
  // MSCKF alone writes neither the key nor the section into its configuration.
  const fs::path dir = fs::temp_directory_path() / "oat_experiment_test_batch";
  fs::remove_all(dir);
  ExperimentOptions options = Tiny();
  options.landmark_levels = {20};
  EXPECT_FALSE(ResolvedConfiguration(options)["experiment"]["estimators"]);
  EXPECT_FALSE(ResolvedConfiguration(options)["batch"]);
  options.estimators = {StudyEstimator::kMsckf, StudyEstimator::kBatch};
  EXPECT_TRUE(ResolvedConfiguration(options)["batch"]);
  const ExperimentSummary summary = RunExperiment(options, dir.string(), {}, "experiment_test");
  EXPECT_EQ(summary.failed, 0);
  const YAML::Node status = yaml::ParseFile((dir / "runs/trial_0/random_lm20.yaml").string());
  ASSERT_TRUE(status["batch"]) << yaml::Emit(status);
  EXPECT_EQ(status["batch"]["status"].as<std::string>(), "ok") << yaml::Emit(status["batch"]);
  const double batch_error = status["batch"]["final_err_p_norm"].as<double>();
  EXPECT_GT(batch_error, 0.0);
  EXPECT_LT(batch_error, 0.1);  // from a 5 cm / 1° (per axis) guess
  const std::string csv = ReadFile((dir / "summary.csv").string());
  EXPECT_NE(csv.find(",batch_status,batch_final_err_p_norm,"), std::string::npos);
  const std::string report = ReadFile((dir / "report.md").string());
  EXPECT_NE(report.find("## MSCKF against the batch estimator"), std::string::npos);
  EXPECT_NE(report.find("| Random | 20 |"), std::string::npos) << report;
  fs::remove_all(dir);
}

// An MSCKF that calibrates t_d gets the prediction with t_d: its σ(t_d) beside the MSCKF's in
// the run status and in summary.csv (the column a study without t_d does not have).
TEST(Runner, ThePredictionHasTheTimeOffsetWhereTheMsckfCalibratesIt) {
  const fs::path dir = fs::temp_directory_path() / "oat_experiment_test_predicted_t_d";
  fs::remove_all(dir);
  ExperimentOptions options = Tiny();
  options.landmark_levels = {20};
  options.methods.resize(1);  // random
  options.estimator.calibrate_time_offset = true;
  const ExperimentSummary summary = RunExperiment(options, dir.string(), {}, "experiment_test");
  EXPECT_EQ(summary.failed, 0);
  const YAML::Node status = yaml::ParseFile((dir / "runs/trial_0/random_lm20.yaml").string());
  ASSERT_TRUE(status["predicted_sigma"]["t_d"]) << yaml::Emit(status);
  const double predicted = status["predicted_sigma"]["t_d"].as<double>();
  EXPECT_GT(predicted, 0.0);
  EXPECT_LT(predicted, options.simulation.calibration.TimeOffsetPriorStd());
  EXPECT_TRUE(status["final_sigma_t_d"]);
  const std::string csv = ReadFile((dir / "summary.csv").string());
  EXPECT_NE(csv.find(",predicted_sigma_qz_deg,predicted_sigma_t_d_ms,"), std::string::npos) << csv;
  fs::remove_all(dir);
}

TEST(Protocol, TheEstimatorsListIsMsckfThenOptionallyBatch) {
  ExperimentOptions o;
  o.estimators = {StudyEstimator::kBatch};
  EXPECT_THAT(oat::testing::ErrorOf([&] { o.Validate(); }),
              ::testing::HasSubstr("experiment.estimators: must be [msckf] or [msckf, batch]"));
  o.estimators = {StudyEstimator::kMsckf, StudyEstimator::kBatch, StudyEstimator::kBatch};
  EXPECT_THROW(o.Validate(), Error);
  o = ExperimentOptions();
  o.estimators = {StudyEstimator::kMsckf, StudyEstimator::kBatch};
  o.batch.covariance = false;
  EXPECT_THAT(oat::testing::ErrorOf([&] { o.Validate(); }),
              ::testing::HasSubstr("batch.covariance = false"));
  o = ExperimentOptions();
  o.batch.max_iterations = 0;
  EXPECT_THAT(oat::testing::ErrorOf([&] { o.Validate(); }),
              ::testing::HasSubstr("batch.max_iterations = 0"));
}

// Issue 28: nothing reported ok that is not. A window longer than the flight, or so short
// that the windows cannot be counted, is refused with the study; so is a label that would
// break methods.csv, the tables or the figures, and a negative job count.
TEST(Protocol, AWindowThatDoesNotFitTheFlightIsRefusedAtConfigurationTime) {
  ExperimentOptions options = Tiny();  // 11 control points of order 5 at 0.5 s: 3.5 s
  options.observability.window = 100.0;
  EXPECT_THAT(ErrorOf([&] { options.Validate(); }),
              ::testing::HasSubstr("observability.window = 100: longer than the study's flight "
                                   "of 3.5 s"));
  options.observability.window = 1e-5;
  EXPECT_THAT(ErrorOf([&] { options.Validate(); }),
              ::testing::HasSubstr("observability.window = 1e-05: 3.5e+05 windows over the "
                                   "study's 3.5 s flight; the limit is 1e+05"));
  options.observability.window = 0.2001;  // 80.04 IMU periods at 400 Hz
  EXPECT_THAT(ErrorOf([&] { options.Validate(); }),
              ::testing::HasSubstr("observability.window = 0.2001: must span a whole number of "
                                   "IMU periods"));
  options = Tiny();
  options.methods[1].planner.observability.window = 10.0;
  EXPECT_THAT(ErrorOf([&] { options.Validate(); }),
              ::testing::HasSubstr("methods[1].planner.observability.window = 10: longer"));
  EXPECT_NO_THROW(Tiny().Validate());
  EXPECT_NO_THROW(ExperimentOptions().Validate());
}

TEST(Protocol, LabelsThatBreakTheReportAreRefusedNamingTheMethod) {
  for (const std::string& label : {std::string("Min, Max"), std::string("a\nb"),
                                   std::string("a | b"), std::string("$x"), std::string()}) {
    ExperimentOptions options = Tiny();
    options.methods[1].label = label;
    const std::string message = ErrorOf([&] { options.Validate(); });
    EXPECT_THAT(message, ::testing::HasSubstr("methods[1].label = '")) << label;
  }
  ExperimentOptions options = Tiny();
  options.methods[1].label = "a\nb";
  EXPECT_THAT(ErrorOf([&] { options.Validate(); }),
              ::testing::HasSubstr("methods[1].label = 'a\\nb': must not hold a control"));
  options.methods[1].label = "Min. Max. Accel. (σ, marginal)";
  EXPECT_THAT(ErrorOf([&] { options.Validate(); }), ::testing::HasSubstr("any of , |"));
  options.methods[1].label = "Min. Max. Accel. (σ; marginal p_IC)";
  EXPECT_NO_THROW(options.Validate());
}

TEST(Protocol, NegativeJobsAreRefusedNamingTheField) {
  ExperimentOptions options = Tiny();
  options.jobs = -5;
  EXPECT_THAT(ErrorOf([&] { options.Validate(); }),
              ::testing::HasSubstr("experiment.jobs = -5: must be in [0, 1024]"));
}

TEST(Metrics, TrajectoryMetricsSayWhyTheyAreNotFinite) {
  RandomTrajectoryOptions random;
  random.num_control_points = 11;
  const FlatTrajectory<double> trajectory = GenerateRandomTrajectory(random).trajectory;
  ObservabilityOptions o;
  o.window = 100.0;
  std::string why;
  const std::vector<double> values =
      TrajectoryMetrics(o, trajectory, sensor::Calibration(), sensor::PriorStdDevs(), &why);
  ASSERT_EQ(values.size(), TrajectoryMetricNames().size());
  EXPECT_TRUE(std::isnan(values[0]));
  EXPECT_THAT(why, ::testing::HasSubstr("observability.window = 100: longer than the trajectory"));
  why.clear();
  o.window = 0.2;
  for (const double v :
       TrajectoryMetrics(o, trajectory, sensor::Calibration(), sensor::PriorStdDevs(), &why)) {
    EXPECT_TRUE(std::isfinite(v));
  }
  EXPECT_EQ(why, "");
}

// The prediction a run records: without the estimator calibrating t_d, the landmark model's
// 21-state prediction exactly (whatever the planners' time_offset); with it, t_d as a
// nuisance, which can only widen σ(p_IC, θ_IC) and which, as its prior σ shrinks, gives the
// 21-state σ back; σ(t_d) itself lies below its prior.
TEST(Metrics, PredictionHasTheTimeOffsetWhereTheEstimatorCalibratesIt) {
  RandomTrajectoryOptions random;
  random.num_control_points = 11;
  const FlatTrajectory<double> trajectory = GenerateRandomTrajectory(random).trajectory;
  sensor::Calibration rig;
  const sensor::PriorStdDevs prior;
  ObservabilityOptions base;
  const auto predict = [&](bool time_offset) {
    return PredictedExtrinsicStdDevs(base, trajectory, rig, prior, 40, 5.0, 7.0, time_offset);
  };
  // The prediction as it was computed before issue 32.
  ObservabilityOptions before = PredictionOptions(base);
  before.model = ObservationModel::kLandmarks;
  before.landmarks.per_frame = 40;
  before.selection = {"p_IC", "q_IC"};
  const Eigen::VectorXd reference = PredictedStdDevs(
      ObservabilityObjective(before, rig, prior, trajectory).Report(trajectory.control_points()));
  const PredictedSigma without = predict(false);
  ASSERT_TRUE(without.p_IC && without.q_IC);
  EXPECT_FALSE(without.t_d.has_value());
  EXPECT_FALSE(without.error.has_value());
  for (int i = 0; i < 3; ++i) {
    EXPECT_EQ((*without.p_IC)(i), reference(i));
    EXPECT_EQ((*without.q_IC)(i), reference(3 + i));
  }
  base.time_offset = true;  // a planner's option, not the estimator's
  EXPECT_EQ(*predict(false).p_IC, *without.p_IC);

  const PredictedSigma with = predict(true);
  ASSERT_TRUE(with.t_d.has_value());
  EXPECT_GT(*with.t_d, 0.0);
  EXPECT_LT(*with.t_d, rig.TimeOffsetPriorStd());
  for (int i = 0; i < 3; ++i) {
    EXPECT_GE((*with.p_IC)(i), (*without.p_IC)(i) * (1.0 - 1e-9));
    EXPECT_GE((*with.q_IC)(i), (*without.q_IC)(i) * (1.0 - 1e-9));
  }
  rig.timeshift_prior_std = 1e-7;  // t_d all but known: the 21-state model's
  const PredictedSigma known = predict(true);
  EXPECT_LT(((*known.p_IC) - (*without.p_IC)).cwiseQuotient(*without.p_IC).cwiseAbs().maxCoeff(),
            1e-6);
  EXPECT_LT(*known.t_d, 1e-7);
  RecordProperty("sigma_t_d_ms", ToString(1e3 * *with.t_d));
  RecordProperty("sigma_p_IC_widening",
                 ToString(((*with.p_IC).cwiseQuotient(*without.p_IC)).maxCoeff() - 1.0));
}

// A directory written before issue 28 may hold runs recorded ok with `metrics: .nan`: the
// report lists them as failed and still writes summary.csv; a resume does not count them as
// finished, and flies them again.
TEST(Runner, TheReportNeverRefusesItsOwnFiles) {
  const fs::path dir = fs::temp_directory_path() / "oat_experiment_test_nan_metrics";
  fs::remove_all(dir);
  ExperimentOptions options = Tiny();
  options.landmark_levels = {4};
  options.methods.resize(1);  // random: nothing planned
  EXPECT_EQ(RunExperiment(options, dir.string(), {}, "experiment_test").failed, 0);
  const std::string path = (dir / "runs/trial_0/random_lm4.yaml").string();
  YAML::Node status = yaml::ParseFile(path);
  ASSERT_EQ(status["status"].as<std::string>(), "ok");
  status["metrics"][TrajectoryMetricNames()[0]] = ".nan";
  WriteFileAtomically(path, yaml::Emit(status));
  fs::remove(dir / "summary.csv");
  const std::vector<RunStatus> rows = CollectRuns(options, dir.string());
  ASSERT_EQ(rows.size(), 1u);
  EXPECT_FALSE(rows[0].ok());
  EXPECT_NE(rows[0].error.value_or("").find("metrics.e2log_subblock_trace"), std::string::npos)
      << rows[0].error.value_or("");
  WriteReport(options, dir.string());
  EXPECT_NE(ReadFile((dir / "summary.csv").string()).find("0,random,4,failed"), std::string::npos);
  const ExperimentSummary resumed = RunExperiment(options, dir.string(), {}, "experiment_test");
  EXPECT_EQ(resumed.failed, 0);
  const std::string summary = ReadFile((dir / "summary.csv").string());
  EXPECT_NE(summary.find("0,random,4,ok"), std::string::npos) << summary;
  fs::remove_all(dir);
}

}  // namespace
}  // namespace oat::experiment
