"""oat.run_experiment and oat.merge_experiments: a tiny study from a dict and from a file,
resumed, sharded and merged, against `oat experiment`."""

import pytest

import oat

TINY = {
    "experiment": {"trials": 2, "seed": 4, "landmarks": [4], "jobs": 2},
    "methods": [
        {"name": "random", "label": "Random", "paper": True, "planner": "none"},
        {"name": "mma", "label": "Min. Max. Accel.", "paper": True, "planner": {"method": "mma"}},
    ],
    "random_trajectory": {"num_control_points": 11},
}


def test_run_resume_shard_and_merge(cli, tmp_path):
    study = oat.ExperimentOptions(TINY)
    (tmp_path / "tiny.yaml").write_text(study.to_yaml())
    done = []
    summary = oat.run_experiment(TINY, str(tmp_path / "py"), progress=lambda d, t: done.append((d, t)))
    assert (summary.runs, summary.failed, summary.skipped) == (4, 0, 0)
    assert done and done[-1][0] == done[-1][1]  # called to the end
    # As the CLI (issue 30): the statistics and figures are written after the run.
    assert (tmp_path / "py" / "statistics.csv").is_file()
    assert (tmp_path / "py" / "figures" / "final_errors.png").is_file()
    assert "<!-- oat-statistics:begin -->" in (tmp_path / "py" / "report.md").read_text()
    assert summary.seed == 4
    again = oat.run_experiment(str(tmp_path / "tiny.yaml"), str(tmp_path / "py"))
    assert (again.runs, again.skipped) == (4, 4)  # resumed: nothing reruns
    cli("experiment", tmp_path / "tiny.yaml", "-o", tmp_path / "cli", "--no-figures",
        "--no-statistics")
    py_rows = sorted(line.split(",")[:3] for line in
                     (tmp_path / "py" / "summary.csv").read_text().splitlines()[1:])
    cli_rows = sorted(line.split(",")[:3] for line in
                      (tmp_path / "cli" / "summary.csv").read_text().splitlines()[1:])
    assert py_rows == cli_rows
    for name in ("runs/trial_0/random_lm4.csv", "runs/trial_1/mma_lm4.csv",
                 "trajectories/trial_1/mma.yaml"):
        assert (tmp_path / "py" / name).read_bytes() == (tmp_path / "cli" / name).read_bytes()
    for i in (1, 2):
        oat.run_experiment(study, str(tmp_path / f"s{i}"), shard=f"{i}/2", jobs=1,
                           statistics=False, figures=False)
        assert not (tmp_path / f"s{i}" / "statistics.csv").exists()
        assert not (tmp_path / f"s{i}" / "figures").exists()
    merged = oat.merge_experiments([str(tmp_path / "s1"), str(tmp_path / "s2")],
                                   str(tmp_path / "merged"), figures=False)
    assert merged.seed == 4 and (tmp_path / "merged" / "statistics.csv").is_file()
    assert not (tmp_path / "merged" / "figures").exists()
    assert ((tmp_path / "merged" / "runs/trial_1/mma_lm4.csv").read_bytes() ==
            (tmp_path / "py" / "runs/trial_1/mma_lm4.csv").read_bytes())


def test_bad_studies_raise(tmp_path):
    with pytest.raises(oat.Error, match=r"experiment\.landmarks"):
        oat.run_experiment({"experiment": {"landmarks": [0]}}, str(tmp_path / "x"))
    with pytest.raises(oat.Error, match="shard"):
        oat.run_experiment(TINY, str(tmp_path / "x"), shard="3/2")
    with pytest.raises(oat.Error, match="not found"):
        oat.merge_experiments([str(tmp_path / "nothing")], str(tmp_path / "m"))
    with pytest.raises(oat.Error, match="unknown key"):
        oat.run_experiment({"experimnet": {}}, str(tmp_path / "x"))


