"""The statistics' figures, into DIR/figures/ (PNG and PDF):

  pareto             per level, the median cost ratio to the reference against the median
                     final |p_IC| error, with its 95 % interval where n >= MIN_N (each trial's
                     point beside it where fewer ran); each planner's budget sweep and the
                     cost-matched random trajectories as curves
  metric_vs_error    each of the twelve metrics of a trajectory, with its unit, against the
                     final |p_IC| error it reached, one dot per run, and Spearman's rho
  cost_distribution  every trial's acceleration cost relative to the reference's (and a
                     matched random trajectory's relative to its target), a bar at the median
                     where n >= MIN_N
"""
import math
import os

import numpy as np

from .files import METRIC_COLUMNS, METRIC_INFOS, METRIC_BLOCKS, METRIC_KINDS, METRIC_PARTS, \
    MIN_N, MM, warn
from .plotting import (method_colour, plain_linear_axis, plain_log_axis, plt, save, strip,
                       log_limits)
from .procedures import finite, quotient
from .report import MATCH_TOLERANCE, NOT_COMPUTABLE, sig

# Readable names and units of the metrics (docs/math.md §4-§6): E²LOG's A_Ξ with Λ = I is
# ∫ ∇hᵀ∇h dt, and the position output's derivative by p_IC is a rotation, so its p_IC block
# is in seconds; the interval filter's B_Ξ is an information (an inverse covariance), m⁻² for
# p_IC. A log det of a 3 × 3 block is the log of that unit cubed.
INFORMATION_NAMES = {"e2log": "E²LOG", "stochastic": "stochastic information"}
INFORMATION_UNITS = {"e2log": ("s", "s³"), "stochastic": ("m⁻²", "m⁻⁶")}
BLOCK_NAMES = {"subblock": "p_IC sub-block", "marginal": "p_IC marginal"}
KIND_NAMES = {"trace": "trace", "min_eig": "smallest eigenvalue", "log_det": "log det"}


def metric_title(column):
    information, block, kind = METRIC_PARTS[column]
    return (f"{INFORMATION_NAMES.get(information, information)}, "
            f"{BLOCK_NAMES.get(block, block)}")


def metric_label(column):
    """The axis label of a metric column: its kind and unit, e.g. "trace [s]"."""
    information, block, kind = METRIC_PARTS[column]
    unit, cubed = INFORMATION_UNITS.get(information, ("?", "?"))
    name = KIND_NAMES.get(kind, kind)
    return f"{name} [log({cubed})]" if kind == "log_det" else f"{name} [{unit}]"


