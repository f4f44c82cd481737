#!/usr/bin/python3
"""Draws the figures of the paper's experiment (§VI) from the directory the experiment runner
writes, into DIR/figures/ (created if needed), each as PNG and PDF:

  trajectories     the trajectories of one trial (--trial, default the smallest) of every
                   method, start (circle) and goal (star) marked          (paper's Fig. 3)
  extrinsic_error  the signed p_IC error per axis over time, mean and one-sigma band over
                   trials, for the paper's four methods at one landmark level (--landmarks,
                   default the highest)                                    (Fig. comp_trans_all)
  sensitivity      |p_IC error| over time, mean over trials, deterministic (blue) and
                   stochastic (green) at every landmark level (highest solid, lowest dotted);
                   the marginal-p_IC variants, if present, in a second panel (Fig. ext_trans_meas)
  final_errors     mean final |p_IC error| with one-std error bars, per method and landmark
                   level (beside Table I)

    experiment_figures.py DIR [--trial T] [--landmarks N]

Input, DIR/:
  methods.csv                                  name,label,paper — display order; paper=1
                                               marks the paper's four methods
  summary.csv                                  trial,method,landmarks,status,...,
                                               final_err_p_norm,...; status ok | failed
                                               (failed rows have empty numeric fields)
  trajectories/trial_<t>/<method>.csv          sampled trajectory (t,px,py,pz,..., metres)
  runs/trial_<t>/<method>_lm<N>.csv            t,err_px,err_py,err_pz,sigma_p*,err_q_deg,...
                                               (estimate − truth, metres, camera rate)

Failed runs are skipped with a warning on stderr (and a note in the figure); a file or
column missing for a run that did not fail is an error. One line per written file goes to
stdout.
"""
import argparse
import csv
import os
import sys
import textwrap

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from oat_files import read_columns, save_atomically  # noqa: E402

PROG = os.path.basename(sys.argv[0])

# The paper's colours (Figs. 3-5); the marginal variants in lighter shades of the same.
COLOURS = {"random": "tab:red", "mma": "black", "deterministic": "tab:blue",
           "stochastic": "tab:green", "deterministic_marginal": "#6fa8dc",
           "stochastic_marginal": "#7fcf7f"}
METHOD_COLUMNS = ("name", "label", "paper")
SUMMARY_COLUMNS = ("trial", "method", "landmarks", "status", "final_err_p_norm")
RUN_COLUMNS = ("t", "err_px", "err_py", "err_pz")
TRAJECTORY_COLUMNS = ("px", "py", "pz")
AXES = ("x", "y", "z")
CM = 100.0  # metres -> centimetres


def fail(message):
    sys.exit(f"{PROG}: {message}")


def warn(message):
    print(f"{PROG}: warning: {message}", file=sys.stderr)


def trial_key(trial):
    """Sorts trial ids numerically where they are numbers ("2" before "10")."""
    return (0, int(trial), "") if trial.isdigit() else (1, 0, trial)


def read_table(path, needed):
    """The rows of a CSV as dicts of strings, after checking that it has the `needed` columns.
    (Not read_columns: summary.csv has text columns and empty fields.)"""
    if not os.path.isfile(path):
        fail(f"{path}: no such file")
    with open(path, newline="") as f:
        reader = csv.DictReader(f)
        missing = [key for key in needed if key not in (reader.fieldnames or [])]
        if missing:
            fail(f"{path}: missing column(s) {', '.join(missing)}")
        return list(reader)


def read_samples(path, needed):
    """The `needed` numeric columns of a sample CSV (read_columns) as numpy arrays."""
    if not os.path.isfile(path):
        fail(f"{path}: no such file")
    try:
        columns = read_columns(path)
    except (TypeError, ValueError):  # an empty or non-numeric field, or a short row
        fail(f"{path}: a row with a missing or non-numeric value")
    missing = [key for key in needed if key not in columns]
    if missing:
        fail(f"{path}: missing column(s) {', '.join(missing)}")
    return {key: np.asarray(columns[key]) for key in needed}


