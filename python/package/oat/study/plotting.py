"""What the figures share: matplotlib's file backend, the paper's colours, saving as PNG and
PDF, plain tick labels, and the strip plot that shows every trial."""
import math
import os

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from matplotlib.ticker import (FuncFormatter, LogLocator, MaxNLocator,  # noqa: E402
                               NullLocator, ScalarFormatter)

from .files import MIN_N, save_atomically  # noqa: E402

# The paper's colours (Figs. 3-5); the marginal variants in lighter shades of the same.
COLOURS = {"random": "tab:red", "mma": "black", "deterministic": "tab:blue",
           "stochastic": "tab:green", "deterministic_marginal": "#6fa8dc",
           "stochastic_marginal": "#7fcf7f"}


def save(fig, out_dir, name):
    for ext in ("png", "pdf"):
        save_atomically(fig, os.path.join(out_dir, f"{name}.{ext}"))
    plt.close(fig)


def plain_log_axis(axis, subs=None, low=None, high=None):
    """A log-scaled axis with plain tick labels (0.5, 1, 2, 5, 10, never 10^k) and no minor
    ticks (minor ticks of many panels take seconds to draw). Ticks at 1, 2, 5 x 10^k, or at
    the decades alone (`subs`=(1,)) when [low, high] spans more than three decades."""
    if subs is None:
        wide = low is not None and high is not None and low > 0 and high / low > 1e3
        subs = (1.0,) if wide else (1.0, 2.0, 5.0)
    axis.set_major_locator(LogLocator(base=10, subs=subs, numticks=30))
    axis.set_major_formatter(FuncFormatter(lambda value, _: f"{value:g}"))
    axis.set_minor_locator(NullLocator())


def plain_linear_axis(axis, bins=4):
    """A linear axis with at most `bins` + 1 ticks labelled in full: no offset (1e-5+1.8e1)
    and no scientific factor, so that a tick reads as the value it marks."""
    axis.set_major_locator(MaxNLocator(nbins=bins))
    formatter = ScalarFormatter(useOffset=False)
    formatter.set_scientific(False)
    axis.set_major_formatter(formatter)


def method_colour(m, colours=COLOURS):
    """The paper's colour of the method, else its family's: the (planner, marginal) colour for
    a planner (brown and pink for the landmark model's deterministic and stochastic planners),
    orange for a cost-matched random trajectory, grey for another random one."""
    if m.name in colours:
        return colours[m.name]
    if m.matched:
        return "tab:orange"
    if m.is_planner:
        if m.model == "landmarks":
            return "tab:pink" if m.planner == "stochastic" else "tab:brown"
        family = m.planner + ("_marginal" if m.marginal else "")
        return colours.get(family, "tab:purple")
    return "tab:gray"


def strip(ax, position, values, colour, width=0.3, vertical=True, size=12, label=None):
    """Every value as a dot, spread across `width` around `position` so that equal values stay
    visible, and, with at least MIN_N values, a bar at their median. `vertical`: the values
    run along y (positions along x)."""
    values = np.asarray(values, float)
    values = values[np.isfinite(values)]
    if not len(values):
        return
    spread = np.linspace(-width / 2, width / 2, len(values)) if len(values) > 1 else np.zeros(1)
    # Spread in the order of the values, so that neighbours in value are apart on the axis.
    offsets = np.empty(len(values))
    offsets[np.argsort(values, kind="stable")] = spread
    where = position + offsets
    xy = (where, values) if vertical else (values, where)
    ax.scatter(*xy, s=size, color=colour, alpha=0.8, zorder=3, linewidths=0, label=label)
    if len(values) >= MIN_N:
        median = float(np.median(values))
        span = [position - 0.6 * width, position + 0.6 * width]
        if vertical:
            ax.plot(span, [median, median], color="black", linewidth=1.6, zorder=4)
        else:
            ax.plot([median, median], span, color="black", linewidth=1.6, zorder=4)


def finite_positive(values):
    values = np.asarray(values, float)
    return values[np.isfinite(values) & (values > 0)]


def log_limits(values):
    """(low, high) of the positive finite values, or (None, None)."""
    v = finite_positive(values)
    return (float(v.min()), float(v.max())) if len(v) else (None, None)


def isfinite(x):
    return x is not None and math.isfinite(x)
