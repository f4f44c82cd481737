#!/usr/bin/env python3
"""The cost of calling the observability metric from Python against the same call in C++.

    PYTHONPATH=build/release/python /usr/bin/python3 python/benchmarks/metric_overhead.py \\
        build/release/oat/objective/objective_benchmark

Times oat.Objective.value and .value_and_gradient (timeit, median of repeats) on the trajectory
and rig of oat/objective/objective_benchmark.cc (the default 15-point random trajectory, 27
windows, r = 2, H = 0.2 s, tr of the p_IC block), runs that Google Benchmark program's
BM_E2logObjective* and BM_StochasticObjective* in the same run (medians of its repetitions),
and prints both with the difference: the binding's overhead per call. Also times a call that
does no work (a property) and oat.metric, which builds the objective on every call.
docs/benchmarks.md, "Python", records the figures.
"""

import argparse
import json
import statistics
import subprocess
import timeit

import oat


def median_seconds(call, repeat):
    timer = timeit.Timer(call)
    number, _ = timer.autorange()
    return statistics.median(t / number for t in timer.repeat(repeat, number))


def cpp_medians(program, repetitions):
    out = subprocess.run(
        [program, "--benchmark_filter=^BM_(E2log|Stochastic)Objective(AndGradient)?$",
         f"--benchmark_repetitions={repetitions}", "--benchmark_report_aggregates_only=true",
         "--benchmark_format=json"], check=True, capture_output=True, text=True).stdout
    medians = {}
    for b in json.loads(out)["benchmarks"]:
        if b.get("aggregate_name") == "median":
            unit = {"ns": 1e-9, "us": 1e-6, "ms": 1e-3, "s": 1.0}[b["time_unit"]]
            medians[b["run_name"]] = b["real_time"] * unit
    return medians


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("benchmark", help="the objective_benchmark program")
    parser.add_argument("--repeat", type=int, default=9)
    args = parser.parse_args()

    trajectory = oat.random_trajectory()
    rig = oat.Calibration(extrinsics={"initial": {"p_IC": [0.08, -0.03, 0.05],
                                                  "q_IC": [-0.5, 0.5, -0.5, 0.5]}})
    cpp = cpp_medians(args.benchmark, args.repeat)
    rows = []
    for method, name in (("deterministic", "E2log"), ("stochastic", "Stochastic")):
        objective = oat.Objective(trajectory, rig=rig, method=method)
        points = trajectory.control_points
        python_value = median_seconds(lambda: objective.value(points), args.repeat)
        python_both = median_seconds(lambda: objective.value_and_gradient(points), args.repeat)
        rows.append((f"{method} metric", python_value, cpp[f"BM_{name}Objective"]))
        rows.append((f"{method} metric + gradient", python_both,
                     cpp[f"BM_{name}ObjectiveAndGradient"]))
        if method == "deterministic":
            idle = median_seconds(lambda: objective.num_windows, args.repeat)
            fresh = median_seconds(lambda: oat.metric(trajectory, rig=rig, gradient=False),
                                   args.repeat)
    print(f"{'call':34s} {'Python':>11s} {'C++':>11s} {'overhead':>10s}")
    for label, python, native in rows:
        print(f"{label:34s} {1e6 * python:9.1f} us {1e6 * native:9.1f} us "
              f"{1e6 * (python - native):7.1f} us")
    print(f"{'a property (no work)':34s} {1e6 * idle:9.2f} us")
    print(f"{'oat.metric (objective built anew)':34s} {1e6 * fresh:9.1f} us")


if __name__ == "__main__":
    main()
