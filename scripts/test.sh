#!/usr/bin/env bash
# Installs dependencies, builds with warnings as errors, and runs every test:
#   1. the release build (-O3 -Werror: the library, the CLI, the benchmarks, the Python package
#      oat): the command-line tests, the Python scripts' tests and the package's pytest suite,
#      and a smoke run of each benchmark, and alongside it, every
#      combination of the documented CMake options configures (scripts/check_configure.sh);
#   2. a consumer project built against the installed package (find_package(oat)), and the
#      installed Python package imported;
#   3. the sanitizer build (clang, AddressSanitizer + UndefinedBehaviorSanitizer): every unit
#      test, the template-heavy math tests among them, and the command-line tests again;
#      then each parser's libFuzzer target for 15 s (fuzz/README.md).
# The unit tests are built once, in 3., to keep .ci/run within 15 minutes on two cores; with
# OAT_SKIP_SANITIZERS=1 the release build builds and runs them instead (docs/building.md).
# Prints the wall time of each phase. OAT_SKIP_INSTALL=1 skips the package installation,
# OAT_SKIP_SANITIZERS=1 the sanitizer pass. The release build is build/release, shared with
# scripts/main.sh; incremental development: scripts/dev.sh (docs/building.md).
set -euo pipefail
cd "$(dirname "$0")/.."
jobs=$(nproc)

phases=()
phase_name=""
phase_start=$(date +%s)
script_start=$phase_start
phase() {
  local now
  now=$(date +%s)
  if [ -n "$phase_name" ]; then phases+=("$(printf '%-58s %5d s' "$phase_name" $((now - phase_start)))"); fi
  phase_name=$1
  phase_start=$now
  [ -n "$phase_name" ] && echo "=== $phase_name ==="
  return 0
}

if [ "${OAT_SKIP_INSTALL:-0}" != 1 ]; then
  phase "install packages"
  bash scripts/install_deps.sh
fi

# The option-combination check (scripts/check_configure.sh, about 40 s of mostly
# single-threaded CMake) runs alongside the release build, which it slows less than it takes.
phase "release build, -Werror; every option combination configured"
mkdir -p build
bash scripts/check_configure.sh >build/check_configure.log 2>&1 &
check_pid=$!
# The template-heavy math tests (OAT_HEAVY_TESTS) are compiled at -O1 in either build, so
# they are built and run once, in the sanitizer build (unless OAT_SKIP_SANITIZERS=1).
heavy=OFF
unit=OFF
if [ "${OAT_SKIP_SANITIZERS:-0}" = 1 ]; then heavy=ON; unit=ON; fi
cmake -S . -B build/release -G Ninja -DCMAKE_BUILD_TYPE=Release -DOAT_WERROR=ON \
  -DOAT_BUILD_TESTS=ON -DOAT_UNIT_TESTS="$unit" -DOAT_BUILD_BENCHMARKS=ON \
  -DOAT_HEAVY_TESTS="$heavy" -DOAT_SANITIZE=OFF -DOAT_PYTHON=ON \
  -DCMAKE_INSTALL_PREFIX="$PWD/build/ci-install"
cmake --build build/release --parallel "$jobs"
check_status=0
wait "$check_pid" || check_status=$?
cat build/check_configure.log
[ "$check_status" -eq 0 ] || exit "$check_status"

phase "release tests"
ctest --test-dir build/release --output-on-failure --parallel "$jobs"

phase "installed package, consumer project"
rm -rf build/ci-install build/consumer
cmake --install build/release >/dev/null
cmake -S examples/consumer -B build/consumer -G Ninja -DCMAKE_PREFIX_PATH="$PWD/build/ci-install"
cmake --build build/consumer
build/consumer/oat_consumer
# The installed Python package, imported from its install folder alone.
package=$PWD/$(dirname "$(find build/ci-install -path '*/oat/__init__.py' | head -1)")
(cd /tmp && PYTHONPATH="$(dirname "$package")" /usr/bin/python3 -c \
  'import oat; print("installed oat", oat.__version__, "metric", oat.metric(oat.random_trajectory(seed=1)).value)')

if [ "${OAT_SKIP_SANITIZERS:-0}" != 1 ]; then
  # clang, so that the same build holds the libFuzzer targets (fuzz/README.md); -O1 without
  # debug info: a report names the functions of its stack (symbols, frame pointers kept),
  # not their lines; rebuild build/sanitize with -g1 for lines (docs/building.md).
  phase "sanitizer build (address, undefined; clang, with the fuzz targets)"
  cmake -S . -B build/sanitize -G Ninja -DCMAKE_CXX_COMPILER=clang++-14 \
    -DCMAKE_BUILD_TYPE=RelWithDebInfo -DCMAKE_CXX_FLAGS_RELWITHDEBINFO="-O1 -g0" \
    -DOAT_WERROR=ON -DOAT_SANITIZE=ON -DOAT_FUZZ=ON -DOAT_BUILD_TESTS=ON -DOAT_UNIT_TESTS=ON \
    -DOAT_BUILD_BENCHMARKS=OFF -DOAT_HEAVY_TESTS=ON -DOAT_PYTHON=OFF
  cmake --build build/sanitize --parallel "$jobs"

  phase "sanitizer tests"
  ASAN_OPTIONS=detect_leaks=1:abort_on_error=1 UBSAN_OPTIONS=print_stacktrace=1 \
    ctest --test-dir build/sanitize --output-on-failure --parallel "$jobs" -LE fuzz

  # Each parser's fuzz target for OAT_FUZZ_SECONDS (15 s) from its seed corpus, under the
  # same sanitizers; a crash leaves its input in build/sanitize/fuzz/ (fuzz/README.md).
  phase "fuzz targets (5 parsers and journal recovery, 15 s each)"
  ctest --test-dir build/sanitize --output-on-failure --parallel "$jobs" -L fuzz
fi
phase ""

echo "=== time per phase ==="
printf '%s\n' "${phases[@]}"
printf '%-58s %5d s\n' "total" $(($(date +%s) - script_start))
echo "all tests passed"
