// docs/benchmarks.md target 5: one full Ipopt optimisation per method from the default random
// trajectory of seeds 0 … 9. Each benchmark argument is a seed; counters give Ipopt's
// iterations, the metric before/after (J_obs, the planner's own metric; E²LOG tr(p_IC)
// for MMA) and J_accel after; the marginal variants are configs/paper.yaml's. Medians over
// seeds: docs/benchmarks.md. Compare two builds by running each (docs/benchmarks.md).
// BM_PlanWorkerOverhead: what a worker process (plan_worker.h) adds to a plan.
// BM_Plan*Budget2: the budgeted planners of configs/study.yaml, counters J_knot and budget.
#include <benchmark/benchmark.h>

#include "oat/planning/plan_worker.h"
#include "oat/planning/planner.h"
#include "oat/trajectory/acceleration_cost.h"
#include "oat/trajectory/random_trajectory.h"

namespace {

void Plan(benchmark::State& state, oat::PlannerMethod method, bool marginal = false,
          double budget_factor = 0.0) {
  oat::RandomTrajectoryOptions random;
  random.seed = static_cast<std::uint64_t>(state.range(0));
  const oat::FlatTrajectory<double> initial = oat::GenerateRandomTrajectory(random).trajectory;
  oat::PlannerOptions options;
  options.method = method;
  options.observability.metric.marginal = marginal;
  options.accel_budget = budget_factor * oat::KnotAccelerationCost(initial);
  oat::sensor::Calibration rig;
  rig.T_IC_initial.p = Eigen::Vector3d(0.1, 0.0, 0.0);
  rig.T_IC_initial.q = Eigen::Quaterniond(0.5, -0.5, 0.5, -0.5);
  oat::PlanResult plan{initial, {}, 0, 0, 0, 0, 0, 0, {}};
  for (auto _ : state) plan = oat::PlanTrajectory(options, initial, rig);
  state.counters["iterations"] = plan.solver.iterations;
  state.counters["converged"] = plan.solver.Succeeded();
  state.counters["J_obs_before"] = plan.metric_initial;
  state.counters["J_obs_after"] = plan.metric_final;
  state.counters["J_accel_before"] = plan.acceleration_initial;
  state.counters["J_accel_after"] = plan.acceleration_final;
  state.counters["J_knot_after"] = plan.knot_cost_final;
  state.counters["budget"] = options.accel_budget;
}

void BM_PlanDeterministic(benchmark::State& s) { Plan(s, oat::PlannerMethod::kDeterministic); }
void BM_PlanStochastic(benchmark::State& s) { Plan(s, oat::PlannerMethod::kStochastic); }
void BM_PlanMma(benchmark::State& s) { Plan(s, oat::PlannerMethod::kMinimumAcceleration); }
// configs/paper.yaml's two marginal planners: tr of the marginal p_IC information.
void BM_PlanDeterministicMarginal(benchmark::State& s) {
  Plan(s, oat::PlannerMethod::kDeterministic, true);
}
void BM_PlanStochasticMarginal(benchmark::State& s) {
  Plan(s, oat::PlannerMethod::kStochastic, true);
}
// configs/study.yaml's budgeted planners at twice the random trajectory's knot acceleration
// cost (an exact constraint row of the NLP).
void BM_PlanDeterministicBudget2(benchmark::State& s) {
  Plan(s, oat::PlannerMethod::kDeterministic, false, 2.0);
}
void BM_PlanStochasticBudget2(benchmark::State& s) {
  Plan(s, oat::PlannerMethod::kStochastic, false, 2.0);
}
// MMA stopped at Ipopt's starting point, in this process (0) or in a worker process (1): the
// difference is the fork, the pipe and reaping the worker.
void BM_PlanWorkerOverhead(benchmark::State& state) {
  const oat::FlatTrajectory<double> initial =
      oat::GenerateRandomTrajectory(oat::RandomTrajectoryOptions{}).trajectory;
  oat::PlannerOptions options;
  options.method = oat::PlannerMethod::kMinimumAcceleration;
  options.solver.max_iterations = 0;
  const bool in_worker = state.range(0) == 1;
  for (auto _ : state) {
    benchmark::DoNotOptimize(in_worker ? oat::PlanTrajectoryInWorker(options, initial, {})
                                       : oat::PlanTrajectory(options, initial, {}));
  }
}

BENCHMARK(BM_PlanWorkerOverhead)->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_PlanMma)->DenseRange(0, 9)->Iterations(1)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_PlanDeterministic)->DenseRange(0, 9)->Iterations(1)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_PlanStochastic)->DenseRange(0, 9)->Iterations(1)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_PlanDeterministicMarginal)
    ->DenseRange(0, 9)
    ->Iterations(1)
    ->Unit(benchmark::kMillisecond);
BENCHMARK(BM_PlanStochasticMarginal)
    ->DenseRange(0, 9)
    ->Iterations(1)
    ->Unit(benchmark::kMillisecond);
BENCHMARK(BM_PlanDeterministicBudget2)
    ->DenseRange(0, 9)
    ->Iterations(1)
    ->Unit(benchmark::kMillisecond);
BENCHMARK(BM_PlanStochasticBudget2)->DenseRange(0, 9)->Iterations(1)->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
