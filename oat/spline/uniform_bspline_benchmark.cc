// Spline evaluation cost: value and three derivatives of the default R^4 trajectory spline
// (order 5, 15 control points, 0.5 s).
#include <benchmark/benchmark.h>

#include "oat/spline/uniform_bspline.h"

namespace {

oat::UniformBSpline<double, 4> DefaultSpline() {
  Eigen::Matrix<double, 4, 15> c;
  for (int i = 0; i < c.size(); ++i) c.data()[i] = std::sin(0.7 * i);
  return {5, 0.0, 0.5, c};
}

void BM_SplineValueAndThreeDerivatives(benchmark::State& state) {
  const auto spline = DefaultSpline();
  double t = 0.0;
  for (auto _ : state) {
    benchmark::DoNotOptimize(spline.EvaluateUpTo(t, 3));
    t += 0.01;
    if (t > spline.t_end()) t = 0.0;
  }
}
BENCHMARK(BM_SplineValueAndThreeDerivatives);

void BM_SplineValue(benchmark::State& state) {
  const auto spline = DefaultSpline();
  double t = 0.0;
  for (auto _ : state) {
    benchmark::DoNotOptimize(spline.Evaluate(t));
    t += 0.01;
    if (t > spline.t_end()) t = 0.0;
  }
}
BENCHMARK(BM_SplineValue);

}  // namespace

BENCHMARK_MAIN();
