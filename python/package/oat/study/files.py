"""Reading an experiment directory (docs/experiment.md, "Directory layout"): methods.csv,
summary.csv, the run CSVs and the trajectory CSVs, and writing results atomically. The one
reader of the study's files; every other module of oat.study reads through it.

The column names are the library's (oat.summary_columns(), oat.methods_columns(),
oat.trajectory_metric_names()); this module says only which of them a reader requires.
"""
import csv
import math
import os
import re
import sys
from dataclasses import dataclass, field as dataclass_field

import numpy as np

import oat

PROG = "oat.study"
NAN = float("nan")
MM = 1000.0  # metres -> millimetres
AXES = ("x", "y", "z")
# The fewest observations (trials, pairs, runs) in a cell for an interval or a test; below it
# the statistics and the report say "n too small" and the figures show the points alone.
MIN_N = 5

# The library's column lists, in the order it writes them.
METHODS_FILE_COLUMNS = tuple(oat.methods_columns())
SUMMARY_FILE_COLUMNS = tuple(oat.summary_columns())
METRIC_NAMES = tuple(oat.trajectory_metric_names())

# summary.csv's twelve metric columns are metric_<name> (docs/file_formats.md).
METRIC_COLUMNS = tuple(c for c in SUMMARY_FILE_COLUMNS if c.startswith("metric_"))
# The metric names are <information>_<block>_<kind> (kind may hold an underscore: min_eig).
METRIC_PARTS = {f"metric_{n}": tuple(n.split("_", 2)) for n in METRIC_NAMES}
METRIC_INFOS = tuple(dict.fromkeys(p[0] for p in METRIC_PARTS.values()))
METRIC_BLOCKS = tuple(dict.fromkeys(p[1] for p in METRIC_PARTS.values()))
METRIC_KINDS = tuple(dict.fromkeys(p[2] for p in METRIC_PARTS.values()))

# The σ columns of the MSCKF (final_) and of the landmark model's prediction (predicted_),
# by (source, block, axis): final_sigma_px [m], predicted_sigma_qz_deg [deg], ...
_SIGMA = re.compile(r"(final|predicted)_sigma_([pq])([xyz])(_deg)?")
SIGMA = {m.groups()[:3]: c for c in SUMMARY_FILE_COLUMNS for m in [_SIGMA.fullmatch(c)] if m}
SIGMA_COLUMNS = tuple(SIGMA.values())

# What a reader requires; the rest of the library's columns are optional, so that older
# directories are still read (docs/experiment_statistics.md, "Inputs it relies on").
METHOD_COLUMNS = ("name", "label")
SUMMARY_COLUMNS = ("trial", "method", "landmarks", "status", "acceleration_cost", "sse_p_IC",
                   "final_err_p_norm", "final_err_q_deg")
ERROR_AXIS_COLUMNS = tuple(f"final_err_p{a}" for a in AXES)
BATCH_STATUS, BATCH_ERROR = "batch_status", "batch_final_err_p_norm"
# The time offset's columns (issue 32), in a directory only when an estimator calibrated t_d:
# (error, sigma) [ms] of the MSCKF and of the batch estimator.
TIME_OFFSET_COLUMNS = ("final_err_t_d_ms", "final_sigma_t_d_ms")
BATCH_TIME_OFFSET_COLUMNS = ("batch_final_err_t_d_ms", "batch_final_sigma_t_d_ms")
# The landmark model's predicted sigma of t_d [ms], where the MSCKF calibrated t_d.
PREDICTED_TIME_OFFSET_COLUMN = "predicted_sigma_t_d_ms"
RUN_COLUMNS = ("t",) + tuple(f"err_p{a}" for a in AXES)   # runs/trial_T/<method>_lm<N>.csv
TRAJECTORY_COLUMNS = ("px", "py", "pz")                    # trajectories/trial_T/<method>.csv

PLANNERS = ("none", "mma", "deterministic", "stochastic")
# (planner, marginal) of the method names of directories older than the planner column.
LEGACY_METHODS = {"random": ("none", False), "mma": ("mma", False),
                  "deterministic": ("deterministic", False),
                  "stochastic": ("stochastic", False),
                  "deterministic_marginal": ("deterministic", True),
                  "stochastic_marginal": ("stochastic", True)}


