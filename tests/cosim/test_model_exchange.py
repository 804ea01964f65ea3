"""Model Exchange: our plant as an FMI 2.0 Model Exchange FMU (real FMI calls through fmpy's FMU2Model, fmpy's
CVode as the independent integrator) and the master integrating Model Exchange FMUs, with a C bouncing ball
whose bounce times and time event have analytic answers (docs/model-exchange.md)."""
import ctypes
import io
import math
import os
import zipfile
from pathlib import Path

import numpy as np
import pandas
import pytest
from c_fmus import build_c_fmu
from fmi2_me_states import ALLOWED, CONTINUOUS, EVENT, INITIALIZATION, INSTANTIATED, NEXT, REACHABLE, TERMINATED
from fmpy import extract, read_model_description, simulate_fmu
from fmpy.fmi1 import FMICallException
from fmpy.fmi2 import FMU2Model, fmi2OK
from fmpy.validation import validate_fmu
from pandas.api.types import is_bool_dtype, is_numeric_dtype

from qauv.cosim.engine.master import run_system
from qauv.cosim.engine.model_exchange import ModelExchangeInstance
from qauv.cosim.engine.system import Component, System
from qauv.errors import ConfigurationError, SimulationError
from qauv.plant import STATE_NAMES, PlantSimulator, Vehicle

G, E, H0 = 9.81, 0.5, 1.0  # the ball's gravity (m/s2), restitution and drop height (m)
T_MARK = 0.35  # s, its time event
F = (20.0, 15.0, 10.0, 5.0)  # N, a constant thrust that turns and pitches the vehicle


def bounce_times(n):
    """The first n bounce times (s) of the ball dropped from H0 at rest: t1 = sqrt(2 H0 / g), then flights of
    2 e^k t1."""
    t1 = math.sqrt(2 * H0 / G)
    return t1 + 2 * t1 * np.concatenate(([0.0], np.cumsum(E ** np.arange(1, n))))


@pytest.fixture(scope="module")
def ball(tmp_path_factory):
    return build_c_fmu("me_bouncing_ball", tmp_path_factory.mktemp("ball"))


def run_ball(ball, solver, stop=3.0, parameters=None, step=0.1):
    system = System([Component("ball", ball, dict(parameters or {}), solver=solver)], start_time=0.0,
                    stop_time=stop, step=step)
    return run_system(system, None)


# -- the plant as a Model Exchange FMU ----------------------------------------------------------------------


class MEPlant:
    """Our plant instantiated for Model Exchange through fmpy's FMU2Model."""

    def __init__(self, directory, model):
        self.model = model
        self.vr = {v.name: v.valueReference for v in model.modelVariables}
        self.fmu = FMU2Model(guid=model.guid, unzipDirectory=directory,
                             modelIdentifier=model.modelExchange.modelIdentifier, instanceName="plant")
        self.fmu.instantiate()
        self.nx = model.numberOfContinuousStates

    def reach(self, state):
        if state == INSTANTIATED:
            return
        self.fmu.setupExperiment(startTime=0.0)
        self.fmu.enterInitializationMode()
        if state == INITIALIZATION:
            return
        self.fmu.exitInitializationMode()
        if state == CONTINUOUS:
            self.fmu.enterContinuousTimeMode()
        if state == TERMINATED:
            self.fmu.terminate()


@pytest.fixture(scope="module")
def me_plant_dir(plant_fmu, tmp_path_factory):
    return extract(str(plant_fmu), str(tmp_path_factory.mktemp("me_plant")))


def test_the_plant_fmu_offers_both_interfaces_and_validates(plant_fmu):
    model = read_model_description(str(plant_fmu))
    assert model.coSimulation is not None and model.modelExchange is not None
    assert model.numberOfContinuousStates == 12 and model.numberOfEventIndicators == 0
    assert [d.variable.derivative.name for d in model.derivatives] == list(STATE_NAMES)
    assert validate_fmu(str(plant_fmu)) == []


