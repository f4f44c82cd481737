#!/usr/bin/env bash
# The edit-build-test loop: an incremental build in build/dev, then the tests that match.
#
#   scripts/dev.sh                        # rebuild what changed; run every test
#   scripts/dev.sh Msckf                  # rebuild what changed; run the tests matching Msckf
#   scripts/dev.sh -t estimation_test Msckf   # rebuild only estimation_test (and what it
#                                         # links); run its tests matching Msckf
#
# The first call configures build/dev (Release, -Werror, tests and benchmarks, precompiled
# headers, no unity batches) and builds everything, as long as a full build; after that, a change to one .cc
# file recompiles that file and relinks what uses it (docs/building.md has measured times).
# ccache is used when it is installed. Packages must be installed (scripts/install_deps.sh).
set -euo pipefail
cd "$(dirname "$0")/.."

target=""
if [ "${1:-}" = "-t" ]; then
  target=${2:?"-t needs a target name (for example estimation_test)"}
  shift 2
fi
pattern=${1:-}

if [ ! -f build/dev/build.ninja ]; then
  launcher=()
  command -v ccache >/dev/null 2>&1 && launcher=(-DCMAKE_CXX_COMPILER_LAUNCHER=ccache)
  # No unity batches here: a change to one file then recompiles that file alone.
  cmake -S . -B build/dev -G Ninja -DCMAKE_BUILD_TYPE=Release -DOAT_WERROR=ON \
    -DCMAKE_UNITY_BUILD=OFF "${launcher[@]}" >/dev/null
fi

start=$(date +%s%N)
if [ -n "$target" ]; then
  cmake --build build/dev --target "$target"
else
  cmake --build build/dev
fi
elapsed_ms=$((($(date +%s%N) - start) / 1000000))
printf 'dev: built in %d.%01d s\n' $((elapsed_ms / 1000)) $((elapsed_ms % 1000 / 100))

ctest_args=(--test-dir build/dev --output-on-failure --parallel "$(nproc)")
[ -n "$pattern" ] && ctest_args+=(-R "$pattern")
# With -t, only that program's tests (each test carries its program's name as a label).
[ -n "$target" ] && ctest_args+=(-L "^${target}\$")
ctest "${ctest_args[@]}"
