// One flatness sample of the default trajectory: spline derivatives up to snap, then the
// flatness map (attitude, angular velocity and acceleration, IMU input); one cost-matched
// random draw.
#include <benchmark/benchmark.h>

#include "oat/trajectory/acceleration_cost.h"
#include "oat/trajectory/random_trajectory.h"

namespace {

void BM_FlatnessSample(benchmark::State& state) {
  const oat::FlatTrajectory<double> traj =
      oat::GenerateRandomTrajectory(oat::RandomTrajectoryOptions{}).trajectory;
  double t = traj.t0();
  for (auto _ : state) {
    benchmark::DoNotOptimize(traj.StateAt(t));
    t += 0.0137;
    if (t > traj.t_end()) t = traj.t0();
  }
}
BENCHMARK(BM_FlatnessSample);

void BM_FlatnessMapOnly(benchmark::State& state) {
  const oat::FlatTrajectory<double> traj =
      oat::GenerateRandomTrajectory(oat::RandomTrajectoryOptions{}).trajectory;
  oat::FlatOutputDerivatives<double> y = traj.FlatOutputsAt(2.1);
  for (auto _ : state) {
    benchmark::DoNotOptimize(y);  // the compiler may not treat y as constant
    benchmark::DoNotOptimize(oat::FlatnessMap(y));
  }
}
BENCHMARK(BM_FlatnessMapOnly);

// One cost-matched draw of configs/study.yaml (random_x4: 4 × the random trajectory's knot
// acceleration cost, the default 20 000 burn-in steps), seeds 0 … 9 of the random trajectory;
// counter: the steps taken to reach the cost shell.
void BM_CostMatchedDraw(benchmark::State& state) {
  oat::RandomTrajectoryOptions random;
  random.seed = static_cast<std::uint64_t>(state.range(0));
  const oat::RandomTrajectory r = oat::GenerateRandomTrajectory(random);
  oat::CostMatchedOptions options;
  options.target_cost = 4.0 * oat::KnotAccelerationCost(r.trajectory);
  int approach = 0;
  for (auto _ : state) {
    approach = oat::SampleCostMatchedTrajectory(r.trajectory, r.trajectory, r.start, r.end,
                                                random.limits, options)
                   .approach_steps;
  }
  state.counters["approach_steps"] = approach;
}
BENCHMARK(BM_CostMatchedDraw)->DenseRange(0, 9)->Iterations(1)->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
