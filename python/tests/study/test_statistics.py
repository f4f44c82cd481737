"""Tests of oat.study's statistics on synthetic data with known answers:

  - the paired comparison detects a known shift at the power theory predicts, and its
    p-values are uniform under the null (and not under a shift);
  - the bootstrap interval of the median covers the true median at about its nominal rate;
  - Holm's correction and the Wilson interval against hand-computed values;
  - end to end on a fabricated experiment directory: the files, the known effects, the
    report.md insertion and its idempotence, determinism, the seed, tiny and old directories,
    and the error messages.

    PYTHONPATH=build/release/python /usr/bin/python3 -m pytest -q python/tests/study
"""
import contextlib
import csv
import io
import math
import os
import shutil
import subprocess
import sys
import tempfile
import unittest

import numpy as np
from scipy import optimize, stats

from oat.study import files, paired, procedures, results
from oat.study import report as study_report
from oat.study import spearman as ranks
from oat.study.__main__ import main as study_main

BEGIN, END = study_report.BEGIN_MARKER, study_report.END_MARKER

PYTHON = sys.executable


def t_test_power(effect, n, alpha):
    """The power of the two-sided one-sample t-test at standardised effect `effect` (delta /
    sigma) with n observations, from the noncentral t distribution."""
    df = n - 1
    critical = stats.t.ppf(1 - alpha / 2, df)
    nc = effect * math.sqrt(n)
    return stats.nct.sf(critical, df, nc) + stats.nct.cdf(-critical, df, nc)


def binomial_band(p, repetitions, level=0.99):
    """The central `level` range of the rate k/repetitions, k ~ Binomial(repetitions, p)."""
    low, high = stats.binom.interval(level, repetitions, p)
    return low / repetitions, high / repetitions


class PairedComparison(unittest.TestCase):
    N = 100
    ALPHA = 0.01

    def detection_rate(self, effect, repetitions, seed):
        rng = np.random.default_rng(seed)
        detected = 0
        for r in range(repetitions):
            log_ratio = rng.normal(effect, 1.0, self.N)
            e_b = np.exp(rng.normal(-5, 0.5, self.N))  # any positive errors; only the ratio counts
            result = procedures.paired_comparison(e_b * np.exp(log_ratio), e_b, seed,
                                                  f"power/{r}", 50)
            self.assertEqual(result.n, self.N)
            detected += result.p < self.ALPHA
        return detected / repetitions

    def test_detects_a_known_shift_at_the_predicted_power(self):
        # delta/sigma at which the paired t-test (alpha 0.01, n = 100) has power 0.9.
        effect = optimize.brentq(lambda d: t_test_power(d, self.N, self.ALPHA) - 0.9, 0.01, 2)
        self.assertAlmostEqual(t_test_power(effect, self.N, self.ALPHA), 0.9, places=9)
        # Wilcoxon's asymptotic relative efficiency to the t-test on normal data is 3/pi: it
        # has the t-test's power at n * 3/pi observations, 0.883 here (a simulation of 20000
        # repetitions gave 0.884 +- 0.002). The band is the binomial 99 % range of the
        # detection rate around that, widened by 0.01 for the approximation.
        expected = t_test_power(effect, self.N * 3 / math.pi, self.ALPHA)
        repetitions = 300
        low, high = binomial_band(expected, repetitions)
        # Both signs: a one-sided test would miss the negative shift entirely.
        for sign, seed in ((+1, 11), (-1, 12)):
            rate = self.detection_rate(sign * effect, repetitions, seed)
            self.assertGreaterEqual(rate, low - 0.01, f"shift {sign * effect:.3f}")
            self.assertLessEqual(rate, high + 0.01, f"shift {sign * effect:.3f}")

    def p_values(self, effect, repetitions, seed):
        rng = np.random.default_rng(seed)
        p = []
        for r in range(repetitions):
            e_a, e_b = np.exp(rng.normal(0, 0.7, (2, self.N)))
            p.append(procedures.paired_comparison(e_a * np.exp(effect), e_b, seed, f"null/{r}",
                                                  20).p)
        return np.array(p)

    def test_p_values_are_uniform_under_the_null_and_not_under_a_shift(self):
        # log(e_a/e_b) is the difference of two N(0, 0.7^2): symmetric about 0 under the null.
        null = self.p_values(0.0, 400, 21)
        self.assertGreater(stats.kstest(null, "uniform").pvalue, 0.01)
        shifted = self.p_values(0.25, 400, 22)
        self.assertLess(stats.kstest(shifted, "uniform").pvalue, 0.01)

    def test_median_ratio_and_n(self):
        e_b = np.array([1.0, 2.0, 4.0, 8.0, 16.0])
        e_a = e_b * np.array([0.5, 0.25, 2.0, 1.0, 0.5])
        result = procedures.paired_comparison(e_a, e_b, 0, "k", 200)
        self.assertEqual(result.value, 0.5)
        self.assertEqual(result.n, 5)
        self.assertLessEqual(result.low, 0.5)
        self.assertGreaterEqual(result.high, 0.5)
        # Log ratios -0.69, -1.39, 0.69, 0, -0.69: the zero is dropped and the exact
        # two-sided test run on the other four (1 - ... = 0.375 by enumeration of 2^4 signs).
        self.assertAlmostEqual(result.p, stats.wilcoxon(np.log([0.5, 0.25, 2.0, 0.5])).pvalue)
        self.assertAlmostEqual(result.p, 0.375)

    def test_tiny_and_degenerate_inputs_do_not_crash(self):
        self.assertTrue(math.isnan(procedures.paired_comparison([], [], 0, "k", 100).p))
        one = procedures.paired_comparison([1.0], [2.0], 0, "k", 100)
        self.assertEqual((one.value, one.n), (0.5, 1))
        self.assertTrue(math.isnan(one.low) and math.isnan(one.high))
        # Below MIN_N = 5 pairs: the median, but no interval and no test ("n too small").
        two = procedures.paired_comparison([1.0, 3.0], [2.0, 2.0], 0, "k", 100)
        self.assertEqual(two.n, 2)
        self.assertTrue(math.isnan(two.p) and math.isnan(two.low) and math.isnan(two.high))
        four = procedures.paired_comparison([1.0, 3.0, 1.0, 5.0], [2.0, 2.0, 2.0, 2.0], 0, "k",
                                            100)
        self.assertEqual((four.value, four.n), (1.0, 4))  # median of 0.5, 1.5, 0.5, 2.5
        self.assertTrue(math.isnan(four.p) and math.isnan(four.low))
        # At five pairs the test runs; the exact test's smallest p at n = 5 is 2 / 2^5.
        five = procedures.paired_comparison([1.0] * 5, [2.0] * 5, 0, "k", 100)
        self.assertAlmostEqual(five.p, 2 / 2 ** 5)
        self.assertEqual((five.low, five.high), (0.5, 0.5))
        same = procedures.paired_comparison([1.0, 2.0, 3.0, 4.0, 5.0], [1.0, 2.0, 3.0, 4.0, 5.0],
                                            0, "k", 100)
        self.assertEqual((same.value, same.p), (1.0, 1.0))
        self.assertTrue(math.isnan(procedures.paired_comparison([1.0, 2.0, 3.0], [1.0, 2.0, 3.0],
                                                                0, "k", 100).p))


