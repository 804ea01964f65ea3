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
(result.csv holds every row up to the failure). An FMU that ends the run the
FMI 2.0 way (fmi2Discard with fmi2Terminated) ends it normally, with one line
saying so. Figures (the default system's report, qauv.studies.run_report):
only for a system with our plant and controller (instances `plant` and
`controller` with their interfaces); the tracking summary needs the controller
only.
"""
from contextlib import nullcontext
from pathlib import Path

HELP = "run a system (default: the paper's closed loop); write DIR/result.csv and figures"


def add_arguments(parser):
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
    parser.add_argument("--sensing", nargs="?", const="default", metavar="SUITE",
                        help="put sensors and a navigation filter between plant and controller (QAUVSensors.fmu, "
                             "QAUVNavigation.fmu): the default suite, or SUITE (docs/sensing.md)")
    parser.add_argument("--set", action="append", default=[], metavar="INSTANCE.NAME=VALUE",
                        help="set a parameter or hold an unconnected input, e.g. controller.delta=-0.1, "
                             "plant.F1=10 (repeatable)")
    parser.add_argument("--inputs", action="append", default=[], metavar="[INSTANCE=]FILE.csv",
                        help="feed unconnected inputs of INSTANCE from a table (columns time and input names; "
                             "INSTANCE may be left out for a single FMU; repeatable)")
    parser.add_argument("--out", type=Path, default=Path("results/run"), help="output folder (default: results/run)")


def run(args):
    """Run the system (args.system, else args.default_system) into args.out; 0."""
    default = args.default_system
    # the report is prepared first, so that its preparation (e.g. a process importing matplotlib) overlaps the run
    with (default.report() if default is not None and default.report is not None else nullcontext()) as report:
        return _run(args, default, report)


def _run(args, default, report):
    """run(), with the default system's prepared report (draw(plan, outcome, out)) or None."""
    from qauv.cosim.commands.output import check_out_dir
    from qauv.cosim.commands.planning import planned
    from qauv.cosim.engine.extracted import ExtractedFMUs
    from qauv.cosim.engine.master import Master
    from qauv.cosim.engine.settings import apply_settings, set_input_table, set_parameter
    from qauv.cosim.progress import ProgressBar
    from qauv.fmus.packaging.cache import cache_root

    settings = ([f"controller.controller_type={args.type}"] if args.type else []) + args.set

    def change(system):
        apply_settings(system, args.stop_time, args.step, args.coupling)
        if args.sensing is not None:  # the sensors check their periods against the step they are stepped with
            set_parameter(system, f"sensors.communication_step={system.step!r}")
        apply_settings(system, parameters=settings)
        for text in args.inputs:
            set_input_table(system, text)

    check_out_dir(args.out)
    plan = planned(args.system, default, args.ocean, change, sensing=args.sensing)
    unpacked = ExtractedFMUs(cache_root() / "extracted").unpacked(plan)
    if default is not None and default.clear is not None:
        default.clear(args.out)
    bar = ProgressBar()
    described = default.description if default is not None else None
    if args.sensing is not None and described is not None:
        described += f", sensing suite {args.sensing}"
    provenance = {"system": described if args.system is None else str(args.system)}
    try:
        outcome = Master(plan).run(args.out / "result.csv", bar, provenance, keep=True, unpacked=unpacked)
    finally:
        bar.close()
    print(f"wrote {outcome.path} and {args.out / 'run.json'}")
    if outcome.ended_by:
        print(f"ended early: {outcome.ended_by}")
    if report is not None:
        report(plan, outcome, args.out)
    return 0
