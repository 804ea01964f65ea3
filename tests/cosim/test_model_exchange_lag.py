"""QAUVPlantLag: the plant whose Model Exchange interface carries the thruster lag's four states beside the
12 body states (docs/model-exchange.md §1), through real FMI calls (fmpy's FMU2Model and CVode, the master)."""
import ctypes
import math
from pathlib import Path

import numpy as np
import pytest
from fmpy import extract, read_model_description, simulate_fmu
from fmpy.fmi2 import FMU2Model
from fmpy.validation import validate_fmu

from qauv.cosim.engine.master import run_system
from qauv.errors import SimulationError
from qauv.plant import APPLIED_NAMES, STATE_NAMES, PlantSimulator, Vehicle

T = 0.1  # s, the FMU's default thruster time constant
F = (20.0, 15.0, 10.0, 5.0)  # N, a constant thrust that turns and pitches the vehicle
STATES = STATE_NAMES + APPLIED_NAMES


def test_the_lag_plant_has_sixteen_states_and_validates(lag_plant_fmu):
    assert validate_fmu(str(lag_plant_fmu)) == []
    model = read_model_description(str(lag_plant_fmu))
    assert model.modelExchange is not None and model.coSimulation is not None
    assert model.numberOfContinuousStates == 16 and model.numberOfEventIndicators == 0
    assert [d.variable.name for d in model.derivatives] == [f"der({n})" for n in STATES]
    assert [d.variable.unit for d in model.derivatives][12:] == ["N/s"] * 4
    start = {v.name: v.start for v in model.modelVariables}
    assert float(start["T_thruster"]) == T
    # the applied thrusts are states: they depend on nothing but themselves, no input feeds through
    outputs = {o.variable.name: [d.name for d in o.dependencies] for o in model.outputs}
    assert all(outputs[n] == [n] for n in APPLIED_NAMES), outputs


@pytest.fixture(scope="module")
def lag_dir(lag_plant_fmu, tmp_path_factory):
    return extract(str(lag_plant_fmu), str(tmp_path_factory.mktemp("lag_plant")))


def _instance(lag_dir, model, parameters):
    fmu = FMU2Model(guid=model.guid, unzipDirectory=lag_dir, modelIdentifier=model.modelExchange.modelIdentifier,
                    instanceName="lag")
    fmu.instantiate()
    vr = {v.name: v.valueReference for v in model.modelVariables}
    fmu.setReal([vr[n] for n in parameters], list(parameters.values()))
    fmu.setupExperiment(startTime=0.0)
    fmu.enterInitializationMode()
    return fmu, vr


def test_the_lag_states_derivatives_are_the_right_hand_side_with_the_lag(lag_dir, lag_plant_fmu):
    """fmi2GetDerivatives is PlantSimulator.rate with T_thruster bit for bit, its last four the lag's
    (sat(F_c) - F_applied) / T_thruster; the applied thrusts read back as the states set."""
    model = read_model_description(str(lag_plant_fmu))
    fmu, vr = _instance(lag_dir, model, {})
    state = np.array([1.0, -2.0, 3.0, 0.1, -0.2, 0.3, 0.5, -0.1, 0.2, 0.05, -0.03, 0.02, 12.0, -3.0, 4.0, 25.0])
    command = (200.0, -15.0, 10.0, 5.0)  # F1 above F_max: saturated
    try:
        fmu.exitInitializationMode()
        fmu.newDiscreteStates()
        fmu.enterContinuousTimeMode()
        fmu.setReal([vr[f"F{i}"] for i in range(1, 5)], list(command))
        fmu.setTime(2.0)
        fmu.setContinuousStates(state.ctypes.data_as(ctypes.POINTER(ctypes.c_double)), 16)
        dx = np.zeros(16)
        fmu.getDerivatives(dx.ctypes.data_as(ctypes.POINTER(ctypes.c_double)), 16)
        applied = fmu.getReal([vr[n] for n in APPLIED_NAMES])
    finally:
        fmu.freeInstance()
    expected = PlantSimulator(Vehicle(), T_thruster=T).rate(2.0, tuple(state), command)
    assert tuple(dx) == expected
    vehicle = Vehicle()
    saturated = [min(max(f, vehicle.F_min), vehicle.F_max) for f in command]
    assert np.allclose(dx[12:], (np.array(saturated) - state[12:]) / T, rtol=1e-15, atol=0)
    assert applied == list(state[12:])


def test_ideal_thrusters_are_refused_by_the_lag_plants_model_exchange_interface(lag_plant_fmu):
    from qauv.cosim.engine.system import Component, System

    system = System([Component("plant", lag_plant_fmu, {"T_thruster": 0.0}, interface="model-exchange")],
                    stop_time=0.1, step=0.01)
    with pytest.raises(SimulationError, match=r"plant: fmi2ExitInitializationMode at t = 0 s returned error: .*"
                                              r"parameter T_thruster = 0\.0 s: the Model Exchange interface of "
                                              r"QAUVPlantLag has the thruster lag's 4 states"):
        run_system(system, None)


