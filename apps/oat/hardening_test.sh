#!/usr/bin/env bash
# The hardening cases of docs/file_formats.md ("Limits", "Atomic results") and
# docs/experiment.md ("One process per directory"), end to end: every case an adversarial
# user found, with the message the user must now see. Each line is one regression test.
set -u
oat="$1"
source "$(dirname "$0")/cli_test_lib.sh"

# A short flight (3 s) keeps the sanitizer pass quick; the 5.5 s default serves the bounds.
"$oat" trajectory random --seed 3 -o "$dir/t.yaml" >/dev/null
"$oat" trajectory random --seed 3 --control-points 10 -o "$dir/short.yaml" >/dev/null
"$oat" simulate "$dir/short.yaml" --landmarks 4 --seed 1 -o "$dir/ds" >/dev/null

# ---- multi-file results are one unit ----
# A write that fails part-way (here the 3rd file of the dataset) leaves the old dataset whole.
cp -r "$dir/ds" "$dir/ds_before"
fails_with "simulate: failed write" "injected write failure" \
  env OAT_TEST_FAIL_WRITE=2 "$oat" simulate "$dir/short.yaml" --landmarks 9 --seed 2 -o "$dir/ds"
check "simulate: the old dataset is intact" diff -r "$dir/ds_before" "$dir/ds"
check "simulate: no staging folder left" test -z "$(ls -d "$dir"/ds.tmp.* 2>/dev/null)"
check "simulate: the old dataset still estimates" "$oat" estimate "$dir/ds" -o "$dir/e.csv"
check "simulate: a new dataset replaces it whole" "$oat" simulate "$dir/short.yaml" --landmarks 9 --seed 2 -o "$dir/ds"
check "simulate: new record" grep -q "landmarks_per_frame: 9" "$dir/ds/simulation.run.yaml"
mkdir -p "$dir/mine" && echo notes > "$dir/mine/notes.txt"
fails_with "simulate: a folder of the user's is not replaced" "holds 'notes.txt'" \
  "$oat" simulate "$dir/short.yaml" --landmarks 4 -o "$dir/mine"
check "simulate: the user's file kept" test -s "$dir/mine/notes.txt"
mkdir -p "$dir/half" && cp "$dir/ds/imu.csv" "$dir/half/"
fails_with "estimate: an incomplete dataset" "no calibration.yaml" "$oat" estimate "$dir/half" -o "$dir/x.csv"
# A trajectory and its run record: a failure at the record leaves the old pair.
"$oat" trajectory random --seed 4 -o "$dir/pair.yaml" >/dev/null
cp "$dir/pair.yaml" "$dir/pair.before"; cp "$dir/pair.yaml.run.yaml" "$dir/pair.run.before"
fails_with "random: failed record write" "injected write failure" \
  env OAT_TEST_FAIL_WRITE=1 "$oat" trajectory random --seed 5 -o "$dir/pair.yaml"
check "random: old trajectory kept" cmp "$dir/pair.yaml" "$dir/pair.before"
check "random: old record kept" cmp "$dir/pair.yaml.run.yaml" "$dir/pair.run.before"
check "random: no journal or temporary left" test -z "$(ls "$dir"/pair.yaml.* | grep -v run.yaml)"
# A kill after the journal is written: a reader reads the new set and renames nothing; the
# next writer of the set completes it.
journal_header='# OAT commit journal 2: rename each staged file into place'
"$oat" trajectory random --seed 6 -o "$dir/new.yaml" >/dev/null
mv "$dir/new.yaml" "$dir/pair.yaml.tmp.AAAAAA"
mv "$dir/new.yaml.run.yaml" "$dir/pair.yaml.run.yaml.tmp.BBBBBB"
printf '%s\n%s\t%s\n%s\t%s\n# end of journal\n' "$journal_header" pair.yaml.tmp.AAAAAA pair.yaml \
  pair.yaml.run.yaml.tmp.BBBBBB pair.yaml.run.yaml > "$dir/pair.yaml.commit"
