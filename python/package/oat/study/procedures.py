"""The statistical building blocks (docs/experiment_statistics.md, "The statistics"): the
percentile bootstrap, the Wilcoxon signed-rank test, Holm's correction and the Wilson
interval, each scipy's or statsmodels'. Each returns an Estimate; nan marks what the data
cannot give. Below MIN_N observations no interval or test is computed: with two to four
trials a 95 % interval is the sample's range or wider and the smallest exact Wilcoxon p is
0.125, so the report says "n too small" instead.
"""
import math
import warnings
import zlib
from dataclasses import dataclass

import numpy as np
from scipy import stats
from statsmodels.stats.multitest import multipletests

from .files import MIN_N

NAN = float("nan")
CONFIDENCE = 0.95
BOOTSTRAP_METHOD = "percentile"
BATCH_ELEMENTS = 8192         # the size of a batch of bootstrap resamples, in numbers


@dataclass(frozen=True)
class Estimate:
    """A point estimate with its 95 % interval, the number of observations and, for a test, its
    p-value."""
    value: float
    low: float = NAN
    high: float = NAN
    n: int = 0
    p: float = NAN


def finite(values):
    """The finite entries of `values` as an array."""
    values = np.asarray(values, float)
    return values[np.isfinite(values)]


def quotient(a, b):
    """a / b; nan where b is zero or either is nan (a cost of nothing or of a failed plan)."""
    return a / b if b != 0 and math.isfinite(a) and math.isfinite(b) else NAN


def bootstrap_rng(seed, key):
    """The generator of one bootstrap: seeded from the run's seed and a stable name of the
    statistic, so that a result does not depend on the order in which statistics are computed."""
    return np.random.default_rng(np.random.SeedSequence([seed, zlib.crc32(key.encode())]))


def bootstrap_interval(samples, statistic, seed, key, n_resamples, paired=False):
    """The 95 % percentile bootstrap interval (scipy.stats.bootstrap) of statistic(*samples);
    `statistic` takes an `axis` keyword (vectorized). (nan, nan) with fewer than MIN_N
    observations."""
    n = len(samples[0])
    if n < MIN_N:
        return NAN, NAN
    # Resamples in batches of about BATCH_ELEMENTS numbers: small arrays reuse the heap, where
    # large ones are mapped and unmapped each time (twice as slow). The batch size depends on n
    # only, so the resamples drawn are the same on every run.
    batch = max(10, BATCH_ELEMENTS // n)
    with warnings.catch_warnings(), np.errstate(all="ignore"):
        warnings.simplefilter("ignore")  # degenerate resamples of small studies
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
    normal approximation. nan for fewer than MIN_N pairs; 1 if every difference is zero (no
    evidence of any difference)."""
    d = np.asarray(log_ratios, float)
    if len(d) < MIN_N:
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
    finite entries of `p_values`; nan entries (no test: too few pairs) stay nan and do not
    count in the family."""
    p = np.asarray(p_values, float)
    adjusted = np.full(p.shape, NAN)
    finite_p = np.isfinite(p)
    if finite_p.any():
        adjusted[finite_p] = multipletests(p[finite_p], method="holm")[1]
    return adjusted


def wilson(successes, n):
    """The share successes/n with its 95 % Wilson score interval (scipy.stats.binomtest); the
    interval nan below MIN_N runs."""
    if n == 0:
        return Estimate(NAN)
    if n < MIN_N:
        return Estimate(successes / n, n=n)
    interval = stats.binomtest(int(successes), int(n)).proportion_ci(
        confidence_level=CONFIDENCE, method="wilson")
    return Estimate(successes / n, float(interval.low), float(interval.high), n)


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
