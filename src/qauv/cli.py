"""The `qauv` command: qauv.cosim's generic commands, with the paper's closed loop as their default system, and the
study commands of qauv.studies.

`qauv.cosim.cli` runs any subcommand list; this module gives it this package's:
`build` and `export` from qauv.cosim.commands, `run` from qauv.studies.commands.run
(qauv.cosim's with --mcap and --animate), `paper`, `linearize`, `margins`,
`sweep`, `robustness`, `compare`, `limit` and `serve-controller` from qauv.studies.commands, and
qauv.studies.run.default_system.PAPER as the system `run` and `export` take when
no SYSTEM is given.
"""
import os
import sys

from qauv.cosim import cli as cosim_cli

#: Subcommand name: the module that holds it (HELP, add_arguments(parser), run(args)), in the order of `qauv --help`:
#: qauv.cosim's generic commands, then the studies'.
COMMANDS = {**cosim_cli.COMMANDS, **{name: f"qauv.studies.commands.{name}"
                                     for name in ("run", "paper", "linearize", "margins", "sweep", "robustness",
                                                  "compare", "limit")},
            "serve-controller": "qauv.studies.commands.serve_controller"}
#: The subcommands that run the package's own FMUs, found or built in the FMU folder (qauv.fmus.packaging.cache):
#: --fmu-dir.
FMU_COMMANDS = (*cosim_cli.FMU_COMMANDS, "paper", "sweep", "robustness", "compare")


def command():
    """The `qauv` command (its console script): main() with `run` apart from the command's process (an FMU that
    ends its process does not end the command; qauv.cosim.commands.contained); the exit code."""
    return main(contained=True)


def main(argv=None, contained=False):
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
    from qauv.cosim.engine.blas import ONE_THREAD
    from qauv.studies.run.default_system import PAPER

    for name, value in ONE_THREAD.items():
        os.environ.setdefault(name, value)
    return cosim_cli.main(argv, COMMANDS, FMU_COMMANDS, PAPER, contained)


if __name__ == "__main__":
    sys.exit(command())