def _check_library_columns():
    """The names this module uses must be the library's: a renamed column fails here, on
    import, rather than as a missing column of every directory."""
    for needed, have, what in ((METHOD_COLUMNS + ("paper", "planner", "marginal",
                                                  "budget_factor", "match_method",
                                                  "match_factor", "model"),
                                METHODS_FILE_COLUMNS, "oat.methods_columns()"),
                               (SUMMARY_COLUMNS + ERROR_AXIS_COLUMNS + (BATCH_STATUS,
                                                                        BATCH_ERROR) +
                                TIME_OFFSET_COLUMNS + BATCH_TIME_OFFSET_COLUMNS +
                                (PREDICTED_TIME_OFFSET_COLUMN,),
                                SUMMARY_FILE_COLUMNS, "oat.summary_columns()")):
        missing = [c for c in needed if c not in have]
        if missing:
            raise ImportError(f"oat.study: {what} lacks {', '.join(missing)}")
    if METRIC_COLUMNS != tuple(f"metric_{n}" for n in METRIC_NAMES):
        raise ImportError("oat.study: summary.csv's metric_* columns are not "
                          "oat.trajectory_metric_names()")
    if len(SIGMA) != 2 * 2 * len(AXES):
        raise ImportError(f"oat.study: expected twelve sigma columns, found {SIGMA_COLUMNS}")


_check_library_columns()


def fail(message):
    sys.exit(f"{PROG}: {message}")


def warn(message):
    print(f"{PROG}: warning: {message}", file=sys.stderr)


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


def read_columns(path):
    """The columns of a numeric CSV (`oat trajectory sample`'s samples, a trajectory or run
    CSV of a study) as lists of floats."""
    if not os.path.isfile(path):
        fail(f"{path}: no such file")
    with open(path, newline="") as f:
        rows = list(csv.DictReader(f))
    if not rows:
        fail(f"{path}: no samples")
    try:
        return {key: [float(r[key]) for r in rows] for key in rows[0]}
    except (TypeError, ValueError):  # an empty or non-numeric field, or a short row
        fail(f"{path}: a row with a missing or non-numeric value")


def read_samples(path, needed):
    """The `needed` columns of a numeric CSV (read_columns) as numpy arrays."""
    columns = read_columns(path)
    missing = [key for key in needed if key not in columns]
    if missing:
        fail(f"{path}: missing column(s) {', '.join(missing)}")
    return {key: np.asarray(columns[key]) for key in needed}


def write_atomically(path, text):
    """Writes `text` next to `path` and renames it over `path`."""
    tmp = f"{path}.tmp{os.getpid()}"
    with open(tmp, "w", encoding="utf-8", newline="") as f:
        f.write(text)
    os.replace(tmp, path)
    print(f"wrote {path}")


