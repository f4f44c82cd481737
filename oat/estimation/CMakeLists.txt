oat_module(estimation
  SOURCES chi_squared.cc estimate.cc estimate_io.cc estimator.cc evaluation.cc msckf.cc pose_ekf.cc
          propagator.cc state.cc triangulation.cc updater.cc
  DEPS oat::sensor oat::common)

# Tests may use oat::trajectory for their synthetic trajectory (test_datasets.h); the
# library itself may not.
oat_test(estimation_test
  SOURCES chi_squared_test.cc estimate_io_test.cc evaluation_test.cc msckf_test.cc
          pose_ekf_test.cc propagator_test.cc test_datasets.cc triangulation_test.cc
          updater_test.cc
  DEPS oat::estimation oat::trajectory)
oat_benchmark(estimation_benchmark SOURCES estimation_benchmark.cc test_datasets.cc
  DEPS oat::estimation oat::trajectory SMOKE_FILTER "/4$")
