"""The Markdown of the statistics: the section "## Statistics" of statistics.md and report.md
(tables and the cost-accuracy text generated from the numbers), and its insertion between
report.md's marker lines. Lengths in mm, angles in degrees; the SSE in m², Table I's unit."""
import math
import os

import numpy as np

from .files import AXES, METRIC_COLUMNS, fail
from .paired import equal_cost_pairs
from .prediction import PREDICTION_RATIO_TARGET, PREDICTION_RHO_TARGET
from .procedures import MIN_N, finite, quotient
from .targets import TARGETS_MM
from .time_offset import ESTIMATORS, TARGET_MS

BEGIN_MARKER = "<!-- oat-statistics:begin -->"
END_MARKER = "<!-- oat-statistics:end -->"
MATCH_TOLERANCE = 0.10        # a matched random trajectory's cost is within +-10 % of its target
SIGNIFICANT = (0.01, 0.05)    # the Holm p thresholds of the marks ** and *
NOT_COMPUTABLE = "n too small"


def sig(x, digits=3):
    """x to `digits` significant digits, without an exponent between 1e-4 and 1e6."""
    if not math.isfinite(x):
        return "nan"
    text = f"{x:.{digits}g}"
    if "e" in text and 1e-4 <= abs(x) < 1e6:
        decimals = max(0, digits - 1 - math.floor(math.log10(abs(x))))
        text = f"{x:.{decimals}f}"
    return text


def with_interval(row, digits=3, bare=False):
    """"value [low, high]"; "n too small" for what cannot be computed; the value alone if
    `bare` (a table whose lead says that no row has an interval)."""
    if row is None or row.value is None or not math.isfinite(row.value):
        return NOT_COMPUTABLE
    if row.ci_low is None or not (math.isfinite(row.ci_low) and math.isfinite(row.ci_high)):
        return sig(row.value, digits) if bare else f"{sig(row.value, digits)} [{NOT_COMPUTABLE}]"
    return f"{sig(row.value, digits)} [{sig(row.ci_low, digits)}, {sig(row.ci_high, digits)}]"


def share_text(row, bare=False):
    if row is None or not math.isfinite(row.value):
        return NOT_COMPUTABLE
    if row.ci_low is None or not (math.isfinite(row.ci_low) and math.isfinite(row.ci_high)):
        return f"{100 * row.value:.0f} %" + ("" if bare else f" [{NOT_COMPUTABLE}]")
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


def verdict(row, baseline):
    """The judgement of a comparison row (A vs B) in words."""
    if row is None or not math.isfinite(row.value):
        return NOT_COMPUTABLE
    if row.p_holm is None or not math.isfinite(row.p_holm):
        return f"{NOT_COMPUTABLE} for a test (n < {MIN_N})"
    if row.p_holm >= SIGNIFICANT[1]:
        return "not significant (within the spread)"
    better = row.value < 1
    return (f"significantly {'better' if better else 'worse'} than {baseline} "
            f"({100 * abs(1 - row.value):.0f} % {'lower' if better else 'higher'} error, median "
            "over trials)")


def tested(row):
    return row is not None and row.p_holm is not None and math.isfinite(row.p_holm)


def ratio_clause(row, baseline):
    """A comparison row's median ratio with its interval, n, Holm p and verdict; with fewer
    than MIN_N pairs, the median and n and that there is no test."""
    if row is not None and math.isfinite(row.value) and not tested(row):
        return f"{sig(row.value)} (n = {row.n}; {NOT_COMPUTABLE} for an interval or a test)"
    n = row.n if row is not None else 0
    return (f"{with_interval(row)} (n = {n}), Holm p {p_clause(row.p_holm if row else None)} — "
            f"{verdict(row, baseline)}")


def comparison_text(study, results, level, a, b):
    row = results.pair(level, a, b)
    return (f"{study.label(a)} vs {study.label(b)}: median e_A/e_B "
            f"{ratio_clause(row, study.label(b))}")


