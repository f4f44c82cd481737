oat_module(trajectory
  SOURCES acceleration_cost.cc motion_constraints.cc random_trajectory.cc sampling.cc trajectory_io.cc
  DEPS oat::spline oat::common)

oat_test(trajectory_test
  SOURCES flatness_test.cc motion_constraints_test.cc random_trajectory_test.cc sampling_test.cc trajectory_io_test.cc
          options_yaml_test.cc
  DEPS oat::trajectory)
oat_benchmark(trajectory_benchmark SOURCES flatness_benchmark.cc DEPS oat::trajectory
              SMOKE_FILTER "BM_Flatness|BM_CostMatchedDraw/0")
