"""`qauv limit`: the thrusters' physical limit on the paper's spiral in a constant horizontal current.

At each point of one revolution, the quasi-steady trim that holds the spiral
(velocity over ground and yaw rate imposed; pitch, crab angle and the four
thrusts solved; the relative-velocity model), once with roll held at zero and
once with the roll that minimises the largest |F_i| (docs/model.md §12).
Writes DIR/limit.csv (speed, peak_thrust_zero_roll, peak_thrust_free_roll: the
largest |F_i| over the revolution, N; on a circle it does not depend on the
current's direction) and DIR/limit.png, and prints V*, the smallest speed at
which the trim needs more than F_max. Of the paper's vehicle, or of one with
other parameters (--set plant.NAME=VALUE); when that one cannot hold the spiral
even in still water, also the largest helix of the spiral's angular rate and
dive it holds (an orbit in phase with the reference there keeps a constant
distance from it).
"""
import argparse
import math
from pathlib import Path

from qauv.cosim.engine.names import did_you_mean
from qauv.cosim.engine.settings import parse_setting
from qauv.errors import ConfigurationError
from qauv.plant import PARAMETER_NAMES, ParameterError, Vehicle, VehicleParameters
from qauv.studies.analysis.limit_report import compute_limit, draw, summary, write_csv

SPEEDS = (0.0, 0.05, 0.1, 0.15, 0.2, 0.25, 0.3)  # m/s
MAX_SPEED = 0.8  # m/s: the trims pitch the vehicle by 60 deg there; beyond, they stop existing


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--speed", type=float, nargs="+", action="extend", metavar="V",
                        help="current speeds in m/s, repeatable (--speed 0 0.1 or --speed 0 --speed 0.1; "
                             "default: 0 to 0.3 in steps of 0.05)")
    parser.add_argument("--set", action="append", default=[], metavar="plant.NAME=VALUE",
                        help="a parameter of the vehicle (qauv.plant.VehicleParameters: masses, damping, BG_z, "
                             "thruster layout and limits; SI units), repeatable; default: the paper's vehicle")
    parser.add_argument("--out", type=Path, default=Path("results/limit"),
                        help="output folder (default: results/limit)")


def vehicle_from(settings: list[str]) -> Vehicle:
    """The vehicle of the paper with the --set plant.NAME=VALUE settings; one clear line when one cannot be used."""
    values = {}
    for text in settings:
        instance, name, value = parse_setting(text)
        if instance != "plant":
            raise ConfigurationError(f"--set {text!r}: qauv limit takes the plant's parameters only (plant.NAME=VALUE)")
        if name not in PARAMETER_NAMES:
            raise ConfigurationError(f"--set {text!r}: the plant has no parameter {name!r}"
                                     f"{did_you_mean(name, PARAMETER_NAMES)}")
        try:
            values[name] = float(value)
        except ValueError:
            raise ConfigurationError(f"--set {text!r}: expected a number for plant.{name}") from None
    try:
        return Vehicle(VehicleParameters(**values))
    except ParameterError as error:
        raise ConfigurationError(f"--set: {error}") from None


def run(args: argparse.Namespace) -> int:
    speeds = args.speed or list(SPEEDS)
    for v in speeds:
        if not (math.isfinite(v) and 0.0 <= v <= MAX_SPEED):
            raise ConfigurationError(f"--speed {v!r}: expected a current speed in m/s within [0, {MAX_SPEED}]")
    limit = compute_limit(speeds, vehicle_from(args.set))
    args.out.mkdir(parents=True, exist_ok=True)
    for v, zero, free in zip(limit.speeds, limit.zero_roll, limit.free_roll):
        print(f"{v:.3f} m/s: peak thrust {zero:.1f} N (roll zero), {free:.1f} N (roll free)")
    print(summary(limit))
    for path in (write_csv(limit, args.out / "limit.csv"), draw(limit, args.out / "limit.png")):
        print(f"wrote {path}")
    return 0
