oat_module(model DEPS oat::sensor oat::common)

# -O1: the nested autodiff templates take minutes to compile at -O3, and the tests run in
# seconds either way.
oat_test(model_test HEAVY SOURCES model_test.cc DEPS oat::model COMPILE_OPTIONS -O1)
oat_test(model_dynamics_test SOURCES imu_error_dynamics_test.cc DEPS oat::model)
