# The observability objective of a quadrotor's flat-output trajectory: the flatness map,
# the sensor rig and the windows around the generic machinery of oat/observability.
oat_module(objective SOURCES trajectory_objective.cc observability_section.cc
           DEPS oat::observability oat::trajectory oat::sensor NO_PRECOMPILED_HEADERS)

# -O1: these templates take minutes to compile at -O3, and the tests run in seconds either way.
oat_test(objective_test HEAVY SOURCES trajectory_objective_test.cc DEPS oat::objective
         COMPILE_OPTIONS -O1)
# The configuration section's reader: light, so outside the heavy test.
oat_test(observability_section_test SOURCES observability_section_test.cc DEPS oat::objective)
oat_benchmark(objective_benchmark SOURCES objective_benchmark.cc DEPS oat::objective)
