"""The `qauv` command: qauv.cosim's generic commands, with the paper's closed loop as their default system, and the
study commands of qauv.studies.

`qauv.cosim.cli` runs any subcommand list; this module gives it this package's:
`build` and `export` from qauv.cosim.commands, `run` from qauv.studies.commands.run
(qauv.cosim's with --mcap and --animate), `paper`, `linearize`, `margins`,
`sweep`, `robustness`, `compare`, `limit` and `serve-controller` from qauv.studies.commands, and
qauv.studies.run.default_system.PAPER as the system `run` and `export` take when
no SYSTEM is given.
"""
from __future__ import annotations

import os
import sys

from qauv.cosim import cli as cosim_cli
from qauv.cosim.engine.blas import ONE_THREAD

TYPE_CHECKING = False  # typing.TYPE_CHECKING without loading typing; pyright and ruff take it as True
if TYPE_CHECKING:
    from collections.abc import Sequence

#: Subcommand name: (the module that holds it: add_arguments(parser), run(args); its line in `qauv --help`), in the
#: order of `qauv --help`: qauv.cosim's generic commands (`run` with this package's outputs), then the studies'.
COMMANDS: dict[str, tuple[str, str]] = {
    **cosim_cli.COMMANDS,
    "run": ("qauv.studies.commands.run", cosim_cli.COMMANDS["run"][1]),
    "paper": ("qauv.studies.commands.paper", "reproduce the paper's Section 5: Figs. 6-12, summary.csv, validation.md "
                                             "(--validate: sensitivity study)"),
    "linearize": ("qauv.studies.commands.linearize",
                  "trim the plant and linearise it with python-control (model, or a plant FMU)"),
    "margins": ("qauv.studies.commands.margins",
                "loop-at-a-time stability margins of the linearised closed loop, per channel"),
    "sweep": ("qauv.studies.commands.sweep",
              "run a campaign of cases (grid and random draws) on Dask; write DIR/cases.csv and figures"),
    "robustness": ("qauv.studies.commands.robustness",
                   "run the robustness study (ocean current, model mismatch, thruster lag); write DIR/robustness.md"),
    "compare": ("qauv.studies.commands.compare",
                "rank controller FMUs on the robustness studies' cases; write DIR/league.csv, league.md and figures"),
    "limit": ("qauv.studies.commands.limit",
              "the thrusters' physical limit: quasi-steady trims on the spiral in a current, and V*"),
    "serve-controller": ("qauv.studies.commands.serve_controller",
                         "run our controller as the peer of QAUVBridge.fmu over UDP (loopback by default)")}
#: The subcommands that run the package's own FMUs, found or built in the FMU folder (qauv.fmus.packaging.cache):
#: --fmu-dir.
FMU_COMMANDS = (*cosim_cli.FMU_COMMANDS, "paper", "sweep", "robustness", "compare")


def command() -> int:
    """The `qauv` command (its console script): main() with `run` apart from the command's process (an FMU that
    ends its process does not end the command; qauv.cosim.commands.contained); the exit code."""
    return main(contained=True)


def main(argv: Sequence[str] | None = None, contained: bool = False) -> int:
    """Run `qauv` with the arguments `argv` (default: the command line); return the exit code.

    Parameters
    ----------
    argv : list of str, optional
        The arguments after the program name.
    contained : bool
        `run` in a child process (see command()).

    Returns
    -------
    int
        0 when the command succeeded, else the `exit_code` of the QAUVError it raised (see qauv.cosim.cli.main).

    Sets the BLAS pool to one thread (qauv.cosim.engine.blas) where the user has not sized it, for this process
    and those it starts, Dask's workers among them (docs/getting-started.md).
    """
    from qauv.studies.run.default_system import PAPER  # inside: the model packages: main() loads them, not the import

    for name, value in ONE_THREAD.items():
        os.environ.setdefault(name, value)
    return cosim_cli.main(argv, COMMANDS, FMU_COMMANDS, PAPER, contained)


if __name__ == "__main__":
    sys.exit(command())