def _calls(plant):
    """The Model Exchange calls of ALLOWED with valid arguments (states written: zeros, a valid state)."""
    fmu, vr, nx = plant.fmu, plant.vr, plant.nx
    plant.buffer = np.zeros(nx)
    pointer = plant.buffer.ctypes.data_as(_double_pointer())
    return {
        "fmi2SetupExperiment": lambda: fmu.setupExperiment(startTime=0.0),
        "fmi2EnterInitializationMode": fmu.enterInitializationMode,
        "fmi2ExitInitializationMode": fmu.exitInitializationMode,
        "fmi2Terminate": fmu.terminate,
        "fmi2GetReal": lambda: fmu.getReal([vr["x"]]),
        "fmi2SetReal (an input)": lambda: fmu.setReal([vr["F1"]], [1.0]),
        "fmi2SetReal (a fixed parameter)": lambda: fmu.setReal([vr["m"]], [40.0]),
        "fmi2EnterEventMode": fmu.enterEventMode,
        "fmi2NewDiscreteStates": fmu.newDiscreteStates,
        "fmi2EnterContinuousTimeMode": fmu.enterContinuousTimeMode,
        "fmi2CompletedIntegratorStep": fmu.completedIntegratorStep,
        "fmi2SetTime": lambda: fmu.setTime(0.0),
        "fmi2SetContinuousStates": lambda: fmu.setContinuousStates(pointer, nx),
        "fmi2GetEventIndicators": lambda: fmu.getEventIndicators(pointer, 0),
        "fmi2GetContinuousStates": lambda: fmu.getContinuousStates(pointer, nx),
        "fmi2GetDerivatives": lambda: fmu.getDerivatives(pointer, nx),
        "fmi2GetNominalsOfContinuousStates": lambda: fmu.getNominalsOfContinuousStates(pointer, nx),
    }


def _double_pointer():
    return ctypes.POINTER(ctypes.c_double)


def _status(call):
    try:
        call()
    except FMICallException as refused:
        return refused.status
    return fmi2OK


@pytest.mark.parametrize("state", REACHABLE)
def test_every_model_exchange_call_is_allowed_exactly_where_the_standard_allows_it(me_plant_dir, plant_fmu, state):
    model = read_model_description(str(plant_fmu))
    for call in ALLOWED:
        plant = MEPlant(me_plant_dir, model)
        try:
            plant.reach(state)
            allowed = state in ALLOWED[call]
            got = _status(_calls(plant)[call])
            assert (got == fmi2OK) == allowed, f"{call} in {state}: status {got}, allowed: {allowed}"
        finally:
            plant.fmu.freeInstance()


def test_model_exchange_calls_move_the_state_as_the_standard_says(me_plant_dir, plant_fmu):
    model = read_model_description(str(plant_fmu))
    plant = MEPlant(me_plant_dir, model)
    calls = _calls(plant)
    state = INSTANTIATED
    try:
        for call in ("fmi2SetupExperiment", "fmi2EnterInitializationMode", "fmi2ExitInitializationMode",
                     "fmi2NewDiscreteStates", "fmi2EnterContinuousTimeMode", "fmi2SetTime",
                     "fmi2EnterEventMode", "fmi2EnterContinuousTimeMode", "fmi2Terminate"):
            assert _status(calls[call]) == fmi2OK, f"{call} in {state}"
            state = NEXT.get(call, state)
            # the next call allowed only in the new state shows where the FMU is
            probe = {EVENT: "fmi2NewDiscreteStates", CONTINUOUS: "fmi2CompletedIntegratorStep"}.get(state)
            if probe and probe != call:
                assert _status(calls[probe]) == fmi2OK, f"after {call}: not in {state}"
    finally:
        plant.fmu.freeInstance()


def test_the_derivatives_are_the_right_hand_side_that_the_rk4_integrates(me_plant_dir, plant_fmu):
    """fmi2GetDerivatives at a state and thrust is PlantSimulator.rate bit for bit (one model source); the thrust
    is saturated as in the co-simulation step, and der(<state>) reads the same."""
    model = read_model_description(str(plant_fmu))
    plant = MEPlant(me_plant_dir, model)
    state = np.array([1.0, -2.0, 3.0, 0.1, -0.2, 0.3, 0.5, -0.1, 0.2, 0.05, -0.03, 0.02])
    command = (200.0, -15.0, 10.0, 5.0)  # F1 above F_max: saturated
    try:
        plant.reach(CONTINUOUS)
        plant.fmu.setReal([plant.vr[f"F{i}"] for i in range(1, 5)], list(command))
        plant.fmu.setTime(2.0)
        plant.fmu.setContinuousStates(state.ctypes.data_as(_double_pointer()), 12)
        dx = np.zeros(12)
        plant.fmu.getDerivatives(dx.ctypes.data_as(_double_pointer()), 12)
        by_name = plant.fmu.getReal([plant.vr[f"der({n})"] for n in STATE_NAMES])
    finally:
        plant.fmu.freeInstance()
    expected = PlantSimulator(Vehicle()).rate(0.0, tuple(state), command)
    assert tuple(dx) == expected
    assert tuple(by_name) == expected
    # saturated: F1 = 200 N acts as F_max
    assert expected == PlantSimulator(Vehicle()).rate(0.0, tuple(state), (Vehicle().F_max,) + command[1:])


