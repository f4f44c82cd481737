"""The figures of the paper's experiment (§VI), into DIR/figures/, each as PNG and PDF:

  trajectories     the trajectories of one trial (--trial, default the smallest) of every
                   method, start (circle) and goal (star) marked          (paper's Fig. 3)
  extrinsic_error  the signed p_IC error per axis over time [mm] for the paper's four methods
                   at one landmark level (--landmarks, default the highest): mean and 1σ band
                   over the trials, or each trial's curve when fewer than MIN_N trials ran
                                                                           (Fig. comp_trans_all)
  sensitivity      |p_IC error| over time [mm], mean over trials, deterministic (blue) and
                   stochastic (green) at every landmark level (highest solid, lowest dotted);
                   the marginal-p_IC variants, if present, in a second panel (Fig. ext_trans_meas)
  final_errors     every trial's final |p_IC error| [mm] per method and landmark level, a dot
                   per trial and a bar at the median where n >= MIN_N (beside Table I)

Reads methods.csv, summary.csv, trajectories/trial_<t>/<method>.csv and
runs/trial_<t>/<method>_lm<N>.csv through oat.study.files. Needs matplotlib and numpy only.
"""
import os
import textwrap

import numpy as np

from .files import AXES, MIN_N, MM, warn, fail
from .plotting import COLOURS, plain_log_axis, plt, save, strip, log_limits

SENSITIVITY_METHODS = ("deterministic", "stochastic", "deterministic_marginal",
                       "stochastic_marginal")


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


def has_run(study, trial, method):
    return any(k[:2] == (trial, method) for k in study.runs)


def plot_trajectories(study, trial, out_dir):
    fig = plt.figure(figsize=(7.5, 6.5))
    ax = fig.add_subplot(1, 1, 1, projection="3d")
    points = []
    for m in study.methods:
        path = study.trajectory_path(trial, m.name)
        if not os.path.isfile(path) and not has_run(study, trial, m.name):
            warn(f"{os.path.relpath(path, study.dir)} missing (all runs of {m.name} in trial "
                 f"{trial} failed); not drawn")
            continue
        c = study.trajectory(trial, m.name)
        ax.plot(c["px"], c["py"], c["pz"], label=m.label, color=COLOURS.get(m.name))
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


def plot_extrinsic_error(study, landmarks, out_dir):
    fig, axes = plt.subplots(3, 1, sharex=True, figsize=(8, 8))
    trials = set()
    for method in study.paper:
        data = study.errors(method, landmarks)
        if data is None:
            warn(f"no successful run of {method} at {landmarks} landmarks")
            continue
        t, errors, used = data
        trials.update(used)
        errors = errors * MM
        colour = COLOURS.get(method)
        label = study.figure_label(method)
        if len(used) < len(study.trials):
            label += f" ({trials_text(len(used))})"
        mean = errors.mean(axis=0)
        for k, ax in enumerate(axes):
            line, = ax.plot(t, mean[:, k], color=colour, label=label, linewidth=1.3)
            if len(used) >= MIN_N:
                std = std_over_trials(errors)
                ax.fill_between(t, mean[:, k] - std[:, k], mean[:, k] + std[:, k],
                                color=line.get_color(), alpha=0.2, linewidth=0)
            else:  # too few trials for a spread: each trial's own curve
                for run in errors:
                    ax.plot(t, run[:, k], color=line.get_color(), linewidth=0.6, alpha=0.45)
    for k, ax in enumerate(axes):
        ax.axhline(0.0, color="gray", linewidth=0.6)
        ax.set_ylabel(f"$p_{{IC}}$ {AXES[k]} error [mm]")
        ax.grid(True, alpha=0.3)
    axes[-1].set_xlabel("t [s]")
    handles, labels = axes[0].get_legend_handles_labels()
    n = len(trials)
    what = (f"mean ± 1σ over {trials_text(n)}" if n >= MIN_N else
            f"mean (thick) and each of {trials_text(n)} (thin)")
    fig.suptitle(f"Extrinsic translation error at {landmarks} landmarks: {what}")
    if handles:
        fig.legend(handles, labels, loc="upper center", ncol=len(handles), fontsize=9,
                   bbox_to_anchor=(0.5, 0.955), frameon=False)
    note_failures(fig, study.failures(study.paper, landmarks))
    fig.tight_layout(rect=(0, 0.02, 1, 0.93))
    save(fig, out_dir, "extrinsic_error")


