oat_module(common SOURCES csv.cc file_io.cc run_record.cc yaml.cc DEPS Eigen3::Eigen yaml-cpp)

# version.h is generated from the project version.
configure_file(version.h.in ${PROJECT_BINARY_DIR}/include/oat/common/version.h @ONLY)
target_include_directories(oat_common PUBLIC $<BUILD_INTERFACE:${PROJECT_BINARY_DIR}/include>)
install(FILES ${PROJECT_BINARY_DIR}/include/oat/common/version.h
        DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/oat/common)

oat_test(common_test SOURCES so3_test.cc csv_test.cc file_io_test.cc format_test.cc yaml_test.cc
                              autodiff_test.cc random_test.cc test_jacobian_test.cc
         DEPS oat::common)
