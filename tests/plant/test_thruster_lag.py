"""First-order thruster lag: the step response, the surge it drives, the limits, and what is refused.

F_i' = (sat(F_c,i) - F_i) / T from F_i(0) = 0 has the solution F_c (1 - e^(-t/T)) for a step F_c; RK4
multiplies the distance to the target by R(-h/T) = 1 - z + z^2/2 - z^3/6 + z^4/24 (z = h/T) per step, within
z^5 / 120 of e^(-z), so the error after k steps is below k z^5 / 120 |F_c|.
"""
import math

import numpy as np
import pytest

from qauv.plant import PlantSimulator, StepError, VehicleParameters

P = VehicleParameters()
H = 0.01  # s
LEVEL = (0.0,) * 12


def lagged_run(commands, T, duration, n_substeps=1, state=LEVEL):
    """(times, states (n+1, 12), applied thrusts (n+1, 4)) under commands(t) (N) with the lag T (s)."""
    sim = PlantSimulator(state=state, n_substeps=n_substeps, T_thruster=T)
    states, applied = [sim.state], [sim.F_applied]
    for k in range(round(duration / H)):
        sim.step(commands(k * H), H, k * H)
        states.append(sim.state)
        applied.append(sim.F_applied)
    return H * np.arange(len(states)), np.array(states), np.array(applied)


@pytest.mark.parametrize("T, n_substeps", [(0.1, 1), (0.5, 1), (0.02, 4)])
def test_step_response_is_first_order_to_rk4_error(T, n_substeps):
    command = (12.0, -7.5, 30.0, 55.0)  # the last saturates: its target is F_max = 40 N
    target = np.array([12.0, -7.5, 30.0, 40.0])
    t, _, F = lagged_run(lambda _: command, T, 1.0, n_substeps)
    z = H / n_substeps / T
    bound = (t / H * n_substeps)[:, None] * z**5 / 120 * np.abs(target) + 1e-13
    assert np.all(np.abs(F - target * (1 - np.exp(-t / T))[:, None]) <= bound)


def test_lagged_thrust_drives_surge_as_the_two_first_order_systems_in_series():
    """Equal thrust on the four thrusters from rest, level: pure surge, m1 u' = -d1 u + 4 cos(alpha) F(t) with
    F = F_c (1 - e^(-bt)), b = 1/T: u = K/a (1 - e^(-at)) - K/(a - b) (e^(-bt) - e^(-at)), a = d1/m1,
    K = 4 cos(alpha) F_c / m1. The RK4 error is of order t h^4 max(a, b)^5 K / a."""
    T, Fc = 0.3, 20.0
    t, states, _ = lagged_run(lambda _: (Fc,) * 4, T, 10.0)
    m1, d1 = P.m - P.X_udot, -P.X_u
    a, b, K = d1 / m1, 1 / T, 4 * math.cos(P.alpha) * Fc / m1
    u = K / a * (1 - np.exp(-a * t)) - K / (a - b) * (np.exp(-b * t) - np.exp(-a * t))
    np.testing.assert_allclose(states[:, 6], u, rtol=0, atol=t[-1] * H**4 * b**5 * K / a)
    assert np.abs(states[:, [1, 2, 3, 4, 5, 7, 8, 9, 10, 11]]).max() < 1e-12


def test_lagged_thrust_stays_within_the_limits_under_saturating_commands():
    t, _, F = lagged_run(lambda s: tuple(80.0 * math.sin(3.0 * s + k) for k in range(4)), 0.05, 5.0)
    assert F.min() >= P.F_min and F.max() <= P.F_max
    assert F.max() > 0.99 * P.F_max and F.min() < 0.99 * P.F_min


def test_a_short_lag_approaches_the_ideal_thrusters():
    """The lag's effect on the body is of order T: the difference to ideal thrusters shrinks with T."""
    commands = lambda s: (10.0 + 5.0 * math.sin(s), 3.0, -4.0, 8.0 * math.cos(2.0 * s))
    _, ideal, _ = lagged_run(commands, 0.0, 3.0)
    gaps = [np.abs(lagged_run(commands, T, 3.0, n_substeps=4)[1] - ideal).max() for T in (0.04, 0.02, 0.01)]
    assert gaps[1] < 0.6 * gaps[0] and gaps[2] < 0.6 * gaps[1], gaps


def test_zero_time_constant_is_the_ideal_thruster():
    commands = lambda s: (12.0, -7.5, 30.0, 55.0)
    _, states, F = lagged_run(commands, 0.0, 1.0)
    sim = PlantSimulator()
    for k in range(100):
        sim.step(commands(k * H), H, k * H)
    assert tuple(states[-1]) == sim.state and tuple(F[-1]) == (12.0, -7.5, 30.0, 40.0)


@pytest.mark.parametrize("T", [-0.1, -math.inf, math.nan, math.inf])
def test_a_time_constant_that_is_not_a_finite_number_at_least_zero_is_refused(T):
    with pytest.raises(StepError, match=rf"parameter T_thruster = {T!r}: expected a time constant >= 0 s"):
        PlantSimulator(T_thruster=T)


def test_a_time_constant_rk4_cannot_follow_is_refused_and_the_state_kept():
    """RK4 is stable on the lag only for h / T <= 2.785 (the real root of R(z) = 1)."""
    sim = PlantSimulator(T_thruster=0.003)
    sim.step((5.0,) * 4, 0.005)  # h / T = 1.67: stable
    before = sim.state, sim.F_applied
    with pytest.raises(StepError, match=r"T_thruster = 0.003 s is too short for RK4 steps of 0.01 s .*"
                                        r"expected T_thruster >= 0.003591 s"):
        sim.step((5.0,) * 4, 0.01, 0.005)
    assert (sim.state, sim.F_applied) == before
    PlantSimulator(T_thruster=0.003, n_substeps=2).step((5.0,) * 4, 0.01)  # h / n_substeps / T = 1.67
