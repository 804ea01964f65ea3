"""Type 4's path offset under lasting saturation (controller/path_offset.py, docs/model.md §11).

Against geometry (the offset helix is the concentric helix inside), against a tracker told the inner helix, and
against the physics of a thrust-limited vehicle (`plant.limit.largest_circle`).
"""
import json
import math

import numpy as np
import pytest

from qauv.controller import OUTPUT_NAMES, ControllerGains, ReferenceParameters, Tracker, path_offset
from qauv.controller.trajectories import Helix
from qauv.plant import STATE_NAMES, Vehicle, VehicleParameters
from qauv.plant.limit import largest_circle
from qauv.studies import in_process
from qauv.studies.scenario import INITIAL_STATE

H = 0.01  # s
START = [float(INITIAL_STATE.get(f"{n}_init", 0.0)) for n in STATE_NAMES]
PATH_OFFSET = -1  # the last output


@pytest.mark.parametrize("omega", [0.031, -0.05])
def test_the_offset_of_a_helix_towards_its_turn_is_the_concentric_helix_inside_at_the_same_phase(omega):
    """Offset by d towards the centre (to the right for a turn from north towards east, so d of omega's sign),
    a helix point and its velocity are those of the helix of radius R - |d| at the same time."""
    R, d = 37.0, math.copysign(2.5, omega)
    outer, inner = Helix(R, omega, 0.1, (3.0, -4.0, 0.0)), Helix(R - abs(d), omega, 0.1, (3.0, -4.0, 0.0))
    for t in (0.0, 17.3, 101.0, 250.0):
        x, y, _, x_dot, y_dot, _ = outer.at(t)
        assert path_offset.offset_reference(x, y, x_dot, y_dot, d, omega) == pytest.approx(
            [inner.at(t)[i] for i in (0, 1, 3, 4)], rel=1e-12, abs=1e-12)


def test_the_offset_rate_balances_the_radius_given_up_against_the_along_track_lag():
    """Saturated: zero where the offset equals the lag beyond the hand position's, growing below, shrinking above,
    and over one turn period; on a line held; not saturated: d / T_o4 back towards the path."""
    speed, omega, hand, T = 1.26, 0.0314, 0.1, 50.0
    behind = lambda lag: (-lag, 0.0, -speed, 0.0)  # dx, dy, x_d_dot, y_d_dot: the vehicle lag metres behind
    rate = lambda d, lag, turn=omega, saturated=True: path_offset.offset_rate(d, *behind(lag), turn, hand, saturated, T)
    assert rate(0.4, 0.5) == pytest.approx(0.0, abs=1e-15)
    assert rate(0.2, 0.5) == pytest.approx(omega * 0.2 / (2 * math.pi), rel=1e-12)
    assert rate(0.6, 0.5) == pytest.approx(-omega * 0.2 / (2 * math.pi), rel=1e-12)
    assert rate(-0.4, 0.5, -omega) == pytest.approx(0.0, abs=1e-15)  # the other turn: the centre on the left
    assert rate(0.0, 1e3) == pytest.approx(omega * 0.5 * speed / omega / (2 * math.pi), rel=1e-12)  # R / 2 at most
    assert rate(0.7, 3.0, 0.0) == 0.0
    assert rate(0.7, 3.0, saturated=False) == -0.7 / T


def test_a_tracker_with_the_offset_set_runs_the_law_of_a_tracker_told_the_inner_helix():
    """Same state, same measurement: a Type 4 tracker on the spiral with offset d gives the virtual controls and z1
    of one on the concentric spiral of radius R - d without offset, and reports the spiral's own reference."""
    spiral, d = ReferenceParameters(), 1.5
    inner = Tracker(ControllerGains(controller_type=4, T_o4=0.0), reference=ReferenceParameters(
        ref_radius=spiral.ref_radius - d))
    inner.advance(inner.sample(0.0, START), H)
    offset = Tracker(ControllerGains(controller_type=4), reference=spiral)
    offset.restore({**json.loads(json.dumps(inner.snapshot())), "offset": d})
    a, b = offset.sample(H, START), inner.sample(H, START)
    names = ("z1_1", "z1_2", "z1_3", "u_d", "r_d", "w_d")
    picked = lambda s: [s.outputs[OUTPUT_NAMES.index(n)] for n in names]
    assert picked(a) == pytest.approx(picked(b), rel=1e-9, abs=1e-12)
    assert a.outputs[OUTPUT_NAMES.index("x_ref")] == pytest.approx(spiral.trajectory().at(H)[0], rel=1e-15)
    assert a.outputs[PATH_OFFSET] == d


def closed_loop(F_max, duration, T_o4=None, reference=None):
    """(mean |eta1 - eta1_d| of the plant over the last 200 s (m), the final path offset (m)) of the in-process
    Type 4 loop from the paper's start, plant and controller with thrusters of F_max (N)."""
    vehicle = Vehicle(VehicleParameters(F_max=F_max))
    reference = reference or ReferenceParameters()
    tracker = Tracker(ControllerGains(controller_type=4, **({} if T_o4 is None else {"T_o4": T_o4})), vehicle,
                      reference)
    steps = int(round(duration / H))
    states, _ = in_process.closed_loop(INITIAL_STATE, steps, H, tracker=tracker, vehicle=vehicle)
    times = np.arange(steps + 1) * H
    desired = np.array([reference.trajectory().at(t)[:3] for t in times.tolist()])
    error = np.linalg.norm(states[:, :3] - desired, axis=1)
    return float(error[times >= duration - 200.0].mean()), tracker.offset


@pytest.mark.slow
def test_a_vehicle_that_cannot_hold_the_spiral_orbits_inside_it_instead_of_falling_behind():
    """25-N thrusters (no study's plant): the spiral needs 28 N. Orbiting in phase on the largest helix whose
    trims fit (roll held at zero) would keep R - r from the reference; with its offset Type 4 stays within that
    (plus the hand position's delta), towards the centre; without it, it falls behind by more."""
    R, delta = ReferenceParameters().ref_radius, ControllerGains().delta
    r = largest_circle(free_roll=False, vehicle=Vehicle(VehicleParameters(F_max=25.0)))
    assert r is not None and r < R
    bound = R - r + delta
    with_offset, offset = closed_loop(25.0, 600.0)
    without, _ = closed_loop(25.0, 600.0, T_o4=0.0)
    assert with_offset < bound < without, (with_offset, bound, without)
    assert 0.0 < offset < R / 2


def test_on_a_straight_line_the_offset_stays_zero_however_long_the_command_saturates():
    """No offset shortens a line: with thrusters too weak for its speed (6 N for 1.5 m/s) the offset is held at
    its zero while the vehicle falls behind."""
    line = ReferenceParameters(reference=2, ref_speed=1.5, ref_z_rate=0.0)
    error, offset = closed_loop(6.0, 250.0, reference=line)
    assert offset == 0.0 and error > 1.0


def test_a_loop_whose_command_never_saturates_is_bit_for_bit_the_loop_without_the_offset():
    """With thrusters that never saturate (1 kN) the offset stays zero and changes nothing."""
    a, b = closed_loop(1000.0, 200.0), closed_loop(1000.0, 200.0, T_o4=0.0)
    assert a == b and a[1] == 0.0

