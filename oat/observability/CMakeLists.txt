oat_module(observability SOURCES information.cc metrics.cc trajectory_objective.cc weights.cc DEPS oat::model oat::trajectory)

oat_test(observability_test SOURCES information_test.cc lie_derivatives_test.cc metrics_test.cc trajectory_objective_test.cc DEPS oat::observability)
oat_benchmark(observability_benchmark SOURCES observability_benchmark.cc DEPS oat::observability)
