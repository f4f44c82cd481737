"""Checks that a run record holds every field `oat defaults` lists for the sections it uses.

    record_covers.py DEFAULTS RECORD SECTION...    # a command's record: those sections
    record_covers.py DEFAULTS RECORD --experiment  # experiment.run.yaml: sections and methods

Exits non-zero naming every missing field. Used by cli_test.sh and experiment_test.sh.
"""
import sys

import yaml


def missing(defaults, config, path):
    """The keys of `defaults` (recursively through maps) that `config` lacks."""
    out = []
    for key, value in defaults.items():
        if not isinstance(config, dict) or key not in config:
            out.append(path + str(key))
        elif isinstance(value, dict):
            out += missing(value, config[key], path + str(key) + ".")
    return out


def main(argv):
    defaults = yaml.safe_load(open(argv[1]))
    config = yaml.safe_load(open(argv[2]))["config"]
    gaps = []
    if argv[3:] == ["--experiment"]:
        # The pose EKF's own section is `oat estimate`'s; a study runs the MSCKF, and the
        # batch estimator from its own top-level `batch:` when experiment.estimators lists it.
        estimator = {k: v for k, v in defaults["estimator"].items()
                     if k not in ("pose_ekf", "batch")}
        gaps += missing(estimator, config["estimator"], "estimator.")
        if "batch" in config:
            gaps += missing(defaults["estimator"]["batch"], config["batch"], "batch.")
        for section in ("random_trajectory", "simulation"):
            gaps += missing(defaults[section], config[section], section + ".")
        for method in config["methods"]:
            if method["planner"] == "none":
                continue
            for section in ("planner", "observability"):
                gaps += missing(defaults[section], method[section],
                                method["name"] + "." + section + ".")
    else:
        for section in argv[3:]:
            gaps += missing(defaults[section], config.get(section), section + ".")
    if gaps:
        sys.exit("missing from " + argv[2] + ": " + ", ".join(gaps))


if __name__ == "__main__":
    main(sys.argv)
