"""`qauv limit`: the thrusters' physical limit on the paper's spiral in a constant horizontal current.

At each point of one revolution, the quasi-steady trim that holds the spiral
(velocity over ground and yaw rate imposed; pitch, crab angle and the four
thrusts solved; the relative-velocity model), once with roll held at zero and
once with the roll that minimises the largest |F_i| (docs/model.md §12).
Writes DIR/limit.csv (speed, peak_thrust_zero_roll, peak_thrust_free_roll: the
largest |F_i| over the revolution, N; on a circle it does not depend on the
current's direction) and DIR/limit.png, and prints V*, the smallest speed at
which the trim needs more than F_max.
"""
import argparse
import math
from pathlib import Path

from qauv.errors import ConfigurationError
from qauv.studies.analysis.limit_report import compute_limit, draw, summary, write_csv

SPEEDS = (0.0, 0.05, 0.1, 0.15, 0.2, 0.25, 0.3)  # m/s
MAX_SPEED = 0.8  # m/s: the trims pitch the vehicle by 60 deg there; beyond, they stop existing


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--speed", type=float, nargs="+", action="extend", metavar="V",
                        help="current speeds in m/s, repeatable (--speed 0 0.1 or --speed 0 --speed 0.1; "
                             "default: 0 to 0.3 in steps of 0.05)")
    parser.add_argument("--out", type=Path, default=Path("results/limit"),
                        help="output folder (default: results/limit)")


def run(args: argparse.Namespace) -> int:
    speeds = args.speed or list(SPEEDS)
    for v in speeds:
        if not (math.isfinite(v) and 0.0 <= v <= MAX_SPEED):
            raise ConfigurationError(f"--speed {v!r}: expected a current speed in m/s within [0, {MAX_SPEED}]")
    limit = compute_limit(speeds)
    args.out.mkdir(parents=True, exist_ok=True)
    for v, zero, free in zip(limit.speeds, limit.zero_roll, limit.free_roll):
        print(f"{v:.3f} m/s: peak thrust {zero:.1f} N (roll zero), {free:.1f} N (roll free)")
    print(summary(limit))
    for path in (write_csv(limit, args.out / "limit.csv"), draw(limit, args.out / "limit.png")):
        print(f"wrote {path}")
    return 0
