"""Type 4's thruster-lag model and bounded lead (controller/lag.py, docs/model.md §11), against the analytic lag."""
import math

import pytest

from qauv.controller import ControllerGains, ReferenceParameters, Tracker, lag
from qauv.plant import STATE_NAMES, PlantSimulator, Vehicle
from qauv.studies.scenario import INITIAL_STATE

H = 0.01  # s
STEP = (30.0, -12.0, 5.0, 0.0)  # N


def test_the_lag_model_holding_a_command_is_the_exact_first_order_step_response():
    """T F_hat' + F_hat = F_c with F_c held from rest: F_hat(t) = F_c (1 - exp(-t / T)) at every sample."""
    T = 0.23
    thrust = (0.0,) * 4
    for k in range(1, 201):
        thrust = lag.predicted_thrust(thrust, STEP, math.exp(-H / T))
        for got, F in zip(thrust, STEP):
            assert got == pytest.approx(F * (1.0 - math.exp(-k * H / T)), rel=1e-12, abs=1e-12)


@pytest.mark.parametrize("g_lag", [1.0, 1.5, 3.0])
def test_the_lead_is_the_analytic_lead_lag_and_its_command_never_exceeds_g_lag_times_the_law(g_lag):
    """F_c = F_hat + g (F_law - F_hat) driving the lag model: F_hat = F_law / (T/g s + 1) as h -> 0.

    Continuous step response of the law's step F: F_hat = F (1 - exp(-g t / T)),
    F_c = F (1 + (g - 1) exp(-g t / T)): the command's peak is g F, at the step, whatever T.
    """
    T, h = 0.17, 1e-4
    thrust, peak = (0.0,) * 4, 0.0
    for k in range(int(round(0.5 / h))):
        command = lag.command(thrust, STEP, g_lag)
        peak = max(peak, abs(command[0]))
        thrust = lag.predicted_thrust(thrust, command, math.exp(-h / T))
        t = (k + 1) * h
        decay = math.exp(-g_lag * t / T)
        assert thrust[0] == pytest.approx(STEP[0] * (1.0 - decay), abs=STEP[0] * g_lag * h / T)
        assert thrust[1] == pytest.approx(STEP[1] * (1.0 - decay), abs=abs(STEP[1]) * g_lag * h / T)
    assert peak == pytest.approx(g_lag * STEP[0], rel=1e-12)


@pytest.mark.parametrize(("name", "value"), [("g_lag", 0.99), ("g_lag", math.nan), ("T_v4", 0.0), ("T_v4", -1.0),
                                             ("T_v4_sat", 0.0), ("T_o4", -1.0), ("L_eta1", 0.0),
                                             ("L_eta2", -0.2)])
def test_bad_lag_and_yaw_gains_are_refused_naming_the_parameter(name, value):
    with pytest.raises(ValueError, match=name):
        ControllerGains(controller_type=4, **{name: value}).validate()


def run(T_thruster, duration, **gains):
    """(mean |e| from 100 s (m), largest |F_c| over the run and from 100 s (N)) of the in-process Type 4 loop."""
    vehicle = Vehicle()
    plant = PlantSimulator(vehicle, [float(INITIAL_STATE.get(f"{n}_init", 0.0)) for n in STATE_NAMES],
                           T_thruster=T_thruster)
    tracker = Tracker(ControllerGains(controller_type=4, **gains), vehicle, ReferenceParameters())
    errors, peak, steady_peak = [], 0.0, 0.0
    for k in range(int(round(duration / H)) + 1):
        sample = tracker.sample(k * H, plant.state)
        F = sample.outputs[:4]
        peak = max(peak, *map(abs, F))
        if k * H >= 100.0:
            errors.append(math.hypot(*sample.outputs[8:11]))
            steady_peak = max(steady_peak, *map(abs, F))
        tracker.advance(sample, H)
        plant.step(F, H, k * H)
    return sum(errors) / len(errors), peak, steady_peak


@pytest.mark.slow
@pytest.mark.parametrize(("T_thruster", "T_lag"), [(0.0, 0.25), (0.05, 0.4), (0.3, None), (0.45, None)])
def test_a_wrong_lag_model_keeps_the_loop_at_the_hand_offset_with_bounded_commands(T_thruster, T_lag):
    """Thruster lags and assumed T_lag off by far (none of them a study's case): no runaway, no limit cycle."""
    steady, peak, steady_peak = run(T_thruster, 300.0, **({} if T_lag is None else {"T_lag": T_lag}))
    # the start from the paper's initial state commands up to about 70 N whatever the lag; then within F_max
    assert steady <= 0.12 and peak <= 200.0 and steady_peak <= Vehicle().F_max, (steady, peak, steady_peak)


def test_the_sway_filter_runs_at_T_v4_sat_over_a_saturated_step_and_at_T_v4_otherwise():
    """From the paper's start (saturated for its first steps): each step's v_f is the exact solution of its filter
    with the sampled v held, the time constant T_v4_sat (0.3 s, a value of no study) where the sample's command
    saturates and T_v4 where it does not; both kinds of step occur."""
    gains = ControllerGains(controller_type=4, T_v4_sat=0.3)
    vehicle = Vehicle()
    plant = PlantSimulator(vehicle, [float(INITIAL_STATE.get(f"{n}_init", 0.0)) for n in STATE_NAMES])
    tracker = Tracker(gains, vehicle, ReferenceParameters())
    h, seen = 0.01, set()
    for k in range(400):
        sample = tracker.sample(k * h, plant.state)
        before = sample.sway if tracker.sway is None else tracker.sway
        tracker.advance(sample, h)
        saturated = any(d != 0.0 for d in sample.dF)
        T = gains.T_v4_sat if saturated else gains.T_v4
        assert tracker.sway == pytest.approx(before + (sample.sway - before) * (1 - math.exp(-h / T)), rel=1e-12,
                                             abs=1e-15)
        seen.add(saturated)
        plant.step(sample.outputs[:4], h, k * h)
    assert seen == {True, False}
