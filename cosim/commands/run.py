"""`qauv run`: run a co-simulated system and write DIR/result.csv, DIR/run.json and the figures.

With no SYSTEM: the default system of the `qauv` command (qauv.cli: the
paper's closed loop, the spiral, controller Type 3, the scenario's initial
state of docs/model.md, 600 s at 0.01 s, Gauss-Seidel with the controller
first), with the FMUs of the FMU folder (--fmu-dir, $QAUV_FMU_DIR, else the
user cache keyed by the sources' hash), built there when missing; --ocean adds
the ocean current (instance ocean, e.g. --set ocean.V_c_mean=0.3); --sensing
[SUITE] puts sensors and a navigation filter between plant and controller
(instances sensors and navigation, e.g. --set sensors.seed=3). SYSTEM is a
system file (.toml, see qauv.cosim.formats.system_file), an SSP archive (.ssp), an OSP configuration
(OspSystemStructure.xml), as `qauv export` writes them, or a single FMU (.fmu:
instance <file name>, its inputs from their start values, --set or --inputs).
Every FMU is extracted once into the user cache, by content, and reused by
later runs. Exit code 2: the system cannot run (nothing ran); 1: an FMU failed
(result.csv holds every row up to the failure; also when an FMU crashes or
exits the run's process, which the command runs apart, and run.json says so).
An FMU that ends the run the
FMI 2.0 way (fmi2Discard with fmi2Terminated) ends it normally, with one line
saying so. One run at a time writes into DIR (DIR/.run.lock: a second is
refused with one line naming the holder, exit code 2); a run whose result.csv
would not fit the free space of DIR is warned about before it starts; a
result that does not fit is exit code 4 with the complete rows kept; SIGTERM
and SIGHUP stop it as SIGINT does (exit codes 143, 129, 130). --realtime
[FACTOR] holds each step to the wall clock (qauv.cosim.engine.realtime).
What is written beside result.csv and run.json is the application's: its
command sets args.outputs to a RunOutputs (qauv.studies.commands.run: the
figures and the tracking summary, --mcap, --animate).
"""
from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING

from qauv.cosim.commands.planning import RunOutputs, add_sensing_option
from qauv.cosim.engine.system import COUPLINGS

if TYPE_CHECKING:
    import argparse

#: As the `qauv` command, run in a child process of its own: an FMU that ends its process does not end the
#: command (qauv.cosim.commands.contained).
CONTAINED = True


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("system", nargs="?", type=Path,
                        help="system file (.toml, .ssp, OSP .xml) or one FMU (.fmu); default: the paper's closed loop")
    parser.add_argument("--type", type=int, choices=(1, 2, 3, 4),
                        help="controller type (sets controller.controller_type; default 3)")
    parser.add_argument("--stop-time", type=float, metavar="S", help="stop time in s (default: the system's)")
    parser.add_argument("--step", type=float, metavar="H", help="communication step in s (default: the system's)")
    parser.add_argument("--coupling", choices=COUPLINGS, help="default: the system's (gauss-seidel)")
    parser.add_argument("--ocean", action="store_true",
                        help="add the ocean current (OceanCurrent.fmu, instance ocean) to the paper's closed loop")
    parser.add_argument("--current", metavar="SPEED[@DIRECTION]",
                        help="--ocean with a constant current of SPEED m/s flowing toward DIRECTION degrees from "
                             "north, clockwise (default 0), e.g. 0.1@90 (sets ocean.V_c_mean and ocean.beta_c_mean)")
    add_sensing_option(parser)
    parser.add_argument("--set", action="append", default=[], metavar="INSTANCE.NAME=VALUE",
                        help="set a parameter or hold an unconnected input, e.g. controller.delta=-0.1, "
                             "plant.F1=10 (repeatable)")
    parser.add_argument("--inputs", action="append", default=[], metavar="[INSTANCE=]FILE.csv",
                        help="feed unconnected inputs of INSTANCE from a table (columns time and input names; "
                             "INSTANCE may be left out for a single FMU; repeatable)")
    parser.add_argument("--output-interval", type=float, metavar="S",
                        help="time between two rows of result.csv in s, a multiple of the step, and the last row "
                             "(default: every step; the summary and figures still see every step)")
    parser.add_argument("--out", type=Path, default=Path("results/run"), help="output folder (default: results/run)")
    parser.add_argument("--realtime", nargs="?", type=float, const=1.0, metavar="FACTOR",
                        help="hold each step to the wall clock, FACTOR times real time (default 1.0; put SYSTEM "
                             "before it); pacing statistics in run.json (docs/hardware-in-the-loop.md)")


def run(args: argparse.Namespace) -> int:
    """Run the system (args.system, else args.default_system) into args.out, with args.outputs if set; 0."""
    with getattr(args, "outputs", None) or RunOutputs() as outputs:
        from qauv.cosim.commands.running import run_system  # inside: numpy, fmpy load after the outputs entered

        return run_system(args, outputs)
