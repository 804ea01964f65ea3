"""`qauv run`: run a co-simulated system and write DIR/result.csv and the figures.

With no SYSTEM: the paper's closed loop (the spiral, controller Type 3, the
spec section 6 initial state, 600 s at 0.01 s, Gauss-Seidel with the controller
first), with the FMUs in fmus/, built first when missing or stale.
SYSTEM is a system file (.toml, see cosim.system_file), an SSP archive (.ssp)
or an OSP configuration (OspSystemStructure.xml), as `qauv export` writes them.
Exit code 2: the system cannot run (nothing ran); 1: an FMU failed (result.csv
holds every row up to the failure). An FMU that ends the run the FMI 2.0 way
(fmi2Discard with fmi2Terminated) ends it normally, with one line saying so.
Figures: only for a system with our plant and controller (instances `plant`
and `controller` with their interfaces); the tracking summary needs the
controller only.
"""
import importlib
import shlex
import sys
from pathlib import Path

HELP = "run a system (default: the paper's closed loop); write DIR/result.csv and figures"
#: System file readers by suffix: (module, function returning a cosim.system.System).
READERS = {".toml": ("qauv.cosim.formats.system_file", "load_system"), ".ssp": ("qauv.cosim.formats.ssp", "read_ssp"),
           ".xml": ("qauv.cosim.formats.osp", "read_osp")}


def add_arguments(parser):
    from qauv.cosim.engine.plan import COUPLINGS

    parser.add_argument("system", nargs="?", type=Path,
                        help="system file (.toml, .ssp, OSP .xml); default: the paper's closed loop")
    parser.add_argument("--type", type=int, choices=(1, 2, 3),
                        help="controller type (sets controller.controller_type; default 3)")
    parser.add_argument("--stop-time", type=float, metavar="S", help="stop time in s (default: the system's)")
    parser.add_argument("--step", type=float, metavar="H", help="communication step in s (default: the system's)")
    parser.add_argument("--coupling", choices=COUPLINGS, help="default: the system's (gauss-seidel)")
    parser.add_argument("--set", action="append", default=[], metavar="INSTANCE.NAME=VALUE",
                        help="set a parameter or hold an unconnected input, e.g. controller.delta=-0.1, "
                             "plant.F1=10 (repeatable)")
    parser.add_argument("--out", type=Path, default=Path("results/run"), help="output folder (default: results/run)")


def run(args):
    from qauv.cosim.engine.master import Master
    from qauv.cosim.engine.plan import make_plan
    from qauv.cosim.studies.prebuild import build_stale
    from qauv.cosim.progress import ProgressBar
    from qauv.fmus.build import BuildError

    system = load(args.system)
    configure(system, args)
    try:
        build_stale(system)
    except BuildError as error:
        print(f"qauv run: {error}", file=sys.stderr)
        return 1
    plan = make_plan(system)
    bar = ProgressBar()
    provenance = {"command": shlex.join(["qauv", *getattr(args, "argv", ["run"])]),
                  "system": "the paper's closed loop" if args.system is None else str(args.system)}
    try:
        outcome = Master(plan).run(args.out / "result.csv", bar, provenance)
    finally:
        bar.close()
    print(f"wrote {outcome.path} and {args.out / 'run.json'}")
    if outcome.ended_by:
        print(f"ended early: {outcome.ended_by}")
    report(plan, outcome, args.out)
    return 0


def load(path):
    """The System of `path` (by suffix, see READERS), or the paper's closed loop for None."""
    from qauv.cosim.errors import ConfigurationError
    from qauv.cosim.studies.scenario import paper_system

    if path is None:
        return paper_system()
    if path.suffix not in READERS:
        raise ConfigurationError(f"system file {path}: unknown kind {path.suffix!r} (expected {', '.join(READERS)})")
    module, function = READERS[path.suffix]
    return getattr(importlib.import_module(module), function)(path)


def configure(system, args):
    """Apply --stop-time, --step, --coupling, --type and --set to `system`."""
    for name in ("stop_time", "step", "coupling"):
        value = getattr(args, name)
        if value is not None:
            setattr(system, name, value)
    settings = ([f"controller.controller_type={args.type}"] if args.type else []) + args.set
    for text in settings:
        set_parameter(system, text)


def set_parameter(system, text):
    """Apply one INSTANCE.NAME=VALUE (a parameter, or an input to hold); the plan checks it against the FMU."""
    from qauv.cosim.errors import ConfigurationError

    target, equals, value = text.partition("=")
    instance, dot, name = target.partition(".")
    if not (equals and dot and instance and name):
        raise ConfigurationError(f"--set {text!r}: expected INSTANCE.NAME=VALUE")
    components = {c.name: c for c in system.components}
    if instance not in components:
        raise ConfigurationError(f"--set {text!r}: no instance {instance!r} (instances: {', '.join(components)})")
    components[instance].parameters[name] = value


def report(plan, outcome, out):
    """Write the figures and print the summary line; what the system or the result's columns do not allow is skipped."""
    from qauv.cosim.studies.plots import run_figures
    from qauv.cosim.engine.results import read_result
    from qauv.cosim.studies.scenario import CONTROLLER_INTERFACE, PLANT_INTERFACE, interface_mismatch, thrust_limits
    from qauv.cosim.studies.tracking import tracking

    result = read_result(outcome.path)
    controller = interface_mismatch(plan, "controller", CONTROLLER_INTERFACE, "the QAUV controller")
    loop = interface_mismatch(plan, "plant", PLANT_INTERFACE, "the QAUV plant") or controller
    try:
        if loop:
            raise KeyError(loop)
        for path in run_figures(result, out, thrust_limits(plan)):
            print(f"wrote {path}")
    except KeyError as error:
        print(f"figures skipped: {error.args[0]}", file=sys.stderr)
    parts = [f"{outcome.sim_time:g} s simulated in {outcome.wall_time:.2f} s wall, "
             f"real-time factor {outcome.sim_time / outcome.wall_time:.1f}"]
    try:
        if controller:
            raise KeyError(controller)
        t = tracking(result)
        (ex, ey, ez), start = t.max_error, t.transient_end
        parts.insert(0, f"max |e_x| {ex:.3f} m, |e_y| {ey:.3f} m, |e_z| {ez:.3f} m; steady-state error "
                        f"{t.steady_error:.3f} m (mean |e| after t = {start:g} s)")
    except KeyError as error:
        print(f"tracking errors skipped: {error.args[0]}", file=sys.stderr)
    print("; ".join(parts))
