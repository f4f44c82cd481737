#!/usr/bin/env bash
# End-to-end test of `oat experiment`: a tiny study writes every promised file; a killed run
# resumes to the same summary; two shards run with GNU parallel and merged give the same
# summary as one unsharded run (a cost-matched method and the planner it matches in one
# shard); the statistics are written; bad input is rejected.
set -u
oat="$1"
dir=$(mktemp -d)
trap 'rm -rf "$dir"' EXIT
failures=0
fail() { echo "FAIL: $*"; failures=$((failures + 1)); }

cat > "$dir/tiny.yaml" <<'YAML'
experiment: {trials: 2, seed: 4, landmarks: [4, 20], jobs: 2}
methods:
  - {name: random, label: Random, paper: true, planner: none}
  - {name: mma, label: Min. Max. Accel., paper: true, planner: {method: mma}}
  - name: deterministic
    label: Deterministic
    paper: true
    planner: {method: deterministic, solver: {max_iterations: 20}}
  - name: deterministic_b2
    label: Deterministic (budget 2x)
    planner: {method: deterministic, solver: {max_iterations: 10}}
    budget_factor: 2
    landmarks: [4]
  - {name: random_matched, label: Random (cost of Det.), planner: none,
     match: {method: deterministic, burn_in: 2000}, landmarks: [4]}
  - {name: random_x2, label: Random (1.3x), planner: none, match: {factor: 1.3, burn_in: 2000},
     landmarks: [4]}
random_trajectory: {num_control_points: 11}
YAML

# 1. The tiny study, uninterrupted.
if ! "$oat" experiment "$dir/tiny.yaml" -o "$dir/full" >"$dir/full.log" 2>&1; then
  fail "tiny experiment"; cat "$dir/full.log"
fi
for f in experiment.run.yaml methods.csv summary.csv table.md report.md \
         trajectories/trial_0/random.yaml trajectories/trial_1/deterministic.csv \
         runs/trial_0/mma_lm4.csv runs/trial_1/deterministic_lm20.yaml \
         figures/trajectories.png figures/trajectories.pdf figures/extrinsic_error.png \
         figures/extrinsic_error.pdf figures/sensitivity.png figures/sensitivity.pdf \
         figures/final_errors.png figures/final_errors.pdf statistics.csv statistics.md \
         figures/pareto.png figures/metric_vs_error.pdf figures/cost_distribution.png \
         trajectories/trial_1/random_matched.yaml runs/trial_0/random_x2_lm4.yaml; do
  [ -s "$dir/full/$f" ] || fail "tiny experiment did not write $f"
done
[ "$(wc -l < "$dir/full/summary.csv")" -eq 19 ] || fail "summary.csv should have 18 runs"
[ -e "$dir/full/runs/trial_0/random_x2_lm20.yaml" ] && fail "random_x2 flew at 20 landmarks"
grep -q "^## Statistics" "$dir/full/report.md" || fail "report.md lacks the statistics"
grep -q "Not computed yet" "$dir/full/report.md" && fail "the statistics section was not filled"
# (One free control point of 11: twice random's cost lies beyond these limits.) The budget
# holds, the matched draw is within 10 % of its target's cost (summary.csv's
# acceleration_cost is the knot cost that both use).
/usr/bin/python3 - "$dir/full/summary.csv" <<'PY' || fail "budget or cost match violated"
import csv, sys
cost = {(r["trial"], r["method"]): float(r["acceleration_cost"])
        for r in csv.DictReader(open(sys.argv[1])) if r["status"] == "ok"}
for trial in ("0", "1"):
    random = cost[(trial, "random")]
    assert cost[(trial, "deterministic_b2")] <= 2 * random * (1 + 1e-6), trial
    assert abs(cost[(trial, "random_matched")] / cost[(trial, "deterministic")] - 1) <= 0.1, trial
    assert abs(cost[(trial, "random_x2")] / (1.3 * random) - 1) <= 0.1, trial
PY
grep -q ",failed" "$dir/full/summary.csv" && fail "a tiny run failed: $(grep failed "$dir/full/summary.csv")"
grep -q "| Deterministic |" "$dir/full/table.md" || fail "table.md lacks the deterministic row"
grep -q "the paper" "$dir/full/report.md" || fail "report.md lacks the paper's table"
grep -q "tasks" "$dir/full.log" || fail "no progress bar"
# The study's record holds every field of every section it uses, and of every method.
"$oat" defaults > "$dir/defaults.yaml"
/usr/bin/python3 "$(dirname "$0")/record_covers.py" "$dir/defaults.yaml" \
  "$dir/full/experiment.run.yaml" --experiment || fail "experiment record lacks fields"

# 2. Kill mid-way (SIGKILL once the first run has finished), then resume.
# (The statistics are checked on the full and the merged runs; the others skip them.)
"$oat" experiment "$dir/tiny.yaml" -o "$dir/killed" --no-figures --no-statistics >"$dir/killed.log" 2>&1 &
pid=$!
for _ in $(seq 1 600); do
  ls "$dir"/killed/runs/trial_*/*.yaml >/dev/null 2>&1 && break
  sleep 0.02
done
kill -9 "$pid" 2>/dev/null
wait "$pid" 2>/dev/null
finished=$(ls "$dir"/killed/runs/trial_*/*.yaml 2>/dev/null | wc -l)
[ "$finished" -lt 18 ] || fail "the kill came too late to test resuming ($finished runs done)"
# A SIGKILL may land inside an atomic write and leave its temporary; the resume removes it.
if ! "$oat" experiment "$dir/tiny.yaml" -o "$dir/killed" --no-figures --no-statistics >"$dir/resume.log" 2>&1; then
  fail "resume"; cat "$dir/resume.log"