class Experiment:
    """methods.csv and summary.csv of one experiment directory, and access to its runs."""

    def __init__(self, directory):
        self.dir = directory
        path = os.path.join(directory, "methods.csv")
        self.methods = read_table(path, METHOD_COLUMNS)  # display order
        if not self.methods:
            fail(f"{path}: no methods")
        self.label = {m["name"]: m["label"] for m in self.methods}
        self.paper = [m["name"] for m in self.methods if m["paper"].strip() == "1"]

        path = os.path.join(directory, "summary.csv")
        self.ok = {}        # (trial, method, landmarks) -> final |p_IC error| [m]
        self.failed = []    # (trial, method, landmarks or None) of the failed runs
        for line, row in enumerate(read_table(path, SUMMARY_COLUMNS), start=2):
            method, trial = row["method"], row["trial"].strip()
            if method not in self.label:
                warn(f"{path}:{line}: method '{method}' is not in methods.csv; ignored")
                continue
            status = row["status"].strip()
            if status == "ok":
                try:
                    landmarks = int(row["landmarks"])
                    self.ok[(trial, method, landmarks)] = float(row["final_err_p_norm"])
                except (TypeError, ValueError):
                    fail(f"{path}:{line}: ok run with a non-numeric landmarks or "
                         f"final_err_p_norm")
            elif status == "failed":  # its landmarks may be empty, like its numbers
                landmarks = row["landmarks"].strip()
                self.failed.append((trial, method, int(landmarks) if landmarks.isdigit() else None))
            else:
                fail(f"{path}:{line}: status '{status}' is neither ok nor failed")
        if not self.ok:
            fail(f"{path}: no successful runs")
        self.trials = sorted({key[0] for key in self.ok}, key=trial_key)
        self.levels = sorted({key[2] for key in self.ok})
        for trial, method, landmarks in self.failed:
            if landmarks is None:
                warn(f"trial {trial}, {method} failed; skipped")
                continue
            run = self.run_path(trial, method, landmarks)
            state = "present, not used" if os.path.isfile(run) else "missing"
            warn(f"trial {trial}, {method}, {landmarks} landmarks failed; skipped "
                 f"({os.path.relpath(run, directory)} {state})")

    def run_path(self, trial, method, landmarks):
        return os.path.join(self.dir, "runs", f"trial_{trial}", f"{method}_lm{landmarks}.csv")

    def trajectory_path(self, trial, method):
        return os.path.join(self.dir, "trajectories", f"trial_{trial}", f"{method}.csv")

    def errors(self, method, landmarks):
        """(t, errors, trials) of the successful runs of `method` at `landmarks`: errors has
        shape (trials, samples, 3), the signed p_IC error in metres. The runs share the camera
        rate but not necessarily their length, so they are aligned by row index and truncated
        to the shortest run; t is that of the first run. None if no run succeeded."""
        trials = [t for t in self.trials if (t, method, landmarks) in self.ok]
        runs = [read_samples(self.run_path(t, method, landmarks), RUN_COLUMNS) for t in trials]
        if not runs:
            return None
        n = min(len(run["t"]) for run in runs)
        errors = np.stack([np.column_stack([run[f"err_p{a}"][:n] for a in AXES]) for run in runs])
        return runs[0]["t"][:n], errors, trials

    def failures(self, methods=None, landmarks=None):
        """The number of failed runs among `methods` (all if None) at `landmarks` (all if None)."""
        return sum(1 for _, m, lm in self.failed
                   if (methods is None or m in methods) and (landmarks is None or lm == landmarks))


def trials_text(n):
    return f"{n} trial{'s' * (n != 1)}"


def std_over_trials(values):
    """Sample standard deviation over axis 0 (the trials); zero for a single trial."""
    return values.std(axis=0, ddof=1) if len(values) > 1 else np.zeros_like(values[0])


def note_failures(fig, count):
    """Says in the figure's bottom-left corner how many failed runs were left out."""
    if count:
        fig.text(0.01, 0.005, f"{count} failed run{'s' * (count != 1)} skipped", fontsize=7,
                 color="dimgray", ha="left", va="bottom")


def level_styles(levels):
    """Line style per landmark level: highest solid, lowest dotted, those between dashed and
    dash-dot in turn."""
    ordered = sorted(levels, reverse=True)
    styles = {}
    for i, level in enumerate(ordered):
        if i == 0:
            styles[level] = "-"
        elif i == len(ordered) - 1:
            styles[level] = ":"
        else:
            styles[level] = ("--", "-.")[(i - 1) % 2]
    return styles


def save(fig, out_dir, name):
    for ext in ("png", "pdf"):
        save_atomically(fig, os.path.join(out_dir, f"{name}.{ext}"))
    plt.close(fig)


