"""Section `estimator`: the batch estimator against the MSCKF on the same flights
(docs/experiment.md, "Two estimators"), when summary.csv has batch runs."""
import math

from .files import MM
from .procedures import holm, location, paired_comparison
from .results import estimate_row, seed_key


def estimator_rows(study, seed, n_resamples):
    """Per level and method the paired ratio e_MSCKF / e_batch (other = "batch"), and, under
    the batch estimator, every method against the reference (other = the reference), each
    with its Wilcoxon p; Holm over each family."""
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
