"""Section `time_offset`: the camera-IMU time offset t_d, when the estimators calibrated it
(summary.csv's final_err_t_d_ms columns; docs/experiment.md, "The time offset"). Per level,
method and estimator (msckf, and batch where it ran): the median |t_d error| [ms], the median
of the estimator's own final sigma [ms], the share of runs below 1 ms [Wilson], and every
method against the reference as the paired ratio of |t_d errors| with its Wilcoxon p, Holm
over the family; as the paired section treats p_IC."""
import math

import numpy as np

from .procedures import holm, location, paired_comparison, wilson
from .results import estimate_row, seed_key

TARGET_MS = 1.0   # the share of runs whose final |t_d error| is below this
ESTIMATORS = ("msckf", "batch")


def t_d_error(run, estimator):
    """|t_d error| [ms] of `estimator`'s final estimate; nan where it did not calibrate t_d."""
    return abs(run.err_t_d if estimator == "msckf" else run.batch_err_t_d)


def t_d_sigma(run, estimator):
    return run.sigma_t_d if estimator == "msckf" else run.batch_sigma_t_d


def time_offset_rows(study, seed, n_resamples):
    rows = []
    if not study.has_time_offset:
        return rows
    ref = study.reference
    for estimator in ESTIMATORS:
        for level in study.levels:
            for m in study.methods:
                runs = [r for _, r in study.ok(m.name, level)
                        if math.isfinite(t_d_error(r, estimator))]
                if not runs:
                    continue
                errors = [t_d_error(r, estimator) for r in runs]
                sigmas = [s for s in (t_d_sigma(r, estimator) for r in runs) if math.isfinite(s)]
                for quantity, values in (("final_err_t_d_ms", errors),
                                         ("final_sigma_t_d_ms", sigmas)):
                    key = seed_key("time_offset", level, m.name, estimator, quantity, "median")
                    rows.append(estimate_row("time_offset", level, m.name, estimator, quantity,
                                             "median", location(values, "median", seed, key,
                                                                n_resamples)))
                below = int(np.sum(np.array(errors) < TARGET_MS))
                rows.append(estimate_row("time_offset", level, m.name, estimator,
                                         f"share_below_{TARGET_MS:g}ms", "proportion",
                                         wilson(below, len(errors))))
                if m.name == ref:
                    continue
                both = [t for t in study.trials
                        if (t, m.name, level) in study.runs and (t, ref, level) in study.runs]
                pairs = [(study.runs[(t, m.name, level)], study.runs[(t, ref, level)])
                         for t in both]
                pairs = [(a, b) for a, b in pairs if math.isfinite(t_d_error(a, estimator)) and
                         math.isfinite(t_d_error(b, estimator))]
                quantity = f"t_d_err_ratio_{estimator}"
                key = seed_key("time_offset", level, m.name, ref, quantity, "median")
                rows.append(estimate_row("time_offset", level, m.name, ref, quantity, "median",
                                         paired_comparison([t_d_error(a, estimator)
                                                            for a, _ in pairs],
                                                           [t_d_error(b, estimator)
                                                            for _, b in pairs],
                                                           seed, key, n_resamples), test=True))
    tested = [r for r in rows if r.quantity.startswith("t_d_err_ratio_")]
    for row, adjusted in zip(tested, holm([r.p_value for r in tested])):
        row.p_holm = float(adjusted)
    return rows