check "journal: the reader reads the new set" "$oat" trajectory sample "$dir/pair.yaml" -o "$dir/s.csv"
"$oat" trajectory sample "$dir/pair.yaml.tmp.AAAAAA" -o "$dir/s_new.csv" >/dev/null
check "journal: ... its new trajectory" cmp "$dir/s.csv" "$dir/s_new.csv"
check "journal: ... and renames nothing" test -e "$dir/pair.yaml.commit" -a -e "$dir/pair.yaml.tmp.AAAAAA"
check "journal: the next writer completes it" "$oat" trajectory random --seed 7 -o "$dir/pair.yaml"
check "journal: completed and removed" test ! -e "$dir/pair.yaml.commit" -a ! -e "$dir/pair.yaml.tmp.AAAAAA"
check "journal: the writer's record in place" grep -q "seed: 7" "$dir/pair.yaml.run.yaml"

# ---- resource bounds, with the field named ----
fails_with "knot spacing 1e6" "knot_spacing = 1e+06: must be in [0.001, 3600] s" \
  "$oat" trajectory random --knot-spacing 1e6 -o "$dir/x.yaml"
fails_with "knot spacing 1e308" "knot_spacing = 1e+308: must be in [0.001, 3600] s" \
  "$oat" trajectory random --knot-spacing 1e308 -o "$dir/x.yaml"
fails_with "a million control points" "control_points (count) = 1000000: must be at most 100000" \
  "$oat" trajectory random --control-points 1000000 -o "$dir/x.yaml"
/usr/bin/python3 -c "
import sys
rows = ''.join('  - [0, 0, 1, 0]\n' for _ in range(150000))
open(sys.argv[1], 'w').write('order: 5\nknot_spacing: 0.01\nt0: 0\ncontrol_points:\n' + rows)" "$dir/big.yaml"
for command in "metric" "simulate -o $dir/x" "optimize -o $dir/x.yaml --init"; do
  fails_with "150000-row trajectory: $command" "150000 rows, more than 100000" $oat $command "$dir/big.yaml"
done
fails_with "sample rate 1e7" "rate = 1e+07: 5.5e+07 samples over 5.5 s (about" \
  "$oat" trajectory sample "$dir/t.yaml" --rate 1e7 -o "$dir/x.csv"
fails_with "metric window 1e-5" "observability.window = 1e-05: 5.5e+05 windows over 5.5 s" \
  "$oat" metric "$dir/t.yaml" --window 1e-5
fails_with "simulate a million landmarks" "landmarks_per_frame = 1000000: must be in [1, 100000]" \
  "$oat" simulate "$dir/t.yaml" --landmarks 1000000 -o "$dir/x"
fails_with "predict for a million landmarks" "landmarks.per_frame = 1000000: must be in [1, 1e+05]" \
  "$oat" metric "$dir/t.yaml" --predict --landmarks 1000000
printf 'experiment: {trials: 1000000}\n' > "$dir/trials.yaml"
fails_with "a million trials" "experiment.trials = 1000000: 1.8e+07 runs (trials x methods x landmark levels); the limit is 1e+05" \
  "$oat" experiment "$dir/trials.yaml" -o "$dir/x_exp"
fails_with "jobs 100000 (option)" "--jobs = 100000: must be at most 1024" \
  "$oat" experiment -j 100000 -o "$dir/x_exp"
printf 'experiment: {trials: 1, jobs: 100000}\n' > "$dir/jobs.yaml"
fails_with "jobs 100000 (config)" "experiment.jobs = 100000: must be in [0, 1024]" \
  "$oat" experiment "$dir/jobs.yaml" -o "$dir/x_exp"
check "refused runs left no directory" test ! -e "$dir/x_exp"