def test_a_state_the_model_refuses_is_an_error_naming_it(me_plant_dir, plant_fmu):
    model = read_model_description(str(plant_fmu))
    plant = MEPlant(me_plant_dir, model)
    state = np.zeros(12)
    state[4] = math.radians(89.5)  # pitch beyond the Euler-angle singularity's margin
    try:
        plant.reach(CONTINUOUS)
        plant.fmu.setContinuousStates(state.ctypes.data_as(_double_pointer()), 12)
        assert _status(lambda: plant.fmu.getDerivatives(np.zeros(12).ctypes.data_as(_double_pointer()), 12)) != fmi2OK
    finally:
        plant.fmu.freeInstance()


def test_a_thruster_lag_is_refused_by_the_model_exchange_interface(me_plant_dir, plant_fmu):
    model = read_model_description(str(plant_fmu))
    plant = MEPlant(me_plant_dir, model)
    try:
        plant.fmu.setReal([plant.vr["T_thruster"]], [0.1])
        plant.fmu.setupExperiment(startTime=0.0)
        plant.fmu.enterInitializationMode()
        assert _status(plant.fmu.exitInitializationMode) != fmi2OK
    finally:
        plant.fmu.freeInstance()


def _thrust_input():
    return np.array([(0.0,) + F], dtype=[("time", float)] + [(f"F{i}", float) for i in range(1, 5)])


def _cvode_against_co_simulation(plant_fmu, stop):
    """Per state: the largest difference of fmpy's CVode (rtol 1e-8) on the Model Exchange interface from the
    co-simulation plant at h = 1 ms, over its group's largest magnitude (positions, angles, velocities, rates)."""
    me = simulate_fmu(str(plant_fmu), fmi_type="ModelExchange", solver="CVode", relative_tolerance=1e-8,
                      stop_time=stop, output_interval=0.1, input=_thrust_input())
    cs = simulate_fmu(str(plant_fmu), fmi_type="CoSimulation", stop_time=stop, output_interval=0.001,
                      input=_thrust_input())[::100]
    assert np.allclose(me["time"], cs["time"])
    errors = {}
    for group in range(4):
        names = STATE_NAMES[3 * group:3 * group + 3]
        scale = max(np.max(np.abs(cs[n])) for n in names)
        errors.update({n: np.max(np.abs(me[n] - cs[n])) / scale for n in names})
    return errors


def test_cvode_on_the_model_exchange_plant_agrees_with_the_co_simulation_plant(plant_fmu):
    errors = _cvode_against_co_simulation(plant_fmu, 5.0)
    assert max(errors.values()) < 1e-5, errors


@pytest.mark.slow
def test_cvode_agrees_with_the_co_simulation_plant_over_100_s(plant_fmu):
    errors = _cvode_against_co_simulation(plant_fmu, 100.0)
    assert max(errors.values()) < 1e-5, errors


# -- the master integrating Model Exchange FMUs --------------------------------------------------------------


def test_rk4_locates_the_bounces_to_the_event_tolerance(ball):
    """RK4 is exact on the ball's parabola, so the bisection's bracket is the only error: every bounce whose
    flight is longer than the fixed step is found within the tolerance of its analytic time."""
    result = run_ball(ball, {"name": "rk4", "step": 0.01, "tolerance": 1e-10}, step=0.01).result
    count, last = _bounces(result, 6)
    assert set(count) == set(range(1, 7))
    assert np.max(np.abs(last - bounce_times(6)[count - 1])) < 1e-9
    # the time event, at a communication point here (0.35 s as the master's grid has it)
    assert abs(result["ball.mark_time"][-1] - T_MARK) < 1e-12
    assert abs(result["ball.mark_height"][-1] - (H0 - 0.5 * G * T_MARK ** 2)) < 1e-12