def plot_trajectories(exp, trial, out_dir):
    fig = plt.figure(figsize=(7.5, 6.5))
    ax = fig.add_subplot(1, 1, 1, projection="3d")
    points = []
    for method in exp.label:
        path = exp.trajectory_path(trial, method)
        if not os.path.isfile(path) and not any(k[:2] == (trial, method) for k in exp.ok):
            warn(f"{os.path.relpath(path, exp.dir)} missing (all runs of {method} in trial "
                 f"{trial} failed); not drawn")
            continue
        c = read_samples(path, TRAJECTORY_COLUMNS)
        ax.plot(c["px"], c["py"], c["pz"], label=exp.label[method], color=COLOURS.get(method))
        points.append(np.column_stack([c["px"], c["py"], c["pz"]]))
    if points:
        # The start and the goal of every trajectory (they coincide in the paper).
        starts, goals = np.array([p[0] for p in points]), np.array([p[-1] for p in points])
        ax.scatter(*starts.T, color="green", marker="o", s=60, depthshade=False, label="start")
        ax.scatter(*goals.T, color="red", marker="*", s=160, depthshade=False, label="goal")
        # Equal-ish scaling: box sides proportional to the data's extent, but none less than
        # a fifth of the longest so that a flat trajectory stays readable.
        extent = np.ptp(np.vstack(points), axis=0)
        longest = max(extent.max(), 1e-9)
        ax.set_box_aspect(np.maximum(extent, 0.2 * longest) / longest)
        ax.legend(loc="upper left", fontsize=8)
    else:
        warn(f"no trajectories of trial {trial}")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.set_zlabel("z [m]")
    ax.set_title(f"Trajectories of trial {trial}")
    fig.tight_layout()
    save(fig, out_dir, "trajectories")


def plot_extrinsic_error(exp, landmarks, out_dir):
    fig, axes = plt.subplots(3, 1, sharex=True, figsize=(8, 8))
    trials = set()
    for method in exp.paper:
        data = exp.errors(method, landmarks)
        if data is None:
            warn(f"no successful run of {method} at {landmarks} landmarks")
            continue
        t, errors, used = data
        trials.update(used)
        mean, std = errors.mean(axis=0) * CM, std_over_trials(errors) * CM
        colour = COLOURS.get(method)
        label = exp.label[method]
        if len(used) < len(exp.trials):
            label += f" ({trials_text(len(used))})"
        for k, ax in enumerate(axes):
            line, = ax.plot(t, mean[:, k], color=colour, label=label, linewidth=1.3)
            ax.fill_between(t, mean[:, k] - std[:, k], mean[:, k] + std[:, k],
                            color=line.get_color(), alpha=0.2, linewidth=0)
    for k, ax in enumerate(axes):
        ax.axhline(0.0, color="gray", linewidth=0.6)
        ax.set_ylabel(f"$p_{{IC}}$ {AXES[k]} error [cm]")
        ax.grid(True, alpha=0.3)
    axes[-1].set_xlabel("t [s]")
    handles, labels = axes[0].get_legend_handles_labels()
    fig.suptitle(f"Extrinsic translation error at {landmarks} landmarks: "
                 f"mean ± 1σ over {trials_text(len(trials))}")
    if handles:
        fig.legend(handles, labels, loc="upper center", ncol=len(handles), fontsize=9,
                   bbox_to_anchor=(0.5, 0.955), frameon=False)
    note_failures(fig, exp.failures(exp.paper, landmarks))
    fig.tight_layout(rect=(0, 0.02, 1, 0.93))
    save(fig, out_dir, "extrinsic_error")


def plot_sensitivity(exp, out_dir):
    panels = [("Paper's methods", ["deterministic", "stochastic"])]
    marginal = [m for m in ("deterministic_marginal", "stochastic_marginal") if m in exp.label]
    if marginal:
        panels.append(("OAT's marginal $p_{IC}$ variants", marginal))
    fig, axes = plt.subplots(1, len(panels), sharey=True, squeeze=False,
                             figsize=(7 * len(panels), 5))
    styles = level_styles(exp.levels)
    shown = []
    for ax, (title, methods) in zip(axes[0], panels):
        for method in methods:
            if method not in exp.label:
                warn(f"method {method} is not in methods.csv; not in the sensitivity figure")
                continue
            shown.append(method)
            for landmarks in sorted(exp.levels, reverse=True):
                data = exp.errors(method, landmarks)
                if data is None:
                    continue
                t, errors, used = data
                norm = np.linalg.norm(errors, axis=2).mean(axis=0) * CM  # mean of |error|
                label = f"{exp.label[method]}, {landmarks} landmarks"
                if len(used) < len(exp.trials):
                    label += f" ({trials_text(len(used))})"
                ax.plot(t, norm, color=COLOURS.get(method), linestyle=styles[landmarks],
                        label=label, linewidth=1.4)
        ax.set_title(title, fontsize=10)
        ax.set_xlabel("t [s]")
        ax.grid(True, alpha=0.3)
        if ax.get_lines():
            ax.legend(loc="upper right", fontsize=8)
    axes[0][0].set_ylabel("|$p_{IC}$ error| [cm]")
    axes[0][0].set_ylim(bottom=0)
    fig.suptitle(f"Extrinsic translation error vs. landmarks per frame: mean over "
                 f"{trials_text(len(exp.trials))}")
    note_failures(fig, exp.failures(shown))
    fig.tight_layout(rect=(0, 0.02, 1, 1))
    save(fig, out_dir, "sensitivity")


