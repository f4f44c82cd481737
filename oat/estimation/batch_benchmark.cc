// docs/benchmarks.md target 9: the batch estimator (batch_estimator.h) on the simulator's
// default flight, the default random trajectory (5.5 s) flown by oat/sim at 40 and 400
// landmarks per frame (simulated once, outside the timed loop). Budgets: the solve in ≤ 0.5 s
// at 40 landmarks and ≤ 2 s at 400 (BM_BatchSolve: covariance off); BM_Batch adds the
// marginal covariances (ceres::Covariance, SuiteSparseQR), reported apart. Counters:
// solve_s and covariance_s (the summary's, per run), iterations, and peak_rss_MB, the
// process's peak resident memory so far (run one filter alone for one case's peak:
// --benchmark_filter=BM_Batch/400).
#include <benchmark/benchmark.h>
#include <sys/resource.h>

#include <map>

#include "oat/estimation/batch_estimator.h"
#include "oat/sim/simulator.h"
#include "oat/trajectory/random_trajectory.h"

namespace {

const oat::sensor::Dataset& DefaultFlight(int landmarks) {
  static std::map<int, oat::sensor::Dataset> cache;
  auto it = cache.find(landmarks);
  if (it == cache.end()) {
    const oat::FlatTrajectory<double> trajectory = oat::GenerateRandomTrajectory({}).trajectory;
    oat::sim::SimulationOptions options;
    options.camera.landmarks_per_frame = landmarks;
    it = cache.emplace(landmarks, oat::sim::Simulate(trajectory, options).dataset).first;
  }
  return it->second;
}

double PeakRssMegabytes() {
  rusage usage{};
  getrusage(RUSAGE_SELF, &usage);
  return static_cast<double>(usage.ru_maxrss) / 1024.0;  // kB on Linux
}

void Run(benchmark::State& state, bool covariance) {
  const oat::sensor::Dataset& d = DefaultFlight(static_cast<int>(state.range(0)));
  const oat::estimation::InitialState initial = oat::estimation::InitialStateFromGroundTruth(d);
  oat::estimation::BatchOptions options;
  options.covariance = covariance;
  oat::estimation::BatchSummary summary;
  double solve = 0.0, cov = 0.0;
  for (auto _ : state) {
    benchmark::DoNotOptimize(oat::estimation::RunBatch(d, options, initial, &summary));
    solve += summary.solve_time;
    cov += summary.covariance_time;
  }
  const double runs = static_cast<double>(state.iterations());
  state.counters["solve_s"] = solve / runs;
  state.counters["covariance_s"] = cov / runs;
  state.counters["iterations"] = summary.iterations;
  state.counters["landmarks"] = static_cast<double>(summary.landmarks);
  state.counters["peak_rss_MB"] = PeakRssMegabytes();
}

void BM_BatchSolve(benchmark::State& state) { Run(state, false); }
void BM_Batch(benchmark::State& state) { Run(state, true); }
BENCHMARK(BM_BatchSolve)->Arg(40)->Arg(400)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_Batch)->Arg(40)->Arg(400)->Unit(benchmark::kMillisecond)->UseRealTime();

}  // namespace

BENCHMARK_MAIN();