class Bootstrap(unittest.TestCase):
    def test_median_interval_covers_at_about_the_nominal_rate(self):
        # n = 100 from a log-normal with median 5 mm. Percentile intervals of a median
        # undercover a little at small n (a simulation of 2000 repetitions gave 0.946); the
        # band accepts from the binomial 99 % low end around 0.93 to the high end around 0.95.
        repetitions, n, median = 300, 100, 0.005
        rng = np.random.default_rng(31)
        covered = 0
        for r in range(repetitions):
            x = median * np.exp(rng.normal(0, 0.8, n))
            ci = procedures.location(x, "median", 31, f"coverage/{r}", 1000)
            covered += ci.low <= median <= ci.high
        rate = covered / repetitions
        self.assertGreaterEqual(rate, binomial_band(0.93, repetitions)[0])
        self.assertLessEqual(rate, binomial_band(0.95, repetitions)[1])

    def test_seeded_by_key_not_by_order(self):
        x = np.random.default_rng(0).lognormal(size=30)
        a = procedures.location(x, "median", 7, "summary/4/random//final_err_p_mm/median", 500)
        procedures.location(x, "mean", 7, "something/else", 500)  # another bootstrap in between
        b = procedures.location(x, "median", 7, "summary/4/random//final_err_p_mm/median", 500)
        c = procedures.location(x, "median", 8, "summary/4/random//final_err_p_mm/median", 500)
        self.assertEqual((a.low, a.high), (b.low, b.high))
        self.assertNotEqual((a.low, a.high), (c.low, c.high))
        self.assertEqual(a.value, c.value)

    def test_rank_correlation_is_spearmans_rho(self):
        rng = np.random.default_rng(1)
        x = rng.integers(0, 8, 40).astype(float)   # with ties
        y = x + rng.normal(0, 3, 40)
        rho = stats.spearmanr(x, y)[0]
        cx, cy = ranks.dense_codes(x), ranks.dense_codes(y)
        self.assertAlmostEqual(ranks.rank_correlation(cx, cy), rho, places=12)
        np.testing.assert_allclose(ranks.average_ranks(cx), stats.rankdata(x))
        # Bootstrap resamples (duplicated pairs: more ties), vectorized along the last axis.
        idx = rng.integers(0, 40, (50, 40))
        expected = [stats.spearmanr(x[i], y[i])[0] for i in idx]
        np.testing.assert_allclose(ranks.rank_correlation(cx[idx], cy[idx]), expected, rtol=1e-12)
        np.testing.assert_allclose(ranks.rank_correlation(cx[idx].T, cy[idx].T, axis=0), expected,
                                   rtol=1e-12)
        result = ranks.spearman(x, y, 0, "k", 300)
        self.assertAlmostEqual(result.value, rho)
        self.assertLess(result.low, result.value)
        self.assertLess(result.value, result.high)
        self.assertTrue(math.isnan(ranks.spearman([1, 2], [3, 4], 0, "k", 100).value))
        self.assertTrue(math.isnan(ranks.spearman([1, 1, 1, 1], [3, 4, 5, 6], 0, "k", 100).value))


class HolmAndWilson(unittest.TestCase):
    def test_holm_by_hand(self):
        # Sorted: 0.005, 0.01, 0.03, 0.04 times 4, 3, 2, 1 -> 0.02, 0.03, 0.06, 0.04, made
        # monotone: 0.02, 0.03, 0.06, 0.06.
        np.testing.assert_allclose(procedures.holm([0.01, 0.04, 0.03, 0.005]),
                                   [0.03, 0.06, 0.06, 0.02])
        # nan is no member of the family: 3 tests, 0.01 * 3, 0.02 * 2, 0.5 * 1.
        adjusted = procedures.holm([0.01, float("nan"), 0.5, 0.02])
        np.testing.assert_allclose(adjusted[[0, 2, 3]], [0.03, 0.5, 0.04])
        self.assertTrue(math.isnan(adjusted[1]))
        # 0.6 * 2 caps at 1, and 0.7 may not fall below it.
        np.testing.assert_allclose(procedures.holm([0.7, 0.6]), [1.0, 1.0])

    def test_wilson_against_the_closed_form(self):
        z = 1.959963984540054  # the 97.5 % normal quantile
        for k, n in ((7, 20), (0, 10), (10, 10), (1, 5)):
            p = k / n
            centre = (p + z * z / (2 * n)) / (1 + z * z / n)
            half = z / (1 + z * z / n) * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n))
            result = procedures.wilson(k, n)
            self.assertAlmostEqual(result.value, p)
            self.assertAlmostEqual(result.low, centre - half, places=12)
            self.assertAlmostEqual(result.high, centre + half, places=12)
        # By hand for 7 of 20: 0.181192... and 0.567146...
        self.assertAlmostEqual(procedures.wilson(7, 20).low, 0.18119, places=5)
        self.assertAlmostEqual(procedures.wilson(7, 20).high, 0.56715, places=5)
        self.assertTrue(math.isnan(procedures.wilson(0, 0).value))
        # Below MIN_N runs: the share without an interval.
        small = procedures.wilson(1, 2)
        self.assertEqual((small.value, small.n), (0.5, 2))
        self.assertTrue(math.isnan(small.low) and math.isnan(small.high))