def plot_sensitivity(study, out_dir):
    panels = [("Paper's methods", ["deterministic", "stochastic"])]
    marginal = [m for m in SENSITIVITY_METHODS[2:] if m in study.by_name]
    if marginal:
        panels.append(("OAT's marginal $p_{IC}$ variants", marginal))
    fig, axes = plt.subplots(1, len(panels), sharey=True, squeeze=False,
                             figsize=(7 * len(panels), 5))
    styles = level_styles(study.levels)
    shown = []
    for ax, (title, methods) in zip(axes[0], panels):
        for method in methods:
            if method not in study.by_name:
                warn(f"method {method} is not in methods.csv; not in the sensitivity figure")
                continue
            shown.append(method)
            for landmarks in sorted(study.levels, reverse=True):
                data = study.errors(method, landmarks)
                if data is None:
                    continue
                t, errors, used = data
                norm = np.linalg.norm(errors, axis=2).mean(axis=0) * MM  # mean of |error|
                label = f"{study.figure_label(method)}, {landmarks} landmarks"
                if len(used) < len(study.trials):
                    label += f" ({trials_text(len(used))})"
                ax.plot(t, norm, color=COLOURS.get(method), linestyle=styles[landmarks],
                        label=label, linewidth=1.4)
        ax.set_title(title, fontsize=10)
        ax.set_xlabel("t [s]")
        ax.grid(True, alpha=0.3)
        if ax.get_lines():
            ax.legend(loc="upper right", fontsize=8)
    axes[0][0].set_ylabel("|$p_{IC}$ error| [mm]")
    axes[0][0].set_ylim(bottom=0)
    fig.suptitle(f"Extrinsic translation error vs. landmarks per frame: mean over "
                 f"{trials_text(len(study.trials))}")
    note_failures(fig, study.failures(shown))
    fig.tight_layout(rect=(0, 0.02, 1, 1))
    save(fig, out_dir, "sensitivity")


def plot_final_errors(study, out_dir):
    """A strip plot: per method, a column of dots per landmark level, one dot per trial."""
    methods = study.methods
    levels = study.levels
    fig, ax = plt.subplots(figsize=(max(7, 1.3 * len(methods) + 1.5), 5))
    width = 0.8 / len(levels)
    colours = plt.cm.viridis(np.linspace(0.1, 0.85, len(levels)))
    everything = []
    for j, landmarks in enumerate(levels):
        for i, m in enumerate(methods):
            values = [run.err_p * MM for _, run in study.ok(m.name, landmarks)]
            everything += values
            strip(ax, i - 0.4 + width * (j + 0.5), values, colours[j], width=0.7 * width,
                  label=f"{landmarks} landmarks" if i == 0 else None, size=14)
    ax.set_xticks(range(len(methods)))
    ax.set_xticklabels([textwrap.fill(study.figure_label(m.name), 14) for m in methods], fontsize=8)
    ax.set_xlim(-0.5, len(methods) - 0.5)
    for i in range(1, len(methods)):
        ax.axvline(i - 0.5, color="gray", linewidth=0.4, alpha=0.5)
    ax.set_ylabel("final |$p_{IC}$ error| [mm]")
    ax.set_yscale("log")
    low, high = log_limits(everything)
    plain_log_axis(ax.yaxis, low=low, high=high)
    ax.grid(True, axis="y", alpha=0.3)
    ax.legend(fontsize=8, markerscale=1.5)
    n = len(study.trials)
    ax.set_title(f"Final extrinsic translation error: one dot per trial ({trials_text(n)})" +
                 (", bar at the median" if n >= MIN_N else ""), fontsize=10)
    note_failures(fig, study.failures())
    fig.tight_layout(rect=(0, 0.02, 1, 1))
    save(fig, out_dir, "final_errors")


def choose(study, trial, landmarks):
    """The trial and level to draw (the smallest trial, the highest level by default); fails
    naming the choices if either has no successful run."""
    trial = study.trials[0] if trial is None else str(trial).strip()
    if trial not in study.trials:
        fail(f"--trial {trial}: no successful run of that trial "
             f"(trials: {', '.join(study.trials)})")
    landmarks = study.levels[-1] if landmarks is None else landmarks
    if landmarks not in study.levels:
        fail(f"--landmarks {landmarks}: no successful run at that level "
             f"(levels: {', '.join(map(str, study.levels))})")
    return trial, landmarks


def check_inputs(study, trial, landmarks):
    """Fails, before any figure is written, if a file the figures need is missing: the
    trajectory of every method with a successful run in `trial`, and the run CSV of every
    successful run drawn (the paper's methods at `landmarks`, the sensitivity methods at
    every level). Failed runs need no files."""
    needed = [study.trajectory_path(trial, m.name) for m in study.methods
              if has_run(study, trial, m.name)]
    needed += [study.run_path(t, m, lm) for (t, m, lm) in sorted(study.runs)
               if (m in study.paper and lm == landmarks) or m in SENSITIVITY_METHODS]
    for path in needed:
        if not os.path.isfile(path):
            fail(f"{path}: no such file (its run succeeded according to summary.csv)")


def draw(study, trial, landmarks, out_dir):
    """The four figures; `trial` and `landmarks` as choose() returned them."""
    if not study.paper:
        warn("no method of methods.csv has paper=1; extrinsic_error shows none")
    os.makedirs(out_dir, exist_ok=True)
    plot_trajectories(study, trial, out_dir)
    plot_extrinsic_error(study, landmarks, out_dir)
    plot_sensitivity(study, out_dir)
    plot_final_errors(study, out_dir)
