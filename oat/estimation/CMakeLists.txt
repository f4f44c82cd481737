oat_module(estimation
  SOURCES batch_estimator.cc chi_squared.cc estimate.cc estimate_io.cc estimator.cc evaluation.cc
          feature_model.cc filter_driver.cc msckf.cc pose_ekf.cc preintegration.cc propagator.cc state.cc
          triangulation.cc updater.cc
  DEPS oat::model oat::sensor oat::common
  PRIVATE_DEPS Ceres::ceres
  PRIVATE_HEADERS batch_steps.h)
# Ceres's automatic differentiation makes the batch estimator the module's heaviest file: alone,
# so that the other core compiles the rest meanwhile.
set_source_files_properties(batch_estimator.cc PROPERTIES SKIP_UNITY_BUILD_INCLUSION ON)

# The synthetic datasets of the tests and benchmarks, compiled once for both. They may use
# oat::trajectory for their synthetic trajectory (test_datasets.h); the library may not.
if(OAT_BUILD_TESTS OR OAT_BUILD_BENCHMARKS)
  add_library(oat_estimation_test_datasets STATIC test_datasets.cc)
  target_link_libraries(oat_estimation_test_datasets PUBLIC oat::estimation oat::trajectory
                                                     PRIVATE oat_build_flags)
  oat_use_precompiled_headers(oat_estimation_test_datasets oat_pch)
endif()
oat_test(estimation_test
  SOURCES batch_estimator_test.cc batch_steps_test.cc chi_squared_test.cc estimate_io_test.cc
          estimator_section_test.cc evaluation_test.cc feature_model_test.cc msckf_test.cc
          msckf_time_offset_test.cc pose_ekf_test.cc rolling_shutter_test.cc
          preintegration_test.cc propagator_test.cc triangulation_test.cc updater_test.cc
  DEPS oat_estimation_test_datasets Ceres::ceres GTest::gmock)
if(TARGET estimation_test)
  # Two unity batches instead of one: the single batch of all the files was the longest
  # compile of the build (about 90 s under the sanitizers), with the other core idle.
  set_target_properties(estimation_test PROPERTIES UNITY_BUILD_BATCH_SIZE 4)
endif()
oat_benchmark(estimation_benchmark SOURCES estimation_benchmark.cc
  DEPS oat_estimation_test_datasets SMOKE_FILTER "/4$")
# The batch estimator on the simulator's default flight (docs/benchmarks.md target 9): the
# benchmark, not the library, flies it with oat/sim.
oat_benchmark(batch_benchmark SOURCES batch_benchmark.cc DEPS oat::estimation oat::sim oat::trajectory
  SMOKE_FILTER "BM_BatchSolve/40$")
