#!/usr/bin/env bash
# The paper's figures of `python3 -m oat.study` (oat.study.paper_figures): fabricates an
# experiment directory (2 trials x 6 methods x 4 and 40 landmarks, one failed run), draws its
# figures, alone (--no-statistics) and with the statistics', and checks the outputs, the
# warnings and the error messages.
#   PYTHONPATH=build/release/python paper_figures_test.sh
set -euo pipefail
study() { /usr/bin/python3 -m oat.study "$@"; }
dir=$(mktemp -d)
trap 'rm -rf "$dir"' EXIT
exp="$dir/exp"

# The fabricated experiment. Trial 2 is a little shorter than trial 1 (the script truncates
# to the shortest run); trial 2's stochastic run at 4 landmarks failed and has no run CSV.
/usr/bin/python3 - "$exp" <<'EOF'
import math, os, sys
exp = sys.argv[1]
methods = [("random", "Random", 1), ("mma", "Min. Max. Accel.", 1),
           ("deterministic", "Deterministic", 1), ("stochastic", "Stochastic", 1),
           ("deterministic_marginal", "Deterministic (marginal p_IC)", 0),
           ("stochastic_marginal", "Stochastic (marginal p_IC)", 0)]
os.makedirs(exp)
with open(f"{exp}/methods.csv", "w") as f:
    f.write("name,label,paper\n")
    f.writelines(f"{n},{label},{p}\n" for n, label, p in methods)
traj_header = ("t,px,py,pz,qx,qy,qz,qw,vx,vy,vz,ax,ay,az,wx,wy,wz,alphax,alphay,alphaz,"
               "amx,amy,amz,thrust\n")
run_header = "t,err_px,err_py,err_pz,sigma_px,sigma_py,sigma_pz,err_q_deg,sigma_q_deg\n"
summary = ["trial,method,landmarks,status,acceleration_cost,normalized_cost,sse_p_IC,"
           "cost_x_error,final_err_px,final_err_py,final_err_pz,final_err_p_norm,"
           "final_err_q_deg,runtime_s\n"]
for trial in (1, 2):
    os.makedirs(f"{exp}/trajectories/trial_{trial}")
    os.makedirs(f"{exp}/runs/trial_{trial}")
    for i, (name, _, _) in enumerate(methods):
        with open(f"{exp}/trajectories/trial_{trial}/{name}.csv", "w") as f:
            f.write(traj_header)
            for k in range(30):  # from (0, 0, 2) to (3, 2, 2.5) with a method-dependent bulge
                s = k / 29
                bulge = 0.3 * (i + 1) * math.sin(math.pi * s)
                row = [0.25 * k, 3 * s, 2 * s + bulge, 2 + 0.5 * s + 0.5 * bulge] + [0] * 3 + \
                      [1] + [0] * 14 + [9.81] * 2
                f.write(",".join(map(str, row)) + "\n")
        for landmarks in (4, 40):
            if (trial, name, landmarks) == (2, "stochastic", 4):
                summary.append(f"{trial},{name},{landmarks},failed" + "," * 10 + "\n")
                continue
            tau = (4.0 - 0.5 * i) * (1.5 if landmarks == 4 else 1.0)
            rows = 40 if trial == 1 else 36
            with open(f"{exp}/runs/trial_{trial}/{name}_lm{landmarks}.csv", "w") as f:
                f.write(run_header)
                for k in range(rows):
                    t = 0.25 * k
                    d = math.exp(-t / tau)
                    e = [0.05 * d * (1 + 0.2 * trial), -0.03 * d * trial, 0.08 * d]
                    f.write(",".join(map(str, [t] + e + [0.04 * d] * 3 + [2 * d, d])) + "\n")
            norm = math.sqrt(sum(x * x for x in e))
            summary.append(f"{trial},{name},{landmarks},ok,1,0.5,0.01,0.005,"
                           f"{e[0]},{e[1]},{e[2]},{norm},{2 * d},1.5\n")
with open(f"{exp}/summary.csv", "w") as f:
    f.writelines(summary)
EOF

fail() { echo "FAIL: $*"; exit 1; }

# Everything present: 8 files, one stdout line each, a warning about the failed run.
study "$exp" --no-statistics >"$dir/out" 2>"$dir/err" || { cat "$dir/err"; fail "draw"; }
for name in trajectories extrinsic_error sensitivity final_errors; do
  for ext in png pdf; do
    test -s "$exp/figures/$name.$ext" || fail "figures/$name.$ext missing or empty"
  done
done
test "$(grep -c '^wrote ' "$dir/out")" -eq 8 || { cat "$dir/out"; fail "expected 8 'wrote' lines"; }
grep -q "stochastic: 1 failed run(s) skipped (trials 2)" "$dir/err" ||
  { cat "$dir/err"; fail "no failed-run warning"; }
test ! -e "$exp/statistics.csv" || fail "--no-statistics wrote statistics.csv"

# The options.
study "$exp" --no-statistics --trial 2 --landmarks 4 >/dev/null 2>&1 ||
  fail "--trial 2 --landmarks 4"
expect_failure() {  # expect_failure PATTERN ARGS...: must exit non-zero and print PATTERN
  local pattern="$1"; shift
  if study "$@" >"$dir/out" 2>&1; then fail "$* exited 0"; fi
  grep -qF -- "$pattern" "$dir/out" || { cat "$dir/out"; fail "$*: message lacks '$pattern'"; }
}
expect_failure "--landmarks 400" "$exp" --landmarks 400

# With the statistics: the paper's figures and the statistics' (12 files: this summary.csv
# has no metric columns, so no metric_vs_error), the statistics' three files, and nothing
# else on stdout.
study "$exp" --resamples 50 >"$dir/out" 2>"$dir/err" || { cat "$dir/err"; fail "study"; }
for name in pareto cost_distribution; do
  test -s "$exp/figures/$name.png" || fail "figures/$name.png missing or empty"
done
grep -q "no metric columns; figures/metric_vs_error not drawn" "$dir/err" ||
  { cat "$dir/err"; fail "no warning about metric_vs_error"; }
test "$(grep -c '^wrote ' "$dir/out")" -eq 15 || { cat "$dir/out"; fail "expected 15 'wrote' lines"; }
# Nothing is written when an input is missing (checked first).
rm "$exp/statistics.csv"

# A missing run CSV of a successful run is an error, naming the file.
mv "$exp/runs/trial_1/deterministic_lm40.csv" "$dir/moved.csv"
expect_failure "deterministic_lm40.csv" "$exp"
mv "$dir/moved.csv" "$exp/runs/trial_1/deterministic_lm40.csv"

# A missing column is an error naming the column; a missing summary.csv, naming summary.csv.
sed -i '1s/final_err_p_norm/final_err_norm/' "$exp/summary.csv"
expect_failure "final_err_p_norm" "$exp"
rm "$exp/summary.csv"
expect_failure "summary.csv" "$exp"
rm "$exp/methods.csv"
expect_failure "methods.csv" "$exp"

test ! -e "$exp/statistics.csv" || fail "a refused study wrote statistics.csv"

echo "paper_figures_test: all checks passed"
