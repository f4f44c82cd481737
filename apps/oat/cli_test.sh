#!/usr/bin/env bash
# End-to-end test of the oat command line: outputs, run records, exit codes, error messages.
set -u
oat="$1"
source_dir="$2"
source "$(dirname "$0")/cli_test_lib.sh"

check "help" "$oat" --help
# oat defaults: every field of every section; a run record must hold every field it uses.
check "defaults" "$oat" defaults
"$oat" defaults > "$dir/defaults.yaml"
check "defaults of one section" "$oat" defaults rig
fails_with "defaults unknown section" "section 'rigg'" "$oat" defaults rigg
covers() {  # covers RECORD SECTION...: the record's config has every key of those sections
  /usr/bin/python3 "$source_dir/apps/oat/record_covers.py" "$dir/defaults.yaml" "$@"
}
check "version" "$oat" --version
check "random" "$oat" trajectory random --seed 3 -o "$dir/t.yaml"
check "trajectory file written" test -s "$dir/t.yaml"
check "run record written" grep -q "seed: 3" "$dir/t.yaml.run.yaml"
check "random record has every field" covers "$dir/t.yaml.run.yaml" random_trajectory
check "sample" "$oat" trajectory sample "$dir/t.yaml" --rate 50 -o "$dir/s.csv" --tum "$dir/s.tum"
check "csv rows" test "$(wc -l < "$dir/s.csv")" -eq 277   # 5.5 s at 50 Hz: 276 samples + header
check "tum rows" test "$(wc -l < "$dir/s.tum")" -eq 277
check "same seed, same file" "$oat" trajectory random --seed 3 -o "$dir/t2.yaml"
check "reproducible" cmp "$dir/t.yaml" "$dir/t2.yaml"
printf 'random_trajectory:\n  seed: 9\n  limits: {v_max: [1, 1, 1, 1]}\n' > "$dir/cfg.yaml"
check "config file" "$oat" trajectory random --config "$dir/cfg.yaml" -o "$dir/t3.yaml"
check "config resolved" grep -q "seed: 9" "$dir/t3.yaml.run.yaml"

check "shipped config" "$oat" trajectory random --config "$source_dir/configs/random_trajectory.yaml" \
  -o "$dir/t4.yaml"
check "shipped config equals the built-in defaults" \
  "$oat" trajectory random -o "$dir/t5.yaml"
check "same trajectory" diff <(grep -v '^  generator' "$dir/t4.yaml") <(grep -v '^  generator' "$dir/t5.yaml")

# oat metric
check "metric deterministic" "$oat" metric "$dir/t.yaml"
check "metric stochastic to JSON" "$oat" metric "$dir/t.yaml" --method stochastic --metric log_det \
  --select p_IC q_IC --marginal -o "$dir/m.json"
check "metric JSON written" grep -q '"information"' "$dir/m.json"
check "metric record" grep -q "method: stochastic" "$dir/m.json.run.yaml"
check "metric record has every field" covers "$dir/m.json.run.yaml" observability rig prior
check "metric JSON parses" /usr/bin/python3 -c "import json,sys; d=json.load(open(sys.argv[1])); assert len(d['information'])==21 and len(d['per_window'])==27" "$dir/m.json"
fails_with "metric bad method" "--method = 'random'" "$oat" metric "$dir/t.yaml" --method random
fails_with "metric bad block" "unknown block 'p_CI'" "$oat" metric "$dir/t.yaml" --select p_CI
fails_with "metric bad order" "order = 9" "$oat" metric "$dir/t.yaml" --order 9
printf 'observability:\n  windw: 0.2\n' > "$dir/obs.yaml"
fails_with "metric unknown config key" "observability.windw: unknown key" \
  "$oat" metric "$dir/t.yaml" --config "$dir/obs.yaml"
# the landmark model and the predicted accuracy
check "metric predict" "$oat" metric "$dir/t.yaml" --predict --landmarks 40 -o "$dir/p.json"
check "metric predict prints mm and deg" sh -c "\"$oat\" metric \"$dir/t.yaml\" --predict | grep -q 'p_IC .* mm' && \"$oat\" metric \"$dir/t.yaml\" --predict | grep -q 'q_IC .* deg'"
check "metric predict JSON" /usr/bin/python3 -c "import json,sys; d=json.load(open(sys.argv[1])); assert d['model']=='landmarks' and len(d['predicted_std'])==6 and all(0<s<0.05 for s in d['predicted_std'][:3])" "$dir/p.json"
check "metric landmark model a_optimal" "$oat" metric "$dir/t.yaml" --model landmarks --method stochastic \
  --metric a_optimal --marginal
