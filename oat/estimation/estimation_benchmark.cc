// docs/benchmarks.md target 6 (the estimator's share): MSCKF time per second of data at 4, 40 and
// 400 landmarks per frame, stereo at 10 Hz, IMU at 400 Hz, on a 6 s synthetic dataset
// (test_datasets.h: exciting trajectory, noisy IMU and pixels, perturbed T_IC), generated
// once per landmark count outside the timed loop. The counter `s_per_data_s` is the
// estimator's wall time per second of data (the budget is ≤ 0.05); `realtime_factor` its
// inverse. BM_PoseEkf is the pose-sensor EKF on the same trajectory.
#include <benchmark/benchmark.h>

#include <map>

#include "oat/estimation/msckf.h"
#include "oat/estimation/pose_ekf.h"
#include "oat/estimation/test_datasets.h"

namespace {

using oat::estimation::testing::MakeSyntheticDataset;
using oat::estimation::testing::SyntheticOptions;

const oat::sensor::Dataset& Dataset(int landmarks, oat::sensor::SensorMode mode) {
  static std::map<std::pair<int, int>, oat::sensor::Dataset> cache;
  const auto key = std::make_pair(landmarks, static_cast<int>(mode));
  auto it = cache.find(key);
  if (it == cache.end()) {
    SyntheticOptions options;
    options.landmarks_per_frame = landmarks;
    options.mode = mode;
    it = cache.emplace(key, MakeSyntheticDataset(options)).first;
  }
  return it->second;
}

void SetCounters(benchmark::State& state, const oat::sensor::Dataset& d) {
  const double data_seconds = d.imu.back().t - d.imu.front().t;
  state.counters["s_per_data_s"] =
      benchmark::Counter(data_seconds * static_cast<double>(state.iterations()),
                         benchmark::Counter::kIsRate | benchmark::Counter::kInvert);
  state.counters["realtime_factor"] = benchmark::Counter(
      data_seconds * static_cast<double>(state.iterations()), benchmark::Counter::kIsRate);
}

void BM_Msckf(benchmark::State& state) {
  const oat::sensor::Dataset& d =
      Dataset(static_cast<int>(state.range(0)), oat::sensor::SensorMode::kStereo);
  const oat::estimation::InitialState initial = oat::estimation::InitialStateFromGroundTruth(d);
  const oat::estimation::MsckfOptions options;
  for (auto _ : state) {
    benchmark::DoNotOptimize(oat::estimation::RunMsckf(d, options, initial));
  }
  SetCounters(state, d);
}
BENCHMARK(BM_Msckf)->Arg(4)->Arg(40)->Arg(400)->Unit(benchmark::kMillisecond);

void BM_PoseEkf(benchmark::State& state) {
  const oat::sensor::Dataset& d = Dataset(0, oat::sensor::SensorMode::kPose);
  const oat::estimation::InitialState initial = oat::estimation::InitialStateFromGroundTruth(d);
  const oat::estimation::PoseEkfOptions options;
  for (auto _ : state) {
    benchmark::DoNotOptimize(oat::estimation::RunPoseEkf(d, options, initial));
  }
  SetCounters(state, d);
}
BENCHMARK(BM_PoseEkf)->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
