oat_module(common SOURCES file_io.cc DEPS Eigen3::Eigen)

oat_test(common_test SOURCES so3_test.cc file_io_test.cc DEPS oat::common)
