# The observability objective of a quadrotor's flat-output trajectory: the flatness map,
# the sensor rig and the windows around the generic machinery of oat/observability.
oat_module(objective SOURCES trajectory_objective.cc window_information.cc observability_section.cc
           DEPS oat::observability oat::trajectory oat::sensor NO_PRECOMPILED_HEADERS)

# The implementation before issue 13 (test_reference.h), the reference of the tests and the
# benchmarks, compiled once for both; the library does not offer it.
if(OAT_BUILD_TESTS OR OAT_BUILD_BENCHMARKS)
  add_library(oat_objective_test_reference STATIC test_reference.cc)
  target_link_libraries(oat_objective_test_reference PUBLIC oat::objective
                                                     PRIVATE oat_build_flags)
endif()

# -O1: these templates take minutes to compile at -O3, and the tests run in seconds either way.
oat_test(objective_test HEAVY SOURCES trajectory_objective_test.cc window_information_test.cc
         DEPS oat_objective_test_reference COMPILE_OPTIONS -O1)
# The configuration section's reader: light, so outside the heavy test.
oat_test(observability_section_test SOURCES observability_section_test.cc DEPS oat::objective)
oat_benchmark(objective_benchmark SOURCES objective_benchmark.cc
              DEPS oat_objective_test_reference)
