"""The options classes: construction from keyword arguments and dicts, repr, attribute access,
YAML round trips against the CLI's own defaults, and errors that name the field."""

import copy
import pickle
import textwrap

import numpy as np
import pytest

import oat

SECTIONS = {
    "random_trajectory": oat.RandomTrajectoryOptions,
    "observability": oat.ObservabilityOptions,
    "rig": oat.Calibration,
    "prior": oat.PriorStdDevs,
    "planner": oat.PlannerOptions,
    "simulation": oat.SimulationOptions,
    "estimator": oat.EstimatorOptions,
}

ALL_OPTIONS = [
    oat.ObservabilityOptions, oat.MetricOptions, oat.LandmarkModelOptions, oat.Calibration,
    oat.RigidTransform, oat.PriorStdDevs, oat.PlannerOptions, oat.SolverOptions,
    oat.MotionLimits, oat.RandomTrajectoryOptions,
    oat.SimulationOptions, oat.StereoCameraOptions, oat.LeeControllerOptions,
    oat.EstimatorOptions, oat.MsckfOptions, oat.PoseEkfOptions, oat.BatchOptions,
    oat.PropagatorOptions, oat.UpdaterOptions, oat.TriangulationOptions, oat.ExperimentOptions,
]


@pytest.mark.parametrize("section,cls", SECTIONS.items())
def test_defaults_are_the_cli_section(cli, section, cls):
    """to_yaml() of the defaults is, byte for byte, the section `oat defaults` prints."""
    printed = cli("defaults", section)
    header = "# oat defaults (docs/file_formats.md): quaternions are (x, y, z, w)\n"
    assert printed.startswith(header)
    printed = printed[len(header):]
    assert printed.startswith(section + ":\n")
    body = textwrap.dedent(printed[len(section) + 2:])
    assert cls().to_yaml().strip() == body.strip()
    assert cls.from_yaml(body) == cls()
    assert cls.section == section


@pytest.mark.parametrize("cls", ALL_OPTIONS)
def test_every_class_round_trips(cls):
    options = cls()
    assert cls(options.to_dict()) == options
    assert cls.from_yaml(options.to_yaml()) == options
    assert pickle.loads(pickle.dumps(options)) == options
    assert copy.deepcopy(options) == options
    assert repr(options).startswith(cls.__name__ + "(")
    assert cls.__doc__ and options.to_yaml.__doc__
    # The repr is Python that builds the same options.
    assert eval(repr(options), {cls.__name__: cls, "inf": float("inf")}) == options


def test_keyword_arguments_dicts_and_nested_objects():
    a = oat.PlannerOptions(method="stochastic", accel_budget=12.5,
                           solver={"max_iterations": 7}, limits=oat.MotionLimits(v_max=[1, 1, 1, 1]))
    assert a.method == "stochastic"
    assert a.accel_budget == 12.5
    assert a.solver["max_iterations"] == 7
    assert a.solver["tolerance"] == 1e-6  # the other nested fields keep their defaults
    assert a.limits["v_max"] == [1, 1, 1, 1]
    b = oat.PlannerOptions({"method": "stochastic", "accel_budget": 12.5},
                           solver={"max_iterations": 7}, limits={"v_max": [1, 1, 1, 1]})
    assert a == b
    assert "accel_budget=12.5" in repr(a)
    # numpy scalars and arrays are numbers and lists.
    c = oat.PlannerOptions(accel_budget=np.float64(12.5), limits={"v_max": np.ones(4)},
                           solver={"max_iterations": np.int64(7)}, method="stochastic")
    assert c == b
    # A seed beyond 2^63 is kept exactly.
    assert oat.RandomTrajectoryOptions(seed=2**64 - 1).seed == 2**64 - 1


def test_setting_a_field_checks_it_and_keeps_the_old_value_on_error():
    o = oat.ObservabilityOptions()
    o.window = 0.4
    assert o.window == 0.4
    o.metric = {"kind": "log_det", "marginal": True}
    assert o.metric["kind"] == "log_det" and o.metric["marginal"] is True
    with pytest.raises(oat.Error, match=r"ObservabilityOptions\.window = -1: must be > 0"):
        o.window = -1
    assert o.window == 0.4
    assert o.replace(order=3).order == 3 and o.order == 2
    assert "window" in dir(o)
    with pytest.raises(AttributeError, match="no field 'nope'"):
        o.nope


