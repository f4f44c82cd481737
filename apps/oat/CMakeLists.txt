add_executable(oat main.cc metric_command.cc optimize_command.cc simulate_command.cc
                   trajectory_commands.cc)
target_link_libraries(oat PRIVATE oat::config oat::sim oat::sensor oat::planning oat::observability oat::trajectory CLI11::CLI11
                                  oat_build_flags)
install(TARGETS oat)

if(OAT_BUILD_TESTS)
  # End-to-end checks of the command line: exit codes, files written, error messages.
  add_test(NAME cli_test COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli_test.sh $<TARGET_FILE:oat>
                                ${PROJECT_SOURCE_DIR})
endif()
