"""Every statistic of statistics.csv, in its order, and the files they go to."""
import os

from .estimator import estimator_rows
from .files import warn, write_atomically
from .paired import paired_rows
from .prediction import prediction_rows
from .report import check_report, insert_section, statistics_markdown
from .results import Results, statistics_csv
from .spearman import spearman_rows
from .summary import summary_rows
from .targets import target_rows
from .time_offset import time_offset_rows


def analyse(study, seed, n_resamples):
    """The rows of statistics.csv: sections summary, paired, target, spearman, prediction,
    (with batch runs) estimator and (where t_d was calibrated) time_offset."""
    return (summary_rows(study, seed, n_resamples) + paired_rows(study, seed, n_resamples) +
            target_rows(study) + spearman_rows(study, seed, n_resamples) +
            prediction_rows(study, seed, n_resamples) +
            estimator_rows(study, seed, n_resamples) +
            time_offset_rows(study, seed, n_resamples))


def check(study):
    """report.md's text ("" if absent) once its markers are checked, and the warnings about
    what is missing; called before anything is written."""
    report_path = os.path.join(study.dir, "report.md")
    report = check_report(report_path)
    if not os.path.isfile(report_path):
        warn(f"{report_path}: no such file; written with the statistics section alone")
    if not study.metric_columns:
        warn(f"{os.path.join(study.dir, 'summary.csv')}: no metric_* columns; the metrics' "
             "predictive validity (section spearman) is skipped")
    return report


def write(study, report, seed, n_resamples, figures):
    """Computes the statistics and writes statistics.csv, statistics.md and report.md; returns
    the Results (for the figures)."""
    results = Results(analyse(study, seed, n_resamples))
    section = statistics_markdown(study, results, seed, n_resamples, figures=figures)
    write_atomically(os.path.join(study.dir, "statistics.csv"), statistics_csv(results.rows))
    write_atomically(os.path.join(study.dir, "statistics.md"), section)
    write_atomically(os.path.join(study.dir, "report.md"), insert_section(report, section))
    return results