def _bounces(result, n):
    """(bounces so far, time of the last) at the communication points after the first and up to the n-th bounce."""
    count = np.asarray(result["ball.bounces"]).astype(int)
    rows = (count > 0) & (count <= n)
    return count[rows], np.asarray(result["ball.last_bounce"])[rows]


def test_euler_gives_its_own_discrete_answer(ball):
    """Euler's heights at steps of dt are h_n = H0 - g dt^2 n (n - 1) / 2; the bounce is where the last step's
    straight line crosses zero."""
    dt = 0.01
    result = run_ball(ball, {"name": "euler", "step": dt, "tolerance": 1e-12}, stop=0.6).result
    first = result["ball.last_bounce"][result["ball.bounces"] > 0][0]
    n = np.arange(200)
    h = H0 - G * dt ** 2 * n * (n - 1) / 2
    k = np.argmax(h <= 0) - 1  # the last step start above ground
    # the time event at T_MARK splits one step: Euler's answer from there on is from that split
    assert T_MARK < k * dt
    assert abs(first - (k * dt + h[k] / (G * k * dt))) < 1e-3 * dt
    assert first != pytest.approx(bounce_times(1)[0], abs=1e-3)


def test_cvode_finds_the_bounces(ball):
    result = run_ball(ball, {"name": "cvode", "tolerance": 1e-8}, step=0.01).result
    count, last = _bounces(result, 6)  # CVode's error grows with each bounce: 1.6e-6 s at the 8th
    assert set(count) == set(range(1, 7))
    assert np.max(np.abs(last - bounce_times(6)[count - 1])) < 1e-6
    assert abs(result["ball.mark_time"][-1] - T_MARK) < 1e-12


def test_terminate_simulation_ends_the_run_at_the_event(ball):
    run = run_ball(ball, {"name": "rk4", "step": 0.01, "tolerance": 1e-10}, parameters={"max_bounces": 3})
    assert run.ended_by is not None and run.ended_by.instance == "ball"
    t3 = bounce_times(3)[-1]
    assert abs(run.result["time"][-1] - t3) < 1e-9
    assert run.result["ball.bounces"][-1] == 3
    # the time event inside a communication step: the step ends there
    assert run.result["ball.mark_time"][-1] == T_MARK
    assert abs(run.result["ball.mark_height"][-1] - (H0 - 0.5 * G * T_MARK ** 2)) < 1e-12


@pytest.mark.parametrize("solver, message", [
    ({"name": "rk5"}, "solver 'rk5': expected one of rk4, euler, cvode"),
    ({"name": "cvode", "tolerance": 0.0}, "solver tolerance = 0.0: expected a number > 0"),
    ({"name": "rk4", "step": -1.0}, "solver step = -1.0: expected a number > 0"),
    ({"order": 2}, "solver: unknown key 'order'; expected one of name, step, tolerance"),
])
def test_bad_solvers_are_one_line_naming_the_instance_and_value(ball, solver, message):
    with pytest.raises(ConfigurationError, match=f"instance ball: .*{message}".replace("(", r"\(")
                       .replace(")", r"\)")):
        run_ball(ball, solver)


def test_an_interface_the_fmu_lacks_is_refused(ball, controller_fmu):
    system = System([Component("ball", ball, interface="co-simulation")], stop_time=1.0, step=0.1)
    with pytest.raises(ConfigurationError, match="instance ball: .* has no co-simulation interface "
                                                 r"\(it offers: model-exchange\)"):
        run_system(system, None)
    system = System([Component("c", controller_fmu, interface="model-exchange")], stop_time=1.0, step=0.1)
    with pytest.raises(ConfigurationError, match="instance c: .* has no model-exchange interface"):
        run_system(system, None)


