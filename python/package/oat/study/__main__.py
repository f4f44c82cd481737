"""python3 -m oat.study DIR [--seed S] [--resamples N] [--reference NAME] [--no-figures]
[--no-statistics] [--trial T] [--landmarks N]

The analysis of the directory `oat experiment` writes (docs/experiment_statistics.md), which
`oat experiment` runs itself: statistics.csv, statistics.md and the statistics section of
report.md, then the paper's figures (trajectories, extrinsic_error, sensitivity,
final_errors) and the statistics' (pareto, metric_vs_error, cost_distribution) in figures/,
PNG and PDF. Every bootstrap is seeded from (--seed, the statistic's name): equal inputs
give byte-identical statistics.csv and statistics.md.

Input, DIR/: methods.csv, summary.csv, report.md (optional: the section goes between the
lines <!-- oat-statistics:begin --> and <!-- oat-statistics:end -->, appended if absent), and
for the paper's figures trajectories/trial_T/<method>.csv and runs/trial_T/<method>_lm<N>.csv.
Runs whose status is failed are skipped with a warning; a missing file or column is an error
naming both, reported before anything is written. One line per written file on stdout.
"""
import argparse
import os
import sys

from .files import Study, fail


def positive_int(minimum):
    def parse(text):
        try:
            value = int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"'{text}' is not an integer")
        if value < minimum:
            raise argparse.ArgumentTypeError(f"{value} is less than {minimum}")
        return value
    return parse


def parser():
    p = argparse.ArgumentParser(prog="python3 -m oat.study", description=__doc__,
                                formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("dir", help="the experiment runner's output directory")
    p.add_argument("--seed", type=positive_int(0), default=0,
                   help="seed of the bootstraps (default 0)")
    p.add_argument("--resamples", type=positive_int(10), default=2000,
                   help="bootstrap resamples per interval (default 2000)")
    p.add_argument("--reference", default="random",
                   help="the method costs are relative to and compared with (default random)")
    p.add_argument("--no-figures", action="store_true", help="draw no figures")
    p.add_argument("--no-statistics", action="store_true",
                   help="compute no statistics (the paper's figures only)")
    p.add_argument("--trial", help="trial whose trajectories to draw (default: the smallest)")
    p.add_argument("--landmarks", type=int,
                   help="landmark level of the extrinsic_error figure (default: the highest)")
    return p


def main(argv=None):
    args = parser().parse_args(argv)
    if not os.path.isdir(args.dir):
        fail(f"{args.dir}: no such directory")
    statistics = not args.no_statistics
    study = Study(args.dir, args.reference if statistics else None)
    # Everything that can be refused is checked before anything is written.
    if statistics:
        try:
            from . import analysis
        except ImportError as e:  # scipy or statsmodels missing
            fail(f"the statistics need numpy, scipy and statsmodels ({e}); on Debian: apt-get "
                 "install python3-scipy python3-statsmodels, or pass --no-statistics")
        report = analysis.check(study)
    if not args.no_figures:
        try:
            from . import paper_figures
        except ImportError as e:
            fail(f"the figures need matplotlib ({e}); on Debian: apt-get install "
                 "python3-matplotlib, or pass --no-figures")
        trial, landmarks = paper_figures.choose(study, args.trial, args.landmarks)
        paper_figures.check_inputs(study, trial, landmarks)
    out_dir = os.path.join(args.dir, "figures")
    if statistics:
        results = analysis.write(study, report, args.seed, args.resamples,
                                 figures=not args.no_figures)
    if not args.no_figures:
        paper_figures.draw(study, trial, landmarks, out_dir)
        if statistics:
            from . import figures
            figures.draw(study, results, out_dir)
    sys.stdout.flush()


if __name__ == "__main__":
    main()
