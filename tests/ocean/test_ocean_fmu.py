"""Compliance of the OceanCurrent FMU: model description, the model's numbers, seed, FMU state, a host
with no Python, independent instances, bad parameters refused with fmi2Error."""
import math

import numpy as np
import pytest
from fmi_host import Slave, host_binary, initialization_errors, run_c_host, run_fmpy
from fmpy import read_model_description
from fmpy.fmi1 import FMICallException
from fmpy.validation import validate_fmu

from qauv.ocean import CurrentParameters, GaussMarkovCurrent, current_velocity

H = 0.01  # s
OUTPUTS = ("current_north", "current_east", "current_down")
PARAMETERS = {"V_c_mean": 0.5, "V_c_std": 0.2, "V_c_tau": 0.5, "V_c_min": 0.1, "V_c_max": 1.5, "beta_c_mean": 1.0,
              "beta_c_std": 0.4, "beta_c_tau": 2.0, "alpha_c": 0.1, "seed": 42}
CONTRACT = {**{n: ("output", "Real", "m/s") for n in OUTPUTS},
            **{n: ("parameter", "Real", "m/s") for n in ("V_c_mean", "V_c_std", "V_c_min", "V_c_max")},
            **{n: ("parameter", "Real", "s") for n in ("V_c_tau", "beta_c_tau")},
            **{n: ("parameter", "Real", "rad") for n in ("beta_c_mean", "beta_c_std", "alpha_c")},
            "seed": ("parameter", "Integer", None)}


def started(ocean_dir, name, parameters=PARAMETERS):
    slave = Slave(ocean_dir, name, parameters)
    slave.initialize()
    return slave


def run(slave, n, t0=0.0, h=H):
    """Outputs after each of n steps of h from t0."""
    rows = []
    for k in range(n):
        slave.step(t0 + k * h, h)
        rows.append(slave.get(OUTPUTS))
    return rows


def test_validate_fmu_reports_nothing(ocean_fmu):
    assert validate_fmu(str(ocean_fmu)) == []


def test_interface_is_the_contract(ocean_fmu):
    md = read_model_description(ocean_fmu)
    assert {v.name: (v.causality, v.type, v.unit) for v in md.modelVariables} == CONTRACT
    assert all((v.description or "").strip() for v in md.modelVariables)


def test_fmu_gives_the_numbers_of_the_model_code_at_varying_steps(ocean_dir):
    model = GaussMarkovCurrent(CurrentParameters(**{k: v for k, v in PARAMETERS.items() if k != "seed"}), 42)
    slave = started(ocean_dir, "equal")
    try:
        assert slave.get(OUTPUTS) == list(current_velocity(0.5, 1.0, 0.1))
        t = 0.0
        for h in [0.01, 0.05, 0.2, 0.01, 1.0] * 10:
            slave.step(t, h)
            model.advance(h)
            t += h
            assert slave.get(OUTPUTS) == list(model.velocity)
    finally:
        slave.free()


def test_the_same_seed_gives_the_same_current_and_another_seed_another(ocean_dir):
    sequences = []
    for i, seed in enumerate((42, 42, 43)):
        slave = started(ocean_dir, f"seed{i}", {**PARAMETERS, "seed": seed})
        try:
            sequences.append(run(slave, 100))
        finally:
            slave.free()
    assert sequences[0] == sequences[1] and sequences[0] != sequences[2]


def test_zero_std_is_a_constant_current(ocean_dir):
    slave = started(ocean_dir, "constant", {"V_c_mean": 0.3, "beta_c_mean": 1.57, "alpha_c": -0.05})
    try:
        assert run(slave, 50) == [list(current_velocity(0.3, 1.57, -0.05))] * 50
    finally:
        slave.free()