def test_an_event_iteration_that_does_not_converge_fails_naming_the_instance_and_time(ball, tmp_path):
    """chatter = 1: fmi2NewDiscreteStates asks for new discrete states at every call of the time event at
    T_MARK; the run fails there in one line, with the rows before it in result.csv."""
    system = System([Component("ball", ball, {"chatter": 1}, solver={"name": "rk4"})], start_time=0.0,
                    stop_time=1.0, step=0.1)
    with pytest.raises(SimulationError) as failed:
        run_system(system, tmp_path / "result.csv")
    assert str(failed.value).startswith("ball: the event iteration at t = 0.35 s did not converge: "
                                        "fmi2NewDiscreteStates asked for new discrete states 100 times"), failed.value
    rows = (tmp_path / "result.csv").read_text().splitlines()
    assert np.allclose([float(row.split(",")[0]) for row in rows[1:]], [0.0, 0.1, 0.2, 0.3], rtol=0, atol=1e-12)


def test_a_failing_integration_keeps_the_rows_before_it(tmp_path, plant_fmu):
    """The plant driven into the pitch singularity: the run fails naming the instance, result.csv keeps the rows."""
    system = System([Component("plant", plant_fmu, {"theta_init": math.radians(88.0), "q_init": 1.0},
                               inputs={f"F{i}": 0.0 for i in range(1, 5)}, interface="model-exchange")],
                    stop_time=2.0, step=0.01)
    with pytest.raises(SimulationError, match="plant: "):
        run_system(system, tmp_path / "result.csv")
    rows = (tmp_path / "result.csv").read_text().splitlines()
    assert len(rows) > 1


def test_the_closed_loop_with_the_model_exchange_plant_reproduces_the_co_simulation_one(plant_fmu, controller_fmu):
    """RK4 at the co-simulation plant's step, in the order of plant/integrator.py: the same numbers, but for the
    applied thrusts at the start, which co-simulation reports as F<i>_applied_init (no step taken yet) and Model
    Exchange as the saturated command then (docs/model-exchange.md §3)."""
    from qauv.studies.scenario import paper_system

    folder = Path(plant_fmu).parent
    cs = run_system(paper_system(fmu_dir=folder, stop_time=20.0), None).result
    system = paper_system(fmu_dir=folder, stop_time=20.0)
    plant = next(c for c in system.components if c.name == "plant")
    plant.interface, plant.solver = "model-exchange", {"name": "rk4"}
    me = run_system(system, None).result
    for name in cs.names:
        first = 1 if name.endswith("_applied") else 0
        ours, theirs = np.asarray(me[name])[first:], np.asarray(cs[name])[first:]
        assert np.max(np.abs(ours - theirs)) <= 1e-9 * max(1.0, np.max(np.abs(theirs))), name
    assert np.asarray(me["plant.F1_applied"])[0] == np.asarray(me["controller.F1"])[0]


# -- the C loop's fixed-step solver -------------------------------------------------------------------------


@pytest.fixture(scope="module")
def decay(tmp_path_factory):
    return build_c_fmu("me_decay", tmp_path_factory.mktemp("decay"))


def run_decay(decay, parameters, solver=None, stop=1.0, step=0.1, result_path=None):
    system = System([Component("decay", decay, parameters, solver=solver or {"name": "rk4", "step": 0.025})],
                    start_time=0.0, stop_time=stop, step=step)
    return run_system(system, result_path)


def _rows(run):
    return {name: np.asarray(run.result[name]) for name in run.result.names}


def _python_solver(patch):
    """Have every Model Exchange instance integrated by model_exchange.py's Python solver, not the C loop's."""
    patch.setattr(ModelExchangeInstance, "_integrator", lambda self: None)


def test_the_c_solvers_rk4_is_the_discrete_answer_of_the_decay(decay):
    """Without events, x after k RK4 steps of dt is R(z)^k, R(z) = 1 + z + z^2/2 + z^3/6 + z^4/24, z = -a dt."""
    run = run_decay(decay, {"a": 2.0}, stop=1.0)
    z = -2.0 * 0.025
    R = 1 + z + z ** 2 / 2 + z ** 3 / 6 + z ** 4 / 24
    k = np.rint(np.asarray(run.result["time"]) / 0.025)
    assert np.max(np.abs(np.asarray(run.result["decay.x"]) / R ** k - 1.0)) < 1e-13
    assert list(run.result["decay.steps"]) == list(map(int, k))  # fmi2CompletedIntegratorStep after every step


