"""Shared fixtures of the Python bindings' tests (docs/python.md, "Tests").

Run by CTest (python_bindings_test) with PYTHONPATH at the build tree's package and OAT_CLI
at the `oat` program of the same build, whose files the bindings must reproduce bit for bit.
"""

import os
import subprocess

import pytest

import oat

#: A short trajectory layout, so that every test stays fast: 12 control points of order 5 at
#: 0.5 s (two of them free), a 4 s flight.
SHORT = dict(num_control_points=12)


@pytest.fixture(scope="session")
def cli():
    """Runs the CLI: cli("trajectory", "random", ...) -> its stdout; fails the test on error."""
    path = os.environ.get("OAT_CLI")
    if not path or not os.path.exists(path):
        pytest.skip("OAT_CLI is not set to the oat program (run the tests through CTest)")

    def run(*args):
        done = subprocess.run([path, *map(str, args)], capture_output=True, text=True)
        assert done.returncode == 0, f"oat {' '.join(map(str, args))}: {done.stderr}"
        return done.stdout

    return run


@pytest.fixture(scope="session")
def short_trajectory():
    return oat.random_trajectory(seed=7, **SHORT)


@pytest.fixture(scope="session")
def simulated(tmp_path_factory, short_trajectory):
    """A 4 s stereo flight with 40 landmarks per frame: (Dataset, its folder, trajectory file)."""
    folder = tmp_path_factory.mktemp("sim")
    trajectory_file = folder / "trajectory.yaml"
    short_trajectory.write(str(trajectory_file))
    dataset = oat.simulate(short_trajectory, seed=3, landmarks_per_frame=40)
    dataset.write(str(folder / "dataset"))
    return dataset, folder / "dataset", trajectory_file
