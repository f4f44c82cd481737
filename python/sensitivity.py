#!/usr/bin/python3
"""The estimators' sensitivity to the simulated camera's and IMU's effects
(docs/simulation.md, "Sensitivity of the estimators").

    PYTHONPATH=build/release/python /usr/bin/python3 python/sensitivity.py \
        configs/sensitivity.yaml -o out/sensitivity [--trials N]
        [--effects ideal,blur,...] [--estimator batch [--robust-loss huber]]
        [--time-offset] [--rolling-shutter]

Runs the study of CONFIG once (its plans and its ideal flights: `oat experiment`), then flies
every run's trajectory again, with the run's own sensor seed and initial guess, once per
effect (each alone at the realistic preset's value, then the preset itself), and estimates
with the study's MSCKF (or, with --estimator batch, the batch estimator under its robust
loss), without and with blur-aware weighting (where the rig has an exposure:
with none the two are the same estimator). Writes OUT/sensitivity.csv (one row per trial,
method, effect and weighting) and OUT/sensitivity.md (the table: the median final |p_IC| error
of each method, its paired ratio to the ideal flight, and the paired ratio of each planner to
random, each with a 95 % bootstrap interval, and the Wilcoxon signed-rank p of the planner
against random).

With --time-offset (issue 32), every flight with a camera-IMU time offset is estimated again
with t_d calibrated (calibrate_time_offset; the batch then computes its covariance), and a
second table gives, per effect and method, the median final |t_d error| and sigma [ms] and the
mean over runs of the final NEES of t_d with its 95 % chi-squared band.

With --rolling-shutter, every flight with a line time (the rolling_shutter and preset effects)
is estimated with the rolling shutter modelled (rolling_shutter: true in the estimator
section); run the script without it for the same table unmodelled.
"""

import argparse
import csv
import os
import sys

import numpy as np
from scipy import stats

import oat

# The effects, each alone: the keys of the `simulation:` section that the realistic preset
# sets for it (SimulationOptions::ApplyPreset). "preset" is all of them.
EFFECTS = {
    "ideal": [],
    "blur": [("camera", "exposure_time"), ("blur", None)],
    "rolling_shutter": [("camera", "line_time")],
    "time_offset": [("time_offset", None)],
    # The preset's 5 ms without its drift (10 us/s): a constant offset, what the estimators
    # model (issue 32).
    "time_offset_constant": [("time_offset", "value")],
    "outliers": [("outliers", None)],
    "distortion": [("camera", "distortion")],
    "imu_errors": [("imu_errors", None)],
    "imu_turn_on_bias": [("imu_errors", "turn_on_gyro_bias_std"),
                         ("imu_errors", "turn_on_accel_bias_std")],
    "imu_scale_misalignment": [("imu_errors", k) for k in (
        "gyro_scale", "gyro_misalignment", "gyro_g_sensitivity", "accel_scale",
        "accel_misalignment")],
    "wind": [("wind", None)],
    "preset": None,
    # The preset with the camera's clock right (no time offset, a global shutter): what is
    # left once the estimators model time (issue 32).
    "preset_synchronised": "synchronised",
    # ... and with the IMU's scale, misalignment and g-sensitivity calibrated too (the
    # turn-on bias kept): what is left for a rig whose clock and IMU are calibrated.
    "preset_calibrated": "calibrated",
}


def preset_keys(realistic):
    """The (section, key) pairs the realistic preset changes, from the library itself: where
    its resolved options differ from the ideal ones (key None: the whole section)."""
    ideal = oat.SimulationOptions().to_dict()
    keys = []
    for section, value in realistic.items():
        if section == "preset" or value == ideal.get(section):
            continue
        if isinstance(value, dict) and isinstance(ideal.get(section), dict):
            keys += [(section, k) for k in sorted(set(value) | set(ideal[section]))
                     if value.get(k) != ideal[section].get(k)]
        else:
            keys.append((section, None))
    return keys