@pytest.mark.parametrize("parameters", [
    {"a": 2.0},
    {"a": 2.0, "t_mark": 0.3375},  # a time event inside a communication step and inside a solver step
    {"a": 2.0, "t_mark": 0.3, "event_every": 3},  # step events, one at the time event's communication point
    {"a": 2.0, "event_every": 2, "max_steps": 23},  # terminateSimulation at a solver step inside a step
])
def test_the_c_solver_gives_the_python_solvers_rows_bit_for_bit(decay, parameters, monkeypatch):
    c_loop = run_decay(decay, parameters)
    with monkeypatch.context() as patch:
        _python_solver(patch)
        python = run_decay(decay, parameters)
    ours, theirs = _rows(c_loop), _rows(python)
    assert ours.keys() == theirs.keys()
    for name in ours:
        assert np.array_equal(ours[name], theirs[name]), name
    assert (c_loop.ended_by is None) == (python.ended_by is None) == ("max_steps" not in parameters)


def test_the_c_solver_hands_events_to_the_event_iteration(decay):
    """The time event at 0.35 s (inside the step from 0.3 s, on the solver's grid of 0.025 s) halves x there; a
    step event comes every 3 solver steps; terminateSimulation at the 23rd solver step ends the run at its time,
    23 * 0.025 = 0.575 s, inside the step from 0.5 s."""
    run = run_decay(decay, {"a": 2.0, "t_mark": 0.35, "event_every": 3, "max_steps": 23}, stop=1.0)
    rows = _rows(run)
    assert rows["decay.mark_time"][-1] == 0.35
    assert run.ended_by is not None and run.ended_by.instance == "decay"
    assert rows["time"][-1] == pytest.approx(0.575, abs=1e-12)
    assert rows["decay.steps"][-1] == 23
    assert rows["decay.events"][-1] == 1 + 23 // 3  # the time event, and a step event every third step
    exact = np.exp(-2.0 * rows["time"]) * np.where(rows["time"] >= 0.35, 0.5, 1.0)
    assert np.max(np.abs(rows["decay.x"] - exact)) < 1e-7  # RK4 at 0.025 s: error O(dt^4)


def test_a_call_that_fails_in_the_c_solver_is_one_line_naming_it(decay, tmp_path):
    with pytest.raises(SimulationError) as failed:
        run_decay(decay, {"fail_at": 0.45}, result_path=tmp_path / "result.csv")
    assert str(failed.value).startswith("decay: fmi2GetDerivatives at t = 0.45 s returned error"), failed.value
    rows = pandas.read_csv(tmp_path / "result.csv")
    assert np.allclose(rows["time"], [0.0, 0.1, 0.2, 0.3, 0.4], rtol=0, atol=1e-12)


@pytest.mark.parametrize("solver", [{"name": "rk4"}, {"name": "euler", "step": 0.0025}])
def test_the_c_solver_gives_the_python_solvers_closed_loop_bit_for_bit(plant_fmu, controller_fmu, solver, monkeypatch):
    from qauv.studies.scenario import paper_system

    def closed_loop():
        system = paper_system(fmu_dir=Path(plant_fmu).parent, stop_time=5.0)
        plant = next(c for c in system.components if c.name == "plant")
        plant.interface, plant.solver = "model-exchange", solver
        return _rows(run_system(system, None))

    ours = closed_loop()
    _python_solver(monkeypatch)
    theirs = closed_loop()
    for name in ours:
        assert np.array_equal(ours[name], theirs[name]), name


# -- other tools' Model Exchange FMUs ------------------------------------------------------------------------

REFERENCE = os.environ.get("QAUV_REFERENCE_FMUS")
#: The folder of their FMI 3.0 builds, if any.
REFERENCE3 = os.environ.get("QAUV_REFERENCE_FMUS3")


NO_REFERENCE = pytest.mark.skipif(not REFERENCE, reason="the Modelica Reference FMUs are not built here: set "
                                  "QAUV_REFERENCE_FMUS to the folder of their FMI 2.0 builds "
                                  "(docs/model-exchange.md §4)")


def _reference_fmu(name, fmi_version=2):
    folder = REFERENCE if fmi_version == 2 else REFERENCE3
    if not folder:
        pytest.skip("no FMI 3.0 builds of the Reference FMUs: set QAUV_REFERENCE_FMUS3 to their folder")
    fmu = Path(folder) / f"{name}.fmu"
    if not fmu.exists():
        pytest.skip(f"{fmu} not found")
    return fmu