@pytest.mark.parametrize("kwargs,message", [
    ({"nope": 1}, r"PlannerOptions\.nope: unknown key \(allowed: method, "),
    ({"solver": {"max_iter": 3}}, r"PlannerOptions\.solver\.max_iter: unknown key"),
    ({"method": "best"}, r"PlannerOptions\.method = 'best': expected deterministic, stochastic or mma"),
    ({"accel_budget": "lots"}, r"PlannerOptions\.accel_budget = 'lots': expected a number"),
    ({"accel_budget": [1, 2]}, r"PlannerOptions\.accel_budget.*expected"),
    ({"accel_budget": -1}, r"PlannerOptions\.accel_budget = -1: must be >= 0"),
    ({"accel_budget": float("nan")}, r"PlannerOptions\.accel_budget"),
    ({"fix_yaw": 1}, r"PlannerOptions\.fix_yaw = '1': expected true or false"),
    ({"solver": {"max_iterations": 2.5}}, r"PlannerOptions\.solver\.max_iterations = '2\.5': expected an integer"),
    ({"limits": {"v_max": [1, 2]}}, r"PlannerOptions\.limits\.v_max"),
    ({"limits": {"v_max": object()}}, r"PlannerOptions\.limits\.v_max = <object.*cannot be read"),
])
def test_bad_options_raise_value_errors_naming_the_field(kwargs, message):
    with pytest.raises(ValueError, match=message):
        oat.PlannerOptions(**kwargs)


def test_wrong_argument_types_raise():
    with pytest.raises(oat.Error, match="PlannerOptions: expected PlannerOptions, a dict or None"):
        oat.PlannerOptions(3)
    with pytest.raises(oat.Error, match="keys must be strings"):
        oat.PlannerOptions({1: 2})
    with pytest.raises(oat.Error, match="ObservabilityOptions: expected ObservabilityOptions, a dict or None"):
        oat.ObservabilityOptions(oat.PlannerOptions())
    with pytest.raises(oat.Error, match="line 1"):
        oat.PlannerOptions.from_yaml("method: [")
    assert issubclass(oat.Error, ValueError)


def test_experiment_options_are_the_study():
    study = oat.ExperimentOptions(experiment={"trials": 3, "landmarks": [4]})
    assert study.experiment["trials"] == 3
    assert study.experiment["landmarks"] == [4]
    assert oat.ExperimentOptions.from_yaml(study.to_yaml()) == study
    assert "jobs" not in oat.experiment_configuration(study).split("methods:")[0]


def test_self_containing_values_raise_instead_of_recursing():
    loop = []
    loop.append(loop)
    with pytest.raises(oat.Error, match=r"MotionLimits\.v_max.*nested more than 32 levels"):
        oat.MotionLimits(v_max=loop)
    d = {}
    d["a"] = d
    with pytest.raises(oat.Error, match="nested more than"):
        oat.PlannerOptions(solver=d)

    class DuckOptions:  # has the methods' names but is not an options class
        to_yaml = None

        def to_dict(self):
            return self

    with pytest.raises(oat.Error, match=r"PlannerOptions\.limits = .*cannot be read"):
        oat.PlannerOptions(limits=DuckOptions())


@pytest.mark.parametrize("text", ["007", "1e3", "true", "null", "-0", "2.50", ""])
def test_string_fields_stay_strings(text):
    o = oat.SolverOptions(output_file=text)
    assert o.output_file == text and o.to_dict()["output_file"] == text
    assert oat.SolverOptions(o.to_dict()) == o


def test_non_default_values_round_trip():
    rng = np.random.default_rng(1)
    for value in [0.0, 5e-324, 1 / 3, 1e300, *rng.uniform(0, 1e3, 20)]:
        o = oat.PlannerOptions(acceleration_weight=value, accel_budget=value)
        assert oat.PlannerOptions(o.to_dict()) == o
        assert oat.PlannerOptions.from_yaml(o.to_yaml()) == o
        assert pickle.loads(pickle.dumps(o)) == o
    w = oat.PlannerOptions(acceleration_weight=-0.0)
    assert np.signbit(w.acceleration_weight) and oat.PlannerOptions(w.to_dict()) == w
    sim = oat.SimulationOptions(seed=2**63 + 5, model_file="007.xml", landmarks_per_frame=40,
                                extrinsics={"initial": {"p_IC": [0.1, 0.02, 0.0],
                                                        "q_IC": [0, 0, 0, 1]}})
    assert oat.SimulationOptions(sim.to_dict()) == sim
    assert eval(repr(sim), {"SimulationOptions": oat.SimulationOptions}) == sim


def test_null_unsets_an_optional_field():
    sim = oat.SimulationOptions(extrinsics={"initial": {"p_IC": [0.1, 0, 0]}})
    assert "initial" in sim.extrinsics
    sim.extrinsics = {"initial": None}
    assert "initial" not in sim.extrinsics  # drawn from the prior again
    assert sim == oat.SimulationOptions()


def test_shared_estimator_fields_are_given_once():
    with pytest.raises(oat.Error, match=r"EstimatorOptions\.pose_ekf\.calibrate_extrinsics: give it in the section"):
        oat.EstimatorOptions(pose_ekf={"calibrate_extrinsics": False})
    with pytest.raises(oat.Error, match=r"EstimatorOptions\.batch\.prior: give it in the section"):
        oat.EstimatorOptions(batch={"prior": {"velocity": 1}})
    o = oat.EstimatorOptions(calibrate_extrinsics=False, pose_ekf={"noise_scale": 3})
    assert oat.EstimatorOptions(o.to_dict()) == o and o.pose_ekf["noise_scale"] == 3
