oat_module(model DEPS oat::common)

oat_test(model_test SOURCES model_test.cc DEPS oat::model)
