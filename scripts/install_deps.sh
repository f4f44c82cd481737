#!/usr/bin/env bash
# Installs every Debian 12 package OAT needs to build, test, benchmark and plot.
# Idempotent: safe to run again; apt-get skips what is already installed.
set -euo pipefail

packages=(
  build-essential cmake ninja-build pkg-config git clang-format
  libeigen3-dev            # linear algebra, autodiff (unsupported/AutoDiff)
  coinor-libipopt-dev      # nonlinear programming (planning)
  libceres-dev             # nonlinear least squares (the batch estimator)
  libmujoco-dev            # rigid-body physics (sim)
  libqhull-dev             # Debian's mujoco CMake config names /usr/include/libqhull_r
  libyaml-cpp-dev          # configuration and trajectory files
  libcli11-dev             # command-line parsing
  libspdlog-dev libfmt-dev # logging
  libgtest-dev libgmock-dev googletest # unit tests
  libbenchmark-dev         # Google Benchmark
  libtbb-dev               # parallel experiment runner
  python3-matplotlib python3-numpy # figures
  python3-scipy python3-statsmodels # the study's statistics (python3 -m oat.study)
  python3-yaml             # the CLI test reads run records
  pybind11-dev python3-dev # the Python package `oat` (python/, docs/python.md)
  python3-pytest           # its tests
  parallel                 # GNU parallel, for sharded experiments
  clang-14 libclang-rt-14-dev # the sanitizer pass and libFuzzer (fuzz/), LeakSanitizer
  util-linux               # flock(1), for the experiment directory lock's CLI test
)

if [ "$(id -u)" -ne 0 ]; then
  echo "install_deps.sh: run as root (or with sudo)" >&2
  exit 1
fi

export DEBIAN_FRONTEND=noninteractive
apt-get update
apt-get install -y --no-install-recommends "${packages[@]}"
