"""oat.optimize, oat.simulate, oat.estimate and oat.evaluate against the CLI's files, bit
for bit; their errors; and the GIL released in long calls."""

import os
import threading
import time

import numpy as np
import pytest

import oat

from conftest import SHORT


def test_optimize_matches_the_cli(cli, tmp_path, short_trajectory):
    short_trajectory.write(str(tmp_path / "t.yaml"))
    cli("optimize", "--init", tmp_path / "t.yaml", "--method", "stochastic", "--max-iterations",
        8, "-o", tmp_path / "p.yaml")
    from_cli = oat.read_trajectory(str(tmp_path / "p.yaml"))
    plan, summary = oat.optimize(short_trajectory, method="stochastic",
                                 solver={"max_iterations": 8})
    np.testing.assert_array_equal(plan.control_points, from_cli.control_points)
    assert summary.iterations <= 8 and summary.status == "iteration_limit"
    assert summary.ipopt_status == "Maximum_Iterations_Exceeded" and not summary.succeeded
    assert summary.metric_final == oat.metric(plan, method="stochastic").value
    assert summary.metric_initial == oat.metric(short_trajectory, method="stochastic").value
    assert summary.constraints["max_violation"] <= 1e-6
    assert summary.wall_time > 0 and summary.report


def test_optimize_errors_keep_ipopts_messages(short_trajectory):
    with pytest.raises(oat.Error, match=r"PlannerOptions\.method = 'newton'"):
        oat.optimize(short_trajectory, method="newton")
    with pytest.raises(oat.Error, match="solver options: output_file = '/nonexistent/dir/ipopt.out': cannot be written"):
        oat.optimize(short_trajectory, solver={"output_file": "/nonexistent/dir/ipopt.out",
                                               "max_iterations": 1})


def test_simulation_matches_the_cli(cli, tmp_path, simulated):
    dataset, folder, trajectory_file = simulated
    cli("simulate", trajectory_file, "--seed", 3, "--landmarks", 40, "-o", tmp_path / "cli")
    for name in ("imu.csv", "features.csv", "ground_truth.csv", "landmarks.csv"):
        assert (folder / name).read_bytes() == (tmp_path / "cli" / name).read_bytes(), name
    assert dataset.tracking["rms_position_error"] < 0.05
    assert dataset.mode == "stereo" and "frames" in repr(dataset)


def test_dataset_views(simulated):
    dataset, folder, _ = simulated
    read = oat.read_dataset(str(folder))
    for name in ("imu_t", "gyro", "accel", "frame_t"):
        np.testing.assert_array_equal(getattr(read, name), getattr(dataset, name))
    imu = np.loadtxt(folder / "imu.csv", delimiter=",", skiprows=1)
    np.testing.assert_array_equal(dataset.imu_t, imu[:, 0])
    np.testing.assert_array_equal(np.column_stack([dataset.gyro, dataset.accel]), imu[:, 1:7])
    truth = dataset.ground_truth
    assert truth.q_WI.shape == (len(truth.t), 4)
    assert np.allclose(np.linalg.norm(truth.q_WI, axis=1), 1.0)
    features = dataset.features
    assert len(features.t) == len(features.pixel) > 0
    assert set(np.unique(features.camera)) == {0, 1}
    np.testing.assert_array_equal(features.t, dataset.frame_t[features.frame])
    assert dataset.landmarks.p_W.shape == (len(dataset.landmarks.id), 3)
    assert not dataset.gyro.flags.writeable  # views of the recording, read-only
    assert np.shares_memory(dataset.gyro, dataset.gyro)
    gyro = dataset.gyro
    del dataset  # the view keeps the recording alive
    assert np.isfinite(gyro).all()
    assert read.calibration.camera["rate"] == 10
    assert read.tracking is None


