"""What a generic command (`qauv run`, `qauv export`) takes from the application that assembles the `qauv` command.

The default system (DefaultSystem: qauv.cli's is the paper's closed loop of
qauv.studies; qauv.cosim's own command line has none), what `qauv run` writes
beside its result (RunOutputs) and the --sensing option. Light to import:
qauv.cli loads it at start-up. A system file or the default system is read,
changed (settings), its FMUs of this package built where stale
(qauv.cosim.commands.prebuild), and only then planned: `planned` of
qauv.cosim.commands.running, which loads numpy and fmpy; the formats read files
and build nothing.
"""
from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

from qauv.cosim.engine.system import System

TYPE_CHECKING = False  # typing.TYPE_CHECKING without loading typing; pyright and ruff take it as True
if TYPE_CHECKING:
    import argparse
    from pathlib import Path

    from qauv.cosim.engine.master import Run
    from qauv.cosim.engine.plan import Plan
    from qauv.cosim.engine.row_sinks import RowWriter, RunColumns


def add_sensing_option(parser: argparse.ArgumentParser) -> None:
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
    """What the generic commands take from the application that assembles `qauv`: the system when none is given
    (what `qauv run` writes beside its result is the application command's: RunOutputs).

    Attributes
    ----------
    description : str
        How run.json and messages name the system, e.g. "the paper's closed loop".
    system : callable
        system(ocean) -> System: the default system, with the ocean current when `ocean` is True.
    sensing : callable, optional
        sensing(ocean, name) -> the default system with the sensing loop of suite `name` between plant and
        controller (`qauv run --sensing`); ConfigurationError for an unknown suite.
    """

    description: str
    system: Callable[[bool], System]
    sensing: Callable[[bool, str], System] | None = None


class RunOutputs:
    """What an application writes beside result.csv and run.json of `qauv run` (args.outputs): none here.

    The command enters it before it plans the system (what it prepares, e.g. a process importing matplotlib,
    overlaps the planning and the run) and leaves it when the command ends; in between, on what entering returned:
    clear(out) before the run writes into the folder `out`, observers(plan, out) for the run's observers of every
    row (Master.run), and after(plan, outcome, out) once the run is written.
    """

    def __enter__(self) -> RunOutputs:
        return self

    def __exit__(self, *exc: object) -> None:
        return None

    def clear(self, out: Path) -> None:
        """Remove from `out` what an earlier run's outputs left there."""

    def observers(self, plan: Plan, out: Path) -> list[Callable[[RunColumns], RowWriter]]:
        """Factories f(RunColumns) of the run's observers of every row (Master.run's `observers`)."""
        return []

    def after(self, plan: Plan, outcome: Run, out: Path) -> None:
        """Write what needs the whole run, once result.csv and run.json are written."""
