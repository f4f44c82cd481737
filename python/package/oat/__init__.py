"""OAT, Observability-Aware Trajectories, from Python.

The C++ library's trajectories, observability metrics, planners, simulator, estimators and
studies, with numpy arrays in and out. Every function and class has a docstring with its
units; docs/python.md is the guide.

    import oat
    initial = oat.random_trajectory(seed=3)
    plan, summary = oat.optimize(initial, method="stochastic")
    dataset = oat.simulate(plan, seed=1)
    estimates = oat.estimate(dataset)
    print(oat.evaluate(estimates, dataset).summary["final_p_IC_error_norm"])

Library errors (an unknown option, a wrong type, an invalid value, an unreadable file) raise
oat.Error, a ValueError, naming the field.
"""

from ._oat import *  # noqa: F401,F403
from ._oat import Error, __version__  # noqa: F401

#: The tangent blocks of a 21-dimensional state, in the order of every information matrix,
#: covariance and selection: three entries each.
STATE_BLOCKS = ("p_WI", "q_WI", "v_W", "b_g", "b_a", "p_IC", "q_IC")


def block_slice(name):
    """The slice of tangent block `name` (one of STATE_BLOCKS) in a 21-vector or matrix."""
    try:
        i = STATE_BLOCKS.index(name)
    except ValueError:
        raise Error(f"block_slice: '{name}': expected one of {', '.join(STATE_BLOCKS)}") from None
    return slice(3 * i, 3 * i + 3)


def _analyse(directory, seed, statistics, figures):
    """The study's statistics and figures (`python3 -m oat.study`), as `oat experiment` writes
    them after a run: a missing numpy, scipy, statsmodels or matplotlib, or a failure, is a
    warning that names the command to run by hand, since every number is written already."""
    if not statistics and not figures:
        return
    import warnings
    argv = [str(directory), "--seed", str(seed)]
    if not figures:
        argv.append("--no-figures")
    if not statistics:
        argv.append("--no-statistics")
    try:
        from .study.__main__ import main
        main(argv)
    except (SystemExit, Exception) as e:  # noqa: BLE001 (the study's numbers are written)
        warnings.warn(f"the study's statistics and figures were not written ({e}); run "
                      f"python3 -m oat.study {' '.join(argv)}", RuntimeWarning, stacklevel=3)


_compiled_run_experiment = run_experiment  # noqa: F405
_compiled_merge_experiments = merge_experiments  # noqa: F405


def run_experiment(config, output, shard="1/1", jobs=None, progress=None, statistics=True,
                   figures=True, **sections):
    """Runs (or resumes) a study into the folder `output`, as `oat experiment CONFIG -o
    OUTPUT` does, and then, as it does too, writes its statistics (statistics.csv and the
    statistics of report.md) and figures (figures/*.png, *.pdf) with oat.study, unless
    statistics=False or figures=False.

    """
    summary = _compiled_run_experiment(config, output, shard=shard, jobs=jobs,
                                       progress=progress, **sections)
    _analyse(summary.directory, summary.seed, statistics, figures)
    return summary


def merge_experiments(sources, output, statistics=True, figures=True):
    """Merges shard folders of one study into `output`, as `oat experiment merge` does, and
    writes the merged study's statistics and figures unless told not to.

    """
    summary = _compiled_merge_experiments(sources, output)
    _analyse(summary.directory, summary.seed, statistics, figures)
    return summary


run_experiment.__doc__ += _compiled_run_experiment.__doc__
merge_experiments.__doc__ += _compiled_merge_experiments.__doc__
