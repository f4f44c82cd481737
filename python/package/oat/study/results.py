"""The rows of statistics.csv: one per statistic, named by (section, level, method, other,
quantity, statistic), and the file's text."""
import csv
import io
import math
from dataclasses import dataclass

import numpy as np

CSV_COLUMNS = ("section", "level", "method", "other", "quantity", "statistic", "value",
               "ci_low", "ci_high", "n", "p_value", "p_holm")


@dataclass
class Row:
    section: str
    level: int
    method: str
    other: str
    quantity: str
    statistic: str
    value: float
    ci_low: float = None    # None: not applicable (an empty field); nan: not computable
    ci_high: float = None
    n: int = None
    p_value: float = None
    p_holm: float = None

    @property
    def key(self):
        return (self.section, self.level, self.method, self.other, self.quantity, self.statistic)


def seed_key(section, level, method, other, quantity, statistic):
    """The stable name of a statistic that seeds its bootstrap, e.g.
    "paired/400/deterministic/random/final_err_p_ratio/median"."""
    return "/".join((section, str(level), method, other, quantity, statistic))


def estimate_row(section, level, method, other, quantity, statistic, estimate, test=False):
    return Row(section, level, method, other, quantity, statistic, estimate.value, estimate.low,
               estimate.high, estimate.n, estimate.p if test else None)


class Results:
    """The rows of statistics.csv, looked up by their key."""

    def __init__(self, rows):
        self.rows = rows
        self.by_key = {r.key: r for r in rows}

    def get(self, section, level, method, other, quantity, statistic):
        return self.by_key.get((section, level, method, other, quantity, statistic))

    def pair(self, level, a, b):
        return self.get("paired", level, a, b, "final_err_p_ratio", "median")

    def pair_cost(self, level, a, b):
        return self.get("paired", level, a, b, "cost_ratio", "median")

    def family_size(self):
        return sum(1 for r in self.rows if r.section == "paired" and r.p_holm is not None and
                   math.isfinite(r.p_holm))


def csv_number(x):
    """A field of statistics.csv: empty if not applicable, nan if not computable, else six
    significant digits."""
    if x is None:
        return ""
    if isinstance(x, (int, np.integer)) and not isinstance(x, bool):
        return str(int(x))
    return "nan" if not math.isfinite(x) else "%.6g" % x


def statistics_csv(rows):
    out = io.StringIO()
    writer = csv.writer(out, lineterminator="\n")
    writer.writerow(CSV_COLUMNS)
    for r in rows:
        writer.writerow([r.section, r.level, r.method, r.other, r.quantity, r.statistic,
                         csv_number(r.value), csv_number(r.ci_low), csv_number(r.ci_high),
                         csv_number(r.n), csv_number(r.p_value), csv_number(r.p_holm)])
    return out.getvalue()