def method_paragraph(study, results, seed, n_resamples):
    failed = len(study.failed)
    return (
        f"{len(study.trials)} trials, {len(study.methods)} methods, landmark levels "
        f"{', '.join(map(str, study.levels))}; {failed} failed run{'s' * (failed != 1)} "
        f"skipped. Seed {seed}, {n_resamples} bootstrap resamples; every number is also in "
        "statistics.csv (python3 -m oat.study, docs/experiment_statistics.md). Lengths are in "
        "mm, angles in degrees, the SSE (a sum of squared errors over the flight) in m², the "
        "unit of Table I.\n\n"
        "**Method.** Intervals are 95 % percentile bootstrap intervals over trials "
        "(scipy.stats.bootstrap, method='percentile'), each seeded from the seed and the "
        "statistic's name. A paired comparison of methods A and B uses the trials on which both "
        "ran: the median over trials of the ratio e_A/e_B of the final |p_IC| errors with its "
        "bootstrap interval, and a two-sided Wilcoxon signed-rank test of log(e_A/e_B) "
        "(scipy.stats.wilcoxon). The p-values are corrected by Holm's method "
        "(statsmodels multipletests) over the family of all comparisons that could be tested "
        f"({results.family_size() or 'none here'}): every pair of methods once, at every "
        "level. "
        f"The shares of runs below {TARGETS_MM[0]:g} and {TARGETS_MM[1]:g} mm have Wilson "
        "intervals (scipy.stats.binomtest). Spearman's ρ (scipy.stats.spearmanr) relates each "
        "observability metric of a trajectory to the final |p_IC| error it reached, over all "
        "trajectories of a level; its interval is a paired bootstrap. Cost ratios divide a "
        f"trajectory's acceleration cost by that of {study.label(study.reference)} in the same "
        f"trial. \"{NOT_COMPUTABLE}\": fewer than {MIN_N} observations (trials, pairs or runs) "
        "in the cell, too few for an interval or a test; the value is still given.")


def small_study_note(study):
    """A sentence for a study whose cells all hold fewer than MIN_N trials, or nothing."""
    if len(study.trials) >= MIN_N:
        return []
    n = len(study.trials)
    return [f"**{n} trial{'s' * (n != 1)}: too few for intervals and tests.** With fewer than "
            f"{MIN_N} trials per cell no confidence interval, Wilcoxon test or Holm p is "
            f"computed (\"{NOT_COMPUTABLE}\"); the medians and means below are of {n} "
            f"value{'s' * (n != 1)} each, and the figures show every trial. "
            f"`configs/paper.yaml` (6 trials) or `configs/study.yaml` (100) give a study "
            "whose differences can be tested.", ""]


def too_few_trials(study):
    """Every cell holds fewer than MIN_N trials: the tables drop the intervals and tests and
    say so once."""
    return len(study.trials) < MIN_N