# ---- plausibility, with the right field blamed ----
sed 's/^t0: .*/t0: 1e16/' "$dir/t.yaml" > "$dir/t0.yaml"
fails_with "t0 1e16" "t0 = 1e+16: must be in [-1e+10, 1e+10] s" "$oat" simulate "$dir/t0.yaml" -o "$dir/x"
/usr/bin/python3 -c "
import sys, re
text = open(sys.argv[1]).read()
open(sys.argv[2], 'w').write(re.sub(r'control_points:\n  - \[[^]]*\]', 'control_points:\n  - [1e200, 0, 1, 0]', text, count=1))" \
  "$dir/t.yaml" "$dir/huge_point.yaml"
fails_with "control point 1e200" "control_points[0][x] = 1e+200: must be within ±1e+05 m" \
  "$oat" metric "$dir/huge_point.yaml"
fails_with "--q-ic 1e300" "--q-ic = (1e+300 1e+300 0 1) (x y z w) has norm 1.414" \
  "$oat" metric "$dir/t.yaml" --q-ic 1e300 1e300 0 1
fails_with "--q-ic not unit" "--q-ic = (0 0 0 2) (x y z w) has norm 2: must be a unit quaternion" \
  "$oat" metric "$dir/t.yaml" --q-ic 0 0 0 2
printf 'simulation:\n  camera: {baseline: 0}\n' > "$dir/baseline.yaml"
fails_with "stereo baseline 0" "camera.baseline = 0: must be > 0 for a stereo rig" \
  "$oat" simulate "$dir/t.yaml" --config "$dir/baseline.yaml" -o "$dir/x"
cp -r "$dir/ds" "$dir/ds_prior"
sed -i 's/prior_std_p_IC: .*/prior_std_p_IC: 0/' "$dir/ds_prior/calibration.yaml"
fails_with "zero extrinsic prior" "extrinsics.prior_std_p_IC = 0: must be > 0 to calibrate" \
  "$oat" estimate "$dir/ds_prior" -o "$dir/x.csv"
check "zero prior with fixed extrinsics" "$oat" estimate "$dir/ds_prior" --fixed-extrinsics -o "$dir/fixed.csv"
cp -r "$dir/ds" "$dir/ds_cut"
head -c 20000 "$dir/ds/imu.csv" | head -n -1 > "$dir/ds_cut/imu.csv"
fails_with "truncated imu.csv" "outside the IMU's time range" "$oat" estimate "$dir/ds_cut" -o "$dir/x.csv"
cp -r "$dir/ds" "$dir/ds_px"
sed -i '2s/^\([^,]*,[^,]*,[^,]*\),[^,]*,/\1,5000,/' "$dir/ds_px/features.csv"
fails_with "pixel far outside" "features.csv:2: pixel (5000, " "$oat" estimate "$dir/ds_px" -o "$dir/x.csv"
cp -r "$dir/ds" "$dir/ds_bom"
printf '\xef\xbb\xbf' | cat - "$dir/ds/imu.csv" > "$dir/ds_bom/imu.csv"
check "a byte-order mark is accepted" "$oat" estimate "$dir/ds_bom" -o "$dir/bom.csv"
"$oat" estimate "$dir/ds" -o "$dir/e2.csv" >/dev/null
check "and changes nothing" cmp "$dir/bom.csv" "$dir/e2.csv"
cp -r "$dir/ds" "$dir/ds_ctl"
sed -i '1s/^t,/t\x01,/' "$dir/ds_ctl/imu.csv"
fails_with "a control byte in a header is shown" "header 't\\x01,wx" "$oat" estimate "$dir/ds_ctl" -o "$dir/x.csv"
printf 'rig:\n  imu: {gyro_noise_density: -1}\n' > "$dir/neg_noise.yaml"
fails_with "negative noise (deterministic)" "imu.gyro_noise_density = -1: must be >= 0" \
  "$oat" optimize --method deterministic --init "$dir/t.yaml" --config "$dir/neg_noise.yaml" -o "$dir/x.yaml"
printf 'prior:\n  velocity: -1\n' > "$dir/neg_prior.yaml"
fails_with "negative prior (deterministic)" "prior.velocity = -1: must be in [1e-09, 1000]" \
  "$oat" optimize --method deterministic --init "$dir/t.yaml" --config "$dir/neg_prior.yaml" -o "$dir/x.yaml"