def test_restored_state_continues_the_same_sequence(ocean_dir):
    slave = started(ocean_dir, "restore")
    try:
        run(slave, 30)
        saved = slave.fmu.getFMUstate()
        first = run(slave, 50, t0=0.3)
        slave.fmu.setFMUstate(saved)
        second = run(slave, 50, t0=0.3)
        slave.fmu.freeFMUstate(saved)
    finally:
        slave.free()
    assert first == second and len(set(map(tuple, first))) == 50


def test_serialized_state_continues_the_same_sequence_in_a_fresh_instance(ocean_dir):
    slave = started(ocean_dir, "original")
    try:
        run(slave, 30)
        state = slave.fmu.serializeFMUstate(slave.fmu.getFMUstate())
        expected = run(slave, 50, t0=0.3)
    finally:
        slave.free()
    fresh = started(ocean_dir, "fresh", {"seed": 7})  # another seed and parameters: the state brings its own
    try:
        fresh.fmu.setFMUstate(fresh.fmu.deSerializeFMUstate(state))
        assert run(fresh, 50, t0=0.3) == expected
    finally:
        fresh.free()


def test_c_host_without_python_runs_the_fmu_like_fmpy(ocean_dir, tmp_path_factory):
    args = (ocean_dir, 0.0, H, 200, {}, PARAMETERS, OUTPUTS)
    c_run, py_run = run_c_host(host_binary(tmp_path_factory), *args), run_fmpy(*args)
    assert c_run.returncode == 0, c_run.log
    for name in OUTPUTS:
        assert np.array_equal(c_run.outputs[name], py_run.outputs[name]), name
    assert len(set(c_run.outputs["current_north"])) > 100


def test_instances_in_one_process_are_independent(ocean_dir):
    cases = [PARAMETERS, {**PARAMETERS, "seed": 5, "V_c_std": 0.05}]
    a, b = (started(ocean_dir, f"instance{i}", p) for i, p in enumerate(cases))
    try:
        interleaved = [[], []]
        for k in range(50):
            for rows, slave in zip(interleaved, (a, b)):
                rows += run(slave, 1, k * H)
    finally:
        a.free()
        b.free()
    solo = []
    for p in cases:
        slave = started(ocean_dir, "solo", p)
        try:
            solo.append(run(slave, 50))
        finally:
            slave.free()
    assert interleaved == solo and solo[0] != solo[1]


INVALID = [
    ({"V_c_std": -0.1}, "V_c_std = -0.1: expected >= 0 m/s"),
    ({"beta_c_std": -0.1}, "beta_c_std = -0.1: expected >= 0 rad"),
    ({"V_c_min": -0.2}, "V_c_min = -0.2: expected V_c_min >= 0 m/s"),
    ({"V_c_max": -0.2}, "V_c_max = -0.2: expected >= V_c_min = 0.0 m/s"),
    ({"V_c_min": 1.0, "V_c_max": 0.5}, "V_c_max = 0.5: expected >= V_c_min = 1.0 m/s"),
    ({"V_c_std": 0.1, "V_c_tau": 0.0}, "V_c_tau = 0.0: expected a correlation time > 0 s when V_c_std = 0.1 m/s > 0"),
    ({"beta_c_std": 0.2, "beta_c_tau": -1.0}, "beta_c_tau = -1.0: expected a correlation time > 0 s"),
    ({"V_c_mean": math.nan}, "V_c_mean = nan: expected a finite number"),
    ({"alpha_c": math.inf}, "alpha_c = inf: expected a finite number"),
]


@pytest.mark.parametrize("parameters, message", INVALID)
def test_an_unusable_parameter_is_refused_with_fmi2Error_naming_it(ocean_dir, parameters, message):
    messages = initialization_errors(ocean_dir, parameters)
    assert any(message in m for m in messages), messages


def test_after_a_refusal_the_process_runs_a_good_instance(ocean_dir):
    refused = Slave(ocean_dir, "refused", {"V_c_std": -1.0})
    with pytest.raises(FMICallException):
        refused.initialize()
    refused.free()
    slave = started(ocean_dir, "after")
    try:
        assert len(run(slave, 10)) == 10
    finally:
        slave.free()
