"""The plant in a uniform ocean current: Galilean invariance, drift with the water, an analytic drift.

The expectations are mechanics anyone can check: a constant current only shifts
the frame (positions by v_c t, attitudes unchanged); an unpowered vehicle ends up
moving with the water; a level vehicle heading into a current along its axis
drifts like a first-order system with the surge time constant m1 / d1.
"""
import math

import numpy as np
import pytest

from qauv.plant import PlantSimulator, StepError, VehicleParameters
from qauv.plant.kinematics import J1

P = VehicleParameters()
H = 0.01  # s
CURRENT = (0.3, -0.4, 0.1)  # m/s, north, east, down
#: Away from level, turning and moving: every term of the dynamics is active.
START = (1.0, -2.0, 3.0, 0.2, -0.15, 0.7, 0.8, -0.2, 0.1, 0.3, -0.2, 0.25)


def thrust(t):
    """A thrust history (N) that keeps the vehicle manoeuvring, one thruster saturating at times."""
    return (10.0 + 8.0 * math.sin(0.7 * t), -5.0 + 30.0 * math.cos(0.3 * t), 20.0 * math.sin(1.1 * t),
            45.0 * math.cos(0.5 * t))


def run(state, duration, h, current=None, thrusts=thrust):
    """States (n+1, 12) of a PlantSimulator run under `thrusts(t)` held over each step."""
    sim = PlantSimulator(state=state)
    states = [sim.state]
    for k in range(round(duration / h)):
        sim.step(thrusts(k * h), h, k * h, current)
        states.append(sim.state)
    return np.array(states)


def moving_with_the_water(state, current):
    """`state` with the body-frame current J1^T v_c added to (u, v, w)."""
    moved = np.array(state, dtype=float)
    moved[6:9] += np.array(J1(*state[3:6])).T @ np.array(current)
    return moved


def galilean_discrepancy(duration, h):
    """Largest |eta1_B - eta1_A - v_c t| (m) and |eta2_B - eta2_A| (rad) over a run A in still water and
    a run B started moving with the water in the current CURRENT, both under the same thrust."""
    a = run(START, duration, h)
    b = run(moving_with_the_water(START, CURRENT), duration, h, CURRENT)
    t = h * np.arange(len(a))[:, None]
    return (np.abs(b[:, :3] - a[:, :3] - t * np.array(CURRENT)).max(), np.abs(b[:, 3:6] - a[:, 3:6]).max())


def test_a_constant_current_only_shifts_positions_by_v_c_t():
    """Run B differs from run A by integration error only: small, and it falls as h^4 (RK4) when h halves."""
    position, attitude = galilean_discrepancy(20.0, 2 * H)
    position_fine, attitude_fine = galilean_discrepancy(20.0, H)
    assert position < 1e-6 and attitude < 1e-6, (position, attitude)
    # fourth order: a factor 16; at least 8 leaves room for the rounding floor
    assert position_fine < position / 8 and attitude_fine < attitude / 8, \
        (position, position_fine, attitude, attitude_fine)


def test_the_body_velocities_of_the_run_in_the_current_are_those_of_still_water_plus_the_water():
    a = run(START, 10.0, H)
    b = run(moving_with_the_water(START, CURRENT), 10.0, H, CURRENT)
    expected = np.array([moving_with_the_water(x, CURRENT)[6:9] for x in a])
    assert np.abs(b[:, 6:9] - expected).max() < 1e-6
    np.testing.assert_allclose(b[:, 9:], a[:, 9:], rtol=0, atol=1e-6)


@pytest.mark.parametrize("current", [(0.5, 0.0, 0.0), (0.2, -0.7, 0.15), (-0.4, 0.3, -0.2)])
def test_unpowered_vehicle_from_rest_drifts_to_the_current(current):
    """Zero thrust: the relative velocity decays (damping), so J1 nu1 -> v_c. The slowest decay is the surge
    time constant m1 / d1 = 1.68 s; after 60 s that leaves e^-36 of the initial 1 m/s."""
    states = run((0.0, 0.0, 5.0, 0.1, -0.1, 0.8, 0, 0, 0, 0, 0, 0), 60.0, H, current, thrusts=lambda t: (0.0,) * 4)
    final = states[-1]
    ned_velocity = np.array(J1(*final[3:6])) @ final[6:9]
    np.testing.assert_allclose(ned_velocity, current, rtol=0, atol=1e-9)
    np.testing.assert_allclose(final[9:], 0.0, atol=1e-9)


def test_level_vehicle_heading_into_the_current_drifts_as_the_surge_first_order_system():
    """psi = 0, level, at rest, current V along north: only surge moves. m1 u_r' = -d1 u_r with u_r(0) = -V:
    u(t) = V (1 - e^(-a t)) and x(t) = V t - (V / a) (1 - e^(-a t)), a = d1 / m1. Each RK4 step errs by at
    most (a h)^5 / 120 of |u_r| <= V, so u errs by less than t a^5 h^4 V / 120 and x by less than t times that."""
    V, duration = 0.6, 20.0
    states = run((0.0,) * 12, duration, H, (V, 0.0, 0.0), thrusts=lambda t: (0.0,) * 4)
    a = -P.X_u / (P.m - P.X_udot)
    t = H * np.arange(len(states))
    u_bound = duration * a**5 * H**4 * V / 120
    np.testing.assert_allclose(states[:, 6], V * (1 - np.exp(-a * t)), rtol=0, atol=u_bound)
    np.testing.assert_allclose(states[:, 0], V * t - V / a * (1 - np.exp(-a * t)), rtol=0, atol=duration * u_bound)
    assert np.abs(states[:, [1, 2, 3, 4, 5, 7, 8, 9, 10, 11]]).max() == 0.0


def test_zero_current_is_still_water_bit_for_bit():
    assert np.array_equal(run(START, 2.0, H, (0.0, 0.0, 0.0)), run(START, 2.0, H))


def test_a_current_that_makes_the_state_non_finite_is_refused_and_the_state_kept():
    sim = PlantSimulator(state=START)
    sim.step(thrust(0.0), H)
    before = sim.state
    with pytest.raises(StepError, match="non-finite"):
        sim.step(thrust(H), H, H, (math.nan, 0.0, 0.0))
    assert sim.state == before