def effect_section(base, realistic, effect):
    """The simulation section of `base` (a resolved section: every key given) with `effect`
    taken from the realistic preset. The preset rows set every preset key explicitly: beside
    `preset:`, a resolved section's own keys would override the preset's."""
    whole = EFFECTS[effect] in (None, "synchronised", "calibrated")
    keys = preset_keys(realistic) if whole else EFFECTS[effect]
    section = {k: (dict(v) if isinstance(v, dict) else v) for k, v in base.items()}
    for key, sub in keys:
        if key not in realistic:
            raise SystemExit(f"the realistic preset has no '{key}': this OAT predates it")
        if sub is None:
            section[key] = realistic[key]
        elif sub in realistic[key]:
            section.setdefault(key, {})[sub] = realistic[key][sub]
        else:
            section.get(key, {}).pop(sub, None)
    if whole:
        section["preset"] = "realistic"
    if EFFECTS[effect] in ("synchronised", "calibrated"):
        section["time_offset"] = {"value": 0.0, "drift": 0.0}
        section["camera"]["line_time"] = 0.0
    if EFFECTS[effect] == "calibrated":
        section["imu_errors"] = dict(section["imu_errors"])
        for k in ("gyro_scale", "gyro_misalignment", "gyro_g_sensitivity", "accel_scale",
                  "accel_misalignment"):
            section["imu_errors"][k] = [0.0, 0.0, 0.0]
    return section


def yaml_keys(node):
    """PyYAML reads the key `true:` (extrinsics.true) as the bool True: back to the text."""
    if isinstance(node, dict):
        return {("true" if k is True else "false" if k is False else k): yaml_keys(v)
                for k, v in node.items()}
    if isinstance(node, list):
        return [yaml_keys(v) for v in node]
    return node


def summary_cell(values, rng, scale=1.0, digits=2):
    """The median and its 95 % bootstrap interval; below five values, the values themselves
    (an interval of so few says nothing)."""
    values = np.asarray(values, dtype=float) * scale
    if values.size < 5:
        return ", ".join(f"{v:.{digits}f}" for v in sorted(values))
    median, lo, hi = bootstrap_median(values, rng)
    return f"{median:.{digits}f} [{lo:.{digits}f}, {hi:.{digits}f}]"


