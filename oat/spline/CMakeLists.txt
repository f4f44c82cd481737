oat_module(spline SOURCES uniform_bspline.cc DEPS oat::common)

oat_test(spline_test SOURCES uniform_bspline_test.cc DEPS oat::spline)
oat_benchmark(spline_benchmark SOURCES uniform_bspline_benchmark.cc DEPS oat::spline)