def save_atomically(fig, path, dpi=110):
    """Saves the matplotlib figure `fig` next to `path` and renames it over `path` (a reader
    never sees a half-written file)."""
    root, ext = os.path.splitext(path)
    tmp = f"{root}.tmp{os.getpid()}{ext}"
    fig.savefig(tmp, dpi=dpi)
    os.replace(tmp, path)
    print(f"wrote {path}")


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
    paper: bool = False   # one of the paper's four methods (its figures)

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
    sigmas: dict = dataclass_field(default_factory=dict)   # SIGMA_COLUMNS -> value
    # The batch estimator's final |p_IC error| [m] on the same flight (issue 17's columns
    # batch_status, batch_final_err_p_norm): nan unless it ran and converged.
    batch_err_p: float = NAN
    # The final t_d error (signed) and sigma [ms] of the MSCKF and of the batch estimator: nan
    # where it did not calibrate t_d (TIME_OFFSET_COLUMNS).
    err_t_d: float = NAN
    sigma_t_d: float = NAN
    batch_err_t_d: float = NAN
    batch_sigma_t_d: float = NAN
    # The landmark model's predicted sigma of t_d [ms]: nan where summary.csv has none
    # (PREDICTED_TIME_OFFSET_COLUMN).
    predicted_sigma_t_d: float = NAN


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
            optional_float(row.get("match_factor"), path, line, "match_factor"), model,
            field(row, "paper") == "1"))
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
    method, landmarks), the acceleration cost of each (trial, method)'s trajectory, and the
    paths of the run and trajectory CSVs. `reference`, if given, must be a method."""

    def __init__(self, directory, reference=None):
        self.dir = directory
        self.methods = read_methods(os.path.join(directory, "methods.csv"))
        self.by_name = {m.name: m for m in self.methods}
        if reference is not None and reference not in self.by_name:
            fail(f"--reference {reference}: not a method of "
                 f"{os.path.join(directory, 'methods.csv')}")
        self.reference = reference
        self.paper = [m.name for m in self.methods if m.paper]

        path = os.path.join(directory, "summary.csv")
        rows, columns = read_table(path, SUMMARY_COLUMNS)
        self.metric_columns = [c for c in METRIC_COLUMNS if c in columns]
        self.has_sigmas = all(c in columns for c in SIGMA_COLUMNS)
        self.has_time_offset = any(c in columns for c in TIME_OFFSET_COLUMNS +
                                   BATCH_TIME_OFFSET_COLUMNS)
        # Both the prediction's and the MSCKF's sigma of t_d: the prediction is validated.
        self.has_time_offset_prediction = all(c in columns for c in (
            PREDICTED_TIME_OFFSET_COLUMN, "final_sigma_t_d_ms"))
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
        status = field(row, "status")
        if status == "failed":  # its numeric fields are empty, and its landmarks may be
            self.failed.append((trial, method, int(landmarks) if landmarks.isdigit() else None))
            return
        if status != "ok":
            fail(f"{path}:{line}: status '{status}' is neither ok nor failed")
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
        err_axes = tuple(metric_value(field(row, c), path, line, c) for c in ERROR_AXIS_COLUMNS)
        sigmas = {c: metric_value(field(row, c), path, line, c) for c in SIGMA_COLUMNS}
        batch = NAN
        batch_t_d = (NAN, NAN)
        if row.get(BATCH_STATUS) == "ok":
            batch = metric_value(field(row, BATCH_ERROR), path, line, BATCH_ERROR)
            batch_t_d = tuple(metric_value(field(row, c), path, line, c)
                              for c in BATCH_TIME_OFFSET_COLUMNS)
        t_d = tuple(metric_value(field(row, c), path, line, c) for c in TIME_OFFSET_COLUMNS)
        predicted_t_d = metric_value(field(row, PREDICTED_TIME_OFFSET_COLUMN), path, line,
                                     PREDICTED_TIME_OFFSET_COLUMN)
        self.runs[key] = Run(numbers["final_err_p_norm"], numbers["final_err_q_deg"],
                             numbers["sse_p_IC"], numbers["acceleration_cost"], metrics,
                             err_axes, sigmas, batch, t_d[0], t_d[1], *batch_t_d,
                             predicted_t_d)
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

    def figure_label(self, method):
        """The label a figure shows: the method's own, and where another method has the same
        label (configs/paper.yaml's three landmark planners, one for each level), the
        landmark levels it flew, so that no two ticks or legend entries read the same."""
        label = self.label(method)
        if sum(m.label == label for m in self.methods) < 2:
            return label
        levels = sorted({k[2] for k in self.runs if k[1] == method})
        return f"{label}, {', '.join(map(str, levels))} lm" if levels else f"{label} [{method}]"

    def run_path(self, trial, method, landmarks):
        return os.path.join(self.dir, "runs", f"trial_{trial}", f"{method}_lm{landmarks}.csv")

    def trajectory_path(self, trial, method):
        return os.path.join(self.dir, "trajectories", f"trial_{trial}", f"{method}.csv")

    def trajectory(self, trial, method):
        """The sampled positions (px, py, pz [m]) of the trajectory of (trial, method)."""
        return read_samples(self.trajectory_path(trial, method), TRAJECTORY_COLUMNS)

    def errors(self, method, landmarks):
        """(t, errors, trials) of the successful runs of `method` at `landmarks`: errors has
        shape (trials, samples, 3), the signed p_IC error in metres. The runs share the camera
        rate but not necessarily their length, so they are aligned by row index and truncated
        to the shortest run; t is that of the first run. None if no run succeeded."""
        trials = [t for t in self.trials if (t, method, landmarks) in self.runs]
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
