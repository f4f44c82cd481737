"""Section `paired`: every unordered pair of methods once, per level, on the trials where
both ran: the median error ratio with its interval, the Wilcoxon p-value and Holm's over the
whole family; the cost ratio beside it, untested."""
import math

from .procedures import finite, holm, location, paired_comparison, quotient
from .results import estimate_row, seed_key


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
