// One flatness sample of the default trajectory: spline derivatives up to snap, then the
// flatness map (attitude, angular velocity and acceleration, IMU input).
#include <benchmark/benchmark.h>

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

}  // namespace

BENCHMARK_MAIN();
