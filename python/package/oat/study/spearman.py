"""The metrics' predictive validity (section `spearman`): Spearman's rho between each
observability metric of a trajectory and the final |p_IC| error it reached, over every
trajectory of a level, with a paired bootstrap interval whose statistic is vectorized over
the resamples by counting ranks."""
import math
import warnings

import numpy as np
from scipy import stats

from .files import MM, trial_key
from .procedures import MIN_N, NAN, Estimate, bootstrap_interval
from .results import estimate_row, seed_key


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
    last or first). rho nan with fewer than three pairs or a constant input; its interval and
    p-value nan with fewer than MIN_N pairs."""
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
    if n < MIN_N:
        return Estimate(rho, n=n)
    low, high = bootstrap_interval((dense_codes(x), dense_codes(y)), rank_correlation, seed, key,
                                   n_resamples, paired=True)
    return Estimate(rho, low, high, n, p)



def level_runs(study, level):
    """The successful runs of `level` in trial order, then methods.csv's order."""
    order = [m.name for m in study.methods]
    return [study.runs[k] for k in sorted(study.runs, key=lambda k: (
        trial_key(k[0]), order.index(k[1]))) if k[2] == level]


def spearman_rows(study, seed, n_resamples):
    rows = []
    for level in study.levels:
        runs = level_runs(study, level)
        errors = [run.err_p * MM for run in runs]
        for column in study.metric_columns:
            key = seed_key("spearman", level, "", "", column, "spearman_rho")
            estimate = spearman([run.metrics[column] for run in runs], errors, seed, key,
                                n_resamples)
            rows.append(estimate_row("spearman", level, "", "", column, "spearman_rho", estimate,
                                     test=True))
    return rows
