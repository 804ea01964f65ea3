"""Model Exchange in FMI 3.0 (docs/model-exchange.md §1): `qauv build --fmi-version 3` gives the plant an FMI 3.0
Model Exchange interface over the binding of the FMI 2.0 one. Checked through real FMI 3.0 calls (fmpy's
FMU3Model, simulate_fmu with CVode, our master) against the FMI 2.0 build, which tests/cosim/test_model_exchange.py
checks against the right-hand side, the co-simulation plant and analytic answers."""
import ctypes
from pathlib import Path

import numpy as np
import pytest
from fmi3_me_states import ALLOWED, CONTINUOUS, INITIALIZATION, INSTANTIATED, NOT_SUPPORTED, REACHABLE, TERMINATED
from fmi_host import host_binary, run_c_host
from fmpy import extract, read_model_description, simulate_fmu
from fmpy.fmi1 import FMICallException
from fmpy.fmi2 import FMU2Model
from fmpy.fmi3 import FMU3Model, FMU3Slave
from fmpy.validation import validate_fmu

from qauv.cosim.engine.master import run_system
from qauv.plant import STATE_NAMES
from qauv.studies.scenario import paper_system

F = (20.0, 15.0, 10.0, 5.0)  # N, a constant thrust that turns and pitches the vehicle
#: A state away from rest and trim (m, rad, m/s, rad/s), in STATE_NAMES order.
STATE = (3.0, -2.0, 1.5, 0.2, -0.3, 1.1, 0.8, -0.2, 0.1, 0.05, -0.04, 0.03)


@pytest.fixture(scope="module")
def plant3_dir(fmi3_dir, tmp_path_factory):
    return extract(str(fmi3_dir / "QAUVPlant.fmu"), str(tmp_path_factory.mktemp("me_plant3")))


@pytest.fixture(scope="module")
def plant2_dir(plant_fmu, tmp_path_factory):
    return extract(str(plant_fmu), str(tmp_path_factory.mktemp("me_plant2")))


def _pointer(array):
    return array.ctypes.data_as(ctypes.POINTER(ctypes.c_double))


def test_the_fmi3_plant_offers_both_interfaces_and_validates(fmi3_dir, plant_fmu):
    fmu = str(fmi3_dir / "QAUVPlant.fmu")
    model, model2 = read_model_description(fmu), read_model_description(str(plant_fmu))
    assert model.fmiVersion == "3.0" and model.coSimulation is not None and model.modelExchange is not None
    assert model.modelExchange.modelIdentifier == model.coSimulation.modelIdentifier == "QAUVPlant"
    assert model.numberOfContinuousStates == 12 and model.numberOfEventIndicators == 0
    assert [d.variable.derivative.name for d in model.derivatives] == list(STATE_NAMES)
    assert [d.variable.name for d in model.derivatives] == [d.variable.name for d in model2.derivatives]
    assert validate_fmu(fmu) == []


@pytest.mark.parametrize("name", ["QAUVController", "OceanCurrent"])
def test_fmus_without_continuous_states_stay_co_simulation_only(fmi3_dir, name):
    assert read_model_description(str(fmi3_dir / f"{name}.fmu")).modelExchange is None


def _me_instance(cls, directory, model, **instantiate):
    fmu = cls(guid=model.guid, unzipDirectory=directory, modelIdentifier=model.modelExchange.modelIdentifier,
              instanceName="plant")
    fmu.instantiate(**instantiate)
    return fmu


def _derivatives_at(fmu, model, fmi3):
    """der(x) at STATE under the thrust F, at t = 0.5 s, in continuous-time mode."""
    vr = {v.name: v.valueReference for v in model.modelVariables}
    set_real = fmu.setFloat64 if fmi3 else fmu.setReal
    if fmi3:
        fmu.enterInitializationMode(startTime=0.0)
    else:
        fmu.setupExperiment(startTime=0.0)
        fmu.enterInitializationMode()
    set_real([vr[f"F{i}"] for i in range(1, 5)], list(F))
    fmu.exitInitializationMode()
    if fmi3:
        fmu.updateDiscreteStates()
    else:
        fmu.newDiscreteStates()
    fmu.enterContinuousTimeMode()
    fmu.setTime(0.5)
    x, dx = np.array(STATE), np.zeros(12)
    fmu.setContinuousStates(_pointer(x), 12)
    (fmu.getContinuousStateDerivatives if fmi3 else fmu.getDerivatives)(_pointer(dx), 12)
    return dx


