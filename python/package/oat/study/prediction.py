"""Section `prediction`: the landmark model's predicted sigma against the MSCKF's own final
sigma and against the error reached, per level, over every run (docs/observability.md,
"Predicted accuracy"): of p_IC and q_IC, and of the time offset t_d where summary.csv has both
its predicted and its MSCKF sigma (an estimator that calibrated t_d; issue 32)."""
import math

import numpy as np
from scipy import stats

from .files import AXES, MM, SIGMA, SIGMA_COLUMNS
from .procedures import MIN_N, Estimate, bootstrap_rng, median_range, quotient, rms
from .results import estimate_row, seed_key
from .spearman import level_runs, spearman

# The landmark model's validation targets (docs/observability.md, "Predicted accuracy").
PREDICTION_RATIO_TARGET = (0.67, 1.5)   # median predicted / MSCKF sigma, every level
PREDICTION_RHO_TARGET = 0.6             # Spearman's rho of predicted sigma and |error|, 400


def predicted(run, block, axis):
    return run.sigmas[SIGMA[("predicted", block, axis)]]


def msckf(run, block, axis):
    return run.sigmas[SIGMA[("final", block, axis)]]


def positive(value):
    return math.isfinite(value) and value > 0


def time_offset_rows(level, runs):
    """t_d's rows at `level` [ms]: the median predicted / MSCKF sigma over the runs that have
    both (the rest counted), their medians, the RMS t_d error reached and its ratio to the
    RMS predicted sigma."""
    usable = [r for r in runs if positive(r.predicted_sigma_t_d) and positive(r.sigma_t_d)
              and math.isfinite(r.err_t_d)]
    rows = [estimate_row("prediction", level, "", "", "runs_without_t_d_prediction", "count",
                         Estimate(float(len(runs) - len(usable)), n=len(runs)))]
    if not usable:
        return rows
    n = len(usable)
    predicted_t_d = [r.predicted_sigma_t_d for r in usable]
    msckf_t_d = [r.sigma_t_d for r in usable]
    errors = [r.err_t_d for r in usable]
    for quantity, statistic, estimate in (
            ("sigma_t_d_predicted_over_msckf", "median_range90",
             median_range([quotient(p, m) for p, m in zip(predicted_t_d, msckf_t_d)])),
            ("predicted_sigma_t_d_ms", "median", Estimate(float(np.median(predicted_t_d)), n=n)),
            ("msckf_sigma_t_d_ms", "median", Estimate(float(np.median(msckf_t_d)), n=n)),
            ("err_t_d_ms", "rms", Estimate(rms(errors), n=n)),
            ("rms_err_over_rms_predicted_t_d", "ratio",
             Estimate(quotient(rms(errors), rms(predicted_t_d)), n=n))):
        rows.append(estimate_row("prediction", level, "", "", quantity, statistic, estimate))
    return rows


def prediction_rows(study, seed, n_resamples):
    rows = []
    if not study.has_sigmas:
        return rows
    for level in study.levels:
        runs = level_runs(study, level)
        if study.has_time_offset_prediction:
            rows += time_offset_rows(level, runs)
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
            ratios = [quotient(predicted(r, block, a), msckf(r, block, a))
                      for r in runs for a in AXES]
            add("", "", f"sigma_{block}_predicted_over_msckf", "median_range90",
                median_range(ratios))
            for a in AXES:
                add("", a, f"sigma_{block}_predicted_over_msckf", "median_range90",
                    median_range([quotient(predicted(r, block, a), msckf(r, block, a))
                                  for r in runs]))
        # Per axis: the median predicted and MSCKF sigma and the RMS error reached [mm].
        for a, axis in enumerate(AXES):
            add("", axis, "predicted_sigma_p_mm", "median",
                Estimate(MM * float(np.median([predicted(r, "p", axis) for r in runs])),
                         n=len(runs)))
            add("", axis, "msckf_sigma_p_mm", "median",
                Estimate(MM * float(np.median([msckf(r, "p", axis) for r in runs])),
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
                                 rms([predicted(r, "p", axis) for r in own]))
                ratios.append(ratio)
                add(m.name, axis, "rms_err_over_rms_predicted_p", "ratio",
                    Estimate(ratio, n=len(own)))
        add("", "", "rms_err_over_rms_predicted_p", "median_range90", median_range(ratios))
        # Does the predicted sigma rank the trajectories by the error they reach?
        norm = [math.sqrt(sum(predicted(r, "p", a) ** 2 for a in AXES)) for r in runs]
        errors = [r.err_p for r in runs]
        key = seed_key("prediction", level, "", "", "predicted_sigma_p", "spearman_rho")
        add("", "", "predicted_sigma_p", "spearman_rho",
            spearman(norm, errors, seed, key, n_resamples), test=True)
        # The most any σ can reach: ρ when every error is drawn from N(0, diag σ²) of the
        # prediction itself (a perfect predictor), median and 95 % range of 200 draws. Its own
        # fixed stream (seed 0): a Monte Carlo of the data, not a bootstrap, so --seed leaves
        # it unchanged.
        sigma = np.array([[predicted(r, "p", a) for a in AXES] for r in runs])
        if len(runs) >= MIN_N:
            rng = bootstrap_rng(0, seed_key("prediction", level, "", "", "predicted_sigma_p",
                                            "spearman_rho_ceiling"))
            draws = [stats.spearmanr(np.linalg.norm(sigma, axis=1),
                                     np.linalg.norm(rng.standard_normal(sigma.shape) * sigma,
                                                    axis=1))[0] for _ in range(200)]
            add("", "", "predicted_sigma_p", "spearman_rho_ceiling",
                Estimate(float(np.median(draws)), float(np.percentile(draws, 2.5)),
                         float(np.percentile(draws, 97.5)), len(runs)))
        final = [math.sqrt(sum(msckf(r, "p", a) ** 2 for a in AXES)) for r in runs]
        key = seed_key("prediction", level, "", "", "msckf_sigma_p", "spearman_rho")
        add("", "", "msckf_sigma_p", "spearman_rho",
            spearman(final, errors, seed, key, n_resamples), test=True)
        add("", "", "predicted_sigma_p_norm_mm", "median",
            Estimate(MM * float(np.median(norm)), n=len(runs)))
        add("", "", "err_p_mm", "median", Estimate(MM * float(np.median(errors)), n=len(runs)))
    return rows