class Report(unittest.TestCase):
    def test_insert_section(self):
        section = "## Statistics\n\nnumbers\n"
        once = study_report.insert_section("# Report\n\ntext", section)
        self.assertEqual(once, f"# Report\n\ntext\n\n{BEGIN}\n{section}"
                               f"{END}\n")
        self.assertEqual(study_report.insert_section(once, section), once)
        middle = f"# R\n{BEGIN}\nold\n{END}\n## After\n"
        self.assertEqual(study_report.insert_section(middle, section),
                         f"# R\n{BEGIN}\n{section}{END}\n## After\n")

    def test_malformed_markers_are_refused(self):
        with tempfile.TemporaryDirectory() as tmp:
            path = os.path.join(tmp, "report.md")
            for text in (f"{BEGIN}\n", f"{END}\n{BEGIN}\n",
                         f"{BEGIN}\n{END}\n" * 2):
                with open(path, "w") as f:
                    f.write(text)
                with self.assertRaises(SystemExit) as e:
                    study_report.check_report(path)
                self.assertIn(f"{path}: the markers", e.exception.code)
            self.assertEqual(study_report.check_report(os.path.join(tmp, "absent.md")), "")

    def test_pairs_once_each_baseline_second(self):
        study = type("S", (), {})()
        study.reference = "random"
        study.methods = [files.Method("random", "R", "none", False, None, None, None),
                         files.Method("a", "A", "deterministic", False, None, None, None),
                         files.Method("m", "M", "none", False, None, None, 2.0),
                         files.Method("b", "B", "stochastic", False, 1.0, None, None)]
        pairs = paired.pair_orientation(study)
        self.assertEqual(len(pairs), 6)
        self.assertEqual(len({frozenset(p) for p in pairs}), 6)
        self.assertIn(("a", "random"), pairs)
        self.assertIn(("m", "random"), pairs)
        self.assertIn(("b", "m"), pairs)
        self.assertIn(("a", "b"), pairs)

    def test_figure_labels_tell_methods_of_one_label_apart(self):
        # configs/paper.yaml gives its three landmark planners (one a level) one label: the
        # figures add the levels each flew, and leave a label no other method has as it is.
        study = type("S", (), {})()
        study.methods = [files.Method("random", "Random", "none", False, None, None, None),
                         files.Method("lm_4", "L", "stochastic", True, None, None, None),
                         files.Method("lm_40", "L", "stochastic", True, None, None, None),
                         files.Method("lm_none", "L", "stochastic", True, None, None, None)]
        study.by_name = {m.name: m for m in study.methods}
        study.runs = {("0", "random", 4): None, ("0", "random", 40): None,
                      ("0", "lm_4", 4): None, ("1", "lm_4", 4): None, ("0", "lm_40", 40): None}
        label = lambda name: files.Study.figure_label(study, name)  # noqa: E731
        study.label = lambda name: study.by_name[name].label
        self.assertEqual(label("random"), "Random")
        self.assertEqual(label("lm_4"), "L, 4 lm")
        self.assertEqual(label("lm_40"), "L, 40 lm")
        self.assertEqual(label("lm_none"), "L [lm_none]")  # flew nowhere: its name


# ---------------------------------------------------------------------------------------------
# End to end.

METHODS = [  # name, label, paper, planner, marginal, budget_factor, match_method, match_factor
    ("random", "Random", 1, "none", 0, "", "", ""),
    ("mma", "Min. Max. Accel.", 1, "mma", 0, "", "", ""),
    ("deterministic", "Deterministic", 1, "deterministic", 0, "", "", ""),
    ("deterministic_b1", "Deterministic, 1x random's cost", 0, "deterministic", 0, "1", "", ""),
    ("deterministic_b2", "Deterministic, 2x random's cost", 0, "deterministic", 0, "2", "", ""),
    ("stochastic_marginal", "Stochastic (marginal p_IC)", 0, "stochastic", 1, "", "", ""),
    ("random_x2", "Random at 2x cost", 0, "none", 0, "", "", "2"),
    ("random_match_deterministic", "Random at deterministic's cost", 0, "none", 0, "",
     "deterministic", ""),
]
# The known truth: each method's median error relative to random's, and its cost relative to
# random's (the matched ones at their targets' cost).
ERROR_FACTOR = {"random": 1.0, "mma": 5.0, "deterministic": 0.5, "deterministic_b1": 0.5,
                "deterministic_b2": 0.55, "stochastic_marginal": 0.6, "random_x2": 1.0,
                "random_match_deterministic": 0.5}
COST_FACTOR = {"random": 1.0, "mma": 0.3, "deterministic": 3.5, "deterministic_b1": 0.97,
               "deterministic_b2": 1.95, "stochastic_marginal": 6.0}
LEVELS = {4: 0.020, 40: 0.010, 400: 0.006}  # random's median final |p_IC error| [m]
# The fabricated σ: the MSCKF's tracks each run's expected error; the prediction is a fixed
# multiple of it (p_IC, q_IC), so the ratios are known exactly.
PREDICTED_OVER_MSCKF = {"p": 1.25, "q": 0.8}
SUMMARY_HEADER = ["trial", "method", "landmarks", "metric_e2log_subblock_trace", "status",
                  "acceleration_cost", "normalized_cost", "sse_p_IC", "cost_x_error",
                  "final_err_px", "final_err_py", "final_err_pz", "final_err_p_norm",
                  "final_err_q_deg"] + \
    [c for c in files.METRIC_COLUMNS if c != "metric_e2log_subblock_trace"] + ["runtime_s"]