fails_with "metric bad model" "--model = 'camera'" "$oat" metric "$dir/t.yaml" --model camera
fails_with "metric no landmarks" "landmarks.per_frame = 0" "$oat" metric "$dir/t.yaml" --landmarks 0
printf 'observability:\n  model: landmarks\n  landmarks: {min_depth: 9}\n' > "$dir/lm.yaml"
fails_with "metric depth range" "landmarks.max_depth = 7" "$oat" metric "$dir/t.yaml" --config "$dir/lm.yaml"

# oat optimize
check "optimize mma from a seed" "$oat" optimize --method mma --random-seed 3 -o "$dir/mma.yaml"
check "optimize deterministic from a file" "$oat" optimize --init "$dir/t.yaml" -o "$dir/det.yaml"
check "optimize stochastic" "$oat" optimize --method stochastic --init "$dir/t.yaml" \
  --max-iterations 5 -o "$dir/sto.yaml"
check "optimized file is read by sample" "$oat" trajectory sample "$dir/det.yaml" -o "$dir/det.csv"
check "optimized file is read by metric" "$oat" metric "$dir/sto.yaml" --method stochastic
check "optimize on the landmark model" "$oat" optimize --method stochastic --model landmarks \
  --landmarks 40 --init "$dir/t.yaml" --max-iterations 3 -o "$dir/lm_sto.yaml"
check "landmark plan records its model" grep -q "model: landmarks" "$dir/lm_sto.yaml.run.yaml"
check "optimize record" grep -q "method: deterministic" "$dir/det.yaml.run.yaml"
check "optimize record has every field" covers "$dir/det.yaml.run.yaml" planner observability rig prior
check "optimize from a seed records its generator" covers "$dir/mma.yaml.run.yaml" random_trajectory
fails_with "optimize needs an init" "exactly one of" "$oat" optimize -o "$dir/x.yaml"
fails_with "optimize bad method" "--method = 'fast'" "$oat" optimize --method fast --random-seed 1 -o "$dir/x.yaml"
printf 'planner:\n  limits: {v_max: [0.05, 0.05, 0.05, 0.05]}\n' > "$dir/slow.yaml"
fails_with "optimize infeasible" "infeasible" "$oat" optimize --init "$dir/t.yaml" --config "$dir/slow.yaml" -o "$dir/x.yaml"
# The acceleration budget: it holds, is recorded, and an impossible one names the least cost.
check "optimize with a budget" "$oat" optimize --random-seed 3 --accel-budget 12 --max-iterations 40 -o "$dir/bud.yaml"
check "budget recorded" grep -q "accel_budget: 12" "$dir/bud.yaml"
check "budget held" /usr/bin/python3 -c "import sys, yaml; m = yaml.safe_load(open(sys.argv[1]))['metadata']['plan']; sys.exit(m['knot_acceleration_cost_final'] > 12 * (1 + 1e-6))" "$dir/bud.yaml"
fails_with "optimize budget below the least cost" "below the least knot acceleration cost" \
  "$oat" optimize --random-seed 3 --accel-budget 0.001 --max-iterations 30 -o "$dir/x.yaml"
fails_with "optimize negative budget" "accel_budget = -5" "$oat" optimize --random-seed 3 --accel-budget -5 -o "$dir/x.yaml"
# Issue 30: the flags oat metric has, on optimize too, and "at random's own cost" as a factor:
# F = 1 holds J_knot to the initial trajectory's, which oat metric prints.
check "optimize the landmark model's A-optimal marginal planner at random's cost" \
  "$oat" optimize --method stochastic --model landmarks --landmarks 40 --metric a_optimal \
  --marginal --select p_IC --accel-budget-factor 1 --random-seed 3 --max-iterations 30 \
  -o "$dir/lmf.yaml"
