"""oat.Trajectory: construction, control points, sampling against `oat trajectory sample`,
files against `oat trajectory random`, random draws, and bad input."""

import numpy as np
import pytest

import oat

from conftest import SHORT


def test_construction_and_properties():
    points = np.column_stack([np.linspace(0, 1, 8), np.zeros(8), np.full(8, 2.0), np.zeros(8)])
    t = oat.Trajectory(points, order=5, knot_spacing=0.25, t0=1.0)
    assert (t.order, t.num_control_points, t.knot_spacing, t.t0) == (5, 8, 0.25, 1.0)
    assert t.duration == pytest.approx(4 * 0.25) and t.t_end == pytest.approx(2.0)
    np.testing.assert_array_equal(t.control_points, points)
    assert t.control_points.shape == (8, 4)
    moved = t.with_control_points(points + [0, 0, 1, 0])
    assert moved.control_points[0, 2] == 3.0 and moved.t0 == 1.0
    assert "8 control points" in repr(t)
    # A Python list works as well as an array.
    assert oat.Trajectory(points.tolist(), order=5).num_control_points == 8


def test_random_trajectory_matches_the_cli(cli, tmp_path):
    cli("trajectory", "random", "--seed", 11, "--control-points", 12, "-o", tmp_path / "a.yaml")
    from_cli = oat.read_trajectory(str(tmp_path / "a.yaml"))
    ours = oat.random_trajectory(seed=11, **SHORT)
    np.testing.assert_array_equal(ours.control_points, from_cli.control_points)
    assert ours.knot_spacing == from_cli.knot_spacing and ours.order == from_cli.order
    # The same seed gives the same trajectory; another seed another.
    again = oat.random_trajectory(oat.RandomTrajectoryOptions(seed=11, **SHORT))
    np.testing.assert_array_equal(again.control_points, ours.control_points)
    assert not np.array_equal(oat.random_trajectory(seed=12, **SHORT).control_points,
                              ours.control_points)


def test_files_round_trip_bit_for_bit(tmp_path, short_trajectory):
    path = tmp_path / "t.yaml"
    short_trajectory.write(str(path))
    back = oat.read_trajectory(str(path))
    np.testing.assert_array_equal(back.control_points, short_trajectory.control_points)
    assert oat.Trajectory.from_yaml(short_trajectory.to_yaml()).to_yaml() == short_trajectory.to_yaml()
    oat.write_trajectory(str(tmp_path / "u.yaml"), back)
    assert (tmp_path / "u.yaml").read_text() == path.read_text()


def test_sampling_matches_the_cli(cli, tmp_path, short_trajectory):
    short_trajectory.write(str(tmp_path / "t.yaml"))
    cli("trajectory", "sample", tmp_path / "t.yaml", "--rate", 40, "-o", tmp_path / "s.csv")
    table = np.loadtxt(tmp_path / "s.csv", delimiter=",", skiprows=1)
    s = short_trajectory.sample_rate(40)
    ours = np.column_stack([s.t, s.position, s.quaternion, s.velocity, s.acceleration,
                            s.angular_velocity, s.angular_acceleration, s.specific_force,
                            s.thrust])
    np.testing.assert_array_equal(ours, table)  # the CLI writes numbers exactly
    at = short_trajectory.sample(s.t)
    np.testing.assert_array_equal(at.position, s.position)
    np.testing.assert_array_equal(at.quaternion, s.quaternion)
    np.testing.assert_array_equal(at.specific_force, s.specific_force)
    # Unit quaternions with continuous signs; the ideal accelerometer is R^T (a - g).
    assert np.allclose(np.linalg.norm(s.quaternion, axis=1), 1.0)
    assert np.all(np.sum(s.quaternion[1:] * s.quaternion[:-1], axis=1) > 0)
    assert np.allclose(np.linalg.norm(s.specific_force, axis=1), s.thrust)
    one = short_trajectory.sample(0.5)
    assert one.position.shape == (1, 3)


@pytest.mark.parametrize("points,message", [
    (np.zeros((8, 3)), r"control_points: expected shape \(N, 4\).*got \(8, 3\)"),
    (np.zeros(8), r"control_points: expected shape \(N, 4\).*got \(8,\)"),
    ("abc", r"control_points: expected"),
    (np.full((8, 4), np.nan), r"control"),
    (np.full((8, 4), 1e9), r"control"),
])
def test_bad_control_points_raise(points, message):
    with pytest.raises(oat.Error, match=message):
        oat.Trajectory(points, order=5)


def test_bad_layout_and_times_raise(short_trajectory):
    with pytest.raises(oat.Error, match="knot_spacing"):
        oat.Trajectory(np.zeros((8, 4)), order=5, knot_spacing=-1)
    with pytest.raises(oat.Error, match=r"times\[1\] = 99: must be in the trajectory's \[t0, t_end\]"):
        short_trajectory.sample([0.0, 99.0])
    with pytest.raises(oat.Error, match=r"times\[0\] = nan"):
        short_trajectory.sample([np.nan])
    with pytest.raises(oat.Error, match="rate"):
        short_trajectory.sample_rate(0)
    with pytest.raises(oat.Error, match="not_here.yaml"):
        oat.read_trajectory("/nonexistent/not_here.yaml")
    with pytest.raises(oat.Error, match="RandomTrajectoryOptions.num_control_points"):
        oat.random_trajectory(num_control_points=-3)


def test_a_bool_is_not_a_number(tmp_path):
    # Issue 28: Python's bool is an int, but order=True is no order (it was taken as 1).
    points = np.column_stack([np.linspace(0, 1, 8), np.zeros(8), np.full(8, 2.0), np.zeros(8)])
    with pytest.raises(oat.Error, match=r"order = True: expected an integer, got a bool"):
        oat.Trajectory(points, order=True)
    with pytest.raises(oat.Error, match=r"order = 5.0: expected an integer, got a float"):
        oat.Trajectory(points, order=5.0)
    with pytest.raises(oat.Error, match=r"knot_spacing = True: expected a number, got a bool"):
        oat.Trajectory(points, knot_spacing=True)
    with pytest.raises(oat.Error, match=r"t0 = False: expected a number, got a bool"):
        oat.Trajectory(points, t0=False)
    t = oat.Trajectory(points, order=np.int64(5), knot_spacing=1, t0=np.float64(0.5))
    assert (t.order, t.knot_spacing, t.t0) == (5, 1.0, 0.5)
    with pytest.raises(oat.Error, match=r"rate_hz = True: expected a number, got a bool"):
        t.sample_rate(True)
    # The options classes refuse a bool for a number too.
    with pytest.raises(oat.Error, match=r"order"):
        oat.ObservabilityOptions().order = True
