"""The heavy half of the generic commands `qauv run` and `qauv export`: a system planned (`planned`) and run
(`run_system`), with numpy and fmpy.

Apart from qauv.cosim.commands.run and qauv.cosim.commands.planning, which the
`qauv` command imports at start-up: `qauv run` imports this module once it has
entered its outputs (an application's figure worker is then running, e.g.
qauv.studies.run.outputs), `qauv export` at its top.
"""
from __future__ import annotations

import math

from qauv.cosim.commands.output import check_out_dir, folder_lock, warn_if_too_large
from qauv.cosim.commands.prebuild import build_stale
from qauv.cosim.engine.extracted import ExtractedFMUs
from qauv.cosim.engine.master import Master
from qauv.cosim.engine.plan import make_plan
from qauv.cosim.engine.realtime import Pacer, summary
from qauv.cosim.engine.row_sinks import rows_per_output
from qauv.cosim.engine.settings import (
    UnknownInstance,
    apply_settings,
    refuse_repeats,
    set_input_table,
    set_parameter,
)
from qauv.cosim.formats.exchange import plan_read
from qauv.cosim.formats.loading import read_system
from qauv.cosim.progress import MissionProgress, ProgressBar
from qauv.errors import ConfigurationError
from qauv.fmus.packaging.cache import cache_root

TYPE_CHECKING = False  # typing.TYPE_CHECKING without loading typing; pyright and ruff take it as True
if TYPE_CHECKING:
    import argparse
    from collections.abc import Callable
    from os import PathLike

    from qauv.cosim.commands.planning import DefaultSystem, RunOutputs
    from qauv.cosim.engine.plan import Plan
    from qauv.cosim.engine.system import System


def planned(path: str | PathLike[str] | None, default: DefaultSystem | None = None, ocean: bool | str = False,
            change: Callable[[System], None] | None = None, build: Callable[[System], None] | None = None,
            sensing: str | None = None) -> Plan:
    """The Plan of system file `path`, or of the default system when `path` is None.

    Parameters
    ----------
    path : path-like or None
        A system file `qauv.cosim.formats.loading.read_system` reads; None: `default.system(ocean)`.
    default : DefaultSystem, optional
        The default system; None: a SYSTEM must be given.
    ocean : bool or str
        The default system with the ocean current; refused with a system file, naming the option (a str, e.g.
        "--current", else --ocean).
    change : callable, optional
        change(system) before the FMUs are built and the system planned (settings, input tables).
    build : callable, optional
        build(system) makes the system's FMUs ready before it is planned (default: build_stale, which builds
        the package's FMUs in the FMU folder that are missing or stale).
    sensing : str, optional
        The default system with the sensing loop of this suite (`default.sensing`); refused with a system file.

    Returns
    -------
    qauv.cosim.engine.plan.Plan

    Raises
    ------
    qauv.errors.ConfigurationError
        No SYSTEM and no default, --ocean or --sensing with a system file, or what the reader and the plan refuse.
    """
    if path is not None and ocean:
        option = ocean if isinstance(ocean, str) else "--ocean"
        extends = default.description if default is not None else "the default system"
        raise ConfigurationError(f"{option} with system file {path}: {option} extends {extends}; "
                                 "add the OceanCurrent FMU to the system file instead")
    if path is not None and sensing is not None:
        raise ConfigurationError(f"--sensing with system file {path}: --sensing extends the default system; "
                                 "add the QAUVSensors and QAUVNavigation FMUs to the system file instead")
    if path is not None:
        system, models = read_system(path)
    elif default is None:
        raise ConfigurationError("no SYSTEM given and this command has no default system: expected a system file "
                                 "(.toml, .ssp, OSP .xml or .fmu)")
    elif sensing is None:
        system, models = default.system(bool(ocean)), None
    elif default.sensing is None:
        raise ConfigurationError(f"--sensing: {default.description} has no sensing loop")
    else:
        system, models = default.sensing(bool(ocean), sensing), None
    if change is not None:
        try:
            change(system)
        except UnknownInstance as error:  # a setting of an instance --ocean would add: say so
            if path is None and not ocean and default is not None and \
                    error.instance in {c.name for c in default.system(True).components}:
                raise ConfigurationError(f"{error}; --ocean or --current adds instance {error.instance}") from None
            raise
    (build or build_stale)(system)
    return make_plan(system) if path is None else plan_read(path, system, models)


def run_system(args: argparse.Namespace, outputs: RunOutputs) -> int:
    """`qauv run` (qauv.cosim.commands.run.run) with the application's entered outputs; 0.

    Parameters
    ----------
    args : argparse.Namespace
        The command's arguments (qauv.cosim.commands.run.add_arguments) and args.default_system.
    outputs : qauv.cosim.commands.planning.RunOutputs
        What entering the application's outputs returned.

    Returns
    -------
    int
    """
    default = args.default_system
    options = ([(f"--type {args.type}", f"controller.controller_type={args.type}")] if args.type else []) + \
        (current_settings(args.current) if args.current is not None else []) + \
        [(f"--set {text}", text) for text in args.set]
    refuse_repeats(options)
    settings = [text for _, text in options]

    def change(system: System) -> None:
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
        outputs.clear(args.out)
        observers = outputs.observers(plan, args.out)
        bar = ProgressBar()
        described = default.description if default is not None else None
        if args.sensing is not None and described is not None:
            described += f", sensing suite {args.sensing}"
        provenance = {"system": described if args.system is None else str(args.system)}
        master = Master(plan)
        master.pacer = pacer
        try:
            outcome = master.run(args.out / "result.csv", MissionProgress(bar, plan.start_time, plan.stop_time),
                                 provenance, unpacked=unpacked, output_interval=args.output_interval,
                                 observers=observers)
        finally:
            bar.close()
        print(f"wrote {outcome.path} and {args.out / 'run.json'}")
        if pacer is not None:
            print(summary(pacer.statistics()))
        if outcome.ended_by:
            print(f"ended early: {outcome.ended_by}")
        outputs.after(plan, outcome, args.out)
    return 0


def current_settings(text: str) -> list[tuple[str, str]]:
    """The settings of `--current SPEED[@DIRECTION]`: a constant current (ocean.V_c_mean in m/s,
    ocean.beta_c_mean in rad from DIRECTION in degrees), as (option, "INSTANCE.NAME=VALUE") pairs.

    Parameters
    ----------
    text : str
        The option's value, e.g. "0.1@90".

    Returns
    -------
    list of (str, str)

    Raises
    ------
    qauv.errors.ConfigurationError
        Not SPEED[@DIRECTION], a speed that is not a finite number >= 0 m/s or a direction that is not finite.
    """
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