check "the factor recorded" grep -q "accel_budget_factor: 1" "$dir/lmf.yaml"
check "the flags reached the planner" /usr/bin/python3 -c "
import sys, yaml
r = yaml.safe_load(open(sys.argv[1]))['config']['observability']
assert r['model'] == 'landmarks' and r['landmarks']['per_frame'] == 40, r
assert r['metric']['kind'] == 'a_optimal' and r['metric']['marginal'] and r['selection'] == ['p_IC'], r
" "$dir/lmf.yaml.run.yaml"
"$oat" trajectory random --seed 3 -o "$dir/r3.yaml" >/dev/null
jknot=$("$oat" metric "$dir/r3.yaml" | sed -n 's/^J_knot \([^ ]*\) .*/\1/p')
check "metric prints J_knot" test -n "$jknot"
check "factor 1 is the initial trajectory's J_knot, as metric prints it" /usr/bin/python3 -c "
import sys, yaml
m = yaml.safe_load(open(sys.argv[1]))['metadata']
assert abs(m['accel_budget'] - float(sys.argv[2])) <= 1e-5 * float(sys.argv[2]), (m['accel_budget'], sys.argv[2])
assert m['plan']['knot_acceleration_cost_final'] <= m['accel_budget'] * (1 + 1e-6), m
" "$dir/lmf.yaml" "$jknot"
fails_with "budget and factor together" "not both" \
  "$oat" optimize --random-seed 3 --accel-budget 5 --accel-budget-factor 1 -o "$dir/x.yaml"
fails_with "factor zero" "--accel-budget-factor = 0: must be a finite number > 0" \
  "$oat" optimize --random-seed 3 --accel-budget-factor 0 -o "$dir/x.yaml"
fails_with "optimize bad metric" "--metric = 'tr'" "$oat" optimize --random-seed 3 --metric tr -o "$dir/x.yaml"

# One rig: what oat defaults rig prints is what --rig reads, partial files keep the defaults,
# and the default rig is the one the simulator flies.
"$oat" defaults rig > "$dir/rig.yaml"
check "defaults rig is a rig file" "$oat" metric "$dir/r3.yaml" --rig "$dir/rig.yaml"
check "the default rig is the flown rig" cmp <("$oat" metric "$dir/r3.yaml" --rig "$dir/rig.yaml") \
  <("$oat" metric "$dir/r3.yaml")
# A 30 Hz camera on a 200 Hz IMU: frames between physics steps (docs/simulation.md).
printf 'rig:\n  imu: {rate: 200}\n  camera: {rate: 30}\n' > "$dir/rig30.yaml"
check "a partial rig file" "$oat" metric "$dir/r3.yaml" --rig "$dir/rig30.yaml" --method stochastic
printf 'rig:\n  camera: {rat: 20}\n' > "$dir/rig_typo.yaml"
fails_with "rig file unknown key" "rig.camera.rat: unknown key" \
  "$oat" metric "$dir/r3.yaml" --rig "$dir/rig_typo.yaml"
printf 'planner: {}\n' > "$dir/rig_none.yaml"
fails_with "rig file without rig:" "planner: unknown key (allowed: rig)" \
  "$oat" metric "$dir/r3.yaml" --rig "$dir/rig_none.yaml"
check "simulate a rig" "$oat" simulate "$dir/r3.yaml" --rig "$dir/rig30.yaml" --landmarks 10 --seed 1 \
  -o "$dir/ds30"
check "the rig flown" grep -q "rate: 30$" "$dir/ds30/calibration.yaml"
check "estimate with a rig" "$oat" estimate "$dir/ds30" --rig "$dir/rig30.yaml" -o "$dir/e30.csv"
cp "$dir/out" "$dir/e30.out"
check "the calibration in mm and degrees, the quaternion's order named" \
  grep -q "final q_IC .* (x y z w) (σ .* deg)" "$dir/e30.out"
# The calibration's result as a rig: the final T_IC as the guess, its σ, and Kalibr's files.
check "estimate writes the calibrated rig" "$oat" estimate "$dir/ds30" --rig "$dir/rig30.yaml" \
  -o "$dir/e30b.csv" --calibrated "$dir/calibrated.yaml" --kalibr "$dir/calibrated"
