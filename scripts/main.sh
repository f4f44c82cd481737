#!/usr/bin/env bash
# The main job on built-in defaults: install dependencies, build, and run the most complete
# OAT pipeline available. Results go to ${OAT_OUT:-out}/.
#
# Today the pipeline is: generate a random feasible trajectory (paper §VI-A), sample its
# state and ideal IMU input at 100 Hz, evaluate its observability of the IMU-camera
# translation p_IC by E²LOG and by the interval information filter, and plan from it with
# the paper's three planners (MMA, deterministic, stochastic); write the trajectories,
# samples, TUM poses, the information matrices and figures. Later stages (simulation,
# estimation, experiment) extend this script as they land.
set -euo pipefail
cd "$(dirname "$0")/.."

if [ "${OAT_SKIP_INSTALL:-0}" != 1 ]; then bash scripts/install_deps.sh; fi
cmake -S . -B build/release -G Ninja -DCMAKE_BUILD_TYPE=Release -DOAT_BUILD_TESTS=OFF \
  -DOAT_BUILD_BENCHMARKS=OFF
cmake --build build/release --parallel "$(nproc)"

out=${OAT_OUT:-out}
mkdir -p "$out"
oat=build/release/apps/oat/oat
"$oat" trajectory random --seed 0 -o "$out/random_trajectory.yaml"
"$oat" trajectory sample "$out/random_trajectory.yaml" --rate 100 -o "$out/samples.csv" \
  --tum "$out/poses.tum"
/usr/bin/python3 python/plot_trajectory.py "$out/samples.csv" -o "$out/trajectory.png"
"$oat" metric "$out/random_trajectory.yaml" --config configs/observability.yaml \
  -o "$out/information_deterministic.json"
"$oat" metric "$out/random_trajectory.yaml" --config configs/observability.yaml \
  --method stochastic -o "$out/information_stochastic.json"
plots=("$out/samples.csv:random")
for method in mma deterministic stochastic; do
  "$oat" optimize --method "$method" --init "$out/random_trajectory.yaml" \
    --config configs/observability.yaml -o "$out/${method}_trajectory.yaml"
  "$oat" trajectory sample "$out/${method}_trajectory.yaml" --rate 100 -o "$out/${method}_samples.csv"
  plots+=("$out/${method}_samples.csv:$method")
done
/usr/bin/python3 python/plot_trajectories.py "${plots[@]}" -o "$out/planned_trajectories.png"
echo "main job done: results in $out/"