def test_overrides_of_a_file_are_an_edit_of_it(tmp_path):
    import yaml

    # The study as a person writes it (a resolved configuration would hold every method's
    # sections already, which a root default no longer reaches).
    (tmp_path / "tiny.yaml").write_text(yaml.safe_dump(TINY))
    edited = dict(TINY, observability={"window": 0.4})
    expected = oat.experiment_configuration(edited)
    assert "window: 0.4" in expected
    assert oat.experiment_configuration(str(tmp_path / "tiny.yaml"),
                                        observability={"window": 0.4}) == expected


def test_bad_arguments_raise_before_anything_runs(tmp_path):
    with pytest.raises(oat.Error, match="progress: expected a callable"):
        oat.run_experiment(TINY, str(tmp_path / "x"), progress=3)
    with pytest.raises(oat.Error, match="config: give an experiment file's path"):
        oat.run_experiment(None, str(tmp_path / "x"))
    with pytest.raises(oat.Error, match="output: expected a path, got ''"):
        oat.run_experiment(TINY, "")
    with pytest.raises(oat.Error, match="sources: expected a list of shard folders"):
        oat.merge_experiments(str(tmp_path / "s1"), str(tmp_path / "m"))
    # Issue 28: negative jobs are refused by the library's validation, and a bool is no count.
    with pytest.raises(oat.Error, match=r"experiment.jobs = -5: must be in \[0, 1024\]"):
        oat.run_experiment(TINY, str(tmp_path / "x"), jobs=-5)
    with pytest.raises(oat.Error, match="jobs = True: expected an integer, got a bool"):
        oat.run_experiment(TINY, str(tmp_path / "x"), jobs=True)
    assert not (tmp_path / "x").exists()

    def fails(done, total):
        raise KeyError("from the callback")

    with pytest.raises(KeyError, match="from the callback"):
        oat.run_experiment(TINY, str(tmp_path / "y"), progress=fails)


def test_a_study_folder_is_one_threads_at_a_time(tmp_path):
    # A merge (or a second study) of a folder that another thread's study holds is refused,
    # as another process's is: the first study calls back while it holds the folder.
    import threading

    held, tried = threading.Event(), threading.Event()
    errors = []

    def progress(done, total):
        if not held.is_set():
            held.set()
            tried.wait(timeout=60)

    def study():
        try:
            oat.run_experiment(TINY, str(tmp_path / "d"), jobs=1, progress=progress)
        except Exception as e:  # noqa: BLE001 - reported below
            errors.append(e)

    worker = threading.Thread(target=study)
    worker.start()
    assert held.wait(timeout=60)
    try:
        with pytest.raises(oat.Error, match="in use by another thread of this process"):
            oat.merge_experiments([str(tmp_path / "d")], str(tmp_path / "m"))
        with pytest.raises(oat.Error, match="in use by another thread of this process"):
            oat.run_experiment(TINY, str(tmp_path / "d"))
    finally:
        tried.set()
        worker.join()
    assert not errors
    oat.merge_experiments([str(tmp_path / "d")], str(tmp_path / "m"))  # once it is free
    assert (tmp_path / "m" / "summary.csv").exists()


def test_a_path_with_a_nul_byte_is_refused(tmp_path):
    with pytest.raises(oat.Error, match=r"output = '.*x\\x00/\.\./y': the path holds a NUL byte"):
        oat.run_experiment(TINY, str(tmp_path / "x") + "\0/../y")
    assert list(tmp_path.iterdir()) == []


def test_a_failed_analysis_is_a_warning_not_an_error(tmp_path, monkeypatch):
    # The study's numbers are written before its statistics: a missing scipy or matplotlib,
    # or a failure, warns and names the command to run by hand, as `oat experiment` does.
    import oat.study.__main__ as study_main

    def broken(argv):
        raise SystemExit("the figures need matplotlib (no module named matplotlib)")
    monkeypatch.setattr(study_main, "main", broken)
    with pytest.warns(RuntimeWarning, match=r"run python3 -m oat.study .* --seed 4"):
        summary = oat.run_experiment(TINY, str(tmp_path / "w"), jobs=1)
    assert summary.runs == 4 and (tmp_path / "w" / "summary.csv").is_file()