check "the calibrated rig is the last estimate, with its sigma" /usr/bin/python3 -c "
import csv, math, sys, yaml
rows = list(csv.DictReader(open(sys.argv[1])))
rig = yaml.safe_load(open(sys.argv[2]))
last = rows[-1]
e = rig['extrinsics']
assert e['initial']['p_IC'] == [float(last[k]) for k in ('picx', 'picy', 'picz')], e
assert e[True] == e['initial'], e  # PyYAML reads the key true as a bool
sigma = rig['metadata']['sigma_p_IC']
cov = rig['metadata']['covariance_T_IC']
assert all(abs(sigma[i] - math.sqrt(cov[i][i])) <= 1e-15 for i in range(3)), (sigma, cov)
assert e['prior_std_p_IC'] == max(sigma), e
assert rig['camera']['rate'] == 30, rig['camera']
" "$dir/e30b.csv" "$dir/calibrated.yaml"
check "the calibrated rig is a rig file" "$oat" metric "$dir/r3.yaml" --rig "$dir/calibrated.yaml"
check "its Kalibr files import back" "$oat" rig import --kalibr "$dir/calibrated-camchain.yaml" \
  "$dir/calibrated-imu.yaml" -o "$dir/reimported.yaml"
check "to the same T_IC" /usr/bin/python3 -c "
import sys, yaml
a, b = (yaml.safe_load(open(p))['extrinsics']['initial'] for p in sys.argv[1:3])
assert max(abs(x - y) for x, y in zip(a['p_IC'] + a['q_IC'], b['p_IC'] + b['q_IC'])) < 1e-12, (a, b)
" "$dir/calibrated.yaml" "$dir/reimported.yaml"
fails_with "an empty --kalibr prefix" "--kalibr = '': expected a PREFIX of file names" \
  "$oat" estimate "$dir/ds30" -o "$dir/xc.csv" --calibrated "$dir/xc.yaml" --kalibr ""
fails_with "a --kalibr folder, not a prefix" "--kalibr = '$dir/': expected a PREFIX" \
  "$oat" estimate "$dir/ds30" -o "$dir/xc.csv" --calibrated "$dir/xc.yaml" --kalibr "$dir/"
fails_with "a calibration with T_IC held fixed" "T_IC was held at its guess" \
  "$oat" estimate "$dir/ds30" -o "$dir/xc.csv" --calibrated "$dir/xc.yaml" --fixed-extrinsics
check "a refused calibration writes nothing" test ! -e "$dir/xc.csv" -a ! -e "$dir/xc.yaml"
# Issue 32: a camera 5 ms late, its offset estimated (--time-offset); the calibrated rig and its
# Kalibr camchain carry it.
printf 'simulation:\n  time_offset: {value: 0.005}\n' > "$dir/sim_td.yaml"
check "simulate a time offset" "$oat" simulate "$dir/r3.yaml" --config "$dir/sim_td.yaml" \
  --landmarks 40 --seed 2 -o "$dir/ds_td"
check "estimate it" "$oat" estimate "$dir/ds_td" --time-offset -o "$dir/etd.csv" \
  --calibrated "$dir/td.yaml" --kalibr "$dir/td"
check "the calibrated rig has t_d" /usr/bin/python3 -c "
import csv, sys, yaml
last = list(csv.DictReader(open(sys.argv[1])))[-1]
rig = yaml.safe_load(open(sys.argv[2]))
chain = yaml.safe_load(open(sys.argv[3]))
t_d, sigma = float(last['td']), float(last['sigma_td'])
assert abs(t_d - 0.005) < max(3 * sigma, 5e-4), (t_d, sigma)
assert rig['camera']['timeshift_cam_imu'] == t_d, rig['camera']
assert rig['camera']['timeshift_prior_std'] == sigma == rig['metadata']['sigma_t_d'], rig
assert chain['cam0']['timeshift_cam_imu'] == t_d, chain['cam0']
" "$dir/etd.csv" "$dir/td.yaml" "$dir/td-camchain.yaml"
check "simulate pose data" "$oat" simulate "$dir/r3.yaml" --sensor pose -o "$dir/dp_td"
fails_with "a time offset on pose data" "calibrate_time_offset = true: the pose EKF does not estimate" \
  "$oat" estimate "$dir/dp_td" --time-offset -o "$dir/x.csv"
fails_with "--model pose with --landmarks" "--landmarks 10 is the landmark model's count; --model pose contradicts it" \
  "$oat" metric "$dir/r3.yaml" --model pose --landmarks 10
printf 'rig:\n  sensor: pose\n' > "$dir/rig_pose_metric.yaml"
fails_with "the landmark model on a pose rig" "sensor = pose: the landmark model predicts a stereo camera's pixels" \
  "$oat" metric "$dir/r3.yaml" --rig "$dir/rig_pose_metric.yaml" --landmarks 10