# ---- second pass (issue 28): journals only touch their own folder's files ----
# The issue's reproducer: a journal beside t.yaml that renames a file elsewhere.
mkdir -p "$dir/v" && echo data > "$dir/v/f" && echo evil > "$dir/v/f.tmp.ABCDEF"
printf '#\n%s\t%s\n' "$dir/v/f.tmp.ABCDEF" "$dir/v/f" > "$dir/t.yaml.commit"
fails_with "journal elsewhere (issue's reproducer): refused" "journal '$dir/t.yaml.commit': is not an OAT commit journal" \
  "$oat" metric "$dir/t.yaml"
check "journal elsewhere: nothing renamed" grep -qx data "$dir/v/f"
printf '%s\n%s\t%s\n# end of journal\n' "$journal_header" "$dir/v/f.tmp.ABCDEF" "$dir/v/f" > "$dir/t.yaml.commit"
fails_with "journal with absolute paths: refused" "names a path outside its own folder" "$oat" metric "$dir/t.yaml"
printf '%s\n%s\t%s\n# end of journal\n' "$journal_header" ../v/f.tmp.ABCDEF ../v/f > "$dir/t.yaml.commit"
fails_with "journal with ../: refused" "names a path outside its own folder" "$oat" metric "$dir/t.yaml"
fails_with "journal: a write to -o refuses it too" "names a path outside its own folder" \
  "$oat" trajectory random --seed 3 -o "$dir/t.yaml"
check "journal with ../: nothing renamed" grep -qx data "$dir/v/f"
ln -s "$dir/v/f" "$dir/t.yaml.tmp.LINK00"
printf '%s\n%s\t%s\n# end of journal\n' "$journal_header" t.yaml.tmp.LINK00 t.yaml > "$dir/t.yaml.commit"
fails_with "journal: a staged link is refused" "t.yaml.tmp.LINK00' is a symbolic link, not a regular file" "$oat" metric "$dir/t.yaml"
cp "$dir/out" "$dir/link.log"
check "journal: ... and the linked file's text is not shown" sh -c "! grep -qw data '$dir/link.log'"
rm "$dir/t.yaml.tmp.LINK00" "$dir/t.yaml.commit"
mkfifo "$dir/t.yaml.commit"
fails_with "journal: a FIFO is refused, not waited on" "journal '$dir/t.yaml.commit': is a FIFO, not a regular file" timeout 10 "$oat" metric "$dir/t.yaml"
rm "$dir/t.yaml.commit"
truncate -s 1G "$dir/t.yaml.commit"
fails_with "journal: a 1 GB sparse journal is refused unread" "more than the 65536" "$oat" metric "$dir/t.yaml"
rm "$dir/t.yaml.commit"
cp -r "$dir/ds" "$dir/ds_journal"
echo evil > "$dir/v/imu.csv.tmp.ABCDEF"
printf '%s\n%s\t%s\n# end of journal\n' "$journal_header" ../../v/imu.csv.tmp.ABCDEF ../../v/f > "$dir/ds_journal/imu.csv.commit"
fails_with "journal shipped in a dataset: estimate refuses it" "ds_journal' holds the journal 'imu.csv.commit'" \
  "$oat" estimate "$dir/ds_journal" -o "$dir/x.csv"
check "journal shipped in a dataset: nothing renamed" grep -qx data "$dir/v/f"

# ---- second pass: an output never destroys an input ----
cp "$dir/t.yaml" "$dir/t.keep"
fails_with "sample -o its input" "-o '$dir/t.yaml' is the same file as the input trajectory" \
  "$oat" trajectory sample "$dir/t.yaml" -o "$dir/t.yaml"
fails_with "metric -o its input" "is the same file as the input trajectory" "$oat" metric "$dir/t.yaml" -o "$dir/t.yaml"
fails_with "metric -o its input by another spelling" "is the same file as the input trajectory" \
  "$oat" metric "$dir/t.yaml" -o "$dir/v/../t.yaml"
