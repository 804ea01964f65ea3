"""The thrusters' physical limit (docs/model.md §12): quasi-steady trims on the spiral in a current.

Each trim is checked as an equilibrium of the plant's own equations
(`plant.dynamics.state_derivative`, the code the FMU integrates), not of the
function the trim solves.
"""
import dataclasses
import math

import pandas as pd
import pytest

from qauv.cli import main
from qauv.plant import Vehicle, VehicleParameters
from qauv.plant.dynamics import generalized_force, state_derivative
from qauv.plant.limit import SPIRAL, largest_circle, peak_thrust, revolution, trim_at

#: The thrusts on which the paper's closed loop (Type 3, 600 s) settles in still water, N
#: (docs/robustness.md rounds them to 22.8, -8.3, 28.1, -9.4).
CLOSED_LOOP_THRUSTS = (22.7501, -8.2649, 28.1257, -9.3924)


def test_still_water_trim_is_the_closed_loop_thrusts_at_every_point():
    # the closed loop holds the hand, |delta| ahead, on the path: its own sway velocity differs from
    # the trim's by delta r = 0.003 m/s, a few mN on each thrust
    for trim in revolution(0.0, points=12):
        assert trim.F == pytest.approx(CLOSED_LOOP_THRUSTS, abs=0.01)


@pytest.mark.parametrize("speed, direction, phi", [(0.0, 0.0, 0.0), (0.1, 0.4, 0.0), (0.17, 2.5, 0.05),
                                                   (0.3, -1.0, -0.1)])
def test_each_trim_is_an_equilibrium_of_the_plant(speed, direction, phi):
    current = (speed * math.cos(direction), speed * math.sin(direction), 0.0)
    vehicle = Vehicle()
    radius, omega, dive = SPIRAL
    for lam in (0.0, 1.3, 3.9):
        trim = trim_at(lam, current, phi)
        dx = state_derivative(vehicle, trim.state, generalized_force(vehicle, trim.F), current)
        assert max(abs(a) for a in dx[6:12]) < 1e-8  # m/s^2, rad/s^2: no body acceleration
        assert dx[0:3] == pytest.approx((-radius * omega * math.sin(lam), radius * omega * math.cos(lam), dive),
                                        abs=1e-12)  # over ground: the spiral's velocity
        assert dx[3:6] == pytest.approx((0.0, 0.0, omega), abs=1e-12)  # steady roll and pitch, the spiral's yaw rate


def test_peak_does_not_depend_on_the_current_direction():
    points = 36
    reference = max(t.peak for t in revolution(0.12, 0.0, points=points))
    # a direction on the grid of points turns the revolution onto itself
    assert max(t.peak for t in revolution(0.12, 2 * math.pi * 7 / points, points=points)) == \
        pytest.approx(reference, abs=1e-9)
    # any other: the same maximum, up to the grid's resolution (the peak's curvature over 10 deg)
    assert max(t.peak for t in revolution(0.12, 1.234, points=points)) == pytest.approx(reference, abs=0.1)


def test_free_roll_never_needs_more_than_zero_roll_and_peak_grows_with_speed():
    peaks = [peak_thrust(v, points=12) for v in (0.0, 0.1, 0.2)]
    free = [peak_thrust(v, free_roll=True, points=12) for v in (0.0, 0.1, 0.2)]
    assert peaks[0] < peaks[1] < peaks[2]
    assert all(f <= p + 1e-9 for f, p in zip(free, peaks))