printf 'rig:\n  camera: {width: 1000000000}\n' > "$dir/rig_wide.yaml"
fails_with "an absurd image" "rig: camera.width = 1000000000: must be in [1, 65536]" \
  "$oat" metric "$dir/r3.yaml" --rig "$dir/rig_wide.yaml"
fails_with "a budget factor below the least cost names the factor" \
  "--accel-budget-factor 0.01 (accel_budget = the factor x the initial J_knot" \
  "$oat" optimize --accel-budget-factor 0.01 --random-seed 3 --max-iterations 20 -o "$dir/x.yaml"
: > "$dir/rig_empty.yaml"
fails_with "an empty rig file" "rig_empty.yaml: expected a rig file: the section rig:" \
  "$oat" metric "$dir/r3.yaml" --rig "$dir/rig_empty.yaml"
printf 'experiment: {trials: 1, landmarks: [10]}\nrig: {sensor: pose}\nmethods:\n  - {name: random, planner: none}\n' \
  > "$dir/study_pose.yaml"
fails_with "a study of a pose-sensor rig, refused before it flies" \
  "rig.sensor (simulation.sensor) = pose: a study flies the stereo camera" \
  "$oat" experiment "$dir/study_pose.yaml" -o "$dir/study_pose"
check "and nothing written" test ! -e "$dir/study_pose"
fails_with "--kalibr without --calibrated" "--kalibr PREFIX needs --calibrated FILE" \
  "$oat" estimate "$dir/ds30" -o "$dir/x.csv" --kalibr "$dir/k"
printf 'rig:\n  sensor: pose\n' > "$dir/rig_pose.yaml"
fails_with "estimate with another sensor's rig" "rig_pose.yaml: sensor = pose, but the dataset holds stereo data" \
  "$oat" estimate "$dir/ds30" --rig "$dir/rig_pose.yaml" -o "$dir/x.csv"
for section in experiment batch methods; do
  check "defaults $section" "$oat" defaults $section
done

fails_with "missing file" "nope.yaml" "$oat" trajectory sample "$dir/nope.yaml" -o "$dir/x.csv"
fails_with "bad rate" "rate = -1" "$oat" trajectory sample "$dir/t.yaml" --rate -1 -o "$dir/x.csv"
fails_with "wrong type" "--seed = 'abc'" "$oat" trajectory random --seed abc -o "$dir/x.yaml"
fails_with "negative seed" "--seed = '-1'" "$oat" trajectory random --seed -1 -o "$dir/x.yaml"
fails_with "huge seed" "--seed" "$oat" trajectory random --seed 18446744073709551616 -o "$dir/x.yaml"
fails_with "huge rate" "rate = 1e+300" "$oat" trajectory sample "$dir/t.yaml" --rate 1e300 -o "$dir/x.csv"
check "sample record beside its own result" grep -q "rate: 50" "$dir/s.csv.run.yaml"
check "generator record kept" grep -q "seed: 3" "$dir/t.yaml.run.yaml"
fails_with "infeasible" "v_max" "$oat" trajectory random --v-max 0.01 0.01 0.01 0.01 -o "$dir/x.yaml"
fails_with "invalid limit" "v_max[z] = -1" "$oat" trajectory random --v-max 1 1 -1 1 -o "$dir/x.yaml"
printf 'random_trajectory:\n  sede: 9\n' > "$dir/bad.yaml"
fails_with "unknown config key" "random_trajectory.sede: unknown key" \
  "$oat" trajectory random --config "$dir/bad.yaml" -o "$dir/x.yaml"
printf 'order: 5\nknot_spacing: .nan\nt0: 0\ncontrol_points: []\n' > "$dir/nan.yaml"
fails_with "NaN in trajectory" "knot_spacing = '.nan'" \
  "$oat" trajectory sample "$dir/nan.yaml" -o "$dir/x.csv"
check "failed runs wrote nothing" test ! -e "$dir/x.csv" -a ! -e "$dir/x.yaml"
# A failing run must not clobber an existing result.
cp "$dir/s.csv" "$dir/keep.csv"
"$oat" trajectory sample "$dir/nan.yaml" -o "$dir/s.csv" >/dev/null 2>&1
check "existing result kept" cmp "$dir/s.csv" "$dir/keep.csv"