ln -s "$dir/t.yaml" "$dir/t_link.yaml"
fails_with "metric -o a link to its input" "is the same file as the input trajectory" \
  "$oat" metric "$dir/t.yaml" -o "$dir/t_link.yaml"
check "the input trajectory is intact" cmp "$dir/t.yaml" "$dir/t.keep"
"$oat" estimate "$dir/ds" -o "$dir/e.csv" >/dev/null
cp "$dir/e.csv" "$dir/e.keep"
fails_with "evaluate -o its estimates" "is the same file as the input estimates" \
  "$oat" evaluate "$dir/ds" "$dir/e.csv" -o "$dir/e.csv"
check "the estimates are intact" cmp "$dir/e.csv" "$dir/e.keep"
cp -r "$dir/ds" "$dir/ds_keep"
fails_with "estimate -o into its dataset" "lies inside the input dataset" \
  "$oat" estimate "$dir/ds" -o "$dir/ds/imu.csv"
check "the dataset is intact" diff -r "$dir/ds" "$dir/ds_keep"
fails_with "simulate -o over the folder of its trajectory" "would replace the folder holding the input trajectory" \
  "$oat" simulate "$dir/ds/../t.yaml" -o "$dir"
printf 'planner:\n  solver: {output_file: %s}\n' "$dir/t.yaml" > "$dir/log_init.yaml"
fails_with "the solver's log over --init" "planner.solver.output_file '$dir/t.yaml' is the same file as the input --init" \
  "$oat" optimize --init "$dir/t.yaml" --config "$dir/log_init.yaml" -o "$dir/x.yaml"
fails_with "--tum over -o" "the output -o" \
  "$oat" trajectory sample "$dir/t.yaml" -o "$dir/s2.csv" --tum "$dir/s2.csv"
fails_with "--tum over -o's run record" "--tum '$dir/s2.csv.run.yaml' is the same file as the output -o's run record" \
  "$oat" trajectory sample "$dir/t.yaml" -o "$dir/s2.csv" --tum "$dir/s2.csv.run.yaml"
check "the input trajectory is still intact" cmp "$dir/t.yaml" "$dir/t.keep"
start=$(date +%s)
fails_with "simulate -o '': refused before the flight" "-o: the path is empty" \
  "$oat" simulate "$dir/t.yaml" -o ''
check "simulate -o '': at once" test $(($(date +%s) - start)) -lt 3
mkdir -p "$dir/X"
check "simulate -o X/none/../ds" "$oat" simulate "$dir/short.yaml" --landmarks 4 -o "$dir/X/none/../ds_r"
cp "$dir/out" "$dir/simulate.log"
check "simulate: prints the path it wrote" grep -q "^wrote $dir/X/ds_r " "$dir/simulate.log"
check "simulate: wrote it there" test -s "$dir/X/ds_r/imu.csv"
fails_with "a NUL byte in a path (Python)" "the path holds a NUL byte" /usr/bin/python3 -c \
  "import sys; sys.path.insert(0, sys.argv[1]); import oat; oat.read_dataset(sys.argv[2]).write(sys.argv[2] + '2\0/../../x')" \
  "$(dirname "$oat")/../../python" "$dir/ds"
check "a NUL byte: nothing written" test ! -e "$dir/ds2" -a ! -e "$dir/x"

# ---- oat experiment: one process per directory, every file checked, failures counted ----
cat > "$dir/one.yaml" <<'YAML'
experiment: {trials: 1, seed: 4, landmarks: [4], jobs: 1}
methods:
  - {name: random, label: Random, paper: true, planner: none}
random_trajectory: {num_control_points: 11}
YAML
sed 's/seed: 4/seed: 5/' "$dir/one.yaml" > "$dir/other.yaml"
check "experiment" "$oat" experiment "$dir/one.yaml" -o "$dir/exp" --no-figures --no-statistics
fails_with "a locked directory" "in use by another oat process" \
  flock "$dir/exp" "$oat" experiment "$dir/one.yaml" -o "$dir/exp" --no-figures --no-statistics