def test_the_fmi3_derivatives_are_the_fmi2_ones(plant3_dir, plant2_dir, plant_fmu, fmi3_dir):
    model3 = read_model_description(str(fmi3_dir / "QAUVPlant.fmu"))
    model2 = read_model_description(str(plant_fmu))
    three = _me_instance(FMU3Model, plant3_dir, model3)
    two = _me_instance(FMU2Model, plant2_dir, model2)
    try:
        dx3, dx2 = _derivatives_at(three, model3, True), _derivatives_at(two, model2, False)
        assert np.array_equal(dx3, dx2) and np.all(np.isfinite(dx3)) and np.any(dx3 != 0)
        assert three.getNumberOfContinuousStates() == 12 and three.getNumberOfEventIndicators() == 0
        time_vr = next(v.valueReference for v in model3.modelVariables if v.name == "time")
        assert three.getFloat64([time_vr]) == [0.5]  # the independent variable follows fmi3SetTime
        nominals = np.zeros(12)
        three.getNominalsOfContinuousStates(_pointer(nominals), 12)
        assert np.array_equal(nominals, np.ones(12))
        assert three.completedIntegratorStep() == (False, False)
    finally:
        three.freeInstance()
        two.freeInstance()


def test_a_model_exchange_call_out_of_its_mode_is_refused_under_its_fmi3_name(plant3_dir, fmi3_dir):
    model = read_model_description(str(fmi3_dir / "QAUVPlant.fmu"))
    log = []
    fmu = _me_instance(FMU3Model, plant3_dir, model, loggingOn=True,
                       logMessage=lambda env, status, category, message: log.append(message.decode()))
    try:
        fmu.enterInitializationMode(startTime=0.0)
        fmu.exitInitializationMode()  # -> EventMode
        x = np.array(STATE)
        with pytest.raises(FMICallException):
            fmu.setContinuousStates(_pointer(x), 12)
        assert "fmi3SetContinuousStates" in log[-1] and "EventMode" in log[-1], log[-1]
        with pytest.raises(FMICallException):
            fmu.getContinuousStateDerivatives(_pointer(x), 11)
        assert "fmi3GetContinuousStateDerivatives" in log[-1] and "11" in log[-1], log[-1]
    finally:
        fmu.freeInstance()


def _reach(fmu, state):
    if state == INSTANTIATED:
        return
    fmu.enterInitializationMode(startTime=0.0)
    if state == INITIALIZATION:
        return
    fmu.exitInitializationMode()
    if state == CONTINUOUS:
        fmu.enterContinuousTimeMode()
    if state == TERMINATED:
        fmu.terminate()


def _calls3(fmu, buffer):
    """The Model Exchange calls of ALLOWED with valid arguments (states written: a valid state)."""
    pointer = _pointer(buffer)
    return {
        "fmi3EnterInitializationMode": lambda: fmu.enterInitializationMode(startTime=0.0),
        "fmi3ExitInitializationMode": fmu.exitInitializationMode,
        "fmi3Terminate": fmu.terminate,
        "fmi3EnterEventMode": fmu.enterEventMode,
        "fmi3UpdateDiscreteStates": fmu.updateDiscreteStates,
        "fmi3EnterContinuousTimeMode": fmu.enterContinuousTimeMode,
        "fmi3CompletedIntegratorStep": fmu.completedIntegratorStep,
        "fmi3SetTime": lambda: fmu.setTime(0.0),
        "fmi3SetContinuousStates": lambda: fmu.setContinuousStates(pointer, 12),
        "fmi3GetEventIndicators": lambda: fmu.getEventIndicators(pointer, 0),
        "fmi3GetContinuousStates": lambda: fmu.getContinuousStates(pointer, 12),
        "fmi3GetContinuousStateDerivatives": lambda: fmu.getContinuousStateDerivatives(pointer, 12),
        "fmi3GetNominalsOfContinuousStates": lambda: fmu.getNominalsOfContinuousStates(pointer, 12),
    }


@pytest.mark.parametrize("state", REACHABLE)
def test_every_fmi3_model_exchange_call_is_allowed_exactly_where_the_standard_allows_it(plant3_dir, fmi3_dir,
                                                                                       state):
    model = read_model_description(str(fmi3_dir / "QAUVPlant.fmu"))
    for call in ALLOWED:
        log = []
        fmu = _me_instance(FMU3Model, plant3_dir, model, loggingOn=True,
                           logMessage=lambda env, status, category, message, log=log: log.append(message.decode()))
        try:
            _reach(fmu, state)
            allowed = state in ALLOWED[call] and (call, state) not in NOT_SUPPORTED
            buffer = np.array(STATE)
            try:
                _calls3(fmu, buffer)[call]()
                ok = True
            except FMICallException:
                ok = False
            assert ok == allowed, f"{call} in {state}: {'ok' if ok else log[-1:]}, allowed: {allowed}"
            if not ok and state not in ALLOWED[call]:
                assert f"{call} is not allowed in state {state}" in log[-1], log[-1]
        finally:
            fmu.freeInstance()


