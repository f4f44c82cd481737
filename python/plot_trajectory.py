#!/usr/bin/python3
"""Plots a sampled trajectory (the CSV of `oat trajectory sample`): the 3-D path with start
and end marked, and velocity, angular velocity and thrust over time. Reads it with the
package's reader (oat.study.files):

    PYTHONPATH=build/release/python python/plot_trajectory.py samples.csv -o fig.png
"""
import argparse

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

from oat.study.files import read_columns, save_atomically  # noqa: E402


def main():
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("samples", help="CSV written by `oat trajectory sample`")
    parser.add_argument("-o", "--output", required=True, help="figure (.png or .pdf)")
    args = parser.parse_args()
    c = read_columns(args.samples)

    fig = plt.figure(figsize=(11, 7))
    ax = fig.add_subplot(2, 2, (1, 3), projection="3d")
    ax.plot(c["px"], c["py"], c["pz"], color="tab:blue")
    ax.scatter(c["px"][0], c["py"][0], c["pz"][0], color="green", marker="s", s=60, label="start")
    ax.scatter(c["px"][-1], c["py"][-1], c["pz"][-1], color="red", marker="s", s=60, label="end")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.set_zlabel("z [m]")
    ax.legend()
    ax.set_title("flat-output trajectory")

    t = c["t"]
    ax = fig.add_subplot(2, 2, 2)
    for key, label in (("vx", "$v_x$"), ("vy", "$v_y$"), ("vz", "$v_z$")):
        ax.plot(t, c[key], label=label)
    ax.set_ylabel("velocity [m/s]")
    ax.legend(loc="upper right")
    ax.grid(True, alpha=0.3)

    ax = fig.add_subplot(2, 2, 4)
    for key, label in (("wx", r"$\omega_x$"), ("wy", r"$\omega_y$"), ("wz", r"$\omega_z$")):
        ax.plot(t, c[key], label=label)
    ax.set_ylabel("body rate [rad/s]")
    ax.set_xlabel("t [s]")
    ax2 = ax.twinx()
    ax2.plot(t, c["thrust"], color="black", linestyle="--", label="thrust/mass")
    ax2.set_ylabel("thrust / mass [m/s²]")
    ax.legend(loc="upper left")
    ax.grid(True, alpha=0.3)
    fig.tight_layout()
    save_atomically(fig, args.output)


if __name__ == "__main__":
    main()
