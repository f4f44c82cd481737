"""The analysis of a study directory that `oat experiment` writes (docs/experiment_statistics.md):

    python3 -m oat.study DIR [--seed S] [--no-figures] [--no-statistics] [--reference random]
                             [--resamples 2000] [--trial T] [--landmarks N]

Modules, each importable alone (this file imports none of them, so reading a CSV needs
neither scipy nor matplotlib):

  files          the one reader of a study's files (methods.csv, summary.csv, run and
                 trajectory CSVs), column names from oat.summary_columns() & co., atomic writes
  procedures     bootstrap, Wilcoxon, Holm, Wilson (scipy, statsmodels); MIN_N
  results        the rows of statistics.csv
  summary, paired, targets, spearman, prediction, estimator, time_offset
                 the sections of statistics.csv
  analysis       all sections in order, and the files they go to
  report         the Markdown section of statistics.md and report.md
  plotting       what the figures share (colours, ticks, strip plots)
  figures        pareto, metric_vs_error, cost_distribution
  paper_figures  the paper's trajectories, extrinsic_error, sensitivity, final_errors
"""
