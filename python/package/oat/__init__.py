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