check "the lock does not outlive its holder" \
  "$oat" experiment "$dir/one.yaml" -o "$dir/exp" --no-figures --no-statistics
for damage in "rm -f" "truncate -s 0" "sed -i /^config:/,\$d"; do
  cp -r "$dir/exp" "$dir/exp_d"
  $damage "$dir/exp_d/experiment.run.yaml"
  fails_with "record damaged ($damage): another study refused" "made by a different study" \
    "$oat" experiment "$dir/other.yaml" -o "$dir/exp_d" --no-figures --no-statistics
  check "record damaged ($damage): the same study resumes" \
    "$oat" experiment "$dir/one.yaml" -o "$dir/exp_d" --no-figures --no-statistics
  rm -rf "$dir/exp_d"
done
cat > "$dir/failing.yaml" <<'YAML'
experiment: {trials: 1, seed: 4, landmarks: [4], jobs: 1}
methods:
  - {name: random, label: Random, paper: true, planner: none}
  - {name: slow, label: Slow, planner: {method: mma, limits: {v_max: [0.05, 0.05, 0.05, 0.05]}}}
random_trajectory: {num_control_points: 11}
YAML
fails_with "failed runs: non-zero exit, counted" "1 of 2 runs failed" \
  "$oat" experiment "$dir/failing.yaml" -o "$dir/exp_f" --no-figures --no-statistics
cp "$dir/out" "$dir/failed.log"
check "failed runs: named with their file" grep -q "oat: failed run: .*slow_lm4.yaml" "$dir/failed.log"
check "failed runs: the report is written" test -s "$dir/exp_f/summary.csv"

# ---- second pass: studies that cannot mix ----
fails_with "-j -5 is refused" "--jobs = -5: must be >= 0" "$oat" experiment "$dir/one.yaml" -j -5 -o "$dir/x_exp"
check "experiment (another study)" "$oat" experiment "$dir/other.yaml" -o "$dir/exp_o" --no-figures --no-statistics
mkdir -p "$dir/mixed" && cp -r "$dir/exp_o/runs" "$dir/exp_o/trajectories" "$dir/mixed/"
: > "$dir/mixed/experiment.run.yaml"
fails_with "merge into another study's runs (empty record)" "made by a different study" \
  "$oat" experiment merge "$dir/exp" -o "$dir/mixed" --no-figures --no-statistics
check "merge into another study's runs: no summary mixing them" test ! -e "$dir/mixed/summary.csv"
cp -r "$dir/exp" "$dir/shard_bad" && cp "$dir/exp_o/runs/trial_0/random_lm4.yaml" "$dir/shard_bad/runs/trial_0/"
fails_with "a shard of this study holding another's runs" "shard_bad/runs/trial_0/random_lm4.yaml: made by a different study" \
  "$oat" experiment merge "$dir/shard_bad" -o "$dir/merged_bad" --no-figures --no-statistics
check "... leaves no output" test ! -e "$dir/merged_bad"
cp -r "$dir/exp" "$dir/shard_tmp" && echo junk > "$dir/shard_tmp/runs/trial_0/random_lm4.yaml.tmp.ABCDEF"
check "merge of a shard with a stale temporary" \
  "$oat" experiment merge "$dir/shard_tmp" -o "$dir/merged_tmp" --no-figures --no-statistics
check "... does not copy it" test -z "$(find "$dir/merged_tmp" -name '*.tmp.*')"
printf '%s\n%s\t%s\n# end of journal\n' "$journal_header" ../../../v/f.tmp.ABCDEF ../../../v/f \
  > "$dir/shard_tmp/runs/trial_0/random_lm4.yaml.commit"
fails_with "a journal in a shard is refused by merge" "random_lm4.yaml.commit" \
  "$oat" experiment merge "$dir/shard_tmp" -o "$dir/merged_j" --no-figures --no-statistics