def test_estimation_and_evaluation_match_the_cli(cli, tmp_path, simulated):
    dataset, folder, _ = simulated
    cli("estimate", folder, "-o", tmp_path / "e.csv")
    cli("evaluate", folder, tmp_path / "e.csv", "-o", tmp_path / "err.csv")
    estimates = oat.estimate(dataset)  # in memory
    estimates.write(str(tmp_path / "py.csv"))
    assert (tmp_path / "py.csv").read_bytes() == (tmp_path / "e.csv").read_bytes()
    from_folder = oat.estimate(str(folder))
    np.testing.assert_array_equal(from_folder.p_IC, estimates.p_IC)
    evaluation = oat.evaluate(estimates, dataset)
    evaluation.write(str(tmp_path / "py_err.csv"))
    assert (tmp_path / "py_err.csv").read_bytes() == (tmp_path / "err.csv").read_bytes()
    from_files = oat.evaluate(str(tmp_path / "e.csv"), str(folder)).summary
    assert from_files["report"] == evaluation.summary["report"]
    np.testing.assert_array_equal(from_files["final_p_IC_error"], evaluation.summary["final_p_IC_error"])
    assert estimates.estimator == "msckf" and len(estimates) == len(estimates.t)
    assert estimates.covariance.shape == (len(estimates), 22, 22)
    np.testing.assert_array_equal(estimates.covariance[-1], estimates.covariance[-1].T)
    final = evaluation.summary["final_p_IC_error_norm"]
    true_p_IC = np.array(dataset.calibration.extrinsics["true"]["p_IC"])
    assert final == pytest.approx(np.linalg.norm(estimates.p_IC[-1] - true_p_IC), abs=1e-12)
    assert evaluation.p_IC_error_norm[-1] == final
    assert np.isnan(evaluation.nees_extrinsics).sum() == 0


def test_batch_and_pose_estimators(short_trajectory):
    stereo = oat.simulate(short_trajectory, seed=5, landmarks_per_frame=20)
    batch = oat.estimate(stereo, estimator="batch", batch={"covariance": False})
    assert batch.estimator == "batch" and batch.batch["converged"]
    assert batch.batch["iterations"] >= 1
    pose = oat.simulate(short_trajectory, seed=5, sensor="pose")
    assert pose.mode == "pose" and len(pose.poses.t) > 0
    ekf = oat.estimate(pose)
    assert ekf.estimator == "pose_ekf" and ekf.batch is None
    fixed = oat.estimate(pose, calibrate_extrinsics=False)
    np.testing.assert_array_equal(fixed.p_IC, np.tile(fixed.p_IC[0], (len(fixed), 1)))
    with pytest.raises(oat.Error, match="pose"):
        oat.estimate(pose, estimator="batch")


def test_a_rig_flies_and_estimates_as_the_cli_rig_option(short_trajectory):
    # Issue 30: one rig, in Python as `--rig`: a 30 Hz camera on a 200 Hz IMU, flown, and
    # estimated with the rig's guess of T_IC.
    rig = oat.Calibration(imu={"rate": 200}, camera={"rate": 30})
    dataset = oat.simulate(short_trajectory, seed=5, landmarks_per_frame=20, rig=rig)
    assert dataset.calibration.camera["rate"] == 30 and dataset.calibration.imu["rate"] == 200
    np.testing.assert_allclose(np.diff(dataset.frame_t), 1 / 30, rtol=0, atol=1e-9)
    guess = dataset.calibration.replace(extrinsics={"initial": {"p_IC": [0.12, 0.01, 0.0]}})
    fixed = oat.estimate(dataset, calibrate_extrinsics=False, rig=guess)
    np.testing.assert_allclose(fixed.p_IC[0], [0.12, 0.01, 0.0], atol=1e-12)
    with pytest.raises(oat.Error, match="rig: sensor = pose, but the dataset holds stereo data"):
        oat.estimate(dataset, rig={"sensor": "pose"})