def plot_final_errors(exp, out_dir):
    methods = list(exp.label)
    levels = exp.levels
    fig, ax = plt.subplots(figsize=(max(7, 1.5 * len(methods) + 1), 5))
    width = 0.8 / len(levels)
    colours = plt.cm.Greys(np.linspace(0.35, 0.85, len(levels)))  # light: few landmarks
    for j, landmarks in enumerate(levels):
        x, mean, std = [], [], []
        for i, method in enumerate(methods):
            values = np.array([exp.ok[(t, method, landmarks)] for t in exp.trials
                               if (t, method, landmarks) in exp.ok]) * CM
            if len(values):
                x.append(i - 0.4 + width * (j + 0.5))
                mean.append(values.mean())
                std.append(std_over_trials(values[:, None])[0])
                if len(values) < len(exp.trials):  # fewer trials than the others: say so
                    ax.annotate(f"n={len(values)}", (x[-1], mean[-1] + std[-1]),
                                xytext=(0, 3), textcoords="offset points", ha="center",
                                fontsize=7, color="dimgray")
        ax.bar(x, mean, width, yerr=std, capsize=3, color=colours[j], edgecolor="black",
               linewidth=0.5, label=f"{landmarks} landmarks", error_kw={"linewidth": 0.9})
    ax.set_xticks(range(len(methods)))
    ax.set_xticklabels([textwrap.fill(exp.label[m], 14) for m in methods], fontsize=8)
    ax.set_ylabel("final |$p_{IC}$ error| [cm]")
    ax.set_ylim(bottom=0)
    ax.grid(True, axis="y", alpha=0.3)
    ax.legend(fontsize=8)
    ax.set_title(f"Final extrinsic translation error: mean ± 1σ over up to "
                 f"{trials_text(len(exp.trials))}", fontsize=10)
    note_failures(fig, exp.failures())
    fig.tight_layout(rect=(0, 0.02, 1, 1))
    save(fig, out_dir, "final_errors")


def check_inputs(exp, trial, landmarks):
    """Fails, before any figure is written, if a file the figures need is missing: the
    trajectory of every method with a successful run in `trial`, and the run CSV of every
    successful run drawn (the paper's methods at `landmarks`, the sensitivity methods at
    every level). Failed runs need no files."""
    needed = [exp.trajectory_path(trial, m) for m in exp.label
              if any(k[:2] == (trial, m) for k in exp.ok)]
    sensitivity = {"deterministic", "stochastic", "deterministic_marginal", "stochastic_marginal"}
    needed += [exp.run_path(t, m, lm) for (t, m, lm) in sorted(exp.ok)
               if (m in exp.paper and lm == landmarks) or m in sensitivity]
    for path in needed:
        if not os.path.isfile(path):
            fail(f"{path}: no such file (its run succeeded according to summary.csv)")


def main():
    parser = argparse.ArgumentParser(description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("dir", help="the experiment runner's output directory")
    parser.add_argument("--trial", help="trial whose trajectories to draw (default: the smallest)")
    parser.add_argument("--landmarks", type=int,
                        help="landmark level of the extrinsic_error figure (default: the highest)")
    args = parser.parse_args()
    if not os.path.isdir(args.dir):
        fail(f"{args.dir}: no such directory")
    exp = Experiment(args.dir)

    trial = exp.trials[0] if args.trial is None else args.trial.strip()
    if trial not in exp.trials:
        fail(f"--trial {trial}: no successful run of that trial (trials: {', '.join(exp.trials)})")
    landmarks = exp.levels[-1] if args.landmarks is None else args.landmarks
    if landmarks not in exp.levels:
        fail(f"--landmarks {landmarks}: no successful run at that level "
             f"(levels: {', '.join(map(str, exp.levels))})")
    if not exp.paper:
        warn("no method of methods.csv has paper=1; extrinsic_error shows none")

    check_inputs(exp, trial, landmarks)

    out_dir = os.path.join(args.dir, "figures")
    os.makedirs(out_dir, exist_ok=True)
    plot_trajectories(exp, trial, out_dir)
    plot_extrinsic_error(exp, landmarks, out_dir)
    plot_sensitivity(exp, out_dir)
    plot_final_errors(exp, out_dir)


if __name__ == "__main__":
    main()
