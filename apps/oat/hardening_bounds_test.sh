#!/usr/bin/env bash
# Issue 28's bounds that bound memory, end to end (docs/file_formats.md, "Limits"): YAML files
# that would crash a reader or cost gigabytes, files larger than their kind may be, rates and
# counts that would allocate past the 2 GB budget, and a CSV cut inside its last number. One
# line per case, with the message the user now sees; sparse files keep it to seconds.
set -u
oat="$1"
source "$(dirname "$0")/cli_test_lib.sh"

"$oat" trajectory random --seed 3 -o "$dir/t.yaml" >/dev/null
"$oat" trajectory random --seed 3 --control-points 10 -o "$dir/short.yaml" >/dev/null
"$oat" simulate "$dir/short.yaml" --landmarks 4 --seed 1 -o "$dir/ds" >/dev/null

# ---- YAML: one document, aliases that end, bounded nesting ----
printf 'random_trajectory: {seed: 1}\n---\nrandom_trajectory: {seed: 2}\n' > "$dir/two.yaml"
fails_with "a second YAML document" "two.yaml: line 2: a second YAML document starts here: a file holds one document" \
  "$oat" trajectory random --config "$dir/two.yaml" -o "$dir/x.yaml"
cp -r "$dir/ds" "$dir/ds_self"
sed -i 's/^metadata:$/metadata:\n  selfref: \&s [*s]/' "$dir/ds_self/calibration.yaml"
fails_with "a self-referencing alias in calibration.yaml" "ds_self/calibration.yaml: line 30, column 16: alias '*s' refers to a node that contains it (a recursive alias)" \
  "$oat" estimate "$dir/ds_self" -o "$dir/x.csv"
{ echo 'l0: &l0 [x, x, x, x, x, x, x, x, x, x]'
  for i in 1 2 3 4 5 6 7 8 9; do
    printf 'l%d: &l%d [' $i $i; for j in 1 2 3 4 5 6 7 8 9; do printf '*l%d, ' $((i - 1)); done
    printf '*l%d]\n' $((i - 1)); done; } > "$dir/laughs.yaml"
start=$(date +%s)
fails_with "billion laughs (600 bytes of nested aliases)" "laughs.yaml: line 6, column 45: more than 1e+06 nodes by here, every alias counted as the nodes it repeats" \
  "$oat" trajectory random --config "$dir/laughs.yaml" -o "$dir/x.yaml"
check "billion laughs: refused at once" test $(($(date +%s) - start)) -lt 3
/usr/bin/python3 -c "import sys; open(sys.argv[1], 'w').write('a: ' + '[' * 5000 + ']' * 5000 + '\n')" "$dir/deep.yaml"
fails_with "YAML nested 5000 deep" "deep.yaml: line 1, column 67: nested 65 levels deep; the limit is 64 levels" \
  "$oat" trajectory random --config "$dir/deep.yaml" -o "$dir/x.yaml"

# ---- size caps by kind, checked before reading (sparse files: nothing is read) ----
truncate -s 2000000 "$dir/big_config.yaml"
fails_with "a 2 MB configuration" "2000000 bytes, more than the 1000000" \
  "$oat" trajectory random --config "$dir/big_config.yaml" -o "$dir/x.yaml"
truncate -s 20000000 "$dir/big_t.yaml"
fails_with "a 20 MB trajectory" "20000000 bytes, more than the 12000000" "$oat" metric "$dir/big_t.yaml"
cp -r "$dir/ds" "$dir/ds_meta" && truncate -s 20000000 "$dir/ds_meta/calibration.yaml"
fails_with "a 20 MB calibration.yaml" "20000000 bytes, more than the 1000000" \
  "$oat" estimate "$dir/ds_meta" -o "$dir/x.csv"
fails_with "a 20 MB --calibration" "20000000 bytes, more than the 1000000" \
  "$oat" metric "$dir/t.yaml" --calibration "$dir/ds_meta/calibration.yaml"
cp -r "$dir/ds" "$dir/ds_sparse" && truncate -s 2500000000 "$dir/ds_sparse/imu.csv"
fails_with "a 2.5 GB sparse imu.csv" "its CSV files hold about 2.5 GB (imu.csv: 2.5e+09 bytes); the limit is 5e+08 bytes, checked before reading" \
  "$oat" estimate "$dir/ds_sparse" -o "$dir/x.csv"
"$oat" estimate "$dir/ds" -o "$dir/e.csv" >/dev/null
truncate -s 600000000 "$dir/e.csv"
fails_with "a 600 MB estimates file" "600000000 bytes, more than the 500000000" \
  "$oat" evaluate "$dir/ds" "$dir/e.csv"

# ---- dataset rows against the declared rates ----
cp -r "$dir/ds" "$dir/ds_rate"
sed -i 's/^\(  rate: \)400$/\1100/' "$dir/ds_rate/calibration.yaml"
fails_with "imu.csv at 4 times imu.rate" "imu.csv: 1201 samples over 3 s (t = 0 to 3): more than imu.rate = 100 Hz gives, at most 331" \
  "$oat" estimate "$dir/ds_rate" -o "$dir/x.csv"

# ---- sampling rates against duration, before allocating ----
fails_with "sample --rate 3e6" "rate = 3e+06: 1.65e+07 samples over 5.5 s (about 33 GB); the limit is 1e+06" \
  "$oat" trajectory sample "$dir/t.yaml" --rate 3e6 -o "$dir/x.csv"
fails_with "sample --rate 3e6, 3 s flight" "rate = 3e+06: 9e+06 samples over 3 s (about 18 GB); the limit is 1e+06" \
  "$oat" trajectory sample "$dir/short.yaml" --rate 3e6 -o "$dir/x.csv"
printf 'experiment: {sample_rate: 2e6}\n' > "$dir/sample_rate.yaml"
fails_with "experiment.sample_rate 2e6" "experiment.sample_rate = 2e+06: 1.1e+07 samples over the study's 5.5 s flight (about 22 GB); the limit is 1e+06" \
  "$oat" experiment "$dir/sample_rate.yaml" -o "$dir/x_exp"
check "refused before the directory is made" test ! -e "$dir/x_exp"

# ---- counts with an upper bound ----
printf 'estimator: {max_clones: 1000}\n' > "$dir/clones.yaml"
fails_with "max_clones 1000" "max_clones = 1000: must be at most 100: the state is 21 + 6 max_clones wide" \
  "$oat" estimate "$dir/ds" --config "$dir/clones.yaml" -o "$dir/x.csv"

# ---- a CSV ends with a newline ----
cp -r "$dir/ds" "$dir/ds_cut"
head -c -3 "$dir/ds/imu.csv" > "$dir/ds_cut/imu.csv"
for pattern in "ds_cut/imu.csv:1202: the last line '3,0.0128" "does not end with a newline: is the file cut short?"; do
  fails_with "imu.csv cut inside its last number" "$pattern" "$oat" estimate "$dir/ds_cut" -o "$dir/x.csv"
done

if [ "$failures" -ne 0 ]; then echo "$failures bounds check(s) failed"; exit 1; fi
echo "all bounds checks passed"
