"""The `qauv` command: qauv.cosim's generic commands, with the paper's closed loop as their default system, and the
study commands of qauv.studies.

`qauv.cosim.cli` runs any subcommand list; this module gives it this package's:
`build`, `run` and `export` from qauv.cosim.commands, `paper`, `linearize`,
`sweep`, `robustness`, `compare` and `limit` from qauv.studies.commands, and
qauv.studies.default_system.PAPER as the system `run` and `export` take when
no SYSTEM is given.
"""
import sys

#: Subcommand name: the module that holds it (HELP, add_arguments(parser), run(args)), in the order of `qauv --help`.
COMMANDS = {name: f"qauv.{'cosim' if name in ('build', 'run', 'export') else 'studies'}.commands.{name}"
            for name in ("build", "run", "paper", "linearize", "export", "sweep", "robustness", "compare", "limit")}
#: The subcommands that run the package's own FMUs, found or built in the FMU folder (qauv.fmus.packaging.cache):
#: --fmu-dir.
FMU_COMMANDS = ("run", "paper", "export", "sweep", "robustness", "compare")


def main(argv=None):
    """Run `qauv` with the arguments `argv` (default: the command line); return the exit code.

    Parameters
    ----------
    argv : list of str, optional
        The arguments after the program name.

    Returns
    -------
    int
        0 when the command succeeded, else the `exit_code` of the QAUVError it raised (see qauv.cosim.cli.main).
    """
    from qauv.cosim.cli import main as run_command
    from qauv.studies.default_system import PAPER

    return run_command(argv, COMMANDS, FMU_COMMANDS, PAPER)


if __name__ == "__main__":
    sys.exit(main())
