oat_module(model DEPS oat::common)

if(OAT_HEAVY_TESTS)
  oat_test(model_test SOURCES model_test.cc DEPS oat::model)
  target_compile_options(model_test PRIVATE -O1)
endif()