def fabricate(directory, trials, failed=(), seed=5, legacy=False):
    """An experiment directory with known effects (ERROR_FACTOR, COST_FACTOR); `failed` lists
    (trial, method, landmarks) runs recorded as failed. metric_stochastic_marginal_log_det
    tracks the error factor; the other metrics are noise. `legacy`: methods.csv with only
    name,label,paper, no metric columns, the paper's methods only."""
    rng = np.random.default_rng(seed)
    os.makedirs(directory)
    methods = [m for m in METHODS if not legacy or m[2] == 1]
    with open(os.path.join(directory, "methods.csv"), "w", newline="") as f:
        writer = csv.writer(f, lineterminator="\n")
        writer.writerow(["name", "label", "paper"] + ([] if legacy else [
            "planner", "marginal", "budget_factor", "match_method", "match_factor"]))
        writer.writerows(m[:3] if legacy else m for m in methods)
    header = [c for c in SUMMARY_HEADER if not (legacy and c.startswith("metric_"))]
    if not legacy:
        header += list(files.SIGMA_COLUMNS)
    rows = []
    for trial in range(trials):
        j_random = 7.0 * math.exp(rng.normal(0, 0.3))
        cost = {"random": j_random}
        for name, *_ in methods:
            if name in COST_FACTOR and name != "random":
                cost[name] = j_random * COST_FACTOR[name] * math.exp(rng.normal(0, 0.05))
        if not legacy:
            cost["random_x2"] = 2 * j_random * rng.uniform(0.91, 1.09)
            cost["random_match_deterministic"] = cost["deterministic"] * rng.uniform(0.91, 1.09)
        trial_effect = rng.normal(0, 0.3)
        for name, *_ in methods:
            metrics = {c: rng.normal(0, 1) for c in files.METRIC_COLUMNS}
            metrics["metric_stochastic_marginal_log_det"] = (-math.log(ERROR_FACTOR[name]) +
                                                             rng.normal(0, 0.1))
            for level, scale in LEVELS.items():
                error = scale * ERROR_FACTOR[name] * math.exp(trial_effect + rng.normal(0, 0.4))
                row = {"trial": trial, "method": name, "landmarks": level, "runtime_s": 1.5}
                if (trial, name, level) in failed:
                    row["status"] = "failed"
                else:
                    axes = error * np.array([0.6, 0.64, 0.48])
                    row.update(status="ok", acceleration_cost=cost[name], normalized_cost=0.1,
                               sse_p_IC=30 * error * error, cost_x_error=0.1,
                               final_err_px=axes[0], final_err_py=axes[1], final_err_pz=axes[2],
                               final_err_p_norm=error, final_err_q_deg=20 * error)
                    row.update(metrics)
                    expected = scale * ERROR_FACTOR[name] * math.exp(trial_effect)
                    for block, share, unit in (("p", (0.5, 0.55, 0.45), ""),
                                               ("q", (10.0, 11.0, 9.0), "_deg")):
                        for axis, part in zip(files.AXES, share):
                            msckf = expected * part
                            row[f"final_sigma_{block}{axis}{unit}"] = msckf
                            row[f"predicted_sigma_{block}{axis}{unit}"] = (
                                PREDICTED_OVER_MSCKF[block] * msckf)
                rows.append(row)
    with open(os.path.join(directory, "summary.csv"), "w", newline="") as f:
        writer = csv.DictWriter(f, header, restval="", extrasaction="ignore",
                                lineterminator="\n")
        writer.writeheader()
        writer.writerows(rows)
    with open(os.path.join(directory, "report.md"), "w") as f:
        f.write("# OAT experiment report\n\nTable I and the figures.\n")


def add_samples(directory):
    """The trajectory and run CSVs of every successful run of summary.csv (ten rows each), for
    the paper's figures: a straight line, and an error that decays with the run's final error."""
    with open(os.path.join(directory, "summary.csv"), newline="") as f:
        rows = [r for r in csv.DictReader(f) if r["status"] == "ok"]
    for r in rows:
        trial, method = r["trial"], r["method"]
        folder = os.path.join(directory, "trajectories", f"trial_{trial}")
        os.makedirs(folder, exist_ok=True)
        path = os.path.join(folder, f"{method}.csv")
        if not os.path.isfile(path):
            with open(path, "w") as f:
                f.write("t,px,py,pz\n" + "".join(f"{0.5 * k},{0.3 * k},{0.2 * k},2\n"
                                                  for k in range(10)))
        folder = os.path.join(directory, "runs", f"trial_{trial}")
        os.makedirs(folder, exist_ok=True)
        final = [float(r[f"final_err_p{a}"]) for a in files.AXES]
        with open(os.path.join(folder, f"{method}_lm{r['landmarks']}.csv"), "w") as f:
            f.write("t,err_px,err_py,err_pz\n")
            for k in range(10):
                decay = 1 + 4 * math.exp(-k)
                f.write(",".join(str(v) for v in [0.5 * k] + [decay * e for e in final]) + "\n")


def command(directory, *args):
    """python3 -m oat.study DIR ARGS, with the PYTHONPATH this test runs under."""
    return [PYTHON, "-m", "oat.study", directory, *args]


