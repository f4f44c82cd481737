add_executable(oat main.cc commands.cc metric_command.cc optimize_command.cc simulate_command.cc estimate_command.cc
                   experiment_command.cc defaults_command.cc observability_flags.cc rig_command.cc
                   trajectory_commands.cc)
target_link_libraries(oat PRIVATE oat::experiment oat::estimation oat::sim oat::sensor oat::planning oat::objective oat::observability oat::trajectory CLI11::CLI11
                                  oat_build_flags)
if(OAT_PRECOMPILED_HEADERS)
  # Its own precompiled header: CLI11 is header-only and the slowest header to parse.
  target_precompile_headers(oat PRIVATE ${OAT_PCH_HEADERS} <CLI/CLI.hpp>)
endif()
# The experiment's statistics and figures are `python3 -m oat.study` (docs/experiment_statistics.md),
# run from the build tree's package when it is built, else from the installed one.
if(OAT_PYTHON)
  target_compile_definitions(
    oat PRIVATE OAT_PYTHON_PACKAGE_DIR="${PROJECT_BINARY_DIR}/python"
                OAT_INSTALLED_PYTHON_PACKAGE_DIR="${CMAKE_INSTALL_PREFIX}/${OAT_PYTHON_INSTALL_DIR}")
endif()
install(TARGETS oat)

if(OAT_BUILD_TESTS)
  # End-to-end checks of the command line: exit codes, files written, error messages.
  add_test(NAME cli_test COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli_test.sh $<TARGET_FILE:oat>
                                ${PROJECT_SOURCE_DIR})
  set_tests_properties(cli_test PROPERTIES COST 1000)
  # oat rig import / export --kalibr on examples/kalibr/, and the imported rig in use.
  add_test(NAME rig_cli_test COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/rig_test.sh $<TARGET_FILE:oat>
                                     ${PROJECT_SOURCE_DIR})
  # The experiment end to end (files, kill and resume, GNU parallel shards and merge) and the
  # hardening cases (bounds, atomic results, the experiment's lock: docs/file_formats.md)
  # check files, messages and exit codes, the same in either build: the release pass runs
  # them. Under the sanitizers, cli_test drives every command once, and the runner, the
  # atomic units and the lock are unit-tested and the parsers fuzzed (docs/building.md).
  if(NOT OAT_SANITIZE)
    add_test(NAME experiment_cli_test COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/experiment_test.sh
                                              $<TARGET_FILE:oat>)
    add_test(NAME hardening_cli_test COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/hardening_test.sh
                                             $<TARGET_FILE:oat>)
    # The low and unclear cases of issue 28, a line each (a few seconds).
    add_test(NAME hardening_cases_cli_test
             COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/hardening_cases_test.sh $<TARGET_FILE:oat>)
    # Issue 28's bounds that bound memory (docs/file_formats.md, "Limits"; a few seconds).
    add_test(NAME hardening_bounds_cli_test
             COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/hardening_bounds_test.sh $<TARGET_FILE:oat>)
    set_tests_properties(experiment_cli_test hardening_cli_test hardening_cases_cli_test
                         hardening_bounds_cli_test PROPERTIES COST 1000)
  endif()
endif()
