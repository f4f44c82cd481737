# Helpers that keep each module's CMakeLists.txt to a list of its files.

# The third-party and standard headers that most of OAT's translation units include. They are
# precompiled once per build, in two flavours: oat_pch for the libraries, benchmarks and
# the CLI, and oat_test_pch (the same plus GoogleTest) for the tests. Every target of the
# project reuses one of them, so all are compiled with the same flags (oat_build_flags).
set(OAT_PCH_HEADERS <algorithm> <array> <cmath> <filesystem> <limits> <map> <memory> <set>
    <sstream> <string> <string_view> <vector> <Eigen/Core> <Eigen/Cholesky> <Eigen/Geometry>
    <Eigen/LU> <yaml-cpp/yaml.h>)

function(oat_precompiled_header_targets)
  if(NOT OAT_PRECOMPILED_HEADERS)
    return()
  endif()
  set(source ${PROJECT_BINARY_DIR}/oat_pch.cc)
  file(CONFIGURE OUTPUT ${source} CONTENT "// Holds the precompiled headers (cmake/OatHelpers.cmake).\n")
  add_library(oat_pch OBJECT ${source})
  target_link_libraries(oat_pch PRIVATE Eigen3::Eigen yaml-cpp oat_build_flags)
  target_precompile_headers(oat_pch PRIVATE ${OAT_PCH_HEADERS})
  # Only the GoogleTest programs use it: a release pass with OAT_UNIT_TESTS=OFF does not
  # compile it (27 s of CPU for nothing, scripts/test.sh).
  if(OAT_BUILD_TESTS AND OAT_UNIT_TESTS)
    add_library(oat_test_pch OBJECT ${source})
    target_link_libraries(oat_test_pch PRIVATE Eigen3::Eigen yaml-cpp GTest::gtest GTest::gmock
                                               oat_build_flags)
    target_precompile_headers(oat_test_pch PRIVATE ${OAT_PCH_HEADERS} <gtest/gtest.h>
                              <gmock/gmock.h>)
    # Compiled as the tests that use it are (oat_test: not instrumented).
    set_target_properties(oat_test_pch PROPERTIES OAT_UNINSTRUMENTED ON)
  endif()
endfunction()

# oat_use_precompiled_headers(TARGET FLAVOUR): TARGET reuses oat_pch or oat_test_pch.
function(oat_use_precompiled_headers target flavour)
  if(OAT_PRECOMPILED_HEADERS)
    target_precompile_headers(${target} REUSE_FROM ${flavour})
  endif()
endfunction()

# oat_module(NAME [SOURCES ...] [DEPS ...] [PRIVATE_DEPS ...] [PRIVATE_HEADERS ...]
#            [NO_PRECOMPILED_HEADERS])
# Defines library oat_NAME with alias oat::NAME, installs it and its headers, except
# PRIVATE_HEADERS: the library's and its tests' own headers that include a private
# dependency, which an installed consumer could not compile.
# A module without sources is an INTERFACE (header-only) library. NO_PRECOMPILED_HEADERS is
# for sources dominated by autodiff template instantiation, which GCC compiles 5-25 % more
# slowly with a large precompiled header loaded (docs/building.md).
function(oat_module name)
  cmake_parse_arguments(ARG "NO_PRECOMPILED_HEADERS" "" "SOURCES;DEPS;PRIVATE_DEPS;PRIVATE_HEADERS"
                        ${ARGN})
  set(target oat_${name})
  if(ARG_SOURCES)
    add_library(${target} ${ARG_SOURCES})
    target_include_directories(${target} PUBLIC $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}>
                                                $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
    target_link_libraries(${target} PUBLIC ${ARG_DEPS} PRIVATE ${ARG_PRIVATE_DEPS}
                                                               $<BUILD_INTERFACE:oat_build_flags>)
    target_compile_features(${target} PUBLIC cxx_std_20)
    set_target_properties(${target} PROPERTIES EXPORT_NAME ${name} POSITION_INDEPENDENT_CODE ON)
    if(ARG_NO_PRECOMPILED_HEADERS)
      # Nor in unity batches: each of these files is heavy enough alone, and batching them
      # would leave one core idle at the end of a build.
      set_target_properties(${target} PROPERTIES UNITY_BUILD OFF)
    else()
      oat_use_precompiled_headers(${target} oat_pch)
    endif()
  else()
    add_library(${target} INTERFACE)
    target_include_directories(${target} INTERFACE $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}>
                                                   $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
    target_link_libraries(${target} INTERFACE ${ARG_DEPS})
    target_compile_features(${target} INTERFACE cxx_std_20)
    set_target_properties(${target} PROPERTIES EXPORT_NAME ${name})
  endif()
  add_library(oat::${name} ALIAS ${target})
  install(TARGETS ${target} EXPORT oatTargets)
  file(RELATIVE_PATH rel ${PROJECT_SOURCE_DIR} ${CMAKE_CURRENT_SOURCE_DIR})
  set(excluded)
  foreach(header IN LISTS ARG_PRIVATE_HEADERS)
    list(APPEND excluded PATTERN ${header} EXCLUDE)
  endforeach()
  install(DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR}/ DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/${rel}
          FILES_MATCHING PATTERN "*.h" PATTERN "test_*.h" EXCLUDE ${excluded})
