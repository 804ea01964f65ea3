"""The system a generic command (`qauv run`, `qauv export`) runs: a system file, or the default system.

The default system is the one of the application that assembles the `qauv`
command (qauv.cli: the paper's closed loop of qauv.studies); qauv.cosim's own
command line has none. Either is read, changed (settings), its FMUs of this
package built where stale (qauv.cosim.commands.prebuild), and only then planned:
the formats read files and build nothing.
"""
from collections.abc import Callable
from contextlib import AbstractContextManager
from dataclasses import dataclass
from pathlib import Path

from qauv.cosim.engine.system import System
from qauv.errors import ConfigurationError


def add_sensing_option(parser):
    """Add --sensing [SUITE]: the sensing loop between plant and controller (`qauv run`, `qauv export` and the
    campaign commands take it alike).

    Parameters
    ----------
    parser : argparse.ArgumentParser
        The subcommand's parser; args.sensing is None, "default" or the suite named.
    """
    parser.add_argument("--sensing", nargs="?", const="default", metavar="SUITE",
                        help="put sensors and a navigation filter between plant and controller (QAUVSensors.fmu, "
                             "QAUVNavigation.fmu): the default suite, or SUITE (docs/sensing.md)")


@dataclass(frozen=True)
class DefaultSystem:
    """What the generic commands take from the application that assembles `qauv`: the system when none is given, the
    report of a run.

    Attributes
    ----------
    description : str
        How run.json and messages name the system, e.g. "the paper's closed loop".
    system : callable
        system(ocean) -> System: the default system, with the ocean current when `ocean` is true.
    report : callable, optional
        report(system_file) -> a context manager that gives draw(plan, outcome, out), called after every `qauv run`,
        of this system (`system_file` None) or a system file: figures into the folder `out` and a summary line, as
        far as the system's instances allow. `qauv run` enters it before it plans the system, so that what the
        report prepares (qauv.studies: a process that imports matplotlib) overlaps the run, and leaves it when the
        command ends.
    clear : callable, optional
        clear(out) before `qauv run` writes into the folder `out`: removes what an earlier report drew.
    sensing : callable, optional
        sensing(ocean, name) -> the default system with the sensing loop of suite `name` between plant and
        controller (`qauv run --sensing`); ConfigurationError for an unknown suite.
    """

    description: str
    system: Callable[[bool], System]
    report: Callable[[Path | None], AbstractContextManager[Callable[..., None]]] | None = None
    clear: Callable[[Path], None] | None = None
    sensing: Callable[[bool, str], System] | None = None


def planned(path, default=None, ocean=False, change=None, build=None, sensing=None):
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
    from qauv.cosim.commands.prebuild import build_stale
    from qauv.cosim.engine.plan import make_plan
    from qauv.cosim.formats.exchange import plan_read
    from qauv.cosim.formats.loading import read_system

    if path is not None and ocean:
        option = ocean if isinstance(ocean, str) else "--ocean"
        extends = default.description if default is not None else "the default system"
        raise ConfigurationError(f"{option} with system file {path}: {option} extends {extends}; "
                                 "add the OceanCurrent FMU to the system file instead")
    if path is not None and sensing is not None:
        raise ConfigurationError(f"--sensing with system file {path}: --sensing extends the default system; "
                                 "add the QAUVSensors and QAUVNavigation FMUs to the system file instead")
    if path is None and default is None:
        raise ConfigurationError("no SYSTEM given and this command has no default system: expected a system file "
                                 "(.toml, .ssp, OSP .xml or .fmu)")
    if path is None and sensing is not None and default.sensing is None:
        raise ConfigurationError(f"--sensing: {default.description} has no sensing loop")
    if path is not None:
        system, models = read_system(path)
    else:
        system, models = (default.system(ocean) if sensing is None else default.sensing(ocean, sensing)), None
    if change is not None:
        change(system)
    (build or build_stale)(system)
    return make_plan(system) if path is None else plan_read(path, system, models)
