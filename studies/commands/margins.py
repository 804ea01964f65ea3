"""`qauv margins`: the closed loop of a controller type linearised about a steady motion, margins per channel.

Runs the loop in-process from the paper's initial state to t0, checks that it
has settled, linearises controller and plant by central differences over one
step (qauv.studies.analysis.closed_loop_linear), and gives loop-at-a-time gain, phase
and delay margins per channel, at the measurements and at the plant input
(qauv.studies.analysis.margins). Writes DIR/margins.json, DIR/nyquist.png and DIR/bode.png
(at the measurements), DIR/nyquist_input.png and DIR/bode_input.png (at the plant input).
"""
import argparse
import math
from pathlib import Path

from qauv.cosim.commands.output import check_out_dir
from qauv.errors import ConfigurationError
from qauv.studies.analysis.margins import loop_margins, summary, write_json, write_plots


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--type", type=int, default=3, dest="controller_type",
                        help="controller type 1, 2, 3 or 4 (default 3)")
    parser.add_argument("--motion", default="turn", help="turn (the paper's spiral, default), circle or line")
    parser.add_argument("--speed", type=float, default=1.0, help="the line's speed in m/s (default 1)")
    parser.add_argument("--t0", type=float, default=300.0, help="time of the linearisation in s (default 300)")
    parser.add_argument("--thruster-lag", type=float, default=0.0, metavar="T",
                        help="the plant's thruster time constant in s (default 0: ideal thrusters)")
    parser.add_argument("--out", type=Path, default=Path("results/margins"),
                        help="output folder (default: results/margins)")


def run(args: argparse.Namespace) -> int:
    if args.controller_type not in (1, 2, 3, 4):
        raise ConfigurationError(f"--type {args.controller_type!r}: expected a controller type 1, 2, 3 or 4")
    if not (math.isfinite(args.thruster_lag) and args.thruster_lag >= 0):
        raise ConfigurationError(f"--thruster-lag {args.thruster_lag!r}: expected a time constant >= 0 s")
    check_out_dir(args.out)
    result = loop_margins(args.controller_type, args.motion, args.speed, args.t0, args.thruster_lag)
    print(summary(result))
    args.out.mkdir(parents=True, exist_ok=True)
    for path in (write_json(args.out / "margins.json", result), *write_plots(result, args.out)):
        print(f"wrote {path}")
    return 0
