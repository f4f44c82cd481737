# libFuzzer targets for every parser (fuzz/README.md): with OAT_FUZZ=ON (clang only), each
# target is built with -fsanitize=fuzzer on top of the build's sanitizers, the parsing
# modules are compiled with libFuzzer's coverage instrumentation, and CTest runs each target
# for OAT_FUZZ_SECONDS from its seed corpus (label "fuzz").
if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
  message(FATAL_ERROR "OAT_FUZZ=ON needs clang (libFuzzer): -DCMAKE_CXX_COMPILER=clang++-14")
endif()
set(OAT_FUZZ_SECONDS 15 CACHE STRING "How long CTest runs each fuzz target [s]")

# libFuzzer's coverage instrumentation (which guides it) where the parsers live: the YAML and
# CSV layers, trajectories, datasets and the configuration readers. Not on the math and the
# filters: their comparisons would be traced too, and the unit tests that share this build
# would run far slower. These modules compile without the precompiled header, which is built
# with the other flags.
foreach(module common spline trajectory sensor)
  set_target_properties(oat_${module} PROPERTIES DISABLE_PRECOMPILE_HEADERS ON)
  target_compile_options(oat_${module} PRIVATE -fsanitize=fuzzer-no-link)
endforeach()
# The configuration readers that are not field lists (those are templates, instrumented in
# the fuzzer's own file): each in the module that owns its section.
foreach(reader experiment/experiment_file estimation/estimator objective/observability_section)
  get_filename_component(module ${reader} DIRECTORY)
  set_property(SOURCE ${PROJECT_SOURCE_DIR}/oat/${reader}.cc TARGET_DIRECTORY oat_${module}
               APPEND PROPERTY COMPILE_OPTIONS -fsanitize=fuzzer-no-link)
  set_property(SOURCE ${PROJECT_SOURCE_DIR}/oat/${reader}.cc TARGET_DIRECTORY oat_${module}
               PROPERTY SKIP_PRECOMPILE_HEADERS ON)
endforeach()


function(oat_fuzz_target name)
  cmake_parse_arguments(ARG "" "" "DEPS" ${ARGN})
  add_executable(${name}_fuzzer ${name}_fuzzer.cc)
  target_link_libraries(${name}_fuzzer PRIVATE ${ARG_DEPS} oat_build_flags)
  target_compile_options(${name}_fuzzer PRIVATE -fsanitize=fuzzer)
  target_link_options(${name}_fuzzer PRIVATE -fsanitize=fuzzer)
  set(work ${CMAKE_CURRENT_BINARY_DIR}/${name}_corpus)
  # New inputs go to the build tree's corpus (the first directory); the seeds stay as they are.
  add_test(NAME ${name}_fuzz
           COMMAND ${CMAKE_COMMAND} -E env ASAN_OPTIONS=detect_leaks=1
                   $<TARGET_FILE:${name}_fuzzer> -max_total_time=${OAT_FUZZ_SECONDS}
                   -timeout=10 -rss_limit_mb=2048 -max_len=65536 -print_final_stats=1
                   -artifact_prefix=${CMAKE_CURRENT_BINARY_DIR}/${name}_ ${work}
                   ${CMAKE_CURRENT_SOURCE_DIR}/corpus/${name})
  set_tests_properties(${name}_fuzz PROPERTIES LABELS fuzz TIMEOUT 300
                       FIXTURES_REQUIRED fuzz_corpus_dirs)
endfunction()

add_test(NAME fuzz_corpus_dirs
         COMMAND ${CMAKE_COMMAND} -E make_directory ${CMAKE_CURRENT_BINARY_DIR}/trajectory_corpus
                 ${CMAKE_CURRENT_BINARY_DIR}/config_corpus ${CMAKE_CURRENT_BINARY_DIR}/dataset_corpus
                 ${CMAKE_CURRENT_BINARY_DIR}/estimate_corpus
                 ${CMAKE_CURRENT_BINARY_DIR}/journal_corpus
                 ${CMAKE_CURRENT_BINARY_DIR}/kalibr_corpus)
set_tests_properties(fuzz_corpus_dirs PROPERTIES FIXTURES_SETUP fuzz_corpus_dirs LABELS fuzz)

oat_fuzz_target(trajectory DEPS oat::trajectory)
oat_fuzz_target(config DEPS oat::experiment)
oat_fuzz_target(dataset DEPS oat::sensor)
oat_fuzz_target(estimate DEPS oat::estimation)
oat_fuzz_target(journal DEPS oat::common)
oat_fuzz_target(kalibr DEPS oat::sensor)