def test_the_realistic_preset_flies_and_sums_up_its_camera(cli, tmp_path, short_trajectory):
    # Issue 31: preset="realistic" is `--preset realistic`, bit for bit, and says what the
    # camera's effects did; the ideal camera says nothing.
    real = oat.simulate(short_trajectory, seed=5, landmarks_per_frame=20, preset="realistic")
    effects = real.camera_effects
    assert effects["frames"] == len(real.frame_t) and effects["time_offset"] > 0.004
    assert 0 < effects["median_blur"] <= effects["p90_blur"]
    assert real.tracking["rms_wind_force"] > 0
    assert oat.simulate(short_trajectory, seed=5, landmarks_per_frame=20).camera_effects is None
    short_trajectory.write(str(tmp_path / "t.yaml"))
    cli("simulate", tmp_path / "t.yaml", "--preset", "realistic", "--seed", 5, "--landmarks", 20,
        "-o", tmp_path / "real")
    real.write(str(tmp_path / "real_py"))
    for name in ("features.csv", "imu.csv", "camera_truth.csv", "ground_truth.csv"):
        assert (tmp_path / "real" / name).read_bytes() == (tmp_path / "real_py" / name).read_bytes()
    with pytest.raises(oat.Error, match=r"SimulationOptions\.preset = 'noisy'"):
        oat.simulate(short_trajectory, preset="noisy")
    # A preset set on an options object replaces every effect, as a file's does its defaults;
    # beside a dict's keys, the keys win.
    o = oat.SimulationOptions()
    o.preset = "realistic"
    assert o == oat.SimulationOptions(preset="realistic")
    assert o.replace(preset="ideal") == oat.SimulationOptions()
    mixed = oat.SimulationOptions({"camera": {"exposure_time": 0.004}}, preset="realistic")
    assert mixed.camera["exposure_time"] == 0.004 and mixed.time_offset["value"] == 0.005
    # rig= keeps the preset's exposure, line time and lens where the rig gives none (--rig).
    flown = oat.simulate(short_trajectory, seed=5, landmarks_per_frame=20, preset="realistic",
                         rig=oat.Calibration(camera={"rate": 20}))
    assert flown.calibration.camera["exposure_time"] == 0.01
    assert flown.calibration.camera["rate"] == 20 and flown.camera_effects["median_blur"] > 0
    # For the pose sensor the preset is its time offset, the IMU's errors and the wind.
    pose = oat.simulate(short_trajectory, seed=5, sensor="pose", preset="realistic")
    assert pose.camera_effects["time_offset"] > 0.004 and pose.tracking["rms_wind_force"] > 0


def test_sensing_errors(tmp_path, simulated):
    dataset, _, _ = simulated
    with pytest.raises(oat.Error, match=r"EstimatorOptions\.max_clones = 1"):
        oat.estimate(dataset, max_clones=1)
    with pytest.raises(oat.Error, match="estimator = 'kalman': expected filter or batch"):
        oat.estimate(dataset, estimator="kalman")
    with pytest.raises(oat.Error, match="calibration.yaml"):
        oat.read_dataset(str(tmp_path))
    with pytest.raises(oat.Error, match="dataset: expected an oat.Dataset"):
        oat.estimate(3)
    with pytest.raises(oat.Error, match=r"SimulationOptions\.landmarks_per_frame = -1"):
        oat.simulate(oat.random_trajectory(**SHORT), landmarks_per_frame=-1)


def test_a_recursive_alias_in_the_metadata_is_an_error_not_a_crash(tmp_path, simulated):
    # It used to build a node that contains itself, and .metadata crashed the interpreter.
    import shutil
    _, folder, _ = simulated
    shutil.copytree(folder, tmp_path / "ds")
    calibration = tmp_path / "ds" / "calibration.yaml"
    assert "metadata:" not in calibration.read_text()  # oat.simulate writes none
    with open(calibration, "a") as f:
        f.write("metadata:\n  selfref: &s [*s]\n")
    with pytest.raises(oat.Error, match=r"calibration\.yaml: line \d+, column \d+: alias '\*s' "
                                        r"refers to a node that contains it \(a recursive alias\)"):
        oat.read_dataset(str(tmp_path / "ds")).metadata


def _progress_while(call):
    """How many times this thread ran Python while `call` ran in another thread."""
    started, done = threading.Event(), threading.Event()
    failure = []

    def worker():
        started.set()
        try:
            call()
        except Exception as e:  # noqa: BLE001 - reported below
            failure.append(e)
        done.set()

    thread = threading.Thread(target=worker)
    begin = time.perf_counter()
    thread.start()
    started.wait()
    count = 0
    while not done.is_set():
        count += 1
    thread.join()
    assert not failure, failure
    return count, time.perf_counter() - begin


@pytest.fixture(scope="module")
def long_flight():
    """A 28 s flight and its 400-landmark recording: calls long enough to watch (0.3-0.6 s)."""
    trajectory = oat.random_trajectory(seed=7, num_control_points=60)
    return trajectory, oat.simulate(trajectory, seed=3)


