// Simulation speed (docs/benchmarks.md: simulate + estimate at 400 landmarks per frame must run at
// least 10× faster than real time). Reports wall time per run of the default random
// trajectory (5.5 s of flight) and "flight_s_per_s", the real-time factor.

#include <benchmark/benchmark.h>

#include "oat/sim/simulator.h"
#include "oat/trajectory/random_trajectory.h"

namespace oat::sim {
namespace {

void BM_SimulateDefaultRandomTrajectory(benchmark::State& state) {
  const FlatTrajectory<double> trajectory = GenerateRandomTrajectory({}).trajectory;
  SimulationOptions options;
  options.camera.landmarks_per_frame = static_cast<int>(state.range(0));
  for (auto _ : state) {
    SimulationResult result = Simulate(trajectory, options);
    benchmark::DoNotOptimize(result.dataset.frames.data());
  }
  state.counters["flight_s_per_s"] =
      benchmark::Counter(trajectory.duration(), benchmark::Counter::kIsIterationInvariantRate);
}
BENCHMARK(BM_SimulateDefaultRandomTrajectory)
    ->Arg(4)
    ->Arg(40)
    ->Arg(400)
    ->Unit(benchmark::kMillisecond);

void BM_VehicleStep(benchmark::State& state) {
  QuadrotorVehicle vehicle;
  vehicle.Reset({0, 0, 2}, Eigen::Quaterniond::Identity(), Eigen::Vector3d::Zero(),
                Eigen::Vector3d::Zero(), Eigen::Vector4d::Constant(453.0));
  for (auto _ : state) {
    vehicle.Step();
    benchmark::DoNotOptimize(vehicle.rotor_speeds().data());
  }
}
BENCHMARK(BM_VehicleStep);

}  // namespace
}  // namespace oat::sim

BENCHMARK_MAIN();
