"""Shared helpers of the plotting scripts: reading OAT's sample CSVs and saving figures
atomically (a reader never sees a half-written file)."""
import csv
import os
import sys


def read_columns(path):
    """The columns of a CSV written by `oat trajectory sample`, as lists of floats."""
    with open(path, newline="") as f:
        rows = list(csv.DictReader(f))
    if not rows:
        sys.exit(f"{os.path.basename(sys.argv[0])}: {path}: no samples")
    return {key: [float(r[key]) for r in rows] for key in rows[0]}


def save_atomically(fig, path, dpi=110):
    """Saves `fig` next to `path` and renames it over `path`."""
    root, ext = os.path.splitext(path)
    tmp = f"{root}.tmp{os.getpid()}{ext}"
    fig.savefig(tmp, dpi=dpi)
    os.replace(tmp, path)
    print(f"wrote {path}")
