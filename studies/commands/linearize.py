"""`qauv linearize`: trim the plant, linearise it (model or FMU), print the analysis, write JSON and plots.

Writes DIR/linear.json (A, B, C, D, signal names, operating point and trim
thrusts; with --fmu also the discrete-time model), DIR/bode.png (Fbar1 -> u,
Fbar2 -> w, Fbar4 -> r) and DIR/poles.png (eigenvalues of A, poles and zeros of
those transfer functions).
"""
import argparse
from pathlib import Path

from qauv.cosim.commands.output import check_out_dir
from qauv.cosim.commands.prebuild import build_stale, our_fmu
from qauv.cosim.engine.system import Component, System
from qauv.studies.analysis.linear_report import linear_report, summary, write_json, write_plots


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--speed", type=float, default=1.0, help="surge speed U in m/s (default 1)")
    parser.add_argument("--depth", type=float, default=10.0, help="depth Z in m (default 10)")
    parser.add_argument("--yaw-rate", type=float, default=0.0,
                        help="body yaw rate R in rad/s (default 0: straight cruise; else a steady turn)")
    parser.add_argument("--thruster-lag", type=float, default=0.0, metavar="T",
                        help="thruster time constant in s (default 0: ideal thrusters); T > 0 adds the four lag states")
    parser.add_argument("--current", action="store_true",
                        help="add the current (current_north, current_east, current_down in m/s) as inputs")
    parser.add_argument("--fmu", type=Path, help="linearise this plant FMU (QAUVPlant interface) at the model's "
                        "trim, by finite differences over one communication step")
    parser.add_argument("--out", type=Path, default=Path("results/linearize"),
                        help="output folder (default: results/linearize)")


def run(args: argparse.Namespace) -> int:
    check_out_dir(args.out)
    fmu = None if args.fmu is None else our_fmu(args.fmu)  # fmus/QAUVPlant.fmu: ours, without a build step
    if fmu is not None:
        build_stale(System([Component("plant", fmu)]))
    report = linear_report(args.speed, args.depth, args.yaw_rate, fmu, args.thruster_lag, args.current)
    print(summary(report))
    args.out.mkdir(parents=True, exist_ok=True)
    for path in (write_json(args.out / "linear.json", report), *write_plots(report.linear, args.out)):
        print(f"wrote {path}")
    return 0
