// The whole paper experiment (docs/benchmarks.md, target 7: configs/paper.yaml, all methods,
// ≤ 15 s wall on this 2-core machine). BM_PaperExperiment/6 is that figure (the paper's four
// and the two marginal planners); BM_PaperExperiment/4 runs the paper's four only.
// One iteration each: run with --benchmark_filter=Paper for the figure.

#include <benchmark/benchmark.h>

#include <filesystem>

#include "oat/experiment/runner.h"

namespace oat::experiment {
namespace {

void RunInFreshDirectory(const ExperimentOptions& options, const char* name) {
  const std::filesystem::path dir = std::filesystem::temp_directory_path() / name;
  std::filesystem::remove_all(dir);
  const ExperimentSummary summary =
      RunExperiment(options, dir.string(), {}, "experiment_benchmark");
  if (summary.failed > 0) throw std::runtime_error(std::to_string(summary.failed) + " runs failed");
  std::filesystem::remove_all(dir);
}

void BM_PaperExperiment(benchmark::State& state) {
  ExperimentOptions options;  // six trials; 4, 40, 400 landmarks
  options.methods.resize(static_cast<size_t>(state.range(0)));
  for (auto _ : state) RunInFreshDirectory(options, "oat_benchmark_paper");
  state.counters["runs"] = static_cast<double>(RunList(options).size());
}
BENCHMARK(BM_PaperExperiment)
    ->Arg(4)
    ->Arg(6)
    ->Iterations(1)
    ->Unit(benchmark::kSecond)
    ->UseRealTime();

void BM_TinyExperiment(benchmark::State& state) {
  ExperimentOptions options;
  options.trials = 1;
  options.landmark_levels = {4, 40};
  options.methods.resize(2);  // random, MMA
  options.random_trajectory.num_control_points = 11;
  for (auto _ : state) RunInFreshDirectory(options, "oat_benchmark_tiny");
}
BENCHMARK(BM_TinyExperiment)->Unit(benchmark::kMillisecond)->UseRealTime();

}  // namespace
}  // namespace oat::experiment

BENCHMARK_MAIN();
