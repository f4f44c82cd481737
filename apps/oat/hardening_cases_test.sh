#!/usr/bin/env bash
# The low and unclear cases of issue 28 ("Hardening, second pass") end to end: each line is
# one regression test, asserting the message a user now sees (docs/estimation.md,
# docs/experiment.md). Short trajectories keep it to a few seconds.
set -u
oat="$1"
source "$(dirname "$0")/cli_test_lib.sh"

"$oat" trajectory random --seed 3 --control-points 10 -o "$dir/short.yaml" >/dev/null  # 3 s

# ---- unclear messages ----
fails_with "an unknown subcommand is named, with the valid ones" \
  "unknown subcommand 'bogus'; the subcommands are trajectory, metric, optimize" "$oat" bogus
for option in start excursion end_min; do
  fails_with "trajectory random --${option/_/-} 1e308 is blamed on the option" "$option[x] = 1e+308" \
    "$oat" trajectory random "--${option/_/-}" 1e308 0 0 0 -o "$dir/x.yaml"
done
fails_with "--start 1e308 names start[x]" "start[x] = 1e+308: must be within ±1e+05 m" \
  "$oat" trajectory random --start 1e308 0 0 0 -o "$dir/x.yaml"
printf 'prior:\n  position: 1e-300\n' > "$dir/tiny_prior.yaml"
fails_with "a prior of 1e-300 is refused by name" "prior.position = 1e-300: must be in [1e-09, 10000]" \
  "$oat" metric "$dir/short.yaml" --method stochastic --config "$dir/tiny_prior.yaml"

# ---- nothing reported ok that is not ----
fails_with "metric: a window longer than the flight" \
  "observability.window = 100: longer than the trajectory (3 s)" \
  "$oat" metric "$dir/short.yaml" --window 100
fails_with "metric: a window of 1e-5" "observability.window = 1e-05: 3e+05 windows over 3 s" \
  "$oat" metric "$dir/short.yaml" --window 1e-5
study() {  # study FILE EXTRA-YAML: a one-run study of the random method
  printf 'experiment: {trials: 1, landmarks: [4], jobs: 1}\nmethods:\n  - {name: random, label: Random, paper: true, planner: none}\nrandom_trajectory: {num_control_points: 10}\n%s' "$2" > "$1"
}
study "$dir/long_window.yaml" $'observability: {window: 100}\n'
fails_with "experiment: a window longer than the flight" \
  "observability.window = 100: longer than the study's flight of 3 s" \
  "$oat" experiment "$dir/long_window.yaml" -o "$dir/x_exp" --no-figures --no-statistics
study "$dir/short_window.yaml" $'observability: {window: 1e-5}\n'
fails_with "experiment: a window of 1e-5" \
  "observability.window = 1e-05: 3e+05 windows over the study's 3 s flight" \
  "$oat" experiment "$dir/short_window.yaml" -o "$dir/x_exp" --no-figures --no-statistics
check "refused studies left no directory" test ! -e "$dir/x_exp"
# A run recorded ok with `metrics: .nan` (the old code's): the report lists it failed and is
# written; a resume flies it again.
study "$dir/one.yaml" ""
check "a one-run study" "$oat" experiment "$dir/one.yaml" -o "$dir/exp" --no-figures --no-statistics
sed -i 's/^\(  e2log_subblock_trace:\).*/\1 .nan/' "$dir/exp/runs/trial_0/random_lm4.yaml"
rm "$dir/exp/summary.csv"
check "a directory with a NaN metric merges, and its report is written" \
  "$oat" experiment merge "$dir/exp" -o "$dir/exp_nan" --no-figures --no-statistics
check "its summary.csv lists the run failed" grep -q "^0,random,4,failed" "$dir/exp_nan/summary.csv"
check "a resume of it completes" "$oat" experiment "$dir/one.yaml" -o "$dir/exp" --no-figures --no-statistics
check "... flying the run again" grep -q "^0,random,4,ok" "$dir/exp/summary.csv"

# ---- the low cases ----
study "$dir/comma.yaml" ""
sed -i 's/label: Random/label: "Random, again"/' "$dir/comma.yaml"
fails_with "a label with a comma" "methods[0].label = 'Random, again': must not hold" \
  "$oat" experiment "$dir/comma.yaml" -o "$dir/x_exp"
sed -i 's/label: "Random, again"/label: "a | b"/' "$dir/comma.yaml"
fails_with "a label with a |" "methods[0].label = 'a | b'" "$oat" experiment "$dir/comma.yaml" -o "$dir/x_exp"
sed -i 's/label: "a | b"/label: "a\\nb"/' "$dir/comma.yaml"
fails_with "a label with a newline" "methods[0].label = 'a\\nb'" "$oat" experiment "$dir/comma.yaml" -o "$dir/x_exp"
fails_with "negative jobs are refused" "--jobs = -5: must be >= 0" \
  "$oat" experiment "$dir/one.yaml" -j -5 -o "$dir/x_exp"
printf 'experiment: {trials: 1, jobs: -5}\n' > "$dir/neg_jobs.yaml"
fails_with "negative jobs in the config" "experiment.jobs = -5: must be in [0, 1024]" \
  "$oat" experiment "$dir/neg_jobs.yaml" -o "$dir/x_exp"
"$oat" simulate "$dir/short.yaml" --landmarks 4 --seed 1 -o "$dir/ds" >/dev/null
"$oat" estimate "$dir/ds" -o "$dir/e.csv" >/dev/null
head -n 1 "$dir/e.csv" > "$dir/empty.csv"
fails_with "evaluate: a header-only estimates file" "$dir/empty.csv: no estimates (the header only)" \
  "$oat" evaluate "$dir/ds" "$dir/empty.csv"
check "evaluate: a real one still works" "$oat" evaluate "$dir/ds" "$dir/e.csv"
"$oat" simulate "$dir/short.yaml" --sensor pose --seed 1 -o "$dir/pose" >/dev/null
/usr/bin/python3 -c "
import sys
lines = open(sys.argv[1]).read().split('\n')
f = lines[10].split(','); f[1] = str(float(f[1]) + 50.0); lines[10] = ','.join(f)
open(sys.argv[1], 'w').write('\n'.join(lines))" "$dir/pose/poses.csv"
"$oat" estimate "$dir/pose" -o "$dir/pe.csv" > "$dir/pose_out" 2>&1
check "pose EKF: the 50 m outlier is rejected by the default gate" grep -q "1 rejected by chi2" "$dir/pose_out"
printf 'estimator:\n  pose_ekf: {chi2_gate: false}\n' > "$dir/no_gate.yaml"
"$oat" estimate "$dir/pose" --config "$dir/no_gate.yaml" -o "$dir/pe2.csv" > "$dir/pose_out2" 2>&1
check "pose EKF: chi2_gate: false uses it" grep -q "0 rejected by chi2" "$dir/pose_out2"
printf 'simulation:\n  camera: {rate: 400}\n' > "$dir/fast_camera.yaml"
"$oat" simulate "$dir/short.yaml" --landmarks 4 --seed 1 --config "$dir/fast_camera.yaml" -o "$dir/fast" >/dev/null
fails_with "batch: a 400 Hz camera is beyond the batch's bound" \
  "the batch estimator: 1201 feature frames (camera.rate = 400 Hz over 3 s); the limit is 1000" \
  "$oat" estimate "$dir/fast" --estimator batch -o "$dir/b.csv"

if ((failures > 0)); then echo "$failures hardening case(s) failed"; exit 1; fi
echo "all hardening cases passed"
