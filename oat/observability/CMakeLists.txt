oat_module(observability SOURCES imu_interval_filter.cc information.cc landmark_information.cc metrics.cc visual_inertial_observability.cc weights.cc
           DEPS oat::model NO_PRECOMPILED_HEADERS)

# -O1: these templates take minutes to compile at -O3, and the tests run in seconds either way.
oat_test(observability_test HEAVY
         SOURCES information_test.cc landmark_time_offset_test.cc lie_derivatives_test.cc
                 metrics_test.cc
         DEPS oat::observability COMPILE_OPTIONS -O1)