@pytest.mark.parametrize("name", ["optimize", "simulate", "estimate"])
def test_long_calls_release_the_gil(name, long_flight):
    trajectory, dataset = long_flight
    calls = {
        "optimize": lambda: oat.optimize(oat.random_trajectory(seed=7), method="stochastic",
                                         observability={"model": "landmarks"},
                                         solver={"max_iterations": 20}),
        "simulate": lambda: oat.simulate(trajectory),
        "estimate": lambda: oat.estimate(dataset),
    }
    # This thread's loop rate while the other one sleeps (time.sleep releases the GIL) ...
    idle_count, idle_seconds = _progress_while(lambda: time.sleep(0.2))
    idle_rate = idle_count / idle_seconds
    # ... and while the other one is in the call. Holding the GIL, a call leaves this thread
    # only the Python around it: Trajectory.sample_rate, which holds it, gave 0.5-1.4 % of the
    # idle rate; released, the loop runs at close to the idle rate throughout.
    count, seconds = _progress_while(calls[name])
    assert seconds > 0.1
    assert count / seconds > 0.25 * idle_rate, (count, seconds, idle_rate)


def test_the_example_runs(tmp_path):
    """examples/python/calibration_trajectory.py end to end, on a short flight."""
    import os
    import subprocess
    import sys

    source = os.environ.get("OAT_SOURCE_DIR")
    if not source:
        pytest.skip("OAT_SOURCE_DIR is not set (run the tests through CTest)")
    figure = tmp_path / "example.png"
    done = subprocess.run([sys.executable, os.path.join(source, "examples/python/calibration_trajectory.py"),
                           str(figure), "--iterations", "5", "--control-points", "12"],
                          capture_output=True, text=True)
    assert done.returncode == 0, done.stderr
    assert "final |p_IC error|" in done.stdout and figure.stat().st_size > 10000


def test_views_hold_their_owner_and_read_the_files(tmp_path, simulated):
    import gc
    import pathlib

    _, folder, _ = simulated
    dataset = oat.read_dataset(pathlib.Path(folder))  # os.PathLike works as str does
    gyro = dataset.gyro
    assert gyro.base is dataset
    saved = gyro.copy()
    del dataset
    gc.collect()
    junk = [np.random.default_rng(i).standard_normal(len(saved) * 3) for i in range(50)]
    np.testing.assert_array_equal(gyro, saved)  # still the recording's memory
    del junk

    estimates = oat.estimate(folder)
    path = tmp_path / "e.csv"
    estimates.write(path)
    table = np.genfromtxt(path, delimiter=",", names=True)
    columns = table.dtype.names
    rows = np.array(table.tolist())
    got = np.column_stack([estimates.t, estimates.p_WI, estimates.q_WI, estimates.v_W,
                           estimates.b_g, estimates.b_a, estimates.p_IC, estimates.q_IC,
                           estimates.t_d])
    np.testing.assert_array_equal(got, rows[:, :25])
    # The covariance's lower triangle, P_i_j with j <= i, row by row.
    for i, j in [(0, 0), (4, 1), (16, 15), (20, 3), (20, 20)]:
        k = columns.index(f"P_{i}_{j}")
        np.testing.assert_array_equal(estimates.covariance[:, i, j], rows[:, k])
        np.testing.assert_array_equal(estimates.covariance[:, j, i], rows[:, k])


def test_bad_arrays_and_arguments(short_trajectory, simulated):
    with pytest.raises(oat.Error, match="times: expected a number or a 1-D array"):
        short_trajectory.sample(None)
    with pytest.raises(oat.Error, match="times: expected"):
        short_trajectory.sample(np.array([0.1 + 1j]))
    with pytest.raises(oat.Error, match="times: expected"):
        short_trajectory.sample(np.zeros((2, 2)))
    with pytest.raises(oat.Error, match="control_points: expected an"):
        oat.Trajectory(np.zeros((12, 4), dtype=complex))
    with pytest.raises(oat.Error, match="path: expected a path"):
        oat.read_trajectory(3)
    with pytest.raises(TypeError):
        oat.estimate(simulated[0], calibrate_extrinsics=None)
    with pytest.raises(oat.Error, match="estimates: expected an oat.Estimates"):
        oat.evaluate(simulated[0], simulated[0])


