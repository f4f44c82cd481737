"""Section `summary`: per method and level, the mean and median of the final errors and the
SSE, the median cost relative to the reference on the same trial, and for a matched random
method its cost relative to its target."""
import numpy as np

from .files import MM, NAN
from .procedures import finite, location, quotient
from .results import Row, estimate_row, seed_key

# The summary quantities: name in statistics.csv, the Run attribute, the factor to its unit.
QUANTITIES = (("final_err_p_mm", "err_p", MM), ("final_err_q_deg", "err_q", 1.0),
              ("sse_p_IC_m2", "sse", 1.0))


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
