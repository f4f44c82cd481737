"""python/sensitivity.py (docs/simulation.md, "Sensitivity of the estimators") on a small
study: it re-flies each run's plan as the study flew it (the ideal row reproduces the run's
final error exactly, or the script stops), and its table has a row per effect and weighting."""

import csv
import os
import subprocess
import sys

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))


def test_the_preset_rows_fly_the_whole_preset():
    # A resolved section gives every key; beside `preset:` its keys would override the
    # preset's, so the preset rows must set each of them (they once flew only the optional
    # camera fields).
    sys.path.insert(0, os.path.join(ROOT, "python"))
    import sensitivity
    import oat
    base = oat.SimulationOptions().to_dict()
    realistic = oat.SimulationOptions(preset="realistic").to_dict()
    assert oat.SimulationOptions(sensitivity.effect_section(base, realistic, "preset")) == \
        oat.SimulationOptions(preset="realistic")
    synced = oat.SimulationOptions(sensitivity.effect_section(base, realistic,
                                                              "preset_synchronised"))
    assert synced.time_offset["value"] == 0 and synced.camera["line_time"] == 0
    assert synced.outliers == realistic["outliers"] and synced.wind == realistic["wind"]
    alone = oat.SimulationOptions(sensitivity.effect_section(base, realistic, "wind"))
    assert alone.wind == realistic["wind"] and alone.outliers["share"] == 0


def test_the_sensitivity_script_reflies_the_study_and_tabulates(tmp_path):
    with open(os.path.join(ROOT, "configs", "sensitivity.yaml")) as f:
        text = f.read()
    assert "trials: 20" in text and "landmarks: [400]" in text
    config = tmp_path / "small.yaml"
    config.write_text(text.replace("trials: 20", "trials: 2").replace("[400]", "[20]"))
    done = subprocess.run(
        [sys.executable, os.path.join(ROOT, "python", "sensitivity.py"), str(config), "-o",
         str(tmp_path / "out"), "--effects", "ideal,blur,time_offset", "--time-offset"],
        capture_output=True, text=True)
    assert done.returncode == 0, done.stderr
    with open(tmp_path / "out" / "sensitivity.csv") as f:
        rows = list(csv.DictReader(f))
    # 2 trials x 2 methods: ideal once; blur without and with blur-aware weighting; the time
    # offset with t_d ignored and estimated (--time-offset, issue 32).
    assert len(rows) == 4 * 5
    assert {(r["effect"], r["blur_aware"], r["t_d_estimated"]) for r in rows} == {
        ("ideal", "0", "0"), ("blur", "0", "0"), ("blur", "1", "0"), ("time_offset", "0", "0"),
        ("time_offset", "0", "1")}
    assert all(float(r["median_blur"]) > 0 for r in rows if r["effect"] == "blur")
    estimated = [r for r in rows if r["t_d_estimated"] == "1"]
    assert all(abs(float(r["t_d_error"])) < 5e-3 and float(r["t_d_sigma"]) > 0 for r in estimated)
    assert all(r["t_d_error"] == "nan" for r in rows if r["t_d_estimated"] == "0")
    table = (tmp_path / "out" / "sensitivity.md").read_text()
    # Five rows under the first header, then the time offset's header and a row per method.
    assert table.count("\n| ") == 5 + 1 + 2
    assert "| blur | yes | no |" in table and "| time_offset | no | yes |" in table
    assert "mean NEES t_d" in table
    assert "n = 2 trials: every point shown" in table  # below n = 5, points, not intervals
    bad = subprocess.run(
        [sys.executable, os.path.join(ROOT, "python", "sensitivity.py"), str(config), "-o",
         str(tmp_path / "bad"), "--effects", "fog"], capture_output=True, text=True)
    assert bad.returncode != 0 and "unknown effect 'fog'" in bad.stderr