def test_every_remaining_attribute(simulated, tmp_path):
    import copy as copy_module

    dataset, _, _ = simulated
    assert dataset.metadata is None or isinstance(dataset.metadata, dict)
    truth = dataset.ground_truth
    for name in ("p_WI", "v_W", "a_W", "omega_I", "b_g", "b_a"):
        assert getattr(truth, name).shape == (len(truth.t), 3)
    assert np.allclose(truth.b_g[0], 0) and np.allclose(truth.b_a[0], 0)
    # The ground truth's velocity is the derivative of its position.
    dt = np.diff(truth.t)
    assert np.allclose(np.diff(truth.p_WI, axis=0) / dt[:, None], 0.5 * (truth.v_W[1:] + truth.v_W[:-1]), atol=2e-3)
    pose = oat.simulate(oat.random_trajectory(seed=2, num_control_points=10), sensor="pose")
    assert pose.poses.p_WC.shape == (len(pose.poses.t), 3)
    assert np.allclose(np.linalg.norm(pose.poses.q_WC, axis=1), 1.0)
    estimates = oat.estimate(dataset)
    assert isinstance(estimates.report, str) and estimates.report
    assert isinstance(estimates.warnings, list)
    assert "Estimates(msckf" in repr(estimates)
    evaluation = oat.evaluate(estimates, dataset)
    for name in ("position_error", "velocity_error", "p_IC_error"):
        assert getattr(evaluation, name).shape == (len(evaluation.t), 3)
    for name in ("orientation_error", "q_IC_error", "nees_pose", "nees_extrinsics"):
        assert getattr(evaluation, name).shape == (len(evaluation.t),)
    assert "Evaluation(" in repr(evaluation)
    with pytest.raises(oat.Error, match="missing.csv"):
        oat.read_estimates(tmp_path / "missing.csv")
    limits = oat.MotionLimits()
    assert copy_module.copy(limits) == limits
    t = oat.random_trajectory(seed=4)
    assert t.acceleration_cost > 0
    assert oat.Trajectory(np.tile([0.0, 0.0, 2.0, 0.0], (10, 1))).acceleration_cost == 0.0


def test_a_new_users_rig_from_kalibr_end_to_end(tmp_path):
    # Issue 30's done-when, in Python: Kalibr's two files -> a rig; the planner a user should
    # fly (the landmark model's A-optimal p_IC) at random's own cost; its predicted sigma;
    # the flight and the MSCKF on that rig; and the calibrated rig, which reads back.
    source = os.environ["OAT_SOURCE_DIR"]
    rig = oat.import_kalibr(os.path.join(source, "examples/kalibr/camchain-rectified.yaml"),
                            os.path.join(source, "examples/kalibr/imu.yaml"),
                            base={"camera": {"rate": 20}})
    assert rig.imu["rate"] == 200 and rig.camera["rate"] == 20
    observability = oat.ObservabilityOptions(
        method="stochastic", model="landmarks", landmarks={"per_frame": 20},
        metric={"kind": "a_optimal", "marginal": True}, selection=["p_IC"])
    initial = oat.random_trajectory(seed=2)
    plan, summary = oat.optimize(initial, method="stochastic", observability=observability,
                                 rig=rig, accel_budget=initial.acceleration_cost,
                                 solver={"max_iterations": 40})
    assert summary.knot_acceleration_cost_final <= initial.acceleration_cost * (1 + 1e-6)
    before = oat.predicted_std(initial, observability, rig=rig)
    after = oat.predicted_std(plan, observability, rig=rig)
    assert np.all(np.isfinite(after)) and after.max() < before.max()
    dataset = oat.simulate(plan, seed=4, landmarks_per_frame=20, rig=rig)
    assert dataset.tracking["saturated_steps"] == 0
    estimates = oat.estimate(dataset)
    calibrated = oat.calibrated_rig(estimates, dataset.calibration)
    np.testing.assert_array_equal(calibrated.rig.extrinsics["initial"]["p_IC"],
                                  estimates.p_IC[-1])
    np.testing.assert_allclose(calibrated.sigma_p_IC ** 2, np.diag(calibrated.covariance)[:3])
    (tmp_path / "calibrated.yaml").write_text(calibrated.text)
    camchain, imu = oat.export_kalibr(calibrated.rig)
    (tmp_path / "camchain.yaml").write_text(camchain)
    (tmp_path / "imu.yaml").write_text(imu)
    back = oat.import_kalibr(tmp_path / "camchain.yaml", tmp_path / "imu.yaml")
    np.testing.assert_allclose(back.extrinsics["initial"]["p_IC"],
                               calibrated.rig.extrinsics["initial"]["p_IC"], atol=1e-12)
