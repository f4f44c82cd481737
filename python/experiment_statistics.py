#!/usr/bin/python3
"""Statistical analysis of the directory `oat experiment` writes (docs/experiment_statistics.md):
bootstrap confidence intervals of the calibration errors, paired Wilcoxon signed-rank tests
between methods with Holm's correction, Wilson intervals of the share of runs that reach a
target accuracy, and Spearman's rho between each observability metric and the error reached.
Every procedure is scipy's or statsmodels'; every bootstrap is seeded from (--seed, the
statistic's name), so equal inputs give byte-identical statistics.csv and statistics.md.

    experiment_statistics.py DIR [--seed S] [--no-figures] [--reference random] [--resamples 2000]

Input, DIR/:
  methods.csv   name,label[,paper,planner,marginal,budget_factor,match_method,match_factor,
                model],
                display order. planner: none (a random trajectory) | mma | deterministic |
                stochastic; marginal 0|1 (the planner optimises the marginal p_IC information);
                budget_factor F: the planner's acceleration cost was held to <= F x the cost
                of the trial's reference trajectory; match_method M / match_factor F: a random
                trajectory drawn at M's cost, or at F x the reference's cost, within +-10 %, in
                the same trial. An older methods.csv has only name,label,paper: the other
                columns are read as empty (the planners of the paper's method names are known).
  summary.csv   one row per run, columns found by name: trial,method,landmarks,status,
                acceleration_cost [m^2/s^4],sse_p_IC [m^2],final_err_p_norm [m],
                final_err_q_deg [deg], and optionally the twelve metric columns
                metric_<e2log|stochastic>_<subblock|marginal>_<trace|min_eig|log_det>, and
                optionally batch_status and batch_final_err_p_norm [m] (the batch estimator).
                Runs whose status is not ok are skipped with a warning.
  report.md     (optional) gets the statistics section between the marker lines
                <!-- oat-statistics:begin --> and <!-- oat-statistics:end -->, which are
                appended if absent.

Output, DIR/ (each written atomically, one line per file on stdout):
  statistics.csv  one row per statistic: section,level,method,other,quantity,statistic,value,
                  ci_low,ci_high,n,p_value,p_holm. Sections summary, paired, target, spearman,
                  prediction, estimator (with batch runs).
                  An empty field: not applicable; nan: not computable (n too small).
  statistics.md   the Markdown section "## Statistics" (tables and the cost-accuracy text)
  report.md       the same section inserted between the markers
  figures/pareto, figures/metric_vs_error, figures/cost_distribution (.png, .pdf) unless
                  --no-figures

A missing file or column is an error naming both.
"""
import argparse
import csv
import io
import math
import os
import sys
import warnings
import zlib
from dataclasses import dataclass

import numpy as np
from scipy import stats
from statsmodels.stats.multitest import multipletests

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))  # experiment_figures, oat_files

PROG = os.path.basename(sys.argv[0])

METHOD_COLUMNS = ("name", "label")  # and, read as empty if absent: planner, marginal,
#                                     budget_factor, match_method, match_factor, model
SUMMARY_COLUMNS = ("trial", "method", "landmarks", "status", "acceleration_cost", "sse_p_IC",
                   "final_err_p_norm", "final_err_q_deg")
METRIC_INFOS = ("e2log", "stochastic")
METRIC_BLOCKS = ("subblock", "marginal")
METRIC_KINDS = ("trace", "min_eig", "log_det")
METRIC_COLUMNS = tuple(f"metric_{i}_{b}_{k}" for i in METRIC_INFOS for b in METRIC_BLOCKS
                       for k in METRIC_KINDS)
AXES = ("x", "y", "z")
SIGMA_COLUMNS = tuple(f"{source}_sigma_{block}{axis}{unit}"
                      for source in ("final", "predicted")
                      for block, unit in (("p", ""), ("q", "_deg")) for axis in AXES)
# The landmark model's validation targets (docs/observability.md, "Predicted accuracy").
PREDICTION_RATIO_TARGET = (0.67, 1.5)   # median predicted / MSCKF sigma, every level
PREDICTION_RHO_TARGET = 0.6             # Spearman's rho of predicted sigma and |error|, 400
PLANNERS = ("none", "mma", "deterministic", "stochastic")
# (planner, marginal) of the method names of directories older than the planner column.
LEGACY_METHODS = {"random": ("none", False), "mma": ("mma", False),
                  "deterministic": ("deterministic", False),
                  "stochastic": ("stochastic", False),
                  "deterministic_marginal": ("deterministic", True),
                  "stochastic_marginal": ("stochastic", True)}

CSV_COLUMNS = ("section", "level", "method", "other", "quantity", "statistic", "value",
               "ci_low", "ci_high", "n", "p_value", "p_holm")
BEGIN_MARKER = "<!-- oat-statistics:begin -->"
END_MARKER = "<!-- oat-statistics:end -->"

CONFIDENCE = 0.95
BOOTSTRAP_METHOD = "percentile"
BATCH_ELEMENTS = 8192         # the size of a batch of bootstrap resamples, in numbers
TARGETS_MM = (5.0, 10.0)      # the shares of runs with a final |p_IC error| below these
MATCH_TOLERANCE = 0.10        # a matched random trajectory's cost is within +-10 % of its target
SIGNIFICANT = (0.01, 0.05)    # the Holm p thresholds of the marks ** and *
MM = 1000.0                   # metres -> millimetres
NAN = float("nan")
NOT_COMPUTABLE = "n too small"

# The summary quantities: name in statistics.csv, the Run attribute, the factor to its unit.
QUANTITIES = (("final_err_p_mm", "err_p", MM), ("final_err_q_deg", "err_q", 1.0),
              ("sse_p_IC_m2", "sse", 1.0))


def fail(message):
    sys.exit(f"{PROG}: {message}")


def warn(message):
    print(f"{PROG}: warning: {message}", file=sys.stderr)


# ---------------------------------------------------------------------------------------------
# The statistical building blocks. Each returns an Estimate; nan marks what the data cannot
# give (too few observations, a constant input).

@dataclass(frozen=True)
class Estimate:
    """A point estimate with its 95 % interval, the number of observations and, for a test, its
    p-value."""
    value: float
    low: float = NAN
    high: float = NAN
    n: int = 0
    p: float = NAN


def bootstrap_rng(seed, key):
    """The generator of one bootstrap: seeded from the run's seed and a stable name of the
    statistic, so that a result does not depend on the order in which statistics are computed."""
    return np.random.default_rng(np.random.SeedSequence([seed, zlib.crc32(key.encode())]))