check "... nothing renamed" grep -qx data "$dir/v/f"
"$oat" experiment merge "$dir/exp" -o "$dir/merged_ref" --no-figures --no-statistics >/dev/null
for k in 0 1 2 3 4 5 6 7; do
  rm -rf "$dir/merged_k"
  env OAT_TEST_FAIL_WRITE=$k "$oat" experiment merge "$dir/exp" -o "$dir/merged_k" --no-figures --no-statistics >/dev/null 2>&1
  if [ -n "$(find "$dir/merged_k" -path '*/runs/*' 2>/dev/null)" ]; then
    check "merge failed at write $k: no run files without the study's record" \
      grep -q "^config:" "$dir/merged_k/experiment.run.yaml"
  fi
  check "merge failed at write $k: a second merge completes it" \
    "$oat" experiment merge "$dir/exp" -o "$dir/merged_k" --no-figures --no-statistics
  check "merge failed at write $k: ... to the clean merge's summary" cmp "$dir/merged_k/summary.csv" "$dir/merged_ref/summary.csv"
done
printf '%s\n%s\t%s\n# end of journal\n' "$journal_header" ../v/f.tmp.ABCDEF ../v/f > "$dir/exp/report.md.commit"
fails_with "a foreign report.md.commit: the resume refuses it" "report.md.commit" \
  "$oat" experiment "$dir/one.yaml" -o "$dir/exp" --no-figures --no-statistics
check "... nothing renamed" grep -qx data "$dir/v/f"
rm "$dir/exp/report.md.commit"

# ---- second pass, adversarial review: what it found, refused ----
mkfifo "$dir/myfifo"
fails_with "-o a FIFO is not replaced" "-o '$dir/myfifo': is a FIFO, not a regular file; not replaced" \
  "$oat" metric "$dir/t.yaml" -o "$dir/myfifo"
check "... it is still a FIFO" test -p "$dir/myfifo"
if mknod "$dir/mynull" c 1 3 2>/dev/null; then
  fails_with "-o a device node is not replaced" "is a device, not a regular file" \
    "$oat" trajectory sample "$dir/t.yaml" -o "$dir/mynull"
  check "... it is still a device" test -c "$dir/mynull"
fi
echo "old log line" > "$dir/log"
fails_with "-o /dev/stdout (into a log file) is refused" "-o '/dev/stdout': below /dev or /proc" \
  sh -c "'$oat' trajectory random --seed 3 -o /dev/stdout >> '$dir/log'"
check "... the log is intact" grep -qx "old log line" "$dir/log"
mkdir -p "$dir/j1" && cp "$dir/t.yaml" "$dir/j1/t.yaml" && echo evil > "$dir/j1/t.yaml.tmp.ABCDEF"
printf '%s\n%s\t%s\n# end of journal\n' "$journal_header" t.yaml.tmp.ABCDEF t.yaml > "$dir/j1/out.json.commit"
fails_with "a journal renaming onto another file of its folder" "does not name the journal's own file first ('out.json')" \
  "$oat" metric "$dir/j1/t.yaml" -o "$dir/j1/out.json"
check "... the input is intact" cmp "$dir/j1/t.yaml" "$dir/t.yaml"
fails_with "-o an input's run record" "is the same file as the input trajectory's run record" \
  "$oat" trajectory sample "$dir/t.yaml" -o "$dir/t.yaml.run.yaml"
fails_with "-o an input's journal name" "a name of OAT's own (a journal" \
  "$oat" trajectory sample "$dir/t.yaml" -o "$dir/s3.csv" --tum "$dir/t.yaml.commit"
fails_with "--tum at the set's own journal" "a name of OAT's own" \
  "$oat" trajectory sample "$dir/t.yaml" -o "$dir/s3.csv" --tum "$dir/s3.csv.commit"
fails_with "-o inside the dataset of --calibration" "lies inside the input --rig's dataset" \
  "$oat" metric "$dir/t.yaml" --calibration "$dir/ds/calibration.yaml" -o "$dir/ds/x.json"
