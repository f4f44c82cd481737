"""oat.metric, oat.Objective and oat.predicted_std against `oat metric`, their gradients
against central differences, and bad input."""

import json

import numpy as np
import pytest

import oat


@pytest.mark.parametrize("flags,kwargs", [
    ([], {}),
    (["--method", "stochastic", "--metric", "log_det", "--select", "p_IC", "q_IC"],
     dict(method="stochastic", metric={"kind": "log_det"}, selection=["p_IC", "q_IC"])),
    (["--landmarks", "20", "--marginal"],
     dict(model="landmarks", landmarks={"per_frame": 20}, metric={"marginal": True})),
])
def test_metric_matches_the_cli(cli, tmp_path, short_trajectory, flags, kwargs):
    short_trajectory.write(str(tmp_path / "t.yaml"))
    cli("metric", tmp_path / "t.yaml", *flags, "-o", tmp_path / "m.json")
    expected = json.loads((tmp_path / "m.json").read_text())
    result = oat.metric(short_trajectory, **kwargs)
    assert result.value == expected["metric"]
    np.testing.assert_array_equal(result.information, np.array(expected["information"]))
    np.testing.assert_array_equal(result.per_window, np.array(expected["per_window"]))
    np.testing.assert_array_equal(result.window_starts, expected["window_starts"])
    assert result.selection == expected["selection"]
    assert result.num_windows == len(expected["window_starts"])
    assert result.gradient.shape == (short_trajectory.num_control_points, 4)


@pytest.mark.parametrize("kwargs", [
    dict(),
    dict(method="stochastic", metric={"kind": "log_det"}),
    dict(metric={"kind": "min_eig", "marginal": True}, selection=["p_IC", "q_IC"]),
    dict(model="landmarks", landmarks={"per_frame": 20}),
])
def test_gradient_matches_central_differences(short_trajectory, kwargs):
    objective = oat.Objective(short_trajectory, **kwargs)
    x = short_trajectory.control_points
    value, gradient = objective.value_and_gradient(x)
    assert value == objective.value(x) == oat.metric(short_trajectory, **kwargs).value
    h = 1e-6
    rng = np.random.default_rng(0)
    # Every free control point (the first and last `order` are pinned by nothing but their
    # own effect on the metric, so all are checked) on a random subset of entries.
    for i, k in rng.choice([(i, k) for i in range(x.shape[0]) for k in range(4)], 12,
                           replace=False):
        plus, minus = x.copy(), x.copy()
        plus[i, k] += h
        minus[i, k] -= h
        numeric = (objective.value(plus) - objective.value(minus)) / (2 * h)
        scale = max(1.0, np.abs(gradient).max())
        assert abs(numeric - gradient[i, k]) <= 1e-5 * scale, (i, k, numeric, gradient[i, k])


def test_objective_reports_and_properties(short_trajectory):
    objective = oat.Objective(short_trajectory, observability={"method": "stochastic"},
                              rig={"extrinsics": {"initial": {"p_IC": [0.1, 0, 0]}}},
                              prior=oat.PriorStdDevs(position=0.01), window=0.4)
    assert objective.options.method == "stochastic" and objective.options.window == 0.4
    assert objective.prior.position == 0.01
    report = objective.report()
    assert report.information.shape == (21, 21)
    assert np.allclose(report.information, report.information.T)
    assert report.per_window.shape == (objective.num_windows, 21, 21)
    np.testing.assert_array_equal(objective.trajectory.control_points,
                                  short_trajectory.control_points)
    assert oat.block_slice("p_IC") == slice(15, 18)


def test_predicted_std_matches_the_cli(cli, tmp_path, short_trajectory):
    short_trajectory.write(str(tmp_path / "t.yaml"))
    cli("metric", tmp_path / "t.yaml", "--predict", "-o", tmp_path / "m.json")
    expected = json.loads((tmp_path / "m.json").read_text())["predicted_std"]
    sigma = oat.predicted_std(short_trajectory, selection=["p_IC", "q_IC"])
    np.testing.assert_array_equal(sigma, expected)


def test_bad_metric_input_raises(short_trajectory):
    with pytest.raises(oat.Error, match=r"ObservabilityOptions\.selection"):
        oat.metric(short_trajectory, selection=["p_XY"])
    with pytest.raises(oat.Error, match=r"ObservabilityOptions\.metric\.kind = 'big'"):
        oat.metric(short_trajectory, metric={"kind": "big"})
    with pytest.raises(oat.Error, match=r"Calibration\.nope: unknown key"):
        oat.metric(short_trajectory, rig={"nope": 1})
    objective = oat.Objective(short_trajectory)
    with pytest.raises(oat.Error, match="control_points: 3 rows; the objective's trajectory has 12"):
        objective.value(np.zeros((3, 4)))
    with pytest.raises(oat.Error, match=r"expected shape \(N, 4\)"):
        objective.value(np.zeros((12, 5)))
    with pytest.raises(TypeError):
        oat.metric("not a trajectory")