def bootstrap_interval(samples, statistic, seed, key, n_resamples, paired=False):
    """The 95 % percentile bootstrap interval (scipy.stats.bootstrap) of statistic(*samples);
    `statistic` takes an `axis` keyword (vectorized). (nan, nan) with fewer than two
    observations."""
    n = len(samples[0])
    if n < 2:
        return NAN, NAN
    # Resamples in batches of about BATCH_ELEMENTS numbers: small arrays reuse the heap, where
    # large ones are mapped and unmapped each time (twice as slow). The batch size depends on n
    # only, so the resamples drawn are the same on every run.
    batch = max(10, BATCH_ELEMENTS // n)
    with warnings.catch_warnings(), np.errstate(all="ignore"):
        warnings.simplefilter("ignore")  # degenerate resamples of tiny studies
        result = stats.bootstrap(tuple(np.asarray(s) for s in samples), statistic,
                                 n_resamples=n_resamples, batch=batch, paired=paired,
                                 vectorized=True,
                                 confidence_level=CONFIDENCE, method=BOOTSTRAP_METHOD,
                                 random_state=bootstrap_rng(seed, key))
    interval = result.confidence_interval
    return float(interval.low), float(interval.high)


def location(values, statistic, seed, key, n_resamples):
    """The mean or median ("mean" | "median") of `values` with its bootstrap interval."""
    function = {"mean": np.mean, "median": np.median}[statistic]
    values = np.asarray(values, float)
    if len(values) == 0:
        return Estimate(NAN)
    low, high = bootstrap_interval((values,), function, seed, key, n_resamples)
    return Estimate(float(function(values)), low, high, len(values))


def wilcoxon_p(log_ratios):
    """The two-sided p-value of the Wilcoxon signed-rank test (scipy.stats.wilcoxon) that
    `log_ratios` are symmetric about 0. Zero differences are dropped first (Wilcoxon's own
    treatment), so that up to 50 others get the exact null distribution rather than scipy's
    normal approximation. nan for no pair; 1 if every difference is zero (no evidence of any
    difference)."""
    d = np.asarray(log_ratios, float)
    if len(d) == 0:
        return NAN
    d = d[d != 0]
    if len(d) == 0:
        return 1.0
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # "sample size too small for normal approximation"
        return float(stats.wilcoxon(d, zero_method="wilcox", alternative="two-sided").pvalue)


def paired_comparison(e_a, e_b, seed, key, n_resamples):
    """The paired comparison of two methods' errors on the same trials: the median of the ratio
    e_a/e_b with its bootstrap interval, and the Wilcoxon signed-rank p-value on log(e_a/e_b).
    Pairs whose ratio is not finite and positive are left out."""
    with np.errstate(divide="ignore", invalid="ignore"):
        ratio = np.asarray(e_a, float) / np.asarray(e_b, float)
    ratio = ratio[np.isfinite(ratio) & (ratio > 0)]
    median = location(ratio, "median", seed, key, n_resamples)
    return Estimate(median.value, median.low, median.high, len(ratio), wilcoxon_p(np.log(ratio)))


def holm(p_values):
    """Holm's step-down adjusted p-values (statsmodels multipletests, method="holm") over the
    finite entries of `p_values`; nan entries stay nan and do not count in the family."""
    p = np.asarray(p_values, float)
    adjusted = np.full(p.shape, NAN)
    finite = np.isfinite(p)
    if finite.any():
        adjusted[finite] = multipletests(p[finite], method="holm")[1]
    return adjusted


def wilson(successes, n):
    """The share successes/n with its 95 % Wilson score interval (scipy.stats.binomtest)."""
    if n == 0:
        return Estimate(NAN)
    interval = stats.binomtest(int(successes), int(n)).proportion_ci(
        confidence_level=CONFIDENCE, method="wilson")
    return Estimate(successes / n, float(interval.low), float(interval.high), n)


def average_ranks(codes, axis=-1):
    """The ranks (ties averaged, as scipy.stats.rankdata) of integer codes along `axis`, by
    counting: a code's rank is the number of smaller codes plus (its count + 1) / 2. Linear in
    the size, where rankdata(axis=...) loops over the bootstrap resamples in Python."""
    codes = np.moveaxis(np.asarray(codes).astype(np.int64), axis, -1)
    shape = codes.shape
    flat = codes.reshape(-1, shape[-1])
    size = int(flat.max()) + 1
    offsets = size * np.arange(flat.shape[0])[:, None]
    counts = np.bincount((flat + offsets).ravel(), minlength=flat.shape[0] * size)
    counts = counts.reshape(flat.shape[0], size)
    table = np.cumsum(counts, axis=1) - counts + (counts + 1) / 2
    return np.moveaxis(np.take_along_axis(table, flat, axis=1).reshape(shape), -1, axis)


def rank_correlation(x_codes, y_codes, axis=-1):
    """Spearman's rho along `axis` of integer codes (the Pearson correlation of their average
    ranks): the vectorized statistic of the bootstrap. Codes of the data (dense_codes) have
    the data's ranks, so this equals scipy.stats.spearmanr of the data and of every resample
    of it (the tests check both)."""
    rx = average_ranks(x_codes, axis)
    ry = average_ranks(y_codes, axis)
    rx = rx - rx.mean(axis=axis, keepdims=True)
    ry = ry - ry.mean(axis=axis, keepdims=True)
    with np.errstate(all="ignore"):  # a constant resample: nan
        return np.sum(rx * ry, axis=axis) / np.sqrt(np.sum(rx * rx, axis=axis) *
                                                    np.sum(ry * ry, axis=axis))


def dense_codes(x):
    """0, 1, ... in the order of the values of x, equal values sharing a code."""
    return np.unique(np.asarray(x, float), return_inverse=True)[1]


def spearman(x, y, seed, key, n_resamples):
    """Spearman's rho of (x, y) and its p-value (scipy.stats.spearmanr), its interval from a
    paired bootstrap (the pairs are resampled). Pairs with a nan are left out (+-inf ranks
    last or first). nan with fewer than three pairs or a constant input."""
    x, y = np.asarray(x, float), np.asarray(y, float)
    keep = ~np.isnan(x) & ~np.isnan(y)
    x, y = x[keep], y[keep]
    n = len(x)
    if n < 3:
        return Estimate(NAN, n=n)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # a constant input: rho is nan
        rho, p = (float(v) for v in stats.spearmanr(x, y))
    if not math.isfinite(rho):
        return Estimate(NAN, n=n)
    low, high = bootstrap_interval((dense_codes(x), dense_codes(y)), rank_correlation, seed, key,
                                   n_resamples, paired=True)
    return Estimate(rho, low, high, n, p)


# ---------------------------------------------------------------------------------------------
# Reading the experiment directory.

@dataclass(frozen=True)
class Method:
    """A row of methods.csv. planner "" if unknown; None for an empty optional field."""
    name: str
    label: str
    planner: str
    marginal: bool
    budget_factor: float
    match_method: str
    match_factor: float
    model: str = "pose"   # a planner's observation model: pose or landmarks

    @property
    def matched(self):
        """A random trajectory drawn at a matched cost."""
        return self.match_method is not None or self.match_factor is not None

    @property
    def is_planner(self):
        return self.planner not in ("", "none")


@dataclass(frozen=True)
class Run:
    """The numbers of one successful run of summary.csv, in its units."""
    err_p: float    # final |p_IC error| [m]
    err_q: float    # final q_IC error [deg]
    sse: float      # sum of squared p_IC errors [m^2]
    cost: float     # acceleration cost [m^2/s^4]
    metrics: dict   # metric column -> value (nan if empty)
    # Per axis, nan where summary.csv does not have them (directories before issue 15): the
    # final p_IC error [m], the MSCKF's final sigma and the landmark model's predicted sigma of
    # p_IC [m] and q_IC [deg].
    err_axes: tuple = (NAN, NAN, NAN)
    sigmas: dict = None   # SIGMA_COLUMNS -> value
    # The batch estimator's final |p_IC error| [m] on the same flight (issue 17's columns
    # batch_status, batch_final_err_p_norm): nan unless it ran and converged.
    batch_err_p: float = NAN


def trial_key(trial):
    """Sorts trial ids numerically where they are numbers ("2" before "10")."""
    return (0, int(trial), "") if trial.isdigit() else (1, 0, trial)


def read_table(path, needed):
    """The rows of a CSV as dicts of strings and its column names, after checking that it has
    the `needed` columns."""
    if not os.path.isfile(path):
        fail(f"{path}: no such file")
    with open(path, newline="") as f:
        reader = csv.DictReader(f)
        columns = reader.fieldnames or []
        missing = [key for key in needed if key not in columns]
        if missing:
            fail(f"{path}: missing column(s) {', '.join(missing)}")
        return list(reader), columns


def field(row, column):
    """A field of a csv.DictReader row, stripped; "" if the row is too short or lacks it."""
    return (row.get(column) or "").strip()


def optional_float(text, path, line, column):
    """The number in `text`; None if empty. Fails naming the file, line and column if `text`
    is not a finite number."""
    text = (text or "").strip()
    if not text:
        return None
    try:
        value = float(text)
    except ValueError:
        value = NAN
    if not math.isfinite(value):
        fail(f"{path}:{line}: column {column}: '{text}' is not a finite number")
    return value


def metric_value(text, path, line, column):
    """A metric of summary.csv: nan if empty or nan (not computed for the trajectory); +-inf
    are kept (a singular information matrix's log det is -inf, the least information)."""
    if not text:
        return NAN
    try:
        return float(text)
    except ValueError:
        fail(f"{path}:{line}: column {column}: '{text}' is not a number")


def read_methods(path):
    """methods.csv as a list of Method in display order."""
    rows, _ = read_table(path, METHOD_COLUMNS)
    if not rows:
        fail(f"{path}: no methods")
    methods = []
    for line, row in enumerate(rows, start=2):
        name = field(row, "name")
        planner = field(row, "planner")
        marginal = field(row, "marginal")
        if planner and planner not in PLANNERS:
            fail(f"{path}:{line}: column planner: '{planner}' is none of {', '.join(PLANNERS)}")
        if marginal not in ("", "0", "1"):
            fail(f"{path}:{line}: column marginal: '{marginal}' is neither 0 nor 1")
        legacy = LEGACY_METHODS.get(name)
        if not planner and legacy:
            planner = legacy[0]
        marginal = marginal == "1" if marginal else bool(legacy and legacy[1])
        match_method = field(row, "match_method") or None
        model = field(row, "model") or "pose"
        if model not in ("pose", "landmarks"):
            fail(f"{path}:{line}: column model: '{model}' is neither pose nor landmarks")
        methods.append(Method(
            name, field(row, "label") or name, planner, marginal,
            optional_float(row.get("budget_factor"), path, line, "budget_factor"), match_method,
            optional_float(row.get("match_factor"), path, line, "match_factor"), model))
    names = [m.name for m in methods]
    for line, m in enumerate(methods, start=2):
        if names.count(m.name) > 1:
            fail(f"{path}:{line}: method '{m.name}' is listed twice")
        if m.match_method is not None and m.match_method not in names:
            fail(f"{path}:{line}: column match_method: '{m.match_method}' is not a method of "
                 f"{os.path.basename(path)}")
    return methods


class Study:
    """methods.csv and summary.csv of one experiment directory: the successful runs by (trial,
    method, landmarks) and the acceleration cost of each (trial, method)'s trajectory."""

    def __init__(self, directory, reference):
        self.dir = directory
        self.methods = read_methods(os.path.join(directory, "methods.csv"))
        self.by_name = {m.name: m for m in self.methods}
        if reference not in self.by_name:
            fail(f"--reference {reference}: not a method of "
                 f"{os.path.join(directory, 'methods.csv')}")
        self.reference = reference

        path = os.path.join(directory, "summary.csv")
        rows, columns = read_table(path, SUMMARY_COLUMNS)
        self.metric_columns = [c for c in METRIC_COLUMNS if c in columns]
        self.has_sigmas = all(c in columns for c in SIGMA_COLUMNS)
        self.runs = {}      # (trial, method, landmarks) -> Run
        self.costs = {}     # (trial, method) -> acceleration cost of its trajectory
        self.failed = []    # (trial, method, landmarks or None)
        for line, row in enumerate(rows, start=2):
            self._add_row(path, line, row)
        if not self.runs:
            fail(f"{path}: no successful runs")
        self.trials = sorted({k[0] for k in self.runs}, key=trial_key)
        self.levels = sorted({k[2] for k in self.runs})
        # One warning per method, not per run: a study of thousands of runs stays readable.
        by_method = {}
        for trial, method, landmarks in self.failed:
            by_method.setdefault(method, []).append((trial, landmarks))
        for method, runs in by_method.items():
            trials = sorted({t for t, _ in runs}, key=trial_key)
            shown = ", ".join(str(t) for t in trials[:8]) + (", ..." if len(trials) > 8 else "")
            warn(f"{method}: {len(runs)} failed run(s) skipped (trials {shown})")

    def _add_row(self, path, line, row):
        method, trial = field(row, "method"), field(row, "trial")
        if method not in self.by_name:
            warn(f"{path}:{line}: method '{method}' is not in methods.csv; ignored")
            return
        landmarks = field(row, "landmarks")
        if field(row, "status") != "ok":  # failed rows have empty numeric fields
            self.failed.append((trial, method, int(landmarks) if landmarks.isdigit() else None))
            return
        if not landmarks.isdigit():
            fail(f"{path}:{line}: column landmarks: '{landmarks}' is not a landmark count")
        numbers = {}
        for column in ("final_err_p_norm", "final_err_q_deg", "sse_p_IC", "acceleration_cost"):
            value = optional_float(field(row, column), path, line, column)
            if value is None:
                fail(f"{path}:{line}: column {column}: empty in a run with status ok")
            numbers[column] = value
        metrics = {}
        for column in self.metric_columns:
            metrics[column] = metric_value(field(row, column), path, line, column)
        key = (trial, method, int(landmarks))
        if key in self.runs:
            fail(f"{path}:{line}: a second run of trial {trial}, {method}, {landmarks} landmarks")
        err_axes = tuple(metric_value(field(row, f"final_err_p{a}"), path, line,
                                      f"final_err_p{a}") for a in AXES)
        sigmas = {c: metric_value(field(row, c), path, line, c) for c in SIGMA_COLUMNS}
        batch = NAN
        if row.get("batch_status") == "ok":
            batch = metric_value(field(row, "batch_final_err_p_norm"), path, line,
                                 "batch_final_err_p_norm")
        self.runs[key] = Run(numbers["final_err_p_norm"], numbers["final_err_q_deg"],
                             numbers["sse_p_IC"], numbers["acceleration_cost"], metrics,
                             err_axes, sigmas, batch)
        self.costs.setdefault((trial, method), numbers["acceleration_cost"])

    def ok(self, method, level):
        """[(trial, Run)] of the successful runs of `method` at `level`, in trial order."""
        return [(t, self.runs[(t, method, level)]) for t in self.trials
                if (t, method, level) in self.runs]

    def cost(self, trial, method):
        """The acceleration cost of the trajectory of (trial, method); nan if no run of it
        succeeded."""
        return self.costs.get((trial, method), NAN)

    def target_name(self, method):
        """What a matched random method's cost is matched to: a method name or "Fxreference"."""
        m = self.by_name[method]
        if m.match_method is not None:
            return m.match_method
        return f"{m.match_factor:g}x{self.reference}"

    def target_cost(self, trial, method):
        """The cost a matched random method's trajectory was drawn at in `trial`."""
        m = self.by_name[method]
        if m.match_method is not None:
            return self.cost(trial, m.match_method)
        return m.match_factor * self.cost(trial, self.reference)

    def label(self, method):
        return self.by_name[method].label


# ---------------------------------------------------------------------------------------------
# The analysis: a list of Rows, the lines of statistics.csv.

@dataclass
class Row:
    section: str
    level: int
    method: str
    other: str
    quantity: str
    statistic: str
    value: float
    ci_low: float = None    # None: not applicable (an empty field); nan: not computable
    ci_high: float = None
    n: int = None
    p_value: float = None
    p_holm: float = None

    @property
    def key(self):
        return (self.section, self.level, self.method, self.other, self.quantity, self.statistic)


def seed_key(section, level, method, other, quantity, statistic):
    """The stable name of a statistic that seeds its bootstrap, e.g.
    "paired/400/deterministic/random/final_err_p_ratio/median"."""
    return "/".join((section, str(level), method, other, quantity, statistic))


def estimate_row(section, level, method, other, quantity, statistic, estimate, test=False):
    return Row(section, level, method, other, quantity, statistic, estimate.value, estimate.low,
               estimate.high, estimate.n, estimate.p if test else None)


def pair_orientation(study):
    """The comparisons of the paired section: every unordered pair of methods once, as (A, B).
    B is the baseline: the reference before a matched random method before any other; between
    two of the same kind, A is the one listed first in methods.csv."""
    def rank(m):
        return 2 if m.name == study.reference else 1 if m.matched else 0
    pairs = []
    for i, x in enumerate(study.methods):
        for y in study.methods[i + 1:]:
            pairs.append((y.name, x.name) if rank(x) > rank(y) else (x.name, y.name))
    return pairs


def summary_rows(study, seed, n_resamples):
    rows = []
    ref = study.reference
    for level in study.levels:
        for m in study.methods:
            runs = study.ok(m.name, level)
            for quantity, attribute, scale in QUANTITIES:
                values = [getattr(run, attribute) * scale for _, run in runs]
                for statistic in ("mean", "median"):
                    key = seed_key("summary", level, m.name, "", quantity, statistic)
                    rows.append(estimate_row("summary", level, m.name, "", quantity, statistic,
                                             location(values, statistic, seed, key, n_resamples)))
            ratios = finite([quotient(run.cost, study.cost(t, ref)) for t, run in runs])
            key = seed_key("summary", level, m.name, ref, "cost_ratio", "median")
            rows.append(estimate_row("summary", level, m.name, ref, "cost_ratio", "median",
                                     location(ratios, "median", seed, key, n_resamples)))
            if m.matched:
                target = study.target_name(m.name)
                ratios = finite([quotient(run.cost, study.target_cost(t, m.name))
                                 for t, run in runs])
                key = seed_key("summary", level, m.name, target, "cost_to_target_ratio", "median")
                rows.append(estimate_row("summary", level, m.name, target, "cost_to_target_ratio",
                                         "median",
                                         location(ratios, "median", seed, key, n_resamples)))
                for statistic, function in (("min", np.min), ("max", np.max)):
                    value = float(function(ratios)) if len(ratios) else NAN
                    rows.append(Row("summary", level, m.name, target, "cost_to_target_ratio",
                                    statistic, value, n=len(ratios)))
    return rows


def paired_rows(study, seed, n_resamples):
    """The paired comparisons, their p-values Holm-corrected over all of them (every level and
    pair); the cost ratios alongside, untested."""
    rows = []
    for level in study.levels:
        for a, b in pair_orientation(study):
            both = [t for t in study.trials if (t, a, level) in study.runs and
                    (t, b, level) in study.runs]
            run_a = [study.runs[(t, a, level)] for t in both]
            run_b = [study.runs[(t, b, level)] for t in both]
            key = seed_key("paired", level, a, b, "final_err_p_ratio", "median")
            rows.append(estimate_row("paired", level, a, b, "final_err_p_ratio", "median",
                                     paired_comparison([r.err_p for r in run_a],
                                                       [r.err_p for r in run_b],
                                                       seed, key, n_resamples), test=True))
            key = seed_key("paired", level, a, b, "cost_ratio", "median")
            ratios = finite([quotient(ra.cost, rb.cost) for ra, rb in zip(run_a, run_b)])
            rows.append(estimate_row("paired", level, a, b, "cost_ratio", "median",
                                     location(ratios, "median", seed, key, n_resamples)))
    tested = [r for r in rows if r.quantity == "final_err_p_ratio"]
    for row, adjusted in zip(tested, holm([r.p_value for r in tested])):
        row.p_holm = float(adjusted)
    return rows


def estimator_rows(study, seed, n_resamples):
    """The batch estimator against the MSCKF on the same flights (docs/experiment.md, "Two
    estimators"), when summary.csv has batch runs: per level and method the paired ratio
    e_MSCKF / e_batch (other = "batch"), and, under the batch estimator, every method against
    the reference (other = the reference), each with its Wilcoxon p; Holm over each family."""
    rows = []
    if not any(math.isfinite(r.batch_err_p) for r in study.runs.values()):
        return rows
    ref = study.reference
    for level in study.levels:
        for m in study.methods:
            runs = [r for _, r in study.ok(m.name, level) if math.isfinite(r.batch_err_p)]
            values = [r.batch_err_p * MM for r in runs]
            key = seed_key("estimator", level, m.name, "", "batch_final_err_p_mm", "median")
            rows.append(estimate_row("estimator", level, m.name, "", "batch_final_err_p_mm",
                                     "median", location(values, "median", seed, key,
                                                        n_resamples)))
            key = seed_key("estimator", level, m.name, "batch", "msckf_over_batch", "median")
            rows.append(estimate_row("estimator", level, m.name, "batch", "msckf_over_batch",
                                     "median", paired_comparison(
                                         [r.err_p for r in runs], [r.batch_err_p for r in runs],
                                         seed, key, n_resamples), test=True))
            if m.name == ref:
                continue
            both = [t for t in study.trials if (t, m.name, level) in study.runs and
                    (t, ref, level) in study.runs]
            a = [study.runs[(t, m.name, level)].batch_err_p for t in both]
            b = [study.runs[(t, ref, level)].batch_err_p for t in both]
            key = seed_key("estimator", level, m.name, ref, "batch_err_p_ratio", "median")
            rows.append(estimate_row("estimator", level, m.name, ref, "batch_err_p_ratio",
                                     "median", paired_comparison(a, b, seed, key, n_resamples),
                                     test=True))
    for quantity in ("msckf_over_batch", "batch_err_p_ratio"):
        tested = [r for r in rows if r.quantity == quantity]
        for row, adjusted in zip(tested, holm([r.p_value for r in tested])):
            row.p_holm = float(adjusted)
    return rows


def target_rows(study):
    rows = []
    for level in study.levels:
        for m in study.methods:
            errors = np.array([run.err_p * MM for _, run in study.ok(m.name, level)])
            for threshold in TARGETS_MM:
                estimate = wilson(int(np.sum(errors < threshold)), len(errors))
                rows.append(estimate_row("target", level, m.name, "",
                                         f"share_below_{threshold:g}mm", "proportion", estimate))
    return rows


def spearman_rows(study, seed, n_resamples):
    rows = []
    for level in study.levels:
        runs = [study.runs[k] for k in sorted(study.runs, key=lambda k: (
            trial_key(k[0]), [m.name for m in study.methods].index(k[1]))) if k[2] == level]
        errors = [run.err_p * MM for run in runs]
        for column in study.metric_columns:
            key = seed_key("spearman", level, "", "", column, "spearman_rho")
            estimate = spearman([run.metrics[column] for run in runs], errors, seed, key,
                                n_resamples)
            rows.append(estimate_row("spearman", level, "", "", column, "spearman_rho", estimate,
                                     test=True))
    return rows


def median_range(values):
    """Estimate(median, 5th percentile, 95th percentile, n) of the finite values: the median
    and its 90 % range (the prediction section's statistic "median_range90")."""
    v = finite(values)
    if v.size == 0:
        return Estimate(NAN)
    return Estimate(float(np.median(v)), float(np.percentile(v, 5)),
                    float(np.percentile(v, 95)), int(v.size))


def rms(values):
    v = finite(values)
    return float(np.sqrt(np.mean(v * v))) if v.size else NAN


def prediction_rows(study, seed, n_resamples):
    """The landmark model's predicted sigma against the MSCKF's own final sigma and against
    the error reached, per level, over every run (docs/experiment_statistics.md)."""
    rows = []
    if not study.has_sigmas:
        return rows
    for level in study.levels:
        runs = [study.runs[k] for k in sorted(study.runs, key=lambda k: (
            trial_key(k[0]), [m.name for m in study.methods].index(k[1]))) if k[2] == level]
        # Runs whose twelve σ are all finite and positive (a failed prediction, or an MSCKF
        # that did not estimate the extrinsics, has none); the rest are counted.
        usable = [r for r in runs if all(math.isfinite(r.sigmas[c]) and r.sigmas[c] > 0
                                         for c in SIGMA_COLUMNS)]
        rows.append(estimate_row("prediction", level, "", "", "runs_without_prediction",
                                 "count", Estimate(float(len(runs) - len(usable)),
                                                   n=len(runs))))
        runs = usable
        usable_ids = {id(r) for r in runs}
        if not runs:
            continue

        def add(method, other, quantity, statistic, estimate, test=False):
            rows.append(estimate_row("prediction", level, method, other, quantity, statistic,
                                     estimate, test=test))

        for block in ("p", "q"):
            unit = "" if block == "p" else "_deg"
            ratios = [quotient(r.sigmas[f"predicted_sigma_{block}{a}{unit}"],
                               r.sigmas[f"final_sigma_{block}{a}{unit}"])
                      for r in runs for a in AXES]
            add("", "", f"sigma_{block}_predicted_over_msckf", "median_range90",
                median_range(ratios))
            for a in AXES:
                add("", a, f"sigma_{block}_predicted_over_msckf", "median_range90",
                    median_range([quotient(r.sigmas[f"predicted_sigma_{block}{a}{unit}"],
                                           r.sigmas[f"final_sigma_{block}{a}{unit}"])
                                  for r in runs]))
        # Per axis: the median predicted and MSCKF sigma and the RMS error reached [mm].
        for a, axis in enumerate(AXES):
            add("", axis, "predicted_sigma_p_mm", "median",
                Estimate(MM * float(np.median([r.sigmas[f"predicted_sigma_p{axis}"]
                                               for r in runs])), n=len(runs)))
            add("", axis, "msckf_sigma_p_mm", "median",
                Estimate(MM * float(np.median([r.sigmas[f"final_sigma_p{axis}"] for r in runs])),
                         n=len(runs)))
            add("", axis, "err_p_mm", "rms",
                Estimate(MM * rms([r.err_axes[a] for r in runs]), n=len(runs)))
        # The RMS error each method reached against the RMS of its predicted sigma, per axis.
        ratios = []
        for m in study.methods:
            own = [r for t, r in study.ok(m.name, level) if id(r) in usable_ids]
            if len(own) < 2:
                continue
            for a, axis in enumerate(AXES):
                ratio = quotient(rms([r.err_axes[a] for r in own]),
                                 rms([r.sigmas[f"predicted_sigma_p{axis}"] for r in own]))
                ratios.append(ratio)
                add(m.name, axis, "rms_err_over_rms_predicted_p", "ratio",
                    Estimate(ratio, n=len(own)))
        add("", "", "rms_err_over_rms_predicted_p", "median_range90", median_range(ratios))
        # Does the predicted sigma rank the trajectories by the error they reach?
        predicted = [math.sqrt(sum(r.sigmas[f"predicted_sigma_p{a}"] ** 2 for a in AXES))
                     for r in runs]
        errors = [r.err_p for r in runs]
        key = seed_key("prediction", level, "", "", "predicted_sigma_p", "spearman_rho")
        add("", "", "predicted_sigma_p", "spearman_rho",
            spearman(predicted, errors, seed, key, n_resamples), test=True)
        # The most any σ can reach: ρ when every error is drawn from N(0, diag σ²) of the
        # prediction itself (a perfect predictor), median and 95 % range of 200 draws. Its own
        # fixed stream (seed 0): a Monte Carlo of the data, not a bootstrap, so --seed leaves
        # it unchanged.
        sigma = np.array([[r.sigmas[f"predicted_sigma_p{a}"] for a in AXES] for r in runs])
        if len(runs) >= 3:
            rng = bootstrap_rng(0, seed_key("prediction", level, "", "", "predicted_sigma_p",
                                            "spearman_rho_ceiling"))
            draws = [stats.spearmanr(np.linalg.norm(sigma, axis=1),
                                     np.linalg.norm(rng.standard_normal(sigma.shape) * sigma,
                                                    axis=1))[0] for _ in range(200)]
            add("", "", "predicted_sigma_p", "spearman_rho_ceiling",
                Estimate(float(np.median(draws)), float(np.percentile(draws, 2.5)),
                         float(np.percentile(draws, 97.5)), len(runs)))
        msckf = [math.sqrt(sum(r.sigmas[f"final_sigma_p{a}"] ** 2 for a in AXES)) for r in runs]
        key = seed_key("prediction", level, "", "", "msckf_sigma_p", "spearman_rho")
        add("", "", "msckf_sigma_p", "spearman_rho",
            spearman(msckf, errors, seed, key, n_resamples), test=True)
        add("", "", "predicted_sigma_p_norm_mm", "median",
            Estimate(MM * float(np.median(predicted)), n=len(runs)))
        add("", "", "err_p_mm", "median", Estimate(MM * float(np.median(errors)), n=len(runs)))
    return rows


def finite(values):
    """The finite entries of `values` as an array."""
    values = np.asarray(values, float)
    return values[np.isfinite(values)]


def quotient(a, b):
    """a / b; nan where b is zero or either is nan (a cost of nothing or of a failed plan)."""
    return a / b if b != 0 and math.isfinite(a) and math.isfinite(b) else NAN


def analyse(study, seed, n_resamples):
    """Every statistic of statistics.csv, in its order."""
    return (summary_rows(study, seed, n_resamples) + paired_rows(study, seed, n_resamples) +
            target_rows(study) + spearman_rows(study, seed, n_resamples) +
            prediction_rows(study, seed, n_resamples) +
            estimator_rows(study, seed, n_resamples))


# ---------------------------------------------------------------------------------------------
# statistics.csv

def csv_number(x):
    """A field of statistics.csv: empty if not applicable, nan if not computable, else six
    significant digits."""
    if x is None:
        return ""
    if isinstance(x, (int, np.integer)) and not isinstance(x, bool):
        return str(int(x))
    return "nan" if not math.isfinite(x) else "%.6g" % x


def statistics_csv(rows):
    out = io.StringIO()
    writer = csv.writer(out, lineterminator="\n")
    writer.writerow(CSV_COLUMNS)
    for r in rows:
        writer.writerow([r.section, r.level, r.method, r.other, r.quantity, r.statistic,
                         csv_number(r.value), csv_number(r.ci_low), csv_number(r.ci_high),
                         csv_number(r.n), csv_number(r.p_value), csv_number(r.p_holm)])
    return out.getvalue()


# ---------------------------------------------------------------------------------------------
# statistics.md

def sig(x, digits=3):
    """x to `digits` significant digits, without an exponent between 1e-4 and 1e6."""
    if not math.isfinite(x):
        return "nan"
    text = f"{x:.{digits}g}"
    if "e" in text and 1e-4 <= abs(x) < 1e6:
        decimals = max(0, digits - 1 - math.floor(math.log10(abs(x))))
        text = f"{x:.{decimals}f}"
    return text


def with_interval(row, digits=3):
    """"value [low, high]"; "n too small" for what cannot be computed."""
    if row is None or row.value is None or not math.isfinite(row.value):
        return NOT_COMPUTABLE
    if row.ci_low is None or not (math.isfinite(row.ci_low) and math.isfinite(row.ci_high)):
        return f"{sig(row.value, digits)} [{NOT_COMPUTABLE}]"
    return f"{sig(row.value, digits)} [{sig(row.ci_low, digits)}, {sig(row.ci_high, digits)}]"


def share_text(row):
    if row is None or not math.isfinite(row.value):
        return NOT_COMPUTABLE
    return (f"{100 * row.value:.0f} % [{100 * row.ci_low:.0f}, {100 * row.ci_high:.0f}]")


def p_text(p):
    if p is None or not math.isfinite(p):
        return NOT_COMPUTABLE
    return "< 0.0001" if p < 1e-4 else sig(p, 2)


def p_clause(p):
    """"= 0.012" or "< 0.0001", to follow "p" in a sentence."""
    text = p_text(p)
    if text == NOT_COMPUTABLE:
        return f": {text}"
    return text if text.startswith("<") else f"= {text}"


def mark(p_holm):
    if p_holm is None or not math.isfinite(p_holm):
        return ""
    return "\\*\\*" if p_holm < SIGNIFICANT[0] else "\\*" if p_holm < SIGNIFICANT[1] else ""


def cell(text):
    return text.replace("|", "\\|")


class Results:
    """The rows of statistics.csv, looked up by their key."""

    def __init__(self, rows):
        self.rows = rows
        self.by_key = {r.key: r for r in rows}

    def get(self, section, level, method, other, quantity, statistic):
        return self.by_key.get((section, level, method, other, quantity, statistic))

    def pair(self, level, a, b):
        return self.get("paired", level, a, b, "final_err_p_ratio", "median")

    def pair_cost(self, level, a, b):
        return self.get("paired", level, a, b, "cost_ratio", "median")

    def family_size(self):
        return sum(1 for r in self.rows if r.section == "paired" and r.p_holm is not None and
                   math.isfinite(r.p_holm))


def equal_cost_pairs(study):
    """(planner, matched random) pairs of equal cost: a planner at budget factor F with a random
    trajectory matched to F x the reference's cost, and any planner with the random trajectory
    matched to it."""
    pairs = []
    for p in study.methods:
        if not p.is_planner:
            continue
        for r in study.methods:
            if not r.matched:
                continue
            if r.match_method == p.name or (
                    r.match_factor is not None and p.budget_factor is not None and
                    math.isclose(r.match_factor, p.budget_factor, rel_tol=1e-9)):
                pairs.append((p.name, r.name))
    return pairs


def verdict(row, baseline):
    """The judgement of a comparison row (A vs B) in words."""
    if row is None or not math.isfinite(row.value) or row.p_holm is None or \
            not math.isfinite(row.p_holm):
        return NOT_COMPUTABLE
    if row.p_holm >= SIGNIFICANT[1]:
        return "not significant (within the spread)"
    better = row.value < 1
    return (f"significantly {'better' if better else 'worse'} than {baseline} "
            f"({100 * abs(1 - row.value):.0f} % {'lower' if better else 'higher'} error, median "
            "over trials)")


def comparison_text(study, results, level, a, b):
    row = results.pair(level, a, b)
    n = row.n if row is not None else 0
    return (f"{study.label(a)} vs {study.label(b)}: median e_A/e_B {with_interval(row)} "
            f"(n = {n}), Holm p {p_clause(row.p_holm if row else None)} — "
            f"{verdict(row, study.label(b))}")


def method_paragraph(study, results, seed, n_resamples):
    failed = len(study.failed)
    return (
        f"{len(study.trials)} trials, {len(study.methods)} methods, landmark levels "
        f"{', '.join(map(str, study.levels))}; {failed} failed run{'s' * (failed != 1)} "
        f"skipped. Seed {seed}, {n_resamples} bootstrap resamples; every number is also in "
        "statistics.csv (python/experiment_statistics.py, docs/experiment_statistics.md).\n\n"
        "**Method.** Intervals are 95 % percentile bootstrap intervals over trials "
        "(scipy.stats.bootstrap, method='percentile'), each seeded from the seed and the "
        "statistic's name. A paired comparison of methods A and B uses the trials on which both "
        "ran: the median over trials of the ratio e_A/e_B of the final |p_IC| errors with its "
        "bootstrap interval, and a two-sided Wilcoxon signed-rank test of log(e_A/e_B) "
        "(scipy.stats.wilcoxon). The p-values are corrected by Holm's method "
        "(statsmodels multipletests) over the family of all "
        f"{results.family_size()} comparisons: every pair of methods once, at every level. "
        f"The shares of runs below {TARGETS_MM[0]:g} and {TARGETS_MM[1]:g} mm have Wilson "
        "intervals (scipy.stats.binomtest). Spearman's ρ (scipy.stats.spearmanr) relates each "
        "observability metric of a trajectory to the final |p_IC| error it reached, over all "
        "trajectories of a level; its interval is a paired bootstrap. Cost ratios divide a "
        f"trajectory's acceleration cost by that of {study.label(study.reference)} in the same "
        f"trial. \"{NOT_COMPUTABLE}\": not computable from the runs available.")


def summary_table(study, results, level):
    ref = study.reference
    lines = [f"### Summary, {level} landmarks", "",
             f"| method | n | final \\|p_IC\\| error, median [mm] | mean [mm] | "
             f"q_IC error, median [°] | SSE, median [m²] | cost / {cell(study.label(ref))}, "
             f"median | < {TARGETS_MM[0]:g} mm | < {TARGETS_MM[1]:g} mm |",
             "|---|---|---|---|---|---|---|---|---|"]
    for m in study.methods:
        def get(quantity, statistic, other=""):
            return results.get("summary", level, m.name, other, quantity, statistic)
        p_median = get("final_err_p_mm", "median")
        if not study.ok(m.name, level):
            continue  # the method does not fly at this level
        cells = [cell(m.label), str(p_median.n), with_interval(p_median),
                 with_interval(get("final_err_p_mm", "mean")),
                 with_interval(get("final_err_q_deg", "median")),
                 with_interval(get("sse_p_IC_m2", "median")),
                 with_interval(get("cost_ratio", "median", ref))]
        cells += [share_text(results.get("target", level, m.name, "",
                                         f"share_below_{t:g}mm", "proportion"))
                  for t in TARGETS_MM]
        lines.append("| " + " | ".join(cells) + " |")
    return lines


def comparison_table(study, results):
    ref = study.reference
    pairs = [(m.name, ref) for m in study.methods if m.name != ref] + equal_cost_pairs(study)
    lines = ["### Comparisons with random and with the random trajectory of equal cost", "",
             "e_A/e_B: the median over trials of the ratio of the final |p_IC| errors (below 1: "
             "A calibrates better), J_A/J_B the same for the acceleration cost; p: two-sided "
             "Wilcoxon signed-rank test of log(e_A/e_B); p_Holm: corrected over all "
             f"{results.family_size()} comparisons of statistics.csv. \\*\\*: p_Holm < "
             f"{SIGNIFICANT[0]:g}, \\*: p_Holm < {SIGNIFICANT[1]:g}.", "",
             "| landmarks | A | B | n | e_A/e_B [95 % CI] | J_A/J_B | p | p_Holm | |",
             "|---|---|---|---|---|---|---|---|---|"]
    for level in study.levels:
        for a, b in pairs:
            row = results.pair(level, a, b)
            if row is None or row.n == 0:
                continue  # A or B does not fly at this level
            cost = results.pair_cost(level, a, b)
            lines.append("| " + " | ".join([
                str(level), cell(study.label(a)), cell(study.label(b)), str(row.n),
                with_interval(row), sig(cost.value) if cost and math.isfinite(cost.value)
                else NOT_COMPUTABLE, p_text(row.p_value), p_text(row.p_holm),
                mark(row.p_holm)]) + " |")
    return lines


def estimator_table(study, results):
    """The batch estimator's section, or nothing when the study did not run it."""
    if not any(r.section == "estimator" for r in results.rows):
        return []
    ref = study.reference
    lines = ["### MSCKF against the batch estimator", "",
             "The same flights estimated by the MSCKF and by the batch estimator (docs/"
             "estimation.md, \"The batch estimator\"), over the runs whose batch solve converged. "
             "e_M/e_B: the median over trials of the paired ratio of the final |p_IC| errors, "
             "MSCKF over batch (above 1: the batch calibrates better); under the batch, e_A/e_ref "
             f"is each method against {cell(study.label(ref))} on the batch's errors (below 1: "
             "the method's gain holds under a batch calibrator). p: two-sided Wilcoxon "
             "signed-rank test of the log ratio; p_Holm: corrected within each column's family. "
             "[95 % bootstrap CI].", "",
             "| landmarks | method | n | batch \\|e\\| [mm] | e_M/e_B | p_Holm | "
             f"e_A/e_ref, batch | p_Holm |", "|---|---|---|---|---|---|---|---|"]
    for level in study.levels:
        for m in study.methods:
            ratio = results.get("estimator", level, m.name, "batch", "msckf_over_batch", "median")
            if ratio is None or ratio.n == 0:
                continue
            median = results.get("estimator", level, m.name, "", "batch_final_err_p_mm", "median")
            versus = results.get("estimator", level, m.name, ref, "batch_err_p_ratio", "median")
            lines.append("| " + " | ".join([
                str(level), cell(study.label(m.name)), str(ratio.n), with_interval(median),
                with_interval(ratio), f"{p_text(ratio.p_holm)} {mark(ratio.p_holm)}".rstrip(),
                with_interval(versus) if versus else "–",
                f"{p_text(versus.p_holm)} {mark(versus.p_holm)}".rstrip() if versus else "–"])
                + " |")
    return lines


def spearman_table(study, results):
    lines = ["### Do the metrics predict the error?", ""]
    if not study.metric_columns:
        return lines + ["summary.csv has no metric_* columns (an older experiment "
                        "directory): the metrics' predictive validity is not computed."]
    header = ["metric"]
    for level in study.levels:
        ns = {results.get("spearman", level, "", "", c, "spearman_rho").n
              for c in study.metric_columns}
        header.append(f"{level} landmarks (n = {'/'.join(map(str, sorted(ns)))})")
    lines += ["Spearman's ρ [95 % CI] between a trajectory's metric and the final |p_IC| "
              "error it reached, over all trajectories (methods and trials) of a level. A "
              "useful metric has ρ clearly below 0: larger information, smaller error. "
              "\\*\\*, \\*: p < 0.01, < 0.05 (uncorrected).", "",
              "| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    for column in study.metric_columns:
        cells = [column[len("metric_"):]]
        for level in study.levels:
            row = results.get("spearman", level, "", "", column, "spearman_rho")
            cells.append(f"{with_interval(row, 2)} {mark(row.p_value)}".rstrip())
        lines.append("| " + " | ".join(cells) + " |")
    missing = [c for c in METRIC_COLUMNS if c not in study.metric_columns]
    if missing:
        lines += ["", f"Not in summary.csv: {', '.join(missing)}."]
    return lines


def prediction_table(study, results):
    lines = ["### Predicted accuracy: the landmark model against the estimator", ""]
    levels = [lv for lv in study.levels
              if results.get("prediction", lv, "", "", "predicted_sigma_p", "spearman_rho")]
    if not levels:
        return lines + ["summary.csv has no predicted_sigma_* columns (a directory before "
                        "issue 15): the prediction is not validated."]

    def get(level, quantity, statistic, method="", other=""):
        return results.get("prediction", level, method, other, quantity, statistic)

    def median_cell(row, digits=3):
        if row is None or not math.isfinite(row.value):
            return NOT_COMPUTABLE
        return f"{sig(row.value, digits)} [{sig(row.ci_low, 2)}, {sig(row.ci_high, 2)}]"

    def axes_cell(level, quantity, statistic):
        values = [get(level, quantity, statistic, other=a) for a in AXES]
        return " / ".join(sig(v.value, 3) if v and math.isfinite(v.value) else "–"
                          for v in values)

    header = ["", *[f"{lv} landmarks (n = {get(lv, 'predicted_sigma_p', 'spearman_rho').n})"
                    for lv in levels]]
    lines += ["For every run, the landmark model (docs/math.md §13) predicts the posterior σ of "
              "p_IC and q_IC per axis from the trajectory alone, at the run's landmark count; "
              "the MSCKF reports its own final σ; the run reaches an error. Ratios are the "
              "median [5th, 95th percentile] over runs and axes (the 90 % range, not a "
              "confidence interval); ρ is Spearman's with its 95 % bootstrap CI over runs (the "
              "methods of a trial share its sensor seed and extrinsic guess, so the interval is "
              "narrower than one that resamples trials). Axes are the IMU frame's x / y / z.",
              "",
              "| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    rows = [
        ("predicted σ(p_IC) / MSCKF σ", lambda lv: median_cell(
            get(lv, "sigma_p_predicted_over_msckf", "median_range90"))),
        ("predicted σ(q_IC) / MSCKF σ", lambda lv: median_cell(
            get(lv, "sigma_q_predicted_over_msckf", "median_range90"))),
        ("RMS error / RMS predicted σ (per method and axis)", lambda lv: median_cell(
            get(lv, "rms_err_over_rms_predicted_p", "median_range90"))),
        (r"ρ(predicted σ, \|error\|)", lambda lv: with_interval(
            get(lv, "predicted_sigma_p", "spearman_rho"), 2)),
        (r"ρ a perfect prediction would reach (errors drawn from N(0, σ²))",
         lambda lv: with_interval(get(lv, "predicted_sigma_p", "spearman_rho_ceiling"), 2)),
        (r"ρ(MSCKF σ, \|error\|), for comparison", lambda lv: with_interval(
            get(lv, "msckf_sigma_p", "spearman_rho"), 2)),
        ("median predicted σ x / y / z [mm]", lambda lv: axes_cell(
            lv, "predicted_sigma_p_mm", "median")),
        ("median MSCKF σ x / y / z [mm]", lambda lv: axes_cell(lv, "msckf_sigma_p_mm", "median")),
        ("RMS error x / y / z [mm]", lambda lv: axes_cell(lv, "err_p_mm", "rms")),
    ]
    for name, cell_of in rows:
        lines.append("| " + " | ".join([name] + [cell_of(lv) for lv in levels]) + " |")
    lines.append("")
    skipped = [(lv, get(lv, "runs_without_prediction", "count")) for lv in levels]
    skipped = [(lv, int(r.value)) for lv, r in skipped if r is not None and r.value > 0]
    if skipped:
        lines += ["Runs without a usable prediction or MSCKF σ, left out: " +
                  ", ".join(f"{n} at {lv} landmarks" for lv, n in skipped) + ".", ""]
    # The targets, and the landmark-count finding.
    lo, hi = PREDICTION_RATIO_TARGET
    for lv in levels:
        row = get(lv, "sigma_p_predicted_over_msckf", "median_range90")
        met = row is not None and lo <= row.value <= hi
        lines.append(f"- {lv} landmarks: median predicted/MSCKF σ(p_IC) {sig(row.value, 3)}, "
                     f"target [{lo}, {hi}]: {'met' if met else '**missed**'}.")
    rho = get(400, "predicted_sigma_p", "spearman_rho") if 400 in levels else None
    if rho is not None:
        met = math.isfinite(rho.value) and rho.value >= PREDICTION_RHO_TARGET
        ceiling = get(400, "predicted_sigma_p", "spearman_rho_ceiling")
        lines.append(f"- 400 landmarks: ρ(predicted σ, |error|) = {with_interval(rho, 2)}, "
                     f"target ≥ {PREDICTION_RHO_TARGET}: {'met' if met else '**missed**'}"
                     + (f" (a perfect prediction would reach {with_interval(ceiling, 2)})"
                        if ceiling is not None else "") + ".")
    for lv in levels:
        pred = [get(lv, "predicted_sigma_p_mm", "median", other=a) for a in AXES]
        err = [get(lv, "err_p_mm", "rms", other=a) for a in AXES]
        hardest_pred = AXES[int(np.argmax([r.value for r in pred]))]
        hardest_err = AXES[int(np.argmax([r.value for r in err]))]
        lines.append(f"- {lv} landmarks: the hardest axis is {hardest_pred} by the prediction "
                     f"and {hardest_err} by the RMS error reached.")
    if 4 in levels and 40 in levels:
        pred = quotient(get(4, "predicted_sigma_p_norm_mm", "median").value,
                        get(40, "predicted_sigma_p_norm_mm", "median").value)
        err = quotient(get(4, "err_p_mm", "median").value, get(40, "err_p_mm", "median").value)
        lines.append(f"- From 40 to 4 landmarks the median predicted |σ(p_IC)| grows "
                     f"{sig(pred, 3)}×; the median error reached grows {sig(err, 3)}×.")
    return lines


def cost_accuracy_paragraphs(study, results):
    """Per level: does a planner held to the reference's own cost (budget factor 1) calibrate
    better than the reference, and does any planner beat the random trajectory of equal cost."""
    ref = study.reference
    lines = ["### Cost and accuracy", ""]
    at_reference_cost = [m.name for m in study.methods if m.is_planner and
                         m.budget_factor is not None and math.isclose(m.budget_factor, 1.0)]
    matched = equal_cost_pairs(study)
    for level in study.levels:
        text = [f"**{level} landmarks.**"]
        rows = [(name, results.pair(level, name, ref)) for name in at_reference_cost]
        rows = [(name, row) for name, row in rows if row is not None and math.isfinite(row.value)]
        if not at_reference_cost:
            text.append(f"No planner ran at budget factor 1 ({study.label(ref)}'s own cost).")
        elif not any(study.ok(name, level) for name in at_reference_cost):
            text.append(f"No planner flew at budget factor 1 ({study.label(ref)}'s own cost) at "
                        "this level.")
        elif not rows:
            text.append(f"At budget factor 1 ({study.label(ref)}'s own cost): {NOT_COMPUTABLE}.")
        else:
            best, row = min(rows, key=lambda item: item[1].value)
            text.append(f"At {study.label(ref)}'s own cost (budget factor 1) the best planner is "
                        f"{study.label(best)}: median e/e_{ref} {with_interval(row)} "
                        f"(n = {row.n}), Holm p {p_clause(row.p_holm)} — "
                        f"{verdict(row, study.label(ref))}.")
        flown = [(p, r) for p, r in matched if study.ok(p, level) and study.ok(r, level)]
        if not matched:
            text.append("No random trajectory was matched to a planner's cost.")
        elif not flown:
            text.append("No planner and random trajectory of equal cost flew at this level.")
        else:
            matched_here = flown
            text.append("Against the random trajectory of equal cost: " + "; ".join(
                comparison_text(study, results, level, p, r) for p, r in matched_here) + ".")
            wins = [(p, results.pair(level, p, r)) for p, r in matched_here]
            wins = [(p, row) for p, row in wins if row is not None and row.p_holm is not None and
                    math.isfinite(row.p_holm) and row.p_holm < SIGNIFICANT[1] and row.value < 1]
            if wins:
                p, row = min(wins, key=lambda item: item[1].value)
                text.append(f"{len(wins)} of {len(matched_here)} planner–random pairs of equal cost "
                            f"favour the planner significantly (Holm p < {SIGNIFICANT[1]:g}); the "
                            f"largest margin: {study.label(p)}, "
                            f"{100 * (1 - row.value):.0f} % lower error (median over trials).")
            else:
                text.append("No planner beats the random trajectory of equal cost significantly "
                            f"(Holm p ≥ {SIGNIFICANT[1]:g}: within the spread).")
        lines += [" ".join(text), ""]
    return lines[:-1]


def matching_lines(study, results):
    """How close the matched random trajectories came to their target cost."""
    lines = []
    for m in study.methods:
        if not m.matched:
            continue
        target = study.target_name(m.name)
        ratios = finite([quotient(study.cost(t, m.name), study.target_cost(t, m.name))
                         for t in study.trials])
        within = int(np.sum(np.abs(ratios - 1) <= MATCH_TOLERANCE + 1e-9))
        text = (f"{cell(m.label)}: cost / target ({target}) in [{sig(ratios.min())}, "
                f"{sig(ratios.max())}]" if len(ratios) else f"{cell(m.label)}: no cost")
        lines.append(f"- {text}; within ±{100 * MATCH_TOLERANCE:.0f} % in {within} of "
                     f"{len(ratios)} trials.")
    if lines:
        lines = ["Matched random trajectories, cost relative to the cost they were matched to:",
                 ""] + lines
    return lines


def statistics_markdown(study, results, seed, n_resamples, figures):
    lines = ["## Statistics", "", method_paragraph(study, results, seed, n_resamples), ""]
    for level in study.levels:
        lines += summary_table(study, results, level) + [""]
    lines += comparison_table(study, results) + [""]
    lines += spearman_table(study, results) + [""]
    lines += prediction_table(study, results) + [""]
    estimators = estimator_table(study, results)
    if estimators:
        lines += estimators + [""]
    lines += cost_accuracy_paragraphs(study, results) + [""]
    match = matching_lines(study, results)
    if match:
        lines += match + [""]
    if figures:
        lines += ["Cost against accuracy (median over trials, 95 % CI), each planner's budget "
                  "sweep and the cost-matched random trajectories as curves:", "",
                  "![pareto](figures/pareto.png)", "",
                  "Each metric against the final error it predicts:", "",
                  "![metric vs error](figures/metric_vs_error.png)", "",
                  "Acceleration cost relative to the reference, and of the matched random "
                  "trajectories relative to their target:", "",
                  "![cost distribution](figures/cost_distribution.png)", ""]
    return "\n".join(lines).rstrip("\n") + "\n"


def insert_section(report, section):
    """`report` with `section` between the statistics markers, replacing what was there; the
    markers and section are appended if absent."""
    block = f"{BEGIN_MARKER}\n{section}{END_MARKER}\n"
    start = report.find(BEGIN_MARKER)
    if start >= 0:
        end = report.find(END_MARKER, start)
        after = end + len(END_MARKER)
        if report.startswith("\n", after):
            after += 1
        return report[:start] + block + report[after:]
    if report and not report.endswith("\n"):
        report += "\n"
    return report + ("\n" if report else "") + block


def check_report(path):
    """The text of report.md ("" if absent), after checking its markers are well formed, so
    that nothing is written for a report that cannot be updated."""
    if not os.path.isfile(path):
        return ""
    with open(path, encoding="utf-8") as f:
        report = f.read()
    begins, ends = report.count(BEGIN_MARKER), report.count(END_MARKER)
    start = report.find(BEGIN_MARKER)
    if begins > 1 or ends > 1 or begins != ends or (
            begins and report.find(END_MARKER) < start):
        fail(f"{path}: the markers {BEGIN_MARKER} and {END_MARKER} must occur once each, in "
             "that order, or not at all")
    return report


def write_atomically(path, text):
    """Writes `text` next to `path` and renames it over `path`."""
    tmp = f"{path}.tmp{os.getpid()}"
    with open(tmp, "w", encoding="utf-8", newline="") as f:
        f.write(text)
    os.replace(tmp, path)
    print(f"wrote {path}")


# ---------------------------------------------------------------------------------------------
# Figures (matplotlib is imported only when they are drawn).

def plain_log_axis(axis, subs=(1.0, 2.0, 5.0)):
    """A log-scaled axis with plain tick labels at 1, 2, 5 x 10^k (or `subs`) and no minor
    ticks (minor ticks of many panels take seconds to draw)."""
    from matplotlib.ticker import FuncFormatter, LogLocator, NullLocator
    axis.set_major_locator(LogLocator(base=10, subs=subs, numticks=30))
    axis.set_major_formatter(FuncFormatter(lambda value, _: f"{value:g}"))
    axis.set_minor_locator(NullLocator())


def method_colour(m, colours):
    """experiment_figures' colour of the method, else its family's: the (planner, marginal)
    colour for a planner, orange for a cost-matched random trajectory."""
    if m.name in colours:
        return colours[m.name]
    if m.matched:
        return "tab:orange"
    if m.is_planner:
        family = m.planner + ("_marginal" if m.marginal else "")
        if m.model == "landmarks":
            return "tab:brown"
        return colours.get(family, "tab:purple")
    return "tab:gray"


def plot_pareto(study, results, out_dir, plt, colours, save):
    levels = study.levels
    fig, axes = plt.subplots(1, len(levels), figsize=(5.0 * len(levels), 4.6), squeeze=False)
    ref = study.reference

    def point(level, name):
        x = results.get("summary", level, name, ref, "cost_ratio", "median")
        y = results.get("summary", level, name, "", "final_err_p_mm", "median")
        if x is None or y is None or not (math.isfinite(x.value) and math.isfinite(y.value)):
            return None
        return x.value, y.value, y.ci_low, y.ci_high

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
        for name, (px, py, _, _) in pts:
            factor = study.by_name[name].budget_factor
            if factor is not None:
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
            colour = method_colour(free[0] if free else members[0], colours)
            draw(ax, level, [m.name for m in budgeted + free], colour, label, "o", True)
        for m in singles:
            draw(ax, level, [m.name], method_colour(m, colours), m.label,
                 "s" if m.planner == "mma" else "^", False)
        draw(ax, level, [ref], method_colour(study.by_name[ref], colours), study.label(ref), "o",
             False, zorder=5, size=8)  # on top of the matched curve it starts
        ax.set_xscale("log")
        ax.set_yscale("log")
        plain_log_axis(ax.xaxis)
        plain_log_axis(ax.yaxis)
        ax.axvline(1.0, color="gray", linewidth=0.6, linestyle=":")
        ax.set_title(f"{level} landmarks", fontsize=10)
        ax.set_xlabel(f"acceleration cost / {study.label(ref)}'s (median over trials)")
        ax.grid(True, alpha=0.25)
    axes[0][0].set_ylabel("final |$p_{IC}$ error| [mm], median, 95 % CI")
    handles, labels = axes[0][-1].get_legend_handles_labels()
    if handles:
        axes[0][-1].legend(handles, labels, fontsize=7, loc="best")
    fig.suptitle(f"Cost against accuracy over {len(study.trials)} trials "
                 "(labels: budget factor)", fontsize=11)
    fig.tight_layout()
    save(fig, out_dir, "pareto")


def plot_metric_vs_error(study, results, out_dir, plt, save):
    if not study.metric_columns:
        warn("summary.csv has no metric columns; figures/metric_vs_error not drawn")
        return
    rows, cols = len(METRIC_INFOS) * len(METRIC_BLOCKS), len(METRIC_KINDS)
    fig, axes = plt.subplots(rows, cols, figsize=(4.0 * cols, 3.0 * rows), squeeze=False)
    level_colours = dict(zip(study.levels, plt.cm.viridis(np.linspace(0.1, 0.85,
                                                                      len(study.levels)))))
    for index, column in enumerate(METRIC_COLUMNS):
        ax = axes[index // cols][index % cols]
        ax.set_title(column[len("metric_"):], fontsize=9)
        if column not in study.metric_columns:
            ax.text(0.5, 0.5, "not in summary.csv", ha="center", va="center",
                    transform=ax.transAxes, fontsize=8, color="dimgray")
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
            ax.scatter(x[keep], y[keep], s=8, color=level_colours[level], alpha=0.7,
                       label=f"{level} lm: ρ = {rho}", linewidths=0)
        values = np.concatenate(values) if values else np.array([])
        if len(values) and values.min() > 0 and values.max() / values.min() > 100:
            ax.set_xscale("log")
            plain_log_axis(ax.xaxis)
        ax.set_yscale("log")
        plain_log_axis(ax.yaxis)
        ax.grid(True, alpha=0.25)
        ax.legend(fontsize=6, loc="best")
        if index % cols == 0:
            ax.set_ylabel("final |$p_{IC}$ error| [mm]", fontsize=8)
        ax.tick_params(labelsize=7)
    fig.suptitle("Observability metric of a trajectory against the final error it reached",
                 fontsize=11)
    # Fixed margins: tight_layout takes seconds on twelve log-scaled panels.
    fig.subplots_adjust(left=0.07, right=0.98, bottom=0.04, top=0.94, wspace=0.25, hspace=0.35)
    save(fig, out_dir, "metric_vs_error")


def plot_cost_distribution(study, out_dir, plt, colours, save):
    ref = study.reference
    matched = [m for m in study.methods if m.matched]
    fig, axes = plt.subplots(1, 2 if matched else 1, squeeze=False,
                             figsize=(12 if matched else 7, 0.45 * len(study.methods) + 1.8))

    def panel(ax, methods, ratio):
        data = [finite([ratio(t, m.name) for t in study.trials]) for m in methods]
        positions = np.arange(len(methods))[::-1]  # display order from the top
        shown = [i for i, d in enumerate(data) if len(d)]
        if shown:
            ax.boxplot([data[i] for i in shown], positions=positions[shown], vert=False,
                       widths=0.6, showfliers=False, medianprops={"color": "black"})
        for i, (m, d) in enumerate(zip(methods, data)):
            jitter = np.linspace(-0.18, 0.18, len(d)) if len(d) > 1 else np.zeros(len(d))
            ax.scatter(d, positions[i] + jitter, s=10, color=method_colour(m, colours),
                       alpha=0.7, zorder=3, linewidths=0)
        ax.set_yticks(positions)
        ax.set_yticklabels([m.label for m in methods], fontsize=8)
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
        ax.set_xlabel(f"cost / the cost it was matched to (band: ±{100 * MATCH_TOLERANCE:.0f} %)")
    fig.suptitle(f"Acceleration cost per trial ({len(study.trials)} trials)", fontsize=11)
    fig.tight_layout()
    save(fig, out_dir, "cost_distribution")


def draw_figures(study, results, out_dir):
    import experiment_figures  # selects the Agg backend; draws nothing on import
    import matplotlib.pyplot as plt
    os.makedirs(out_dir, exist_ok=True)
    colours = experiment_figures.COLOURS
    save = experiment_figures.save  # PNG and PDF, each via oat_files.save_atomically
    plot_pareto(study, results, out_dir, plt, colours, save)
    plot_metric_vs_error(study, results, out_dir, plt, save)
    plot_cost_distribution(study, out_dir, plt, colours, save)


# ---------------------------------------------------------------------------------------------

def positive_int(minimum):
    def parse(text):
        try:
            value = int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"'{text}' is not an integer")
        if value < minimum:
            raise argparse.ArgumentTypeError(f"{value} is less than {minimum}")
        return value
    return parse


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("dir", help="the experiment runner's output directory")
    parser.add_argument("--seed", type=positive_int(0), default=0,
                        help="seed of the bootstraps (default 0)")
    parser.add_argument("--resamples", type=positive_int(10), default=2000,
                        help="bootstrap resamples per interval (default 2000)")
    parser.add_argument("--reference", default="random",
                        help="the method costs are relative to and compared with "
                             "(default random)")
    parser.add_argument("--no-figures", action="store_true", help="write no figures")
    args = parser.parse_args(argv)
    if not os.path.isdir(args.dir):
        fail(f"{args.dir}: no such directory")

    study = Study(args.dir, args.reference)
    report_path = os.path.join(args.dir, "report.md")
    report = check_report(report_path)
    if not os.path.isfile(report_path):
        warn(f"{report_path}: no such file; written with the statistics section alone")
    if not study.metric_columns:
        warn(f"{os.path.join(args.dir, 'summary.csv')}: no metric_* columns; the metrics' "
             "predictive validity (section spearman) is skipped")

    results = Results(analyse(study, args.seed, args.resamples))
    section = statistics_markdown(study, results, args.seed, args.resamples,
                                  figures=not args.no_figures)
    write_atomically(os.path.join(args.dir, "statistics.csv"), statistics_csv(results.rows))
    write_atomically(os.path.join(args.dir, "statistics.md"), section)
    write_atomically(report_path, insert_section(report, section))
    if not args.no_figures:
        draw_figures(study, results, os.path.join(args.dir, "figures"))


if __name__ == "__main__":
    main()