def run_all(commands):
    """Runs the commands at the same time (the machine has two cores and each spends most of a
    second importing scipy); their CompletedProcess in order."""
    processes = [subprocess.Popen(c, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
                 for c in commands]
    results = []
    for c, p in zip(commands, processes):
        out, err = p.communicate()
        results.append(subprocess.CompletedProcess(c, p.returncode, out, err))
    return results


def run_here(*args):
    """oat.study's main(args) in this process (no second import of scipy), as a
    CompletedProcess: a fail() is exit status 1 with its message on stderr."""
    out, err = io.StringIO(), io.StringIO()
    code = 0
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        try:
            study_main(list(args))
        except SystemExit as e:
            code = 0 if e.code is None else 1 if isinstance(e.code, str) else e.code
            if isinstance(e.code, str):
                print(e.code, file=sys.stderr)
    return subprocess.CompletedProcess(args, code, out.getvalue(), err.getvalue())


def read(path):
    with open(path, encoding="utf-8") as f:
        return f.read()


def read_statistics(directory):
    with open(os.path.join(directory, "statistics.csv"), newline="") as f:
        rows = list(csv.DictReader(f))
    return {tuple(r[k] for k in results.CSV_COLUMNS[:6]): r for r in rows}, rows


def drop_column(path, column):
    with open(path, newline="") as f:
        rows = list(csv.DictReader(f))
    with open(path, "w", newline="") as f:
        writer = csv.DictWriter(f, [c for c in rows[0] if c != column], extrasaction="ignore",
                                lineterminator="\n")
        writer.writeheader()
        writer.writerows(rows)


class BatchEstimator(unittest.TestCase):
    """The estimator section: a fabricated study whose batch errors are the MSCKF's halved, so
    every paired ratio e_MSCKF / e_batch is 2 exactly, and one batch run did not converge."""

    def test_ratios_counts_and_markdown(self):
        tmp = tempfile.mkdtemp(prefix="oat_statistics_batch_")
        try:
            directory = os.path.join(tmp, "exp")
            fabricate(directory, 12)
            path = os.path.join(directory, "summary.csv")
            with open(path, newline="") as f:
                rows = list(csv.DictReader(f))
            for row in rows:
                row["batch_status"] = "ok"
                row["batch_final_err_p_norm"] = repr(float(row["final_err_p_norm"]) / 2)
            rows[0]["batch_status"] = "not_converged"  # trial 0, random, 4 landmarks
            with open(path, "w", newline="") as f:
                writer = csv.DictWriter(f, list(rows[0]), lineterminator="\n")
                writer.writeheader()
                writer.writerows(rows)
            result = run_here(directory, "--no-figures", "--resamples", "200")
            self.assertEqual(result.returncode, 0, result.stderr)
            stats, _ = read_statistics(directory)
            ratio = stats[("estimator", "40", "deterministic", "batch", "msckf_over_batch",
                           "median")]
            self.assertAlmostEqual(float(ratio["value"]), 2.0, places=12)
            self.assertEqual(ratio["n"], "12")
            self.assertLess(float(ratio["p_value"]), 0.001)  # 12 equal signs: 2 / 2^12
            left_out = stats[("estimator", "4", "random", "batch", "msckf_over_batch", "median")]
            self.assertEqual(left_out["n"], "11")
            # Under the batch, the known effect deterministic / random = 0.5 is seen again.
            versus = stats[("estimator", "400", "deterministic", "random", "batch_err_p_ratio",
                            "median")]
            self.assertLess(float(versus["value"]), 0.8)
            md = read(os.path.join(directory, "statistics.md"))
            self.assertIn("### MSCKF against the batch estimator", md)
            self.assertIn("| 40 | Deterministic | 12 |", md)
        finally:
            shutil.rmtree(tmp)


class TimeOffsetPrediction(unittest.TestCase):
    """The prediction section on t_d (issue 32): a fabricated study whose MSCKF calibrated t_d,
    with the predicted sigma a known multiple of the MSCKF's and one run without a prediction;
    and the same directory without the predicted column (an MSCKF calibrating t_d before the
    prediction had it): no t_d rows, the rest unchanged."""
    FACTOR = 1.5

    def write(self, directory, predicted):
        path = os.path.join(directory, "summary.csv")
        with open(path, newline="") as f:
            rows = list(csv.DictReader(f))
        for k, row in enumerate(rows):
            if row["status"] != "ok":
                continue
            sigma = 0.2 + 0.01 * (k % 7)             # [ms]
            row["final_sigma_t_d_ms"] = repr(sigma)
            row["final_err_t_d_ms"] = repr((-1) ** k * 0.1 * (1 + k % 5))
            if predicted:
                row["predicted_sigma_t_d_ms"] = repr(self.FACTOR * sigma)
        if predicted:
            rows[0]["predicted_sigma_t_d_ms"] = ""   # trial 0, random, 4 landmarks
        with open(path, "w", newline="") as f:
            writer = csv.DictWriter(f, list(rows[0]), lineterminator="\n")
            writer.writeheader()
            writer.writerows(rows)
        return [r for r in rows if r["status"] == "ok"]

    def test_ratio_medians_and_error(self):
        tmp = tempfile.mkdtemp(prefix="oat_statistics_t_d_")
        try:
            directory = os.path.join(tmp, "exp")
            fabricate(directory, 6)
            rows = self.write(directory, predicted=True)
            result = run_here(directory, "--no-figures", "--resamples", "100")
            self.assertEqual(result.returncode, 0, result.stderr)
            stats, _ = read_statistics(directory)

            def get(level, quantity, statistic):
                return stats[("prediction", str(level), "", "", quantity, statistic)]

            for level in LEVELS:
                used = [r for r in rows if r["landmarks"] == str(level) and
                        r["predicted_sigma_t_d_ms"]]
                ratio = get(level, "sigma_t_d_predicted_over_msckf", "median_range90")
                for column in ("value", "ci_low", "ci_high"):
                    self.assertAlmostEqual(float(ratio[column]), self.FACTOR, places=12)
                self.assertEqual(ratio["n"], str(len(used)))
                predicted = get(level, "predicted_sigma_t_d_ms", "median")
                msckf = get(level, "msckf_sigma_t_d_ms", "median")
                median = float(np.median([float(r["predicted_sigma_t_d_ms"]) for r in used]))
                self.assertAlmostEqual(float(predicted["value"]), median, delta=1e-4 * median)
                self.assertAlmostEqual(float(predicted["value"]) / float(msckf["value"]),
                                       self.FACTOR, delta=1e-4)
                errors = np.array([float(r["final_err_t_d_ms"]) for r in used])
                rms_error = math.sqrt(float(np.mean(errors ** 2)))
                # statistics.csv keeps 5 significant digits.
                self.assertAlmostEqual(float(get(level, "err_t_d_ms", "rms")["value"]),
                                       rms_error, delta=1e-4 * rms_error)
                rms_predicted = math.sqrt(float(np.mean(
                    [float(r["predicted_sigma_t_d_ms"]) ** 2 for r in used])))
                self.assertAlmostEqual(
                    float(get(level, "rms_err_over_rms_predicted_t_d", "ratio")["value"]),
                    rms_error / rms_predicted, delta=1e-4 * rms_error / rms_predicted)
                self.assertEqual(float(get(level, "runs_without_t_d_prediction", "count")
                                       ["value"]), 1.0 if level == 4 else 0.0)
            md = read(os.path.join(directory, "statistics.md"))
            self.assertIn("| predicted σ(t_d) / MSCKF σ | 1.5 [1.5, 1.5] |", md)
            self.assertIn("| median predicted / MSCKF σ(t_d) [ms] |", md)
            self.assertIn("median predicted/MSCKF σ(t_d) 1.5, target [0.67, 1.5]: met.", md)

            # Without the predicted column: the t_d prediction is skipped, p_IC's is as before.
            drop_column(os.path.join(directory, "summary.csv"), "predicted_sigma_t_d_ms")
            result = run_here(directory, "--no-figures", "--resamples", "100")
            self.assertEqual(result.returncode, 0, result.stderr)
            stats, rows_out = read_statistics(directory)
            self.assertFalse([r for r in rows_out if r["section"] == "prediction" and
                              "t_d" in r["quantity"]])
            self.assertTrue([r for r in rows_out if r["section"] == "time_offset"])
            self.assertAlmostEqual(
                float(stats[("prediction", "40", "", "", "sigma_p_predicted_over_msckf",
                             "median_range90")]["value"]), PREDICTED_OVER_MSCKF["p"], places=4)
            self.assertNotIn("σ(t_d) / MSCKF σ", read(os.path.join(directory, "statistics.md")))
        finally:
            shutil.rmtree(tmp)


class EndToEnd(unittest.TestCase):
    """Fabricated directories through the script as a subprocess. All runs are made up front,
    in two rounds of concurrent processes; the tests check their results."""
    TRIALS = 30
    FAILED = ((3, "stochastic_marginal", 40),)
    RESAMPLES = "400"

    @classmethod
    def setUpClass(cls):
        cls.tmp = tempfile.mkdtemp(prefix="oat_statistics_test_")
        path = cls.path
        cls.exp = path("exp")
        fabricate(cls.exp, cls.TRIALS, cls.FAILED)
        for copy in ("seed", "figures", "no_q", "no_methods"):
            shutil.copytree(cls.exp, path(copy))
        # Two trials as in CI; MMA failed everywhere at 4 landmarks (n = 0 there), deterministic
        # in one trial at 40 (one pair).
        fabricate(path("tiny"), 2, [(t, "mma", 4) for t in (0, 1)] + [(1, "deterministic", 40)])
        fabricate(path("legacy"), 4, legacy=True)
        add_samples(path("figures"))
        add_samples(path("tiny"))
        drop_column(os.path.join(path("no_q"), "summary.csv"), "final_err_q_deg")
        os.remove(os.path.join(path("no_methods"), "methods.csv"))
        r = ("--resamples", cls.RESAMPLES)
        cls.first, cls.other_seed, cls.with_figures, cls.tiny = run_all([
            command(cls.exp, "--no-figures", *r),
            command(path("seed"), "--no-figures", *r, "--seed", "1"),
            command(path("figures"), *r),
            command(path("tiny"), "--resamples", "200")])
        cls.csv1 = read(os.path.join(cls.exp, "statistics.csv"))
        cls.md1 = read(os.path.join(cls.exp, "statistics.md"))
        cls.report1 = read(os.path.join(cls.exp, "report.md"))
        cls.stats, cls.rows = read_statistics(cls.exp)
        # Round two: the same directory again in a new process (idempotence, byte-identical
        # files) and, in this one, a report with the markers in its middle.
        second = subprocess.Popen(command(cls.exp, "--no-figures", *r), stdout=subprocess.PIPE,
                                  stderr=subprocess.PIPE, text=True)
        shutil.copytree(cls.exp, path("markers"))
        with open(os.path.join(path("markers"), "report.md"), "w") as f:
            f.write(f"# R\n\n{BEGIN}\nstale\n{END}\n\n## Later\n")
        cls.markers = run_here(path("markers"), "--no-figures", *r)
        out, err = second.communicate()
        cls.second = subprocess.CompletedProcess(second.args, second.returncode, out, err)

    @classmethod
    def tearDownClass(cls):
        shutil.rmtree(cls.tmp)

    @classmethod
    def path(cls, name):
        return os.path.join(cls.tmp, name)

    def get(self, section, level, method, other, quantity, statistic):
        return self.stats[(section, str(level), method, other, quantity, statistic)]

    def test_files_and_messages(self):
        self.assertEqual(self.first.returncode, 0, self.first.stderr)
        wrote = [line for line in self.first.stdout.splitlines() if line.startswith("wrote ")]
        self.assertEqual(wrote, [f"wrote {os.path.join(self.exp, name)}"
                                 for name in ("statistics.csv", "statistics.md", "report.md")])
        self.assertEqual(len(self.first.stdout.splitlines()), 3)
        self.assertIn("stochastic_marginal: 1 failed run(s) skipped (trials 3)",
                      self.first.stderr)
        self.assertFalse([f for f in os.listdir(self.exp) if ".tmp" in f])

    def test_statistics_csv(self):
        self.assertEqual(self.csv1.splitlines()[0], ",".join(results.CSV_COLUMNS))
        m, levels = len(METHODS), len(LEVELS)
        count = {}
        for r in self.rows:
            count[r["section"]] = count.get(r["section"], 0) + 1
        matched = 2
        self.assertEqual(count["summary"], levels * (m * 7 + matched * 3))
        self.assertEqual(count["paired"], levels * m * (m - 1) // 2 * 2)
        self.assertEqual(count["target"], levels * m * 2)
        self.assertEqual(count["spearman"], levels * 12)
        self.assertEqual(self.get("summary", 40, "stochastic_marginal", "", "final_err_p_mm",
                                  "median")["n"], str(self.TRIALS - 1))
        self.assertEqual(self.get("summary", 400, "random", "", "final_err_p_mm",
                                  "median")["n"], str(self.TRIALS))

    def test_known_effects(self):
        for level in LEVELS:
            # Half random's error: detected, the ratio's interval around 0.5.
            row = self.get("paired", level, "deterministic_b1", "random", "final_err_p_ratio",
                           "median")
            self.assertLess(float(row["p_holm"]), 0.01)
            self.assertLess(float(row["ci_low"]), 0.5 * 1.25)
            self.assertGreater(float(row["ci_high"]), 0.5 / 1.25)
            self.assertLess(float(row["ci_high"]), 1.0)
            # Equal errors: not significant.
            row = self.get("paired", level, "deterministic", "random_match_deterministic",
                           "final_err_p_ratio", "median")
            self.assertGreater(float(row["p_holm"]), 0.05)
            # MMA five times worse than deterministic (A listed before B).
            row = self.get("paired", level, "mma", "deterministic", "final_err_p_ratio", "median")
            self.assertGreater(float(row["value"]), 5)
            # The cost ratios of the fabrication.
            cost = float(self.get("summary", level, "deterministic", "random", "cost_ratio",
                                  "median")["value"])
            self.assertAlmostEqual(cost, 3.5, delta=0.3)
            for statistic, bound in (("min", 0.9), ("max", 1.1)):
                target = self.get("summary", level, "random_x2", "2xrandom",
                                  "cost_to_target_ratio", statistic)
                self.assertAlmostEqual(float(target["value"]), 1, delta=0.1)
            # Random's error ~ scale * LogNormal(0, 0.3^2 + 0.4^2): the share below 10 mm.
            share = self.get("target", level, "random", "", "share_below_10mm", "proportion")
            truth = stats.norm.cdf(math.log(0.010 / LEVELS[level]) / 0.5)
            self.assertLessEqual(float(share["ci_low"]), truth + 0.1)
            self.assertGreaterEqual(float(share["ci_high"]), truth - 0.1)
        # The metric that tracks the error, and one that is noise.
        rho = self.get("spearman", 400, "", "", "metric_stochastic_marginal_log_det",
                       "spearman_rho")
        self.assertLess(float(rho["ci_high"]), -0.3)
        self.assertEqual(rho["n"], str(self.TRIALS * len(METHODS)))
        self.assertEqual(self.get("spearman", 40, "", "", "metric_e2log_subblock_trace",
                                  "spearman_rho")["n"], str(self.TRIALS * len(METHODS) - 1))
        noise = self.get("spearman", 400, "", "", "metric_e2log_subblock_trace", "spearman_rho")
        self.assertLess(abs(float(noise["value"])), 0.2)

    def test_holm_over_the_whole_family(self):
        tested = [r for r in self.rows if r["p_value"] and r["section"] == "paired"]
        self.assertEqual(len(tested), len(LEVELS) * len(METHODS) * (len(METHODS) - 1) // 2)
        self.assertEqual(len({(r["level"], frozenset((r["method"], r["other"])))
                              for r in tested}), len(tested))  # each unordered pair once
        p = np.array([float(r["p_value"]) for r in tested])
        holm = np.array([float(r["p_holm"]) for r in tested])
        self.assertTrue(np.all(holm >= p * (1 - 1e-5)))
        smallest = np.argmin(p)  # Holm's first step: the smallest p times the family size
        self.assertAlmostEqual(holm[smallest] / min(1, p[smallest] * len(p)), 1, places=4)
        for r in tested:  # the reference and the matched random trajectories are the baselines
            self.assertNotEqual(r["method"], "random")
            if r["method"].startswith("random_"):
                self.assertIn(r["other"], ("random", "random_match_deterministic", "random_x2"))

    def test_markdown(self):
        md = self.md1
        self.assertTrue(md.startswith("## Statistics\n"))
        for level in LEVELS:
            self.assertIn(f"### Summary, {level} landmarks", md)
            self.assertIn(f"**{level} landmarks.** At Random's own cost (budget factor 1) the "
                          "best planner is Deterministic, 1x random's cost", md)
        self.assertIn("significantly better than Random", md)
        self.assertIn("Deterministic vs Random at deterministic's cost", md)
        self.assertIn("not significant (within the spread)", md)
        self.assertIn("| stochastic_marginal_log_det |", md)
        self.assertIn("\\*\\*", md)
        self.assertNotIn("figures/pareto.png", md)  # --no-figures

    def test_report_insertion_and_idempotence(self):
        self.assertTrue(self.report1.startswith("# OAT experiment report\n\nTable I and the "
                                                "figures.\n\n" + BEGIN + "\n"))
        self.assertTrue(self.report1.endswith(self.md1 + END + "\n"))
        self.assertEqual(self.second.returncode, 0, self.second.stderr)
        # The second run on the same directory: byte-identical files, one section.
        self.assertEqual(read(os.path.join(self.exp, "statistics.csv")), self.csv1)
        self.assertEqual(read(os.path.join(self.exp, "statistics.md")), self.md1)
        report = read(os.path.join(self.exp, "report.md"))
        self.assertEqual(report, self.report1)
        self.assertEqual(report.count("## Statistics"), 1)
        # Markers in the middle of a report: what is between them is replaced, the rest kept.
        self.assertEqual(self.markers.returncode, 0, self.markers.stderr)
        self.assertEqual(read(os.path.join(self.path("markers"), "report.md")),
                         f"# R\n\n{BEGIN}\n{self.md1}{END}\n\n## Later\n")

    def test_another_seed_changes_the_bootstrap_intervals_only(self):
        self.assertEqual(self.other_seed.returncode, 0, self.other_seed.stderr)
        other, _ = read_statistics(self.path("seed"))
        self.assertEqual(set(other), set(self.stats))
        changed = 0
        for key, row in self.stats.items():
            for column in ("value", "n", "p_value", "p_holm"):
                self.assertEqual(row[column], other[key][column], (key, column))
            same = (row["ci_low"], row["ci_high"]) == (other[key]["ci_low"], other[key]["ci_high"])
            if key[0] == "target":
                self.assertTrue(same, key)  # Wilson: no resampling
            changed += not same
        self.assertGreater(changed, len(self.stats) // 2)

    def test_figures(self):
        result, exp = self.with_figures, self.path("figures")
        self.assertEqual(result.returncode, 0, result.stderr)
        for name in ("pareto", "metric_vs_error", "cost_distribution", "trajectories",
                     "extrinsic_error", "sensitivity", "final_errors"):
            for ext in ("png", "pdf"):
                path = os.path.join(exp, "figures", f"{name}.{ext}")
                self.assertGreater(os.path.getsize(path), 1000, path)
                self.assertIn(f"wrote {path}", result.stdout)
        self.assertEqual(len(result.stdout.splitlines()), 3 + 14)
        self.assertIn("![pareto](figures/pareto.png)", read(os.path.join(exp, "statistics.md")))
        # The figures do not change the numbers.
        self.assertEqual(read(os.path.join(exp, "statistics.csv")), self.csv1)

    def test_errors(self):
        summary = os.path.join(self.path("no_q"), "summary.csv")
        no_q = run_here(self.path("no_q"), "--no-figures")
        self.assertNotEqual(no_q.returncode, 0)
        self.assertIn(f"{summary}: missing column(s) final_err_q_deg", no_q.stderr)
        no_methods = run_here(self.path("no_methods"), "--no-figures")
        self.assertNotEqual(no_methods.returncode, 0)
        self.assertIn(f"{os.path.join(self.path('no_methods'), 'methods.csv')}: no such file",
                      no_methods.stderr)
        no_reference = run_here(self.exp, "--no-figures", "--reference", "nonesuch")
        self.assertNotEqual(no_reference.returncode, 0)
        self.assertIn("--reference nonesuch: not a method", no_reference.stderr)
        for result in (no_q, no_methods, no_reference):
            self.assertEqual(result.stdout, "")  # nothing written

    def test_tiny_study(self):
        self.assertEqual(self.tiny.returncode, 0, self.tiny.stderr)
        stats_, rows = read_statistics(self.path("tiny"))
        self.assertEqual(stats_[("summary", "4", "mma", "", "final_err_p_mm", "median")]["value"],
                         "nan")
        one = stats_[("paired", "40", "deterministic", "random", "final_err_p_ratio", "median")]
        self.assertEqual((one["n"], one["ci_low"]), ("1", "nan"))
        for r in rows:
            if r["p_holm"] and r["p_holm"] != "nan":
                self.assertGreater(float(r["p_holm"]), 0.05)  # nothing is significant at n = 2
        md = read(os.path.join(self.path("tiny"), "statistics.md"))
        self.assertIn(study_report.NOT_COMPUTABLE, md)
        # n = 2 < MIN_N: no interval, no test, and the report says so instead of a verdict.
        for r in rows:
            for column in ("ci_low", "ci_high", "p_value", "p_holm"):
                if r["section"] in ("summary", "paired", "target") and r[column]:
                    self.assertEqual(r[column], "nan", (r, column))
        self.assertIn("**2 trials: too few for intervals and tests.**", md)
        self.assertIn("(n = 2; n too small for an interval or a test)", md)
        self.assertIn("No pair could be tested (fewer than 5 trials each).", md)
        self.assertNotIn("not significant (within the spread)", md)
        self.assertNotIn("[n too small]", md)  # said once per table, not in every cell
        self.assertTrue(os.path.isfile(os.path.join(self.path("tiny"), "figures", "pareto.png")))

    def test_prediction(self):
        for level in LEVELS:
            for block in ("p", "q"):
                row = self.get("prediction", level, "", "", f"sigma_{block}_predicted_over_msckf",
                               "median_range90")
                for column in ("value", "ci_low", "ci_high"):
                    self.assertAlmostEqual(float(row[column]), PREDICTED_OVER_MSCKF[block],
                                           places=4)
            # The prediction tracks each run's expected error: a positive rank correlation
            # with the error reached, clearly above 0 over 30 trials x 8 methods.
            rho = self.get("prediction", level, "", "", "predicted_sigma_p", "spearman_rho")
            self.assertGreater(float(rho["value"]), 0.5)
            ceiling = self.get("prediction", level, "", "", "predicted_sigma_p",
                               "spearman_rho_ceiling")
            self.assertTrue(float(ceiling["ci_low"]) <= float(ceiling["value"]) <=
                            float(ceiling["ci_high"]) <= 1.0)
            self.assertGreater(float(ceiling["value"]), 0.0)
            self.assertLess(float(rho["p_value"]), 1e-6)
            # Per axis: the predicted median is the MSCKF's times the factor.
            pred = self.get("prediction", level, "", "x", "predicted_sigma_p_mm", "median")
            msckf = self.get("prediction", level, "", "x", "msckf_sigma_p_mm", "median")
            self.assertAlmostEqual(float(pred["value"]) / float(msckf["value"]),
                                   PREDICTED_OVER_MSCKF["p"], places=4)
            ratio = self.get("prediction", level, "", "", "rms_err_over_rms_predicted_p",
                             "median_range90")
            self.assertTrue(0.1 < float(ratio["value"]) < 10)
        md = self.md1
        self.assertIn("### Predicted accuracy: the landmark model against the estimator", md)
        self.assertIn("median predicted/MSCKF σ(p_IC) 1.25, target [0.67, 1.5]: met.", md)
        self.assertIn("From 40 to 4 landmarks the median predicted |σ(p_IC)| grows", md)

    def test_older_directory(self):
        legacy = run_here(self.path("legacy"), "--no-figures", "--resamples", "100")
        self.assertEqual(legacy.returncode, 0, legacy.stderr)
        self.assertIn("no metric_* columns", legacy.stderr)
        _, rows = read_statistics(self.path("legacy"))
        self.assertFalse([r for r in rows if r["section"] == "spearman"])
        self.assertTrue([r for r in rows if r["section"] == "paired"])
        md = read(os.path.join(self.path("legacy"), "statistics.md"))
        self.assertIn("summary.csv has no metric_* columns", md)
        self.assertIn("summary.csv has no predicted_sigma_* columns", md)
        self.assertFalse([r for r in rows if r["section"] == "prediction"])
        self.assertIn("No planner ran at budget factor 1", md)


if __name__ == "__main__":
    unittest.main()