def test_a_co_simulation_instance_refuses_the_model_exchange_calls(plant3_dir, fmi3_dir):
    model = read_model_description(str(fmi3_dir / "QAUVPlant.fmu"))
    log = []
    fmu = FMU3Slave(guid=model.guid, unzipDirectory=plant3_dir, modelIdentifier="QAUVPlant", instanceName="cs")
    fmu.instantiate(loggingOn=True, logMessage=lambda env, status, category, message: log.append(message.decode()))
    try:
        fmu.enterInitializationMode(startTime=0.0)
        fmu.exitInitializationMode()
        dx = np.zeros(12)
        call = fmu.dll.fmi3GetContinuousStateDerivatives
        call.argtypes, call.restype = [ctypes.c_void_p, ctypes.c_void_p, ctypes.c_size_t], ctypes.c_int
        assert call(fmu.component, dx.ctypes.data, 12) == 3  # fmi3Error
        assert "fmi3GetContinuousStateDerivatives is a Model Exchange function" in log[-1], log[-1]
    finally:
        fmu.freeInstance()


def test_fmpy_integrates_the_fmi3_plant_as_the_fmi2_one(fmi3_dir, plant_fmu):
    """fmpy's CVode (rtol 1e-8) on both Model Exchange builds: every row equal."""
    thrust = np.array([(0.0,) + F], dtype=[("time", float)] + [(f"F{i}", float) for i in range(1, 5)])
    results = [simulate_fmu(str(fmu), fmi_type="ModelExchange", solver="CVode", relative_tolerance=1e-8,
                            stop_time=5.0, output_interval=0.1, input=thrust)
               for fmu in (fmi3_dir / "QAUVPlant.fmu", plant_fmu)]
    assert results[0].dtype.names == results[1].dtype.names and len(results[0]) == 51
    for column in results[0].dtype.names:
        assert np.array_equal(results[0][column], results[1][column]), column
    assert np.max(np.abs(results[0]["x"])) > 1.0  # it moved


@pytest.mark.parametrize("solver", [{"name": "rk4"}, {"name": "cvode", "tolerance": 1e-8}])
def test_the_master_runs_the_fmi3_model_exchange_plant_as_the_fmi2_one(fmi3_dir, plant_fmu, controller_fmu, solver):
    """The closed loop with the FMI 3.0 Model Exchange plant beside the FMI 2.0 controller: the rows of the loop
    with the FMI 2.0 Model Exchange plant, bit for bit."""
    rows = []
    for fmu in (fmi3_dir / "QAUVPlant.fmu", Path(plant_fmu)):
        system = paper_system(fmu_dir=Path(plant_fmu).parent, stop_time=5.0)
        plant = next(c for c in system.components if c.name == "plant")
        plant.fmu, plant.interface, plant.solver = str(fmu), "model-exchange", dict(solver)
        rows.append(run_system(system, None).result)
    assert rows[0].names == rows[1].names
    for name in rows[1].names:
        assert np.array_equal(np.asarray(rows[0][name]), np.asarray(rows[1][name])), name


def test_a_c_host_integrates_the_fmi3_plant_as_the_fmi2_one(plant3_dir, plant2_dir, tmp_path_factory):
    """tests/c_host/me_host (its RK4 at 0.01 s through the Model Exchange calls) on both builds: every row
    equal, the plant moving under thrust and current."""
    inputs = {"F1": 3.0, "F2": -1.5, "F3": 2.0, "F4": 0.5, "current_north": 0.1, "current_down": -0.05}
    outputs = tuple(STATE_NAMES) + ("F1_applied",)
    runs = [run_c_host(host_binary(tmp_path_factory, version, program="me_host"), folder, 0.0, 0.01, 200, inputs,
                       {"u_init": 0.5}, outputs, extra=["nx:12"])
            for version, folder in ((3, plant3_dir), (2, plant2_dir))]
    assert runs[0].returncode == 0 and runs[1].returncode == 0, (runs[0].log, runs[1].log)
    assert np.array_equal(runs[0].times, runs[1].times) and len(runs[0].times) == 201
    for name in outputs:
        assert np.array_equal(runs[0].outputs[name], runs[1].outputs[name]), name
    assert np.ptp(runs[1].outputs["x"]) > 0.5