def plot_pareto(study, results, out_dir):
    levels = study.levels
    fig, axes = plt.subplots(1, len(levels), figsize=(5.0 * len(levels), 4.6), squeeze=False)
    ref = study.reference
    few = len(study.trials) < MIN_N
    factors_drawn = []

    def point(level, name):
        x = results.get("summary", level, name, ref, "cost_ratio", "median")
        y = results.get("summary", level, name, "", "final_err_p_mm", "median")
        if x is None or y is None or not (math.isfinite(x.value) and math.isfinite(y.value)):
            return None
        return x.value, y.value, y.ci_low, y.ci_high

    def trials_of(level, name):
        """Each trial's (cost ratio, error [mm]) of `name` at `level`."""
        pts = [(quotient(run.cost, study.cost(t, ref)), run.err_p * MM)
               for t, run in study.ok(name, level)]
        return [(x, y) for x, y in pts if math.isfinite(x) and x > 0]

    def draw(ax, level, names, colour, label, marker, line, zorder=2, size=6):
        pts = [(name, point(level, name)) for name in names]
        pts = [(name, p) for name, p in pts if p is not None]
        if not pts:
            return
        x = np.array([p[0] for _, p in pts])
        y = np.array([p[1] for _, p in pts])
        low = np.array([p[2] for _, p in pts])
        high = np.array([p[3] for _, p in pts])
        ok = np.isfinite(low) & np.isfinite(high)
        ax.errorbar(x[ok], y[ok], yerr=[y[ok] - low[ok], high[ok] - y[ok]], fmt="none",
                    ecolor=colour, elinewidth=0.9, capsize=2.5, alpha=0.8, zorder=zorder)
        ax.plot(x, y, linestyle="-" if line else "none", marker=marker, color=colour,
                label=label, markersize=size, linewidth=1.3, zorder=zorder)
        if few:
            each = [p for name, _ in pts for p in trials_of(level, name)]
            if each:
                ax.scatter(*zip(*each), s=9, color=colour, alpha=0.45, linewidths=0,
                           zorder=zorder - 0.5, marker=marker)
        for name, (px, py, _, _) in pts:
            factor = study.by_name[name].budget_factor
            if factor is not None:
                factors_drawn.append(factor)
                ax.annotate(f"{factor:g}×", (px, py), xytext=(4, 3), textcoords="offset points",
                            fontsize=7, color=colour)

    families = {}
    for m in study.methods:
        if m.is_planner and m.planner != "mma":
            families.setdefault((m.planner, m.marginal, m.model), []).append(m)
    matched = [m.name for m in study.methods if m.matched]
    singles = [m for m in study.methods if not m.matched and (
        not m.is_planner or m.planner == "mma") and m.name != ref]
    for ax, level in zip(axes[0], levels):
        if matched:
            order = sorted(matched, key=lambda n: (point(level, n) or (math.inf,))[0])
            draw(ax, level, [ref] + order, "tab:orange", "random, cost-matched", "D", True)
        for (planner, marginal, model), members in families.items():
            # A landmark-model family holds one method per level: those of this level.
            members = [m for m in members if point(level, m.name)]
            if not members:
                continue
            budgeted = sorted((m for m in members if m.budget_factor is not None),
                              key=lambda m: m.budget_factor)
            free = [m for m in members if m.budget_factor is None]
            label = free[0].label if free else planner + (" (marginal)" if marginal else "") + (
                ", landmarks" if model == "landmarks" else "")
            colour = method_colour(free[0] if free else members[0])
            draw(ax, level, [m.name for m in budgeted + free], colour, label, "o", True)
        for m in singles:
            draw(ax, level, [m.name], method_colour(m), study.figure_label(m.name),
                 "s" if m.planner == "mma" else "^", False)
        draw(ax, level, [ref], method_colour(study.by_name[ref]), study.label(ref), "o",
             False, zorder=5, size=8)  # on top of the matched curve it starts
        ax.set_xscale("log")
        ax.set_yscale("log")
        plain_log_axis(ax.xaxis, low=ax.get_xlim()[0], high=ax.get_xlim()[1])
        plain_log_axis(ax.yaxis, low=ax.get_ylim()[0], high=ax.get_ylim()[1])
        ax.axvline(1.0, color="gray", linewidth=0.6, linestyle=":")
        ax.set_title(f"{level} landmarks", fontsize=10)
        ax.set_xlabel(f"acceleration cost / {study.label(ref)}'s (median over trials)")
        ax.grid(True, alpha=0.25)
    n = len(study.trials)
    axes[0][0].set_ylabel("final |$p_{IC}$ error| [mm], median" +
                          (", 95 % CI" if not few else " (small dots: each trial)"))
    handles, labels = axes[0][-1].get_legend_handles_labels()
    if handles:
        axes[0][-1].legend(handles, labels, fontsize=7, loc="best")
    notes = []
    if factors_drawn:
        notes.append("labels: budget factor")
    if few:
        notes.append(f"n < {MIN_N}: no intervals")
    fig.suptitle(f"Cost against accuracy over {n} trial{'s' * (n != 1)}" +
                 (f" ({'; '.join(notes)})" if notes else ""), fontsize=11)
    fig.tight_layout()
    save(fig, out_dir, "pareto")


