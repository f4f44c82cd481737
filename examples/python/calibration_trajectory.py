#!/usr/bin/env python3
"""Plan a calibration trajectory, fly it, calibrate on it, and plot what happened.

    PYTHONPATH=build/release/python /usr/bin/python3 examples/python/calibration_trajectory.py

The stochastic planner (Frey et al.'s interval information filter, on OAT's landmark model)
improves a random trajectory for the IMU-camera extrinsics p_IC at the same acceleration
cost; both trajectories are flown in the MuJoCo
quadrotor with a stereo camera, the MSCKF calibrates T_IC online on each, and the figure
(calibration_trajectory.png, or the path given) shows the plans and the p_IC error over time
with its 3-sigma bound. docs/python.md walks through it.
"""

import argparse

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

import oat  # noqa: E402


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("output", nargs="?", default="calibration_trajectory.png")
    parser.add_argument("--seed", type=int, default=1, help="trajectory and sensor-noise seed")
    parser.add_argument("--landmarks", type=int, default=40, help="landmarks per frame")
    parser.add_argument("--iterations", type=int, default=60, help="Ipopt iteration limit")
    parser.add_argument("--flights", type=int, default=5,
                        help="flights of each trajectory, each with its own sensor noise")
    parser.add_argument("--control-points", type=int, default=15,
                        help="of the random start (15: a 5.5 s flight)")
    args = parser.parse_args()

    initial = oat.random_trajectory(seed=args.seed, num_control_points=args.control_points)
    # The landmark model (the stereo pixels of unknown landmarks) with the A-optimal metric of
    # the marginal p_IC information; the plan is held to the random trajectory's own
    # acceleration cost, so that it cannot win by moving more (docs/experiment.md).
    observability = oat.ObservabilityOptions(
        method="stochastic", model="landmarks", landmarks={"per_frame": args.landmarks},
        metric={"kind": "a_optimal", "marginal": True}, selection=["p_IC"])
    plan, summary = oat.optimize(initial, method="stochastic", observability=observability,
                                 accel_budget=initial.acceleration_cost,
                                 solver={"max_iterations": args.iterations})
    print(f"planned: {summary.report}")
    print(f"J_obs {summary.metric_initial:.4g} -> {summary.metric_final:.4g}, "
          f"J_knot {summary.knot_acceleration_cost_initial:.4g} -> {summary.knot_acceleration_cost_final:.4g} m^2/s^4")

    sigma = {name: oat.predicted_std(t, observability) for name, t in
             (("random", initial), ("planned", plan))}
    # One flight's error is one draw of the sensor noise: each trajectory flies several times.
    results = {}
    for name, trajectory in (("random", initial), ("planned", plan)):
        flights = []
        for flight in range(args.flights):
            dataset = oat.simulate(trajectory, seed=1000 * args.seed + flight,
                                   landmarks_per_frame=args.landmarks)
            estimates = oat.estimate(dataset)
            flights.append((estimates, oat.evaluate(estimates, dataset)))
        results[name] = (trajectory, flights)
        final = [e.summary["final_p_IC_error_norm"] for _, e in flights]
        print(f"{name:8s} predicted sigma p_IC {np.round(1e3 * sigma[name], 2)} mm; median final "
              f"|p_IC error| over {args.flights} flights {1e3 * np.median(final):.2f} mm")

    figure, (top, bottom) = plt.subplots(1, 2, figsize=(11, 4.2))
    for name, (trajectory, flights) in results.items():
        s = trajectory.sample_rate(50)
        line, = top.plot(s.position[:, 0], s.position[:, 1], label=name)
        for i, (estimates, evaluation) in enumerate(flights):
            bottom.plot(evaluation.t, 1e3 * evaluation.p_IC_error_norm, color=line.get_color(),
                        alpha=0.6, linewidth=0.8, label=name if i == 0 else None)
        estimates = flights[0][0]
        std = np.sqrt(np.einsum("kii->k", estimates.covariance[:, 15:18, 15:18]))
        bottom.plot(estimates.t, 3e3 * std, "--", color=line.get_color(), linewidth=1.2)
    top.set(xlabel="x [m]", ylabel="y [m]", title="the plans, from above")
    top.axis("equal")
    top.legend()
    bottom.set(xlabel="t [s]", ylabel="|p_IC error| [mm]", yscale="log",
               title="MSCKF calibration, every flight (dashed: 3 sigma)")
    bottom.legend()
    figure.tight_layout()
    figure.savefig(args.output, dpi=120)
    print(f"wrote {args.output}")


if __name__ == "__main__":
    main()