def bootstrap_median(values, rng, n=4000):
    values = np.asarray(values, dtype=float)
    draws = rng.choice(values, size=(n, values.size), replace=True)
    medians = np.median(draws, axis=1)
    return float(np.median(values)), float(np.quantile(medians, 0.025)), float(
        np.quantile(medians, 0.975))


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("config")
    parser.add_argument("-o", "--output", required=True)
    parser.add_argument("--trials", type=int, default=None, help="fly only the first N trials")
    parser.add_argument("--estimator", choices=["filter", "batch"], default="filter",
                        help="the MSCKF (default) or the batch estimator (issue 17)")
    parser.add_argument("--robust-loss", default=None,
                        help="the batch's robust loss (none, huber, cauchy; default: the "
                             "config's batch section, or none)")
    parser.add_argument("--effects", default=",".join(EFFECTS),
                        help="comma-separated subset of " + ",".join(EFFECTS))
    parser.add_argument("--time-offset", action="store_true",
                        help="also estimate t_d where the flight has a time offset (issue 32)")
    parser.add_argument("--rolling-shutter", action="store_true",
                        help="model the rolling shutter (rolling_shutter: true) where the "
                             "flight has a line time")
    args = parser.parse_args()
    effects = args.effects.split(",")
    for e in effects:
        if e not in EFFECTS:
            raise SystemExit(f"--effects: unknown effect '{e}' (known: {', '.join(EFFECTS)})")

    study = os.path.join(args.output, "study")
    oat.run_experiment(args.config, study, statistics=False, figures=False)
    import yaml  # Debian's python3-yaml, beside numpy
    with open(os.path.join(study, "experiment.run.yaml")) as f:
        record = yaml.safe_load(f)
    configuration = yaml_keys(record["config"])
    base = configuration["simulation"]
    estimator = configuration["estimator"]
    realistic = oat.SimulationOptions(preset="realistic").to_dict()
    trials = configuration["experiment"]["trials"]
    if args.trials is not None:
        trials = min(trials, args.trials)
    methods = [m["name"] for m in configuration["methods"]]
    landmarks = configuration["experiment"]["landmarks"][0]

    rows = []
    for effect in effects:
        section = effect_section(base, realistic, effect)
        resolved = oat.SimulationOptions(section).to_dict()
        exposure = resolved["camera"].get("exposure_time", 0)
        weightings = [False, True] if exposure else [False]
        offset = resolved.get("time_offset", {}).get("value", 0.0)
        rolling = args.rolling_shutter and resolved["camera"].get("line_time", 0) > 0
        variants = [(aware, False) for aware in weightings]
        if args.time_offset and offset:
            variants += [(aware, True) for aware in weightings]
        for trial in range(trials):
            for method in methods:
                run_file = os.path.join(study, "runs", f"trial_{trial}", f"{method}_lm{landmarks}.yaml")
                with open(run_file) as f:
                    run = yaml.safe_load(f)
                if run.get("status") != "ok":
                    continue
                plan = oat.read_trajectory(
                    os.path.join(study, "trajectories", f"trial_{trial}", f"{method}.yaml"))
                options = oat.SimulationOptions(section)
                options = options.replace(seed=run["sensor_seed"], landmarks_per_frame=landmarks,
                                          extrinsics={"initial": run["initial_extrinsics"]})
                dataset = oat.simulate(plan, options)
                for aware, calibrate_t_d in variants:
                    est_options = dict(estimator)
                    if aware:
                        est_options["blur_aware"] = {"enabled": True}
                    if calibrate_t_d:
                        est_options["calibrate_time_offset"] = True
                    if rolling:
                        est_options["rolling_shutter"] = True
                    if args.estimator == "batch":
                        batch = dict(est_options.pop("batch", {}), covariance=calibrate_t_d)
                        est_options.pop("max_clones", None)  # the MSCKF's
                        est_options.pop("update", None)
                        if args.robust_loss:
                            batch["robust_loss"] = args.robust_loss
                        estimates = oat.estimate(dataset, estimator="batch",
                                                 options=dict(est_options, batch=batch))
                    else:
                        estimates = oat.estimate(dataset, options=est_options)
                    t_d_error = t_d_sigma = float("nan")
                    if args.estimator == "batch" and not calibrate_t_d:
                        # Without its covariance (the slow part) a batch estimate has no NEES
                        # to evaluate: the final error against the true T_IC directly.
                        truth = np.asarray(dataset.calibration.extrinsics["true"]["p_IC"])
                        error = float(np.linalg.norm(np.asarray(estimates.p_IC)[-1] - truth))
                    else:
                        summary = oat.evaluate(estimates, dataset).summary
                        error = summary["final_p_IC_error_norm"]
                        if calibrate_t_d:
                            t_d_error = summary["final_t_d_error"]
                            t_d_sigma = float(np.sqrt(estimates.covariance[-1][21, 21]))
                    if (effect == "ideal" and args.estimator == "filter" and
                            error != run["final_err_p_norm"]):
                        raise SystemExit(f"{run_file}: the ideal flight again reached {error!r}, "
                                         f"the study {run['final_err_p_norm']!r}: not the same run")
                    effects_summary = dataset.camera_effects or {}
                    rows.append({"effect": effect, "blur_aware": int(aware),
                                 "t_d_estimated": int(calibrate_t_d), "trial": trial,
                                 "method": method, "final_err_p_norm": error,
                                 "t_d_error": t_d_error, "t_d_sigma": t_d_sigma,
                                 "median_blur": effects_summary.get("median_blur", 0.0),
                                 "lost_share": effects_summary.get("lost_share", 0.0),
                                 "tracking_rms": dataset.tracking["rms_position_error"]})
                print(f"{effect} trial {trial} {method}: {rows[-1]['final_err_p_norm']:.4g} m",
                      file=sys.stderr)

    with open(os.path.join(args.output, "sensitivity.csv"), "w", newline="") as f:
        writer = csv.DictWriter(f, fieldnames=list(rows[0]))
        writer.writeheader()
        writer.writerows(rows)
    write_table(rows, methods, os.path.join(args.output, "sensitivity.md"))