# oat simulate
check "simulate" "$oat" simulate "$dir/t.yaml" --landmarks 40 --seed 2 -o "$dir/ds"
for f in calibration.yaml imu.csv features.csv ground_truth.csv landmarks.csv simulation.run.yaml; do
  check "dataset file $f" test -s "$dir/ds/$f"
done
check "dataset imu rows" test "$(wc -l < "$dir/ds/imu.csv")" -eq 2202       # 5.5 s at 400 Hz + header
check "dataset feature rows" test "$(wc -l < "$dir/ds/features.csv")" -eq 4481  # 56 frames x 40 x 2 + header
check "simulate record" grep -q "landmarks_per_frame: 40" "$dir/ds/simulation.run.yaml"
check "simulate record has every field" covers "$dir/ds/simulation.run.yaml" simulation
check "simulate again" "$oat" simulate "$dir/t.yaml" --landmarks 40 --seed 2 -o "$dir/ds2"
check "same seed, same dataset" diff -r -x simulation.run.yaml "$dir/ds" "$dir/ds2"
check "simulate pose sensor" "$oat" simulate "$dir/t.yaml" --sensor pose -o "$dir/dp"
check "pose dataset" test "$(wc -l < "$dir/dp/poses.csv")" -eq 57
check "simulate a planned trajectory" "$oat" simulate "$dir/det.yaml" --landmarks 4 -o "$dir/ddet"
check "simulate the realistic preset" "$oat" simulate "$dir/t.yaml" --preset realistic --landmarks 40 --seed 2 -o "$dir/dreal"
check "realistic dataset has its camera truth" test "$(wc -l < "$dir/dreal/camera_truth.csv")" -gt 50
check "realistic record says so" grep -q "preset: realistic" "$dir/dreal/simulation.run.yaml"
check "realistic metadata sums up the camera" grep -q "median_blur:" "$dir/dreal/calibration.yaml"
check "realistic dataset estimates" "$oat" estimate "$dir/dreal" -o "$dir/dreal_est.csv"
printf 'simulation:\n  camera: {exposure_time: 0}\n  blur: {loss_blur: 0}\n' > "$dir/sim_sharp.yaml"
check "a key overrides the preset" "$oat" simulate "$dir/t.yaml" --preset realistic --config "$dir/sim_sharp.yaml" --landmarks 10 -o "$dir/dsharp"
check "overridden exposure is 0" grep -q "exposure_time: 0$" "$dir/dsharp/simulation.run.yaml"
fails_with "simulate bad preset" "--preset = 'noisy'" "$oat" simulate "$dir/t.yaml" --preset noisy -o "$dir/x"
fails_with "simulate zero landmarks" "landmarks_per_frame = 0" "$oat" simulate "$dir/t.yaml" --landmarks 0 -o "$dir/x"
fails_with "simulate missing model" "model_file = '$dir/none.xml': file not found" \
  "$oat" simulate "$dir/t.yaml" --model "$dir/none.xml" -o "$dir/x"
printf 'simulation:\n  imu: {rate: -5}\n' > "$dir/sim_bad.yaml"
fails_with "simulate negative rate" "simulation.imu.rate = -5" "$oat" simulate "$dir/t.yaml" --config "$dir/sim_bad.yaml" -o "$dir/x"
fails_with "simulate bad sensor" "--sensor = 'lidar'" "$oat" simulate "$dir/t.yaml" --sensor lidar -o "$dir/x"
check "failed runs leave no dataset" test ! -e "$dir/x/calibration.yaml"

