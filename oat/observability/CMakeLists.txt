oat_module(observability DEPS oat::model oat::trajectory)

oat_test(observability_test SOURCES lie_derivatives_test.cc DEPS oat::observability)