def _fmusim_result(fmu, name):
    """The result the Reference FMU carries: fmusim's, forward Euler at the output step."""
    with zipfile.ZipFile(fmu) as archive:
        return pandas.read_csv(io.BytesIO(archive.read(f"extra/org.fmi-standard.fmi-ls-ref/{name}_out.csv")))


@NO_REFERENCE
@pytest.mark.parametrize("fmi_version", [2, 3])
@pytest.mark.parametrize("name, stop", [("BouncingBall", 3.0), ("Stair", 10.0), ("Dahlquist", 10.0),
                                        ("VanDerPol", 20.0), ("Feedthrough", 2.0), ("Resource", 1.0)])
def test_the_reference_fmus_agree_with_fmpy(name, stop, fmi_version):
    """Our master with CVode against fmpy's simulate_fmu with CVode on the same output grid. A run that the FMU
    ends with terminateSimulation (Stair, at 9 s) has its last row after that event iteration, as fmusim's
    result has it; fmpy stops before recording it, so that row is compared with fmusim's. FMI 2.0 and 3.0
    builds (QAUV_REFERENCE_FMUS3)."""
    fmu = _reference_fmu(name, fmi_version)
    step = 0.01 if name != "VanDerPol" else 0.1
    system = System([Component(name.lower(), fmu, interface="model-exchange",
                               solver={"name": "cvode", "tolerance": 1e-8})], start_time=0.0, stop_time=stop,
                    step=step)
    run = run_system(system, None)
    ours = run.result
    theirs = simulate_fmu(str(fmu), fmi_type="ModelExchange", solver="CVode", relative_tolerance=1e-8,
                          stop_time=stop, output_interval=step)
    outputs = [v.name for v in read_model_description(str(fmu)).modelVariables
               if v.causality == "output" and v.type in ("Real", "Integer", "Boolean", "Float64", "Int32")]
    # fmpy adds rows at events (before and after): its row of each communication point is the last at that time
    times = np.asarray(ours["time"])
    rows = np.searchsorted(theirs["time"], times + 1e-9 * max(1.0, stop), side="right") - 1
    assert np.allclose(theirs["time"][rows], times)
    compared = len(times) - (run.ended_by is not None)
    for output in outputs:
        a, b = np.asarray(ours[f"{name.lower()}.{output}"])[:compared], theirs[output][rows][:compared]
        assert np.max(np.abs(a - b)) <= 1e-6 * max(1.0, np.max(np.abs(b))), output
    if run.ended_by is not None:
        last = _fmusim_result(fmu, name).iloc[-1]
        assert times[-1] == last["time"] and name == "Stair"
        assert all(np.asarray(ours[f"{name.lower()}.{o}"])[-1] == last[o] for o in outputs)


@NO_REFERENCE
@pytest.mark.parametrize("name", ["Stair", "Dahlquist", "VanDerPol", "Feedthrough", "Resource"])
def test_the_reference_fmus_give_fmusims_results_with_euler_at_its_step(name):
    """fmusim's Model Exchange results (forward Euler at the output step) from the master's euler at that step.
    BouncingBall is not among them: fmusim handles a state event at the end of the step in which the indicator
    changed sign, the master where it locates it (docs/model-exchange.md §4)."""
    fmu = _reference_fmu(name)
    reference = _fmusim_result(fmu, name)
    times = reference["time"].to_numpy()
    system = System([Component(name.lower(), fmu, interface="model-exchange", solver={"name": "euler"})],
                    start_time=0.0, stop_time=10.0 if name == "Stair" else float(times[-1]),
                    step=float(times[1] - times[0]))
    ours = run_system(system, None).result
    assert np.allclose(np.asarray(ours["time"]), times, rtol=0, atol=1e-9)
    columns = [c for c in reference.columns[1:] if f"{name.lower()}.{c}" in ours.names]
    assert columns, reference.columns
    for column in columns:
        if not (is_numeric_dtype(reference[column]) or is_bool_dtype(reference[column])):  # a String output
            assert [str(v) for v in ours[f"{name.lower()}.{column}"]] == list(reference[column]), column
            continue
        a, b = np.asarray(ours[f"{name.lower()}.{column}"], dtype=float), reference[column].to_numpy(dtype=float)
        assert np.max(np.abs(a - b)) <= 1e-11 * max(1.0, np.max(np.abs(b))), column