def write_table(rows, methods, path):
    rng = np.random.default_rng(0)
    control, planners = methods[0], methods[1:]
    by = {}
    for r in rows:
        by[(r["effect"], r["blur_aware"], r["t_d_estimated"], r["method"], r["trial"])] = (
            r["final_err_p_norm"])
    ideal = {(m, t): e for (eff, aware, td, m, t), e in by.items()
             if eff == "ideal" and not aware and not td}
    with_t_d = any(r["t_d_estimated"] for r in rows)
    lines = []
    for planner in planners:
        lines += [
            f"| effect | blur-aware |{' t_d estimated |' if with_t_d else ''} {control}: blur"
            f" [px] | median [mm] | ratio to ideal | {planner}: blur [px] | median [mm] |"
            f" ratio to ideal | {planner} / {control} | Wilcoxon p |",
            "|---|---|" + ("---|" if with_t_d else "") + "---|---|---|---|---|---|---|---|",
        ]
        keys = sorted({(eff, aware, td) for (eff, aware, td, _, _) in by},
                      key=lambda k: (list(EFFECTS).index(k[0]), k[1], k[2]))
        for effect, aware, td in keys:
            trials = sorted({t for (eff, a, d, m, t) in by if (eff, a, d) == (effect, aware, td)})
            cells = []
            both = [t for t in trials if (effect, aware, td, control, t) in by and
                    (effect, aware, td, planner, t) in by]
            for method in (control, planner):
                blur = np.median([r["median_blur"] for r in rows if r["effect"] == effect and
                                  r["blur_aware"] == aware and r["t_d_estimated"] == td and
                                  r["method"] == method])
                cells.append(f"{blur:.1f}")
                errors = [by[(effect, aware, td, method, t)] for t in both]
                ratios = [by[(effect, aware, td, method, t)] / ideal[(method, t)] for t in both
                          if (method, t) in ideal]
                cells += [summary_cell(errors, rng, scale=1e3), summary_cell(ratios, rng)]
            paired = [by[(effect, aware, td, planner, t)] / by[(effect, aware, td, control, t)]
                      for t in both]
            cells.append(summary_cell(paired, rng))
            if len(both) >= 5:
                p = stats.wilcoxon([by[(effect, aware, td, planner, t)] for t in both],
                                   [by[(effect, aware, td, control, t)] for t in both]).pvalue
                cells.append(f"{p:.2g}")
            else:
                cells.append("—")
            flags = f"| {effect} | {'yes' if aware else 'no'} | "
            if with_t_d:
                flags += f"{'yes' if td else 'no'} | "
            lines.append(flags + " | ".join(cells) + " |")
        lines.append("")
        spread = ("medians with 95 % bootstrap intervals (4000 resamples)" if len(both) >= 5
                  else "every point shown, below five an interval says nothing")
        lines.append(f"n = {len(both)} trials: {spread}; blur: the median over runs of a run's "
                     f"median smear (docs/simulation.md, \"Camera effects\"); ratios are paired "
                     f"per trial; Wilcoxon signed-rank of {planner} against {control}, "
                     f"two-sided, unadjusted.")
        lines.append("")
    if with_t_d:
        lines += time_offset_table(rows, methods, rng)
    with open(path, "w") as f:
        f.write("\n".join(lines) + "\n")
    print("\n".join(lines))


def time_offset_table(rows, methods, rng):
    """Per effect, weighting and method where t_d was estimated: the median final |t_d error|
    and sigma [ms], the share of runs below 1 ms, and the mean final NEES of t_d (1 dof) with
    its 95 % band: n NEES ~ chi2(n) for a consistent estimator."""
    lines = ["| effect | blur-aware | method | n | \\|t_d error\\| [ms] | sigma(t_d) [ms] |"
             " < 1 ms | mean NEES t_d | 95 % band |",
             "|---|---|---|---|---|---|---|---|---|"]
    keys = sorted({(r["effect"], r["blur_aware"]) for r in rows if r["t_d_estimated"]},
                  key=lambda k: (list(EFFECTS).index(k[0]), k[1]))
    for effect, aware in keys:
        for method in methods:
            runs = [r for r in rows if r["t_d_estimated"] and r["effect"] == effect and
                    r["blur_aware"] == aware and r["method"] == method]
            if not runs:
                continue
            errors = np.abs([r["t_d_error"] for r in runs])
            sigmas = np.array([r["t_d_sigma"] for r in runs])
            nees = (errors / sigmas) ** 2
            n = len(runs)
            low, high = stats.chi2.ppf(0.025, n) / n, stats.chi2.ppf(0.975, n) / n
            lines.append(f"| {effect} | {'yes' if aware else 'no'} | {method} | {n} | "
                         f"{summary_cell(errors, rng, scale=1e3, digits=3)} | "
                         f"{summary_cell(sigmas, rng, scale=1e3, digits=3)} | "
                         f"{np.mean(errors < 1e-3):.2f} | {np.mean(nees):.2f} | "
                         f"[{low:.2f}, {high:.2f}] |")
    lines += ["", "The final estimate of each run; NEES = e_td^2 / sigma^2; a consistent "
              "estimator's mean over n runs lies in the band with 95 % probability."]
    return lines


if __name__ == "__main__":
    main()