# oat estimate / oat evaluate
check "estimate" "$oat" estimate "$dir/ds" -o "$dir/est.csv"
check "estimate rows" test "$(wc -l < "$dir/est.csv")" -eq 57
check "estimate record" test -s "$dir/est.csv.run.yaml"
check "estimate record has every field" covers "$dir/est.csv.run.yaml" estimator
check "evaluate" "$oat" evaluate "$dir/ds" "$dir/est.csv" -o "$dir/err.csv"
"$oat" evaluate "$dir/ds" "$dir/est.csv" > "$dir/eval.txt" 2>&1
check "evaluate reports p_IC" grep -q "p_IC final" "$dir/eval.txt"
check "errors written" test -s "$dir/err.csv"
check "estimate pose dataset" "$oat" estimate "$dir/dp" -o "$dir/estp.csv"
check "evaluate pose dataset" "$oat" evaluate "$dir/dp" "$dir/estp.csv"
# The pose EKF's own options reach it, and the resolved record repeats the run exactly.
printf 'estimator:\n  pose_ekf: {noise_scale: 3, chi2_gate: true}\n' > "$dir/est_pose.yaml"
check "estimate with pose EKF options" "$oat" estimate "$dir/dp" --config "$dir/est_pose.yaml" -o "$dir/estp3.csv"
check "pose EKF noise_scale changes the estimates" bash -c "test -s '$dir/estp3.csv' && ! cmp -s '$dir/estp.csv' '$dir/estp3.csv'"
check "pose EKF options recorded" grep -q "chi2_gate: true" "$dir/estp3.csv.run.yaml"
sed -n '/^  estimator:/,$p' "$dir/estp3.csv.run.yaml" | sed 's/^  //' > "$dir/est_resolved.yaml"
check "estimate from the resolved record" "$oat" estimate "$dir/dp" --config "$dir/est_resolved.yaml" -o "$dir/estp4.csv"
check "the resolved record repeats the run" cmp "$dir/estp3.csv" "$dir/estp4.csv"
fails_with "estimate missing dataset" "not a directory" "$oat" estimate "$dir/nowhere" -o "$dir/x.csv"
cp -r "$dir/ds" "$dir/ds_nan"
sed -i '5s/^\([^,]*\),[^,]*,/\1,nan,/' "$dir/ds_nan/imu.csv"
fails_with "estimate NaN in the IMU" "imu.csv:5: column 'wx' = 'nan'" "$oat" estimate "$dir/ds_nan" -o "$dir/x.csv"
check "a failed estimate writes nothing" test ! -e "$dir/x.csv"
printf 'estimator:\n  max_clone: 3\n' > "$dir/est_bad.yaml"
fails_with "estimate unknown key" "estimator.max_clone: unknown key" "$oat" estimate "$dir/ds" --config "$dir/est_bad.yaml" -o "$dir/x.csv"
# The batch estimator (--estimator batch): the same CSV, its solve in the record, its options
# through estimator.batch, and a run repeated bit for bit from its resolved record.
check "estimate batch" "$oat" estimate "$dir/ds" --estimator batch -o "$dir/estb.csv"
check "batch rows" test "$(wc -l < "$dir/estb.csv")" -eq 57
check "batch record names it" grep -q "filter: batch" "$dir/estb.csv.run.yaml"
check "batch record has the solve" grep -q "status: converged" "$dir/estb.csv.run.yaml"
check "evaluate batch" "$oat" evaluate "$dir/ds" "$dir/estb.csv"
printf 'estimator:\n  batch: {robust_loss: huber, loss_scale: 2}\n' > "$dir/est_batch.yaml"
check "batch with options" "$oat" estimate "$dir/ds" --estimator batch --config "$dir/est_batch.yaml" -o "$dir/estb2.csv"
check "batch options recorded" grep -q "robust_loss: huber" "$dir/estb2.csv.run.yaml"
sed -n '/^  estimator:/,/^  batch_solve:/p' "$dir/estb2.csv.run.yaml" | sed '$d' | sed 's/^  //' > "$dir/estb_resolved.yaml"
check "batch from the resolved record" "$oat" estimate "$dir/ds" --estimator batch --config "$dir/estb_resolved.yaml" -o "$dir/estb3.csv"
check "the resolved record repeats the batch run" cmp "$dir/estb2.csv" "$dir/estb3.csv"
fails_with "batch on a pose dataset" "needs a stereo dataset" "$oat" estimate "$dir/dp" --estimator batch -o "$dir/x.csv"
fails_with "unknown estimator" "--estimator = 'kalman'" "$oat" estimate "$dir/ds" --estimator kalman -o "$dir/x.csv"
printf 'estimator:\n  batch: {max_iterations: 0}\n' > "$dir/est_batch_bad.yaml"
fails_with "batch bad option" "estimator.batch.max_iterations = 0" "$oat" estimate "$dir/ds" --estimator batch --config "$dir/est_batch_bad.yaml" -o "$dir/x.csv"
check "a failed batch writes nothing" test ! -e "$dir/x.csv"

if [ "$failures" -ne 0 ]; then echo "$failures CLI check(s) failed"; exit 1; fi
echo "all CLI checks passed"
