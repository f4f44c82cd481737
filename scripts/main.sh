#!/usr/bin/env bash
# The main job on built-in defaults: install dependencies, build, and run the paper's
# experiment end to end on OAT's built-in short study (two trials of the full protocol:
# random, MMA, deterministic, stochastic and the two marginal-p_IC planners, each flown in
# the MuJoCo simulation at 4, 40 and 400 landmarks and estimated by the MSCKF with online
# IMU-camera calibration). Writes ${OAT_OUT:-out}/experiment/report.md with Table I beside
# the paper's, the figures, summary.csv and every run's files; a second run resumes.
# The full protocol is `oat experiment configs/paper.yaml -o out/paper` (about a minute).
# OAT_SKIP_INSTALL=1 skips the package installation. The build directory, build/release,
# is shared with scripts/test.sh: after the tests, this builds nothing new.
set -euo pipefail
cd "$(dirname "$0")/.."

if [ "${OAT_SKIP_INSTALL:-0}" != 1 ]; then bash scripts/install_deps.sh; fi
cmake -S . -B build/release -G Ninja -DCMAKE_BUILD_TYPE=Release -DOAT_BUILD_TESTS=OFF \
  -DOAT_BUILD_BENCHMARKS=OFF -DOAT_SANITIZE=OFF
cmake --build build/release --parallel "$(nproc)"

out=${OAT_OUT:-out}
mkdir -p "$out"
build/release/apps/oat/oat experiment -o "$out/experiment"
echo "main job done: the report is $out/experiment/report.md"