endfunction()

# oat_test(NAME SOURCES... DEPS ... [COMPILE_OPTIONS ...] [HEAVY]): a GoogleTest program
# registered with CTest (unless OAT_UNIT_TESTS=OFF). HEAVY marks the autodiff-template-heavy
# programs: OAT_HEAVY_TESTS=OFF leaves them out, and they use no precompiled header (see oat_module). Under OAT_SANITIZE
# test programs carry no debug info. COMPILE_OPTIONS are
# added after the build type's flags (for example -O1).
function(oat_test name)
  cmake_parse_arguments(ARG "HEAVY" "" "SOURCES;DEPS;COMPILE_OPTIONS" ${ARGN})
  if(NOT OAT_BUILD_TESTS OR NOT OAT_UNIT_TESTS OR (ARG_HEAVY AND NOT OAT_HEAVY_TESTS))
    return()
  endif()
  add_executable(${name} ${ARG_SOURCES})
  target_link_libraries(${name} PRIVATE ${ARG_DEPS} GTest::gtest GTest::gtest_main oat_build_flags)
  target_compile_options(${name} PRIVATE ${ARG_COMPILE_OPTIONS})
  if(OAT_SANITIZE)
    # No debug info for the test programs under the sanitizers: it costs a fifth of their
    # compile time (information_test.cc: 80.5 -> 62.7 s); a report names the functions of
    # its stack by their symbols.
    target_compile_options(${name} PRIVATE -g0)
    # The test programs' own code is not instrumented; the library, the CLI and the fuzz
    # targets are, and every test runs against the instrumented library with the sanitizers'
    # runtime (heap checks, leaks) linked in. Instrumenting the tests' own code cost a third
    # of the sanitizer build's compile time (issues 16 and 18, docs/building.md). The
    # interface's flags are left out by this property: a -fno-sanitize of the test's own
    # would come before them on the command line and lose.
    set_target_properties(${name} PROPERTIES OAT_UNINSTRUMENTED ON)
  endif()
  if(ARG_HEAVY)
    set_target_properties(${name} PROPERTIES UNITY_BUILD OFF)
  else()
    oat_use_precompiled_headers(${name} oat_test_pch)
  endif()
  gtest_discover_tests(${name} DISCOVERY_MODE PRE_TEST
                       PROPERTIES ENVIRONMENT "OAT_SOURCE_DIR=${PROJECT_SOURCE_DIR}"
                                  LABELS ${name})
endfunction()

# oat_benchmark(NAME SOURCES... DEPS ... [SMOKE_FILTER regex]): a Google Benchmark program.
# CTest runs each one briefly (label "benchmark"), restricted to SMOKE_FILTER if given, so
# that a broken benchmark is caught; timings come from running the program itself, see
# docs/benchmarks.md.
function(oat_benchmark name)
  if(NOT OAT_BUILD_BENCHMARKS)
    return()
  endif()
  cmake_parse_arguments(ARG "" "SMOKE_FILTER" "SOURCES;DEPS" ${ARGN})
  add_executable(${name} ${ARG_SOURCES})
  target_link_libraries(${name} PRIVATE ${ARG_DEPS} benchmark::benchmark oat_build_flags)
  oat_use_precompiled_headers(${name} oat_pch)
  if(NOT ARG_SMOKE_FILTER)
    set(ARG_SMOKE_FILTER ".")
  endif()
  if(OAT_BUILD_TESTS)
    add_test(NAME ${name}_smoke COMMAND ${name} --benchmark_min_time=0.001
                                        --benchmark_filter=${ARG_SMOKE_FILTER})
    set_tests_properties(${name}_smoke PROPERTIES LABELS benchmark)
  endif()
endfunction()