def plot_metric_vs_error(study, results, out_dir):
    if not study.metric_columns:
        warn("summary.csv has no metric columns; figures/metric_vs_error not drawn")
        return
    rows, cols = len(METRIC_INFOS) * len(METRIC_BLOCKS), len(METRIC_KINDS)
    fig, axes = plt.subplots(rows, cols, figsize=(4.3 * cols, 3.3 * rows), squeeze=False)
    level_colours = dict(zip(study.levels, plt.cm.viridis(np.linspace(0.1, 0.85,
                                                                      len(study.levels)))))
    errors_all = [run.err_p * MM for run in study.runs.values()]
    y_low, y_high = log_limits(errors_all)
    for index, column in enumerate(METRIC_COLUMNS):
        ax = axes[index // cols][index % cols]
        ax.set_title(metric_title(column), fontsize=9)
        ax.set_xlabel(metric_label(column), fontsize=8, labelpad=2)
        if column not in study.metric_columns:
            ax.text(0.5, 0.5, "not in summary.csv", ha="center", va="center",
                    transform=ax.transAxes, fontsize=8, color="dimgray")
            ax.set_xticks([])
            ax.set_yticks([])
            continue
        values = []
        for level in study.levels:
            runs = [run for (t, m, lm), run in sorted(study.runs.items()) if lm == level]
            x = np.array([run.metrics[column] for run in runs])
            y = np.array([run.err_p * MM for run in runs])
            keep = np.isfinite(x) & np.isfinite(y) & (y > 0)
            values.append(x[keep])
            row = results.get("spearman", level, "", "", column, "spearman_rho")
            rho = sig(row.value, 2) if row and math.isfinite(row.value) else NOT_COMPUTABLE
            ax.scatter(x[keep], y[keep], s=9, color=level_colours[level], alpha=0.75,
                       label=f"{level} lm: ρ = {rho}", linewidths=0)
        values = np.concatenate(values) if values else np.array([])
        if len(values) and values.min() > 0 and values.max() / values.min() > 100:
            ax.set_xscale("log")
            plain_log_axis(ax.xaxis, low=values.min(), high=values.max())
        else:
            plain_linear_axis(ax.xaxis, bins=3)
        ax.set_yscale("log")
        plain_log_axis(ax.yaxis, low=y_low, high=y_high)
        ax.grid(True, alpha=0.25)
        ax.legend(fontsize=6, loc="best")
        if index % cols == 0:
            ax.set_ylabel("final |$p_{IC}$ error| [mm]", fontsize=8)
        ax.tick_params(labelsize=7)
    fig.suptitle("Observability metric of a trajectory against the final error it reached "
                 "(one dot per run; E²LOG with Λ = I)", fontsize=11)
    # Fixed margins: tight_layout takes seconds on twelve log-scaled panels.
    fig.subplots_adjust(left=0.06, right=0.985, bottom=0.05, top=0.94, wspace=0.22,
                        hspace=0.5)
    save(fig, out_dir, "metric_vs_error")


def plot_cost_distribution(study, out_dir):
    ref = study.reference
    matched = [m for m in study.methods if m.matched]
    fig, axes = plt.subplots(1, 2 if matched else 1, squeeze=False,
                             figsize=(12 if matched else 7, 0.45 * len(study.methods) + 1.8))

    def panel(ax, methods, ratio):
        positions = np.arange(len(methods))[::-1]  # display order from the top
        for i, m in enumerate(methods):
            strip(ax, positions[i], finite([ratio(t, m.name) for t in study.trials]),
                  method_colour(m), width=0.36, vertical=False)
        ax.set_yticks(positions)
        ax.set_yticklabels([study.figure_label(m.name) for m in methods], fontsize=8)
        ax.grid(True, axis="x", which="both", alpha=0.25)

    panel(axes[0][0], study.methods, lambda t, name: quotient(study.cost(t, name),
                                                              study.cost(t, ref)))
    axes[0][0].set_xscale("log")
    plain_log_axis(axes[0][0].xaxis, subs=(1.0,))  # MMA's ratios reach 1e-7: decades only
    axes[0][0].axvline(1.0, color="gray", linewidth=0.6, linestyle=":")
    axes[0][0].set_xlabel(f"acceleration cost / {study.label(ref)}'s in the same trial")
    if matched:
        ax = axes[0][1]
        panel(ax, matched, lambda t, name: quotient(study.cost(t, name),
                                                    study.target_cost(t, name)))
        ax.axvspan(1 - MATCH_TOLERANCE, 1 + MATCH_TOLERANCE, color="tab:green", alpha=0.12)
        for x in (1 - MATCH_TOLERANCE, 1 + MATCH_TOLERANCE):
            ax.axvline(x, color="tab:green", linewidth=0.8, linestyle="--")
        low, high = ax.get_xlim()
        ax.set_xlim(min(low, 1 - 1.5 * MATCH_TOLERANCE), max(high, 1 + 1.5 * MATCH_TOLERANCE))
        plain_linear_axis(ax.xaxis, bins=5)
        ax.set_xlabel(f"cost / the cost it was matched to (band: ±{100 * MATCH_TOLERANCE:.0f} %)")
    n = len(study.trials)
    fig.suptitle(f"Acceleration cost per trial: one dot per trial ({n} trial{'s' * (n != 1)})" +
                 (", bar at the median" if n >= MIN_N else ""), fontsize=11)
    fig.tight_layout()
    save(fig, out_dir, "cost_distribution")


def draw(study, results, out_dir):
    os.makedirs(out_dir, exist_ok=True)
    plot_pareto(study, results, out_dir)
    plot_metric_vs_error(study, results, out_dir)
    plot_cost_distribution(study, out_dir)
