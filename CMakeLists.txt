cmake_minimum_required(VERSION 3.22)
project(oat VERSION 0.1.0 LANGUAGES CXX
        DESCRIPTION "Observability-Aware Trajectories: planning and closed-loop evaluation")

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)

if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(OAT_BUILD_TESTS "Build the unit tests" ON)
option(OAT_BUILD_BENCHMARKS "Build the Google Benchmark programs" ON)
# The observability and model tests instantiate nested autodiff templates over the whole
# visual-inertial model and take the longest to compile; OFF leaves them out (for a quick
# local build: scripts/test.sh always builds them, in both passes).
option(OAT_HEAVY_TESTS "Build the template-heavy observability and model tests" ON)
# With OAT_BUILD_TESTS: OFF leaves out every GoogleTest program and keeps the command-line,
# Python and benchmark smoke tests (scripts/test.sh builds the unit tests once, in the
# sanitizer pass; docs/building.md).
option(OAT_UNIT_TESTS "Build the GoogleTest programs" ON)
option(OAT_WERROR "Treat compiler warnings as errors" OFF)
option(OAT_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
# libFuzzer targets for every parser, run briefly by CTest (clang only; fuzz/README.md).
option(OAT_FUZZ "Build and run the libFuzzer targets (needs clang)" OFF)
# Precompiled third-party and standard headers (Eigen, yaml-cpp, GoogleTest, CLI11): 1-3 s
# saved on each ordinary source file (docs/building.md). OAT's own headers are never
# precompiled, so a missing include of one of them still fails to compile.
option(OAT_PRECOMPILED_HEADERS "Precompile the third-party headers" ON)
# The Python package `oat` (pybind11; docs/python.md). Not with OAT_SANITIZE: an
# instrumented extension module needs the sanitizer runtime preloaded into Python.
option(OAT_PYTHON "Build the Python bindings (import oat)" ON)
if(OAT_PYTHON AND OAT_SANITIZE)
  message(STATUS "OAT_PYTHON is off under OAT_SANITIZE")
  set(OAT_PYTHON OFF)
endif()

# Unity builds: each target compiles its sources in batches of up to eight per translation
# unit, which removes the repeated parsing and template instantiation they share
# (docs/building.md has the figures). The autodiff-heavy observability code is compiled one
# file at a time (see oat_module). -DCMAKE_UNITY_BUILD=OFF turns it off.
if(NOT DEFINED CMAKE_UNITY_BUILD)
  set(CMAKE_UNITY_BUILD ON)
endif()

include(GNUInstallDirs)
include(CMakePackageConfigHelpers)

find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(yaml-cpp REQUIRED)
find_package(CLI11 REQUIRED)
find_package(mujoco REQUIRED)
find_package(TBB REQUIRED)
find_package(Ceres 2.1 REQUIRED)

# Warnings and sanitizers apply to our own targets only, through this interface target.
add_library(oat_build_flags INTERFACE)
target_compile_options(oat_build_flags INTERFACE -Wall -Wextra -Wpedantic
                       $<$<BOOL:${OAT_WERROR}>:-Werror>)
# GCC 12's -Wrestrict misfires on std::string concatenation at -O3 (GCC bug 105329).
if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU" AND CMAKE_CXX_COMPILER_VERSION VERSION_LESS 13)
  target_compile_options(oat_build_flags INTERFACE -Wno-restrict)
endif()
if(OAT_SANITIZE)
  # Four UBSan checks are left out; on this Eigen- and template-heavy code they cost more
  # compile time than they add checks (docs/building.md): vptr (OAT makes no polymorphic
  # downcasts), null (AddressSanitizer reports a null dereference with its stack), alignment
  # (Eigen's own alignment assertions are on: the pass is built without NDEBUG) and
  # object-size (an access outside its object, which AddressSanitizer finds on the heap, the
  # stack and in globals; it alone cost 22 % of the compile time, issue 18).
  # A target with the property OAT_UNINSTRUMENTED (the test programs, cmake/OatHelpers.cmake)
  # compiles its own code without them: a -fno-sanitize of its own would come before these
  # interface flags on the command line, and the later flag wins.
  set(oat_sanitize_flags "-fsanitize=address$<COMMA>undefined;-fno-sanitize=vptr$<COMMA>null$<COMMA>alignment$<COMMA>object-size;-fno-sanitize-recover=all")
  target_compile_options(oat_build_flags INTERFACE
                         "$<$<NOT:$<BOOL:$<TARGET_PROPERTY:OAT_UNINSTRUMENTED>>>:${oat_sanitize_flags}>"
                         -fno-omit-frame-pointer)
  target_link_options(oat_build_flags INTERFACE -fsanitize=address,undefined)
endif()
if(OAT_PRECOMPILED_HEADERS)
  # One precompiled header serves libraries and executables only if both are compiled alike:
  # -fPIC for all (the static libraries must be position-independent anyway, for shared
  # consumers; it overrides the executables' default -fPIE). A header that does not match a
  # target's flags is silently ignored by GCC; -Winvalid-pch makes that an error (with
  # OAT_WERROR), so the speed-up cannot quietly vanish.
  target_compile_options(oat_build_flags INTERFACE -fPIC -Winvalid-pch)
endif()

if(OAT_BUILD_TESTS)
  enable_testing()
  find_package(GTest REQUIRED)
  include(GoogleTest)
endif()
if(OAT_BUILD_BENCHMARKS)
  find_package(benchmark REQUIRED)
endif()

list(APPEND CMAKE_MODULE_PATH ${CMAKE_CURRENT_SOURCE_DIR}/cmake)
include(OatHelpers)
oat_precompiled_header_targets()

add_subdirectory(oat)
# Before the CLI, which runs the package's oat.study from where python/ puts it.
if(OAT_PYTHON)
  add_subdirectory(python)
endif()
add_subdirectory(apps/oat)
if(OAT_FUZZ)
  add_subdirectory(fuzz)
endif()

# Installable package: find_package(oat) then link oat::trajectory etc.
install(EXPORT oatTargets NAMESPACE oat:: DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/oat)
configure_package_config_file(cmake/oatConfig.cmake.in ${CMAKE_CURRENT_BINARY_DIR}/oatConfig.cmake
                              INSTALL_DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/oat)
write_basic_package_version_file(${CMAKE_CURRENT_BINARY_DIR}/oatConfigVersion.cmake
                                 COMPATIBILITY SameMinorVersion)
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/oatConfig.cmake
              ${CMAKE_CURRENT_BINARY_DIR}/oatConfigVersion.cmake
        DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/oat)