def _thrust_input():
    return np.array([(0.0,) + F], dtype=[("time", float)] + [(f"F{i}", float) for i in range(1, 5)])


def test_cvode_on_the_lag_plant_agrees_with_its_co_simulation(lag_plant_fmu):
    """fmpy's CVode (rtol 1e-8) on the 16 states against the co-simulation plant with the same lag at h = 1 ms, per
    group of three states (and the four thrusts) over the group's largest magnitude: within 1e-5."""
    me = simulate_fmu(str(lag_plant_fmu), fmi_type="ModelExchange", solver="CVode", relative_tolerance=1e-8,
                      stop_time=5.0, output_interval=0.1, input=_thrust_input())
    cs = simulate_fmu(str(lag_plant_fmu), fmi_type="CoSimulation", stop_time=5.0, output_interval=0.001,
                      input=_thrust_input())[::100]
    assert np.allclose(me["time"], cs["time"])
    groups = [STATE_NAMES[3 * g:3 * g + 3] for g in range(4)] + [APPLIED_NAMES]
    errors = {}
    for names in groups:
        scale = max(np.max(np.abs(cs[n])) for n in names)
        errors.update({n: np.max(np.abs(me[n] - cs[n])) / scale for n in names})
    assert max(errors.values()) < 1e-5, errors
    # the lag from rest: F (1 - exp(-t / T)) at t = 0.5 s
    row = int(np.argmin(np.abs(me["time"] - 0.5)))
    assert me["F1_applied"][row] == pytest.approx(F[0] * (1 - math.exp(-0.5 / T)), rel=1e-6)


def test_the_closed_loop_with_the_lag_plant_in_model_exchange_reproduces_its_co_simulation(lag_plant_fmu,
                                                                                           controller_fmu):
    """RK4 at the communication step on the 16 states, in the order of plant/integrator.py: the co-simulation
    rows to 1e-9 in every column, the applied thrusts from the start (they are states in both)."""
    from qauv.studies.scenario import paper_system

    def closed_loop(interface):
        system = paper_system(fmu_dir=Path(controller_fmu).parent, stop_time=20.0)
        plant = next(c for c in system.components if c.name == "plant")
        plant.fmu = lag_plant_fmu
        if interface == "model-exchange":
            plant.interface, plant.solver = interface, {"name": "rk4"}
        return run_system(system, None).result

    cs, me = closed_loop("co-simulation"), closed_loop("model-exchange")
    for name in cs.names:
        ours, theirs = np.asarray(me[name]), np.asarray(cs[name])
        assert np.max(np.abs(ours - theirs)) <= 1e-9 * max(1.0, np.max(np.abs(theirs))), name
    applied = np.asarray(me["plant.F1_applied"])
    assert applied[0] == 0.0 and applied[1] != np.asarray(me["controller.F1"])[0]  # lagging its command


def test_a_lag_too_short_for_the_step_is_refused_in_co_simulation_not_in_model_exchange(lag_plant_fmu):
    """The importer's solver chooses its steps in Model Exchange; co-simulation refuses RK4 steps beyond 2.785 T."""
    from qauv.cosim.engine.system import Component, System

    def run(interface):
        component = Component("plant", lag_plant_fmu, {"T_thruster": 0.002}, inputs=dict(zip(("F1", "F2"), F)),
                              interface=interface, solver={"name": "rk4", "step": 0.0005} if interface else None)
        return run_system(System([component], stop_time=0.1, step=0.01), None)

    with pytest.raises(SimulationError, match="T_thruster = 0.002 s is too short"):
        run(None)
    assert np.asarray(run("model-exchange").result["plant.F1_applied"])[-1] == pytest.approx(F[0], rel=1e-9)


def test_the_fmi3_lag_plant_validates_and_runs_as_the_fmi2_one(lag_plant_fmu, controller_fmu, tmp_path_factory):
    """Built for FMI 3.0 (docs/fmi3.md): valid, 16 continuous states, and the closed loop with it in Model Exchange
    under the master's RK4 gives the rows of the FMI 2.0 build bit for bit."""
    from qauv.fmus.packaging.build import build_fmu
    from qauv.studies.scenario import paper_system

    fmu3 = build_fmu("QAUVPlantLag", tmp_path_factory.mktemp("lag3"), fmi_version=3)
    assert validate_fmu(str(fmu3)) == []
    assert read_model_description(str(fmu3)).numberOfContinuousStates == 16

    def closed_loop(fmu):
        system = paper_system(fmu_dir=Path(controller_fmu).parent, stop_time=2.0)
        plant = next(c for c in system.components if c.name == "plant")
        plant.fmu, plant.interface, plant.solver = fmu, "model-exchange", {"name": "rk4"}
        return run_system(system, None).result

    two, three = closed_loop(lag_plant_fmu), closed_loop(fmu3)
    for name in two.names:
        assert np.array_equal(np.asarray(three[name]), np.asarray(two[name])), name