def test_the_largest_circle_is_where_the_trims_reach_the_thrust_limit():
    """A plant that cannot hold the spiral (heave added mass and damping and surge damping 20 % up, the
    metacentric height 15 % down: its trims need 49 N at zero roll, 45 N rolling) can hold a smaller helix at the
    spiral's angular rate and dive: the largest is where its trims need F_max exactly, larger when the roll is
    free. The nominal vehicle's is the spiral itself; with thrusters of 5 N none is found."""
    assert largest_circle(points=12) == SPIRAL[0]
    p = VehicleParameters()
    heavy = Vehicle(dataclasses.replace(p, Z_wdot=1.2 * p.Z_wdot, Z_w=1.2 * p.Z_w, X_u=1.2 * p.X_u,
                                        BG_z=0.85 * p.BG_z))
    _, omega, dive = SPIRAL
    radii = {}
    for free_roll in (False, True):
        radii[free_roll] = r = largest_circle(free_roll, heavy, points=12)
        assert r is not None and r < SPIRAL[0]
        assert peak_thrust(0.0, free_roll, heavy, (r - 0.01, omega, dive), points=12) < heavy.F_max
        assert peak_thrust(0.0, free_roll, heavy, (r + 0.01, omega, dive), points=12) > heavy.F_max
    assert radii[False] < radii[True]
    assert largest_circle(vehicle=Vehicle(dataclasses.replace(p, F_max=5.0)), points=12) is None


@pytest.mark.slow
def test_limit_command_writes_the_table_and_v_star(tmp_path, capsys):
    assert main(["limit", "--speed", "0.1", "--speed", "0.2", "--out", str(tmp_path)]) == 0  # repeats add up
    table = pd.read_csv(tmp_path / "limit.csv")
    assert list(table.columns) == ["speed", "peak_thrust_zero_roll", "peak_thrust_free_roll"]
    assert table["peak_thrust_zero_roll"].tolist() == pytest.approx([peak_thrust(0.1), peak_thrust(0.2)], rel=1e-12)
    assert (tmp_path / "limit.png").stat().st_size > 0
    printed = capsys.readouterr().out
    v_star = float(printed.split("V* (roll held at zero): ")[1].split(" m/s")[0])
    assert peak_thrust(v_star - 0.002) < Vehicle().F_max < peak_thrust(v_star + 0.002)


@pytest.mark.slow
def test_limit_of_another_vehicle_names_the_largest_helix_it_holds(tmp_path, capsys):
    """--set plant.NAME=VALUE: the trims of that vehicle; one that cannot hold the spiral in still water gets,
    instead of V*, the largest helix it holds (largest_circle's radius, both rolls)."""
    settings = {"Z_wdot": -47.5, "Z_w": -93.3, "X_u": -29.2, "BG_z": 0.17}
    arguments = [a for name, value in settings.items() for a in ("--set", f"plant.{name}={value}")]
    assert main(["limit", "--speed", "0", *arguments, "--out", str(tmp_path)]) == 0
    heavy = Vehicle(VehicleParameters(**settings))
    table = pd.read_csv(tmp_path / "limit.csv")
    assert table["peak_thrust_zero_roll"].tolist() == pytest.approx([peak_thrust(0.0, vehicle=heavy)], rel=1e-12)
    printed = capsys.readouterr().out
    for label, free_roll in (("roll held at zero", False), ("roll free", True)):
        line = printed.split(f"V* ({label}): ")[1].splitlines()[0]
        assert line.startswith("none: still water already needs more than 40 N")
        radius = float(line.split("has radius ")[1].split(" m")[0])
        assert radius == pytest.approx(largest_circle(free_roll, heavy), abs=1e-3)


@pytest.mark.parametrize("setting, message", [
    ("plant.mass=41", "the plant has no parameter 'mass'"),
    ("controller.delta=0.2", "takes the plant's parameters only"),
    ("plant.m=heavy", "expected a number for plant.m"),
    ("plant.m=-1", "parameter m = -1.0: expected m > 0"),
])
def test_limit_refuses_a_setting_it_cannot_use(setting, message, tmp_path, capsys):
    assert main(["limit", "--set", setting, "--out", str(tmp_path)]) == 2
    err = capsys.readouterr().err
    assert message in err and len(err.strip().splitlines()) == 1


@pytest.mark.parametrize("speed", ["-0.1", "nan", "2"])
def test_limit_refuses_a_bad_speed(speed, tmp_path, capsys):
    assert main(["limit", "--speed", speed, "--out", str(tmp_path)]) == 2
    assert "--speed" in capsys.readouterr().err