mkdir -p "$dir/user/runs/mine" && echo p > "$dir/user/notes.tmp.backup" && echo p > "$dir/user/runs/mine/data.tmp.v2save"
fails_with "experiment -o a folder of the user's" "holds 'notes.tmp.backup', which an experiment does not write" \
  "$oat" experiment "$dir/one.yaml" -o "$dir/user" --no-figures --no-statistics
check "... its files are kept" test -s "$dir/user/notes.tmp.backup" -a -s "$dir/user/runs/mine/data.tmp.v2save"
fails_with "experiment -o a dataset" "which an experiment does not write" \
  "$oat" experiment "$dir/one.yaml" -o "$dir/ds" --no-figures --no-statistics
cp -r "$dir/exp" "$dir/exp_j"
cp "$dir/exp_j/runs/trial_0/random_lm4.yaml" "$dir/exp_j/runs/trial_0/random_lm4.yaml.tmp.QQQQQQ"
cp "$dir/exp_o/runs/trial_0/random_lm4.yaml" "$dir/exp_j/runs/trial_0/random_lm4.yaml"
printf '%s\n%s\t%s\n# end of journal\n' "$journal_header" random_lm4.yaml.tmp.QQQQQQ random_lm4.yaml > "$dir/exp_j/runs/trial_0/random_lm4.yaml.commit"
fails_with "a journal masking another study's run in runs/ (resume)" "OAT writes no journal there" \
  "$oat" experiment "$dir/one.yaml" -o "$dir/exp_j" --no-figures --no-statistics
fails_with "... (merge)" "OAT writes no journal in a study's runs/" \
  "$oat" experiment merge "$dir/exp_j" -o "$dir/merged_jj" --no-figures --no-statistics
cp -r "$dir/exp" "$dir/exp_c" && cp "$dir/exp_o/runs/trial_0/random_lm4.csv" "$dir/exp_c/runs/trial_0/"
fails_with "merge: another study's CSV beside this study's status" "random_lm4.csv: not the CSV its" \
  "$oat" experiment merge "$dir/exp_c" -o "$dir/merged_c" --no-figures --no-statistics
check "resume: another study's CSV: the run is flown again" \
  "$oat" experiment "$dir/one.yaml" -o "$dir/exp_c" --no-figures --no-statistics
check "... to this study's CSV" cmp "$dir/exp_c/runs/trial_0/random_lm4.csv" "$dir/exp/runs/trial_0/random_lm4.csv"
cp -r "$dir/exp" "$dir/exp_l" && ln -sf "$dir/exp_o/runs/trial_0/random_lm4.csv" "$dir/exp_l/runs/trial_0/random_lm4.csv"
fails_with "merge: a symlinked CSV in a shard" "a symbolic link or not a regular file where a study writes one" \
  "$oat" experiment merge "$dir/exp_l" -o "$dir/merged_l" --no-figures --no-statistics
fails_with "merge -o inside a source" "lie one inside the other" \
  "$oat" experiment merge "$dir/exp" -o "$dir/exp/inner" --no-figures --no-statistics
check "... nothing made there" test ! -e "$dir/exp/inner"
mkdir -p "$dir/ds4/imu.csv" && echo mine > "$dir/ds4/imu.csv/notes.txt"
fails_with "simulate -o a folder whose imu.csv is a folder of the user's" "'imu.csv' is a folder" \
  "$oat" simulate "$dir/short.yaml" --landmarks 4 -o "$dir/ds4"
check "... its files are kept" test -s "$dir/ds4/imu.csv/notes.txt"
mkdir -p "$dir/empty_cwd"
fails_with "simulate -o . (the working directory): refused before the flight" "is the working directory" \
  sh -c "cd '$dir/empty_cwd' && '$oat' simulate '$dir/short.yaml' --landmarks 4 -o ."

if [ "$failures" -ne 0 ]; then echo "$failures hardening check(s) failed"; exit 1; fi
echo "all hardening checks passed"
