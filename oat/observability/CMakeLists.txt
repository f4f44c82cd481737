oat_module(observability SOURCES information.cc metrics.cc trajectory_objective.cc
                                  visual_inertial_observability.cc weights.cc
           DEPS oat::model oat::trajectory NO_PRECOMPILED_HEADERS)

# -O1: these templates take minutes to compile at -O3, and the tests run in seconds either way.
oat_test(observability_test HEAVY
         SOURCES information_test.cc lie_derivatives_test.cc metrics_test.cc
                 trajectory_objective_test.cc
         DEPS oat::observability COMPILE_OPTIONS -O1)
oat_benchmark(observability_benchmark SOURCES observability_benchmark.cc DEPS oat::observability)
