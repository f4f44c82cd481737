oat_module(observability SOURCES information.cc metrics.cc trajectory_objective.cc weights.cc DEPS oat::model oat::trajectory)

if(OAT_HEAVY_TESTS)
  oat_test(observability_test SOURCES information_test.cc lie_derivatives_test.cc metrics_test.cc trajectory_objective_test.cc DEPS oat::observability)
  # -O1: these templates take minutes to compile at -O3, and the tests run in seconds either way.
  target_compile_options(observability_test PRIVATE -O1)
endif()
oat_benchmark(observability_benchmark SOURCES observability_benchmark.cc DEPS oat::observability)
