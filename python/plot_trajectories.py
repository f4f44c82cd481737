#!/usr/bin/python3
"""Overlays several sampled trajectories (CSVs of `oat trajectory sample`) in 3-D, with the
start and the goal marked as in the paper's Fig. 3, and their speed over time.

    PYTHONPATH=build/release/python python/plot_trajectories.py \
        random.csv:random mma.csv:MMA det.csv:deterministic -o fig.png

The CSVs are read with the package's reader (oat.study.files).
"""
import argparse
import os

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

from oat.study.files import read_columns, save_atomically  # noqa: E402

COLOURS = {"random": "tab:red", "deterministic": "tab:blue", "stochastic": "tab:green",
           "mma": "black", "MMA": "black"}


def main():
    parser = argparse.ArgumentParser(description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("inputs", nargs="+", help="samples.csv:label")
    parser.add_argument("-o", "--output", required=True, help="figure (.png or .pdf)")
    args = parser.parse_args()
    fig = plt.figure(figsize=(12, 5.5))
    ax3 = fig.add_subplot(1, 2, 1, projection="3d")
    ax_v = fig.add_subplot(1, 2, 2)
    first = None
    for item in args.inputs:
        path, _, label = item.partition(":")
        label = label or os.path.basename(path)
        c = read_columns(path)
        colour = COLOURS.get(label)
        ax3.plot(c["px"], c["py"], c["pz"], label=label, color=colour)
        speed = [(vx * vx + vy * vy + vz * vz) ** 0.5 for vx, vy, vz in zip(c["vx"], c["vy"], c["vz"])]
        ax_v.plot(c["t"], speed, label=label, color=colour)
        first = first or c
    ax3.scatter(first["px"][0], first["py"][0], first["pz"][0], color="green", marker="s", s=70,
                label="start")
    ax3.scatter(first["px"][-1], first["py"][-1], first["pz"][-1], color="red", marker="s", s=70,
                label="goal")
    ax3.set_xlabel("x [m]")
    ax3.set_ylabel("y [m]")
    ax3.set_zlabel("z [m]")
    ax3.legend(loc="upper left", fontsize=8)
    ax_v.set_xlabel("t [s]")
    ax_v.set_ylabel("speed [m/s]")
    ax_v.grid(True, alpha=0.3)
    ax_v.legend(fontsize=8)
    fig.tight_layout()
    save_atomically(fig, args.output)


if __name__ == "__main__":
    main()
