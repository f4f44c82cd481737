# Helpers that keep each module's CMakeLists.txt to a list of its files.

# oat_module(NAME [SOURCES ...] [DEPS ...] [PRIVATE_DEPS ...])
# Defines library oat_NAME with alias oat::NAME, installs it and its headers.
# A module without sources is an INTERFACE (header-only) library.
function(oat_module name)
  cmake_parse_arguments(ARG "" "" "SOURCES;DEPS;PRIVATE_DEPS" ${ARGN})
  set(target oat_${name})
  if(ARG_SOURCES)
    add_library(${target} ${ARG_SOURCES})
    target_include_directories(${target} PUBLIC $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}>
                                                $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
    target_link_libraries(${target} PUBLIC ${ARG_DEPS} PRIVATE ${ARG_PRIVATE_DEPS}
                                                               $<BUILD_INTERFACE:oat_build_flags>)
    target_compile_features(${target} PUBLIC cxx_std_20)
    set_target_properties(${target} PROPERTIES EXPORT_NAME ${name} POSITION_INDEPENDENT_CODE ON)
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
  install(DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR}/ DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/${rel}
          FILES_MATCHING PATTERN "*.h" PATTERN "test_*.h" EXCLUDE)
endfunction()

# oat_test(NAME SOURCES... DEPS ...): a GoogleTest program registered with CTest.
function(oat_test name)
  if(NOT OAT_BUILD_TESTS)
    return()
  endif()
  cmake_parse_arguments(ARG "" "" "SOURCES;DEPS" ${ARGN})
  add_executable(${name} ${ARG_SOURCES})
  target_link_libraries(${name} PRIVATE ${ARG_DEPS} GTest::gtest GTest::gtest_main oat_build_flags)
  gtest_discover_tests(${name} DISCOVERY_MODE PRE_TEST
                       PROPERTIES ENVIRONMENT "OAT_SOURCE_DIR=${PROJECT_SOURCE_DIR}")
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
  if(NOT ARG_SMOKE_FILTER)
    set(ARG_SMOKE_FILTER ".")
  endif()
  if(OAT_BUILD_TESTS)
    add_test(NAME ${name}_smoke COMMAND ${name} --benchmark_min_time=0.001
                                        --benchmark_filter=${ARG_SMOKE_FILTER})
    set_tests_properties(${name}_smoke PROPERTIES LABELS benchmark)
  endif()
endfunction()
