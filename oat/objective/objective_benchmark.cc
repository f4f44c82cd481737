// docs/benchmarks.md, the objective rows: the observability objectives on the default 15-point
// random trajectory (order 5, 0.5 s, 5.5 s: 27 windows), r = 2, H = 0.2 s, J = tr of the p_IC
// block; plus the marginal (Schur-complement) variants, and each measured again through the
// reference implementation (BM_Reference_*) for the old/new ratios.
#include <benchmark/benchmark.h>

#include "oat/objective/test_reference.h"
#include "oat/objective/trajectory_objective.h"
#include "oat/trajectory/random_trajectory.h"

namespace {

oat::sensor::Calibration Rig() {
  oat::sensor::Calibration rig;
  rig.T_IC_initial.p = Eigen::Vector3d(0.08, -0.03, 0.05);
  rig.T_IC_initial.q = Eigen::Quaterniond(0.5, -0.5, 0.5, -0.5);
  return rig;
}

void Run(benchmark::State& state, oat::InformationMethod method, bool gradient, bool marginal,
         bool reference = false, bool landmarks = false, int grid = 2) {
  const oat::FlatTrajectory<double> traj =
      oat::GenerateRandomTrajectory(oat::RandomTrajectoryOptions{}).trajectory;
  oat::ObservabilityOptions options;
  options.method = method;
  options.metric.marginal = marginal;
  if (landmarks) {
    options.model = oat::ObservationModel::kLandmarks;
    options.landmarks.grid = grid;
    options.metric.kind = oat::MetricKind::kAOptimal;
  }
  Eigen::Matrix4Xd g;
  if (reference) {
    const oat::testing::ReferenceObjective objective(options, Rig(), {}, traj);
    for (auto _ : state) {
      benchmark::DoNotOptimize(objective.Evaluate(traj.control_points(), gradient ? &g : nullptr));
    }
    return;
  }
  const oat::ObservabilityObjective objective(options, Rig(), {}, traj);
  for (auto _ : state) {
    benchmark::DoNotOptimize(objective.Evaluate(traj.control_points(), gradient ? &g : nullptr));
  }
}

void BM_E2logObjective(benchmark::State& s) {
  Run(s, oat::InformationMethod::kDeterministic, false, false);
}
void BM_E2logObjectiveAndGradient(benchmark::State& s) {
  Run(s, oat::InformationMethod::kDeterministic, true, false);
}
void BM_E2logMarginalObjective(benchmark::State& s) {
  Run(s, oat::InformationMethod::kDeterministic, false, true);
}
void BM_E2logMarginalObjectiveAndGradient(benchmark::State& s) {
  Run(s, oat::InformationMethod::kDeterministic, true, true);
}
void BM_StochasticObjective(benchmark::State& s) {
  Run(s, oat::InformationMethod::kStochastic, false, false);
}
void BM_StochasticObjectiveAndGradient(benchmark::State& s) {
  Run(s, oat::InformationMethod::kStochastic, true, false);
}
void BM_StochasticMarginalObjectiveAndGradient(benchmark::State& s) {
  Run(s, oat::InformationMethod::kStochastic, true, true);
}
// The landmark model (docs/math.md §13), M = grid³ representative landmarks, on the
// A-optimal marginal of p_IC (the study's landmark planners): target ≤ 10× the pose model's.
void BM_LandmarkE2logObjective(benchmark::State& s) {
  Run(s, oat::InformationMethod::kDeterministic, false, true, false, true);
}
void BM_LandmarkE2logObjectiveAndGradient(benchmark::State& s) {
  Run(s, oat::InformationMethod::kDeterministic, true, true, false, true);
}
void BM_LandmarkStochasticObjective(benchmark::State& s) {
  Run(s, oat::InformationMethod::kStochastic, false, true, false, true);
}
void BM_LandmarkStochasticObjectiveAndGradient(benchmark::State& s) {
  Run(s, oat::InformationMethod::kStochastic, true, true, false, true);
}
void BM_LandmarkStochasticObjectiveAndGradientGrid(benchmark::State& s) {
  Run(s, oat::InformationMethod::kStochastic, true, true, false, true,
      static_cast<int>(s.range(0)));
}
// The implementation before issue 13 (testing::ReferenceObjective, test_reference.h), measured in
// the same run for the ratios of docs/benchmarks.md.
void BM_Reference_E2logObjective(benchmark::State& s) {
  Run(s, oat::InformationMethod::kDeterministic, false, false, true);
}
void BM_Reference_E2logObjectiveAndGradient(benchmark::State& s) {
  Run(s, oat::InformationMethod::kDeterministic, true, false, true);
}
void BM_Reference_E2logMarginalObjective(benchmark::State& s) {
  Run(s, oat::InformationMethod::kDeterministic, false, true, true);
}
void BM_Reference_E2logMarginalObjectiveAndGradient(benchmark::State& s) {
  Run(s, oat::InformationMethod::kDeterministic, true, true, true);
}
void BM_Reference_StochasticObjective(benchmark::State& s) {
  Run(s, oat::InformationMethod::kStochastic, false, false, true);
}
void BM_Reference_StochasticObjectiveAndGradient(benchmark::State& s) {
  Run(s, oat::InformationMethod::kStochastic, true, false, true);
}
void BM_Reference_StochasticMarginalObjectiveAndGradient(benchmark::State& s) {
  Run(s, oat::InformationMethod::kStochastic, true, true, true);
}
BENCHMARK(BM_E2logObjective)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_E2logObjectiveAndGradient)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_E2logMarginalObjective)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_E2logMarginalObjectiveAndGradient)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_StochasticObjective)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_StochasticObjectiveAndGradient)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_StochasticMarginalObjectiveAndGradient)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_LandmarkE2logObjective)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_LandmarkE2logObjectiveAndGradient)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_LandmarkStochasticObjective)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_LandmarkStochasticObjectiveAndGradient)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_LandmarkStochasticObjectiveAndGradientGrid)
    ->Arg(1)
    ->Arg(3)
    ->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_Reference_E2logObjective)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_Reference_E2logObjectiveAndGradient)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_Reference_E2logMarginalObjective)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_Reference_E2logMarginalObjectiveAndGradient)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_Reference_StochasticObjective)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_Reference_StochasticObjectiveAndGradient)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_Reference_StochasticMarginalObjectiveAndGradient)->Unit(benchmark::kMicrosecond);

}  // namespace

BENCHMARK_MAIN();
