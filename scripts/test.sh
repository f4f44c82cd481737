#!/usr/bin/env bash
# Installs dependencies, builds with warnings as errors, and runs every test: the unit and
# CLI tests, a smoke run of each benchmark, a consumer project built against the installed
# package (find_package(oat)), and the whole test suite again under AddressSanitizer +
# UndefinedBehaviorSanitizer (without the template-heavy observability and model test
# programs, which only the release pass builds: see OAT_HEAVY_TESTS in CMakeLists.txt).
set -euo pipefail
cd "$(dirname "$0")/.."
jobs=$(nproc)

if [ "${OAT_SKIP_INSTALL:-0}" != 1 ]; then bash scripts/install_deps.sh; fi

echo "=== release build, -Werror ==="
cmake -S . -B build/ci -G Ninja -DCMAKE_BUILD_TYPE=Release -DOAT_WERROR=ON \
  -DCMAKE_INSTALL_PREFIX="$PWD/build/ci-install"
cmake --build build/ci --parallel "$jobs"
ctest --test-dir build/ci --output-on-failure --parallel "$jobs"

echo "=== installed package: find_package(oat) from a separate project ==="
rm -rf build/ci-install build/consumer
cmake --install build/ci >/dev/null
cmake -S examples/consumer -B build/consumer -G Ninja -DCMAKE_PREFIX_PATH="$PWD/build/ci-install"
cmake --build build/consumer
build/consumer/oat_consumer

if [ "${OAT_SKIP_SANITIZERS:-0}" != 1 ]; then
  echo "=== address + undefined sanitizer build ==="
  cmake -S . -B build/asan -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo \
    -DCMAKE_CXX_FLAGS_RELWITHDEBINFO="-O1 -g" -DOAT_WERROR=ON -DOAT_SANITIZE=ON \
    -DOAT_BUILD_BENCHMARKS=OFF -DOAT_HEAVY_TESTS=OFF
  cmake --build build/asan --parallel "$jobs"
  ASAN_OPTIONS=detect_leaks=1:abort_on_error=1 UBSAN_OPTIONS=print_stacktrace=1 \
    ctest --test-dir build/asan --output-on-failure --parallel "$jobs"
fi
echo "all tests passed"