fi
find "$dir/killed" -name '*.tmp.*' | grep -q . && fail "a resumed run left a temporary file"
grep -q "done before" "$dir/resume.log" || fail "resume log"
grep -q "Not computed yet" "$dir/killed/report.md" || fail "--no-statistics computed the statistics"
[ -e "$dir/killed/statistics.csv" ] && fail "--no-statistics wrote statistics.csv"
cmp -s "$dir/full/summary.csv" "$dir/killed/summary.csv" || {
  fail "resumed summary differs"; diff "$dir/full/summary.csv" "$dir/killed/summary.csv"; }

# 3. Two shards with GNU parallel, then merge.
parallel --halt now,fail=1 "$oat" experiment "$dir/tiny.yaml" -o "$dir/shard{}" --shard {}/2 \
  --no-figures --no-statistics -j 1 ::: 1 2 >"$dir/shards.log" 2>&1 || { fail "sharded runs"; cat "$dir/shards.log"; }
[ "$(grep -c ',ok,' "$dir/shard1/summary.csv")" -lt 18 ] || fail "shard 1 ran every run"
if ! "$oat" experiment merge "$dir/shard1" "$dir/shard2" -o "$dir/merged" >"$dir/merge.log" 2>&1; then
  fail "merge"; cat "$dir/merge.log"
fi
cmp -s "$dir/full/summary.csv" "$dir/merged/summary.csv" || {
  fail "merged summary differs"; diff "$dir/full/summary.csv" "$dir/merged/summary.csv"; }
cmp -s "$dir/full/table.md" "$dir/merged/table.md" || fail "merged table differs"
cmp -s "$dir/full/statistics.csv" "$dir/merged/statistics.csv" || fail "merged statistics differ"
[ -s "$dir/merged/figures/sensitivity.png" ] || fail "merge drew no figures"

# 4. Bad input.
expect_error() {  # expect_error PATTERN ARGS...
  local pattern="$1"; shift
  if "$oat" "$@" >"$dir/err" 2>&1; then fail "'$*' exited 0";
  elif ! grep -qF -- "$pattern" "$dir/err"; then fail "'$*' message lacks '$pattern': $(cat "$dir/err")"; fi
}
expect_error "--shard = '3/2'" experiment "$dir/tiny.yaml" -o "$dir/x" --shard 3/2
printf 'experiment: {trails: 2}\n' > "$dir/bad.yaml"
expect_error "experiment.trails: unknown key" experiment "$dir/bad.yaml" -o "$dir/x"
printf 'experiment: {landmarks: [4, 0]}\n' > "$dir/bad2.yaml"
expect_error "experiment.landmarks = 0" experiment "$dir/bad2.yaml" -o "$dir/x"
printf 'methods:\n  - {name: random, planner: none, match: {method: nope}}\n' > "$dir/bad3.yaml"
expect_error "methods[0].match.method = 'nope'" experiment "$dir/bad3.yaml" -o "$dir/x"
printf 'methods:\n  - {name: mma, planner: {method: mma}, budget_factor: 2}\n' > "$dir/bad4.yaml"
expect_error "methods[0].budget_factor = 2" experiment "$dir/bad4.yaml" -o "$dir/x"
printf 'experiment: {landmarks: [4]}\nmethods:\n  - {name: random, planner: none, landmarks: [40]}\n' > "$dir/bad5.yaml"
expect_error "methods[0].landmarks = 40" experiment "$dir/bad5.yaml" -o "$dir/x"
printf 'methods:\n  - {name: random, planner: none, match: {factor: 2, tolerance: 3}}\n' > "$dir/bad6.yaml"
expect_error "methods[0].match.tolerance = 3" experiment "$dir/bad6.yaml" -o "$dir/x"
printf 'experiment: {trials: 3, seed: 4, landmarks: [4, 20]}\n' > "$dir/other.yaml"
expect_error "holds a different experiment" experiment "$dir/other.yaml" -o "$dir/full"
"$oat" experiment "$dir/other.yaml" -o "$dir/other" --shard 1/12 --no-figures --no-statistics >/dev/null 2>&1 || fail "other study"
expect_error "records a different experiment" experiment merge "$dir/full" "$dir/other" -o "$dir/y"
# Two finished copies of one run must agree (but for their run time).
cp -r "$dir/shard1" "$dir/shard1b"
run=$(grep -l "status: ok" "$dir"/shard1b/runs/trial_*/*.yaml | head -1)
printf 'tampered: 1\n' >> "$run"
expect_error "conflicting copies of runs/" experiment merge "$dir/shard1" "$dir/shard1b" -o "$dir/y"
expect_error "not found" experiment merge "$dir/full" "$dir/nowhere" -o "$dir/y"
[ -e "$dir/x/summary.csv" ] && fail "a rejected run wrote results"

if [ "$failures" -ne 0 ]; then echo "$failures experiment check(s) failed"; exit 1; fi
echo "all experiment checks passed"
