// docs/benchmarks.md, the objective rows: the observability objectives on the default 15-point
// random trajectory (order 5, 0.5 s, 5.5 s: 27 windows), r = 2, H = 0.2 s, J = tr of the p_IC
// block; plus the marginal (Schur-complement) variants.
#include <benchmark/benchmark.h>

#include "oat/objective/trajectory_objective.h"
#include "oat/trajectory/random_trajectory.h"

namespace {

oat::sensor::Calibration Rig() {
  oat::sensor::Calibration rig;
  rig.T_IC_initial.p = Eigen::Vector3d(0.08, -0.03, 0.05);
  rig.T_IC_initial.q = Eigen::Quaterniond(0.5, -0.5, 0.5, -0.5);
  return rig;
}

void Run(benchmark::State& state, oat::InformationMethod method, bool gradient, bool marginal) {
  const oat::FlatTrajectory<double> traj =
      oat::GenerateRandomTrajectory(oat::RandomTrajectoryOptions{}).trajectory;
  oat::ObservabilityOptions options;
  options.method = method;
  options.metric.marginal = marginal;
  const oat::ObservabilityObjective objective(options, Rig(), {}, traj);
  Eigen::Matrix4Xd g;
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
BENCHMARK(BM_E2logObjective)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_E2logObjectiveAndGradient)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_E2logMarginalObjective)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_E2logMarginalObjectiveAndGradient)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_StochasticObjective)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_StochasticObjectiveAndGradient)->Unit(benchmark::kMicrosecond);

}  // namespace

BENCHMARK_MAIN();
