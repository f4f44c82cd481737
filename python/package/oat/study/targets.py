"""Section `target`: per method and level, the share of runs whose final |p_IC| error is
below each target, with its Wilson interval."""
import numpy as np

from .files import MM
from .procedures import wilson
from .results import estimate_row

TARGETS_MM = (5.0, 10.0)      # the shares of runs with a final |p_IC error| below these


def target_rows(study):
    rows = []
    for level in study.levels:
        for m in study.methods:
            errors = np.array([run.err_p * MM for _, run in study.ok(m.name, level)])
            for threshold in TARGETS_MM:
                estimate = wilson(int(np.sum(errors < threshold)), len(errors))
                rows.append(estimate_row("target", level, m.name, "",
                                         f"share_below_{threshold:g}mm", "proportion", estimate))
    return rows
