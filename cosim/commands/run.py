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
and SIGHUP stop it as SIGINT does (exit codes 143, 129, 130). Figures (the
default system's report, qauv.studies.run.report):
only for a system with our plant and controller (instances `plant` and
`controller` with their interfaces); the tracking summary needs the controller
only. --realtime [FACTOR] holds each step to the wall clock (qauv.cosim.engine.realtime). An application's
command may set args.outputs, outputs(plan, out) -> (observers, after): more observers of the rows (factories
for Master.run) and after(outcome), called once the run is written (qauv.studies.commands.run: --mcap, --animate).
"""
from contextlib import nullcontext
from pathlib import Path

HELP = "run a system (default: the paper's closed loop); write DIR/result.csv and figures"
#: As the `qauv` command, run in a child process of its own: an FMU that ends its process does not end the
#: command (qauv.cosim.commands.contained).
CONTAINED = True


def add_arguments(parser):
    from qauv.cosim.commands.planning import add_sensing_option
    from qauv.cosim.engine.system import COUPLINGS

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


def run(args):
    """Run the system (args.system, else args.default_system) into args.out; 0."""
    default = args.default_system
    # the report is prepared first, so that its preparation (e.g. a process importing matplotlib) overlaps the run
    prepared = default.report(args.system) if default is not None and default.report is not None else nullcontext()
    with prepared as report:
        return _run(args, default, report)


def _run(args, default, report):
    """run(), with the default system's prepared report (draw(plan, outcome, out)) or None."""
    from qauv.cosim.commands.output import check_out_dir, folder_lock, warn_if_too_large
    from qauv.cosim.commands.planning import planned
    from qauv.cosim.engine.extracted import ExtractedFMUs
    from qauv.cosim.engine.master import Master
    from qauv.cosim.engine.realtime import Pacer, summary
    from qauv.cosim.engine.row_sinks import rows_per_output
    from qauv.cosim.engine.settings import apply_settings, refuse_repeats, set_input_table, set_parameter
    from qauv.cosim.progress import MissionProgress, ProgressBar
    from qauv.fmus.packaging.cache import cache_root

    options = ([(f"--type {args.type}", f"controller.controller_type={args.type}")] if args.type else []) + \
        (current_settings(args.current) if args.current is not None else []) + \
        [(f"--set {text}", text) for text in args.set]
    refuse_repeats(options)
    settings = [text for _, text in options]

    def change(system):
        apply_settings(system, args.stop_time, args.step, args.coupling)
        if args.sensing is not None:  # the sensors check their periods against the step they are stepped with
            set_parameter(system, f"sensors.communication_step={system.step!r}")
        apply_settings(system, parameters=settings)
        for text in args.inputs:
            set_input_table(system, text)

    pacer = None if args.realtime is None else Pacer(args.realtime)
    check_out_dir(args.out)
    ocean = "--current" if args.current is not None else args.ocean
    plan = planned(args.system, default, ocean, change, sensing=args.sensing)
    every = 1 if args.output_interval is None else rows_per_output(args.output_interval, plan.step)
    unpacked = ExtractedFMUs(cache_root() / "extracted").unpacked(plan)
    args.out.mkdir(parents=True, exist_ok=True)
    with folder_lock(args.out, "run"):
        warn_if_too_large(plan, args.out, every)
        if default is not None and default.clear is not None:
            default.clear(args.out)
        outputs, after = args.outputs(plan, args.out) if getattr(args, "outputs", None) else ((), None)
        bar = ProgressBar()
        described = default.description if default is not None else None
        if args.sensing is not None and described is not None:
            described += f", sensing suite {args.sensing}"
        provenance = {"system": described if args.system is None else str(args.system)}
        master = Master(plan)
        master.pacer = pacer
        observe = getattr(report, "observe", None)  # the report's observers of every row, instead of the rows
        try:
            outcome = master.run(args.out / "result.csv", MissionProgress(bar, plan.start_time, plan.stop_time),
                                 provenance, keep=observe is None and report is not None, unpacked=unpacked,
                                 output_interval=args.output_interval,
                                 observers=[*outputs, *(observe(plan) if observe else ())])
        finally:
            bar.close()
        print(f"wrote {outcome.path} and {args.out / 'run.json'}")
        if pacer is not None:
            print(summary(pacer.statistics()))
        if outcome.ended_by:
            print(f"ended early: {outcome.ended_by}")
        if report is not None:
            report(plan, outcome, args.out)
        if after is not None:
            after(outcome)
    return 0


def current_settings(text):
    """The settings of `--current SPEED[@DIRECTION]`: a constant current (ocean.V_c_mean in m/s,
    ocean.beta_c_mean in rad from DIRECTION in degrees), as (option, "INSTANCE.NAME=VALUE") pairs.

    Raises
    ------
    qauv.errors.ConfigurationError
        Not SPEED[@DIRECTION], a speed that is not a finite number >= 0 m/s or a direction that is not finite.
    """
    import math

    from qauv.errors import ConfigurationError

    speed, at, direction = text.partition("@")
    try:
        values = float(speed), float(direction) if at else 0.0
    except ValueError:
        values = (math.nan, math.nan)
    if not (math.isfinite(values[0]) and values[0] >= 0 and math.isfinite(values[1])):
        raise ConfigurationError(f"--current {text!r}: expected SPEED[@DIRECTION], a speed >= 0 m/s and a "
                                 "direction in degrees from north, clockwise (e.g. 0.1@90)")
    option = f"--current {text}"
    return [(option, f"ocean.V_c_mean={values[0]!r}"), (option, f"ocean.beta_c_mean={math.radians(values[1])!r}")]
