"""The `qauv` command line: one subcommand per module of `cosim.commands`.

Each module has HELP (one line), add_arguments(parser) and run(args) -> 0; it
imports what it needs inside run(), so that `qauv --help` stays fast. Errors
are mapped to exit codes here and only here: a `qauv.errors.QAUVError` exits
with its `exit_code` (ConfigurationError 2: the input was refused before
anything ran; SimulationError and BuildError 1), after one line
`qauv COMMAND: message` on stderr; SIGINT exits 130 with one line.
"""
import argparse
import importlib
import os
import shlex
import sys
from contextlib import contextmanager
from pathlib import Path

from qauv import __version__
from qauv.errors import QAUVError

#: Subcommand names, each the module qauv.cosim.commands.<name> or qauv.studies.commands.<name>.
COMMANDS = {"build": "qauv.cosim.commands", "run": "qauv.cosim.commands", "paper": "qauv.studies.commands",
            "linearize": "qauv.studies.commands", "export": "qauv.cosim.commands", "sweep": "qauv.studies.commands",
            "robustness": "qauv.studies.commands", "compare": "qauv.studies.commands",
            "limit": "qauv.studies.commands"}
#: The subcommands that run the package's own FMUs, found or built in the FMU folder (qauv.fmus.cache).
FMU_COMMANDS = ("run", "paper", "export", "sweep", "robustness", "compare")


def parser():
    """The argument parser of `qauv`, one subparser per module of COMMANDS."""
    p = argparse.ArgumentParser(prog="qauv", description="The QAUV FMUs of Cheng et al. (JMSE 2025): "
                                "build them, run them, reproduce the paper's results.")
    p.add_argument("--version", action="version", version=f"%(prog)s {__version__}")
    sub = p.add_subparsers(dest="command", required=True)
    for name, package in COMMANDS.items():
        module = importlib.import_module(f"{package}.{name}")
        command = sub.add_parser(name, help=module.HELP, description=module.__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
        module.add_arguments(command)
        if name in FMU_COMMANDS:
            command.add_argument("--fmu-dir", type=Path, metavar="DIR",
                                 help="folder of the package's FMUs, built there when missing or stale (default: "
                                      "$QAUV_FMU_DIR, else the user cache keyed by the sources' hash)")
        command.set_defaults(run=module.run)
    return p


def main(argv=None):
    """Run `qauv` with the arguments `argv` (default: the command line); return the exit code.

    Parameters
    ----------
    argv : list of str, optional
        The arguments after the program name.

    Returns
    -------
    int
        0 when the command succeeded, else the `exit_code` of the QAUVError it raised.
    """
    argv = list(sys.argv[1:] if argv is None else argv)
    args = parser().parse_args(argv)
    args.argv = argv
    from qauv.cosim.engine.provenance import invoked

    try:
        with _fmu_folder(getattr(args, "fmu_dir", None)), invoked(shlex.join(["qauv", *argv]),
                                                                  getattr(args, "quick", None)):
            return args.run(args)
    except QAUVError as error:
        print(f"qauv {args.command}: {error}", file=sys.stderr)
        return error.exit_code
    except KeyboardInterrupt:  # SIGINT outside a campaign's own handling: one line, not a traceback
        print(f"qauv {args.command}: interrupted", file=sys.stderr)
        return 130


@contextmanager
def _fmu_folder(folder):
    """With `folder` (--fmu-dir) given, $QAUV_FMU_DIR names it for the block: every default of the FMU folder, a
    local cluster's workers' too, reads it."""
    if folder is None:
        yield
        return
    from qauv.fmus.cache import ENV

    previous = os.environ.get(ENV)
    os.environ[ENV] = str(folder.resolve())
    try:
        yield
    finally:
        if previous is None:
            del os.environ[ENV]
        else:
            os.environ[ENV] = previous


if __name__ == "__main__":
    sys.exit(main())