def summary_table(study, results, level):
    ref = study.reference
    bare = too_few_trials(study)
    lead = ([f"Median and mean over {len(study.trials)} trials; no 95 % intervals "
             f"({NOT_COMPUTABLE}: n < {MIN_N}).", ""] if bare else
            ["Median and mean over trials [95 % bootstrap CI]; shares of runs below the "
             "targets [95 % Wilson CI].", ""])
    lines = [f"### Summary, {level} landmarks", ""] + lead + [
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
        cells = [cell(m.label), str(p_median.n), with_interval(p_median, bare=bare),
                 with_interval(get("final_err_p_mm", "mean"), bare=bare),
                 with_interval(get("final_err_q_deg", "median"), bare=bare),
                 with_interval(get("sse_p_IC_m2", "median"), bare=bare),
                 with_interval(get("cost_ratio", "median", ref), bare=bare)]
        cells += [share_text(results.get("target", level, m.name, "",
                                         f"share_below_{t:g}mm", "proportion"), bare=bare)
                  for t in TARGETS_MM]
        lines.append("| " + " | ".join(cells) + " |")
    return lines


def comparison_table(study, results):
    ref = study.reference
    pairs = [(m.name, ref) for m in study.methods if m.name != ref] + equal_cost_pairs(study)
    bare = too_few_trials(study)
    lines = ["### Comparisons with random and with the random trajectory of equal cost", "",
             "e_A/e_B: the median over trials of the ratio of the final |p_IC| errors (below 1: "
             "A calibrates better), J_A/J_B the same for the acceleration cost"]
    if bare:
        lines[-1] += (f". No interval and no test ({NOT_COMPUTABLE}: fewer than {MIN_N} "
                      "pairs in every comparison).")
        lines += ["", "| landmarks | A | B | n | e_A/e_B | J_A/J_B |", "|---|---|---|---|---|---|"]
    else:
        lines[-1] += ("; p: two-sided Wilcoxon signed-rank test of log(e_A/e_B); p_Holm: "
                      f"corrected over all {results.family_size()} tested comparisons of "
                      f"statistics.csv. \\*\\*: p_Holm < {SIGNIFICANT[0]:g}, \\*: p_Holm < "
                      f"{SIGNIFICANT[1]:g}.")
        lines += ["", "| landmarks | A | B | n | e_A/e_B [95 % CI] | J_A/J_B | p | p_Holm | |",
                  "|---|---|---|---|---|---|---|---|---|"]
    for level in study.levels:
        for a, b in pairs:
            row = results.pair(level, a, b)
            if row is None or row.n == 0:
                continue  # A or B does not fly at this level
            cost = results.pair_cost(level, a, b)
            cells = [str(level), cell(study.label(a)), cell(study.label(b)), str(row.n),
                     with_interval(row, bare=bare),
                     sig(cost.value) if cost and math.isfinite(cost.value) else NOT_COMPUTABLE]
            if not bare:
                cells += [p_text(row.p_value), p_text(row.p_holm), mark(row.p_holm)]
            lines.append("| " + " | ".join(cells) + " |")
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
             "e_A/e_ref, batch | p_Holm |", "|---|---|---|---|---|---|---|---|"]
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


def time_offset_table(study, results):
    """The time offset's section, or nothing when no estimator calibrated t_d."""
    if not any(r.section == "time_offset" for r in results.rows):
        return []
    ref = study.reference
    bare = too_few_trials(study)
    lines = ["### The camera–IMU time offset", "",
             "Where the estimators calibrated t_d (docs/estimation.md, \"Time offset\"): the "
             "median over trials of the final |t_d error| and of the estimator's own σ [ms], the "
             f"share of runs below {TARGET_MS:g} ms [95 % Wilson CI], and e_A/e_ref, the median "
             f"paired ratio of the |t_d errors| against {cell(study.label(ref))} (below 1: the "
             "method calibrates t_d better); p_Holm: two-sided Wilcoxon signed-rank test of the "
             "log ratio, corrected over the section's comparisons. [95 % bootstrap CI].", "",
             "| estimator | landmarks | method | n | \\|t_d error\\| [ms] | σ(t_d) [ms] | "
             f"< {TARGET_MS:g} ms | e_A/e_ref | p_Holm |", "|---|---|---|---|---|---|---|---|---|"]
    for estimator in ESTIMATORS:
        for level in study.levels:
            for m in study.methods:
                def get(quantity, statistic, other=estimator):
                    return results.get("time_offset", level, m.name, other, quantity, statistic)
                error = get("final_err_t_d_ms", "median")
                if error is None or error.n == 0:
                    continue
                versus = get(f"t_d_err_ratio_{estimator}", "median", ref)
                lines.append("| " + " | ".join([
                    estimator, str(level), cell(study.label(m.name)), str(error.n),
                    with_interval(error, bare=bare),
                    with_interval(get("final_sigma_t_d_ms", "median"), bare=bare),
                    share_text(get(f"share_below_{TARGET_MS:g}ms", "proportion"), bare=bare),
                    with_interval(versus, bare=bare) if versus else "–",
                    f"{p_text(versus.p_holm)} {mark(versus.p_holm)}".rstrip()
                    if versus and not bare else "–"]) + " |")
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
              "p_IC and q_IC per axis (and of t_d where the MSCKF calibrated it) from the "
              "trajectory alone, at the run's landmark count; "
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
    if any(get(lv, "sigma_t_d_predicted_over_msckf", "median_range90") for lv in levels):
        # Where the MSCKF calibrated t_d and the prediction has it (issue 32).
        def pair_cell(level, *quantities):
            values = [get(level, q, s) for q, s in quantities]
            return " / ".join(sig(v.value, 3) if v and math.isfinite(v.value) else "–"
                              for v in values)

        rows += [
            ("predicted σ(t_d) / MSCKF σ", lambda lv: median_cell(
                get(lv, "sigma_t_d_predicted_over_msckf", "median_range90"))),
            ("median predicted / MSCKF σ(t_d) [ms]", lambda lv: pair_cell(
                lv, ("predicted_sigma_t_d_ms", "median"), ("msckf_sigma_t_d_ms", "median"))),
            ("RMS t_d error [ms] / its ratio to the RMS predicted σ(t_d)", lambda lv: pair_cell(
                lv, ("err_t_d_ms", "rms"), ("rms_err_over_rms_predicted_t_d", "ratio"))),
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
        t_d = get(lv, "sigma_t_d_predicted_over_msckf", "median_range90")
        if t_d is not None and math.isfinite(t_d.value):
            met = lo <= t_d.value <= hi
            lines.append(f"- {lv} landmarks: median predicted/MSCKF σ(t_d) {sig(t_d.value, 3)}, "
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
                        f"{study.label(best)}: median e/e_{ref} "
                        f"{ratio_clause(row, study.label(ref))}.")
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
                text.append(f"{len(wins)} of {len(matched_here)} planner–random pairs of equal "
                            f"cost favour the planner significantly (Holm p < "
                            f"{SIGNIFICANT[1]:g}); the largest margin: {study.label(p)}, "
                            f"{100 * (1 - row.value):.0f} % lower error (median over trials).")
            elif not any(tested(results.pair(level, p, r)) for p, r in matched_here):
                text.append(f"No pair could be tested (fewer than {MIN_N} trials each).")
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
    lines = ["## Statistics", ""] + small_study_note(study)
    lines += [method_paragraph(study, results, seed, n_resamples), ""]
    for level in study.levels:
        lines += summary_table(study, results, level) + [""]
    lines += comparison_table(study, results) + [""]
    lines += spearman_table(study, results) + [""]
    lines += prediction_table(study, results) + [""]
    estimators = estimator_table(study, results)
    if estimators:
        lines += estimators + [""]
    time_offset = time_offset_table(study, results)
    if time_offset:
        lines += time_offset + [""]
    lines += cost_accuracy_paragraphs(study, results) + [""]
    match = matching_lines(study, results)
    if match:
        lines += match + [""]
    if figures:
        lines += [f"Cost against accuracy (median over trials, with its 95 % CI where n ≥ "
                  f"{MIN_N}), each planner's budget sweep and the cost-matched random "
                  "trajectories as curves:", "",
                  "![pareto](figures/pareto.png)", "",
                  "Each metric of a trajectory against the final error it reached (one dot per "
                  "run):", "",
                  "![metric vs error](figures/metric_vs_error.png)", "",
                  "Acceleration cost relative to the reference, and of the matched random "
                  f"trajectories relative to their target (one dot per trial; a bar at the "
                  f"median where n ≥ {MIN_N}):", "",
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

