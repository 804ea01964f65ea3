"""A `qauv` command line over a list of subcommand modules; on its own, the generic commands of `cosim.commands`.

Each subcommand is a module with add_arguments(parser) and run(args) -> 0,
listed with its one-line help, so that only the module of the subcommand
named is imported. The `qauv` entry point (qauv.cli) passes the package's whole
list, with the studies' commands and the default system of `run` and
`export` (args.default_system, a qauv.cosim.commands.planning.DefaultSystem
or None). Errors
are mapped to exit codes here and only here: a `qauv.errors.QAUVError` exits
with its `exit_code` (ConfigurationError 2: the input was refused before
anything ran; SimulationError and BuildError 1; OutputError 4), after one line
`qauv COMMAND: message` on stderr; an OSError of an output that does not fit
(a full disk or quota, qauv.errors.FULL) or may not be written (its permissions,
qauv.errors.UNWRITABLE) is one line and exit code 4 too; a
stop signal exits 128 + its number with one line (SIGINT 130, SIGTERM 143,
SIGHUP 129).
"""
from __future__ import annotations

import argparse
import importlib
import os
import shlex
import sys
from pathlib import Path

from qauv._version import __version__
from qauv.cosim.engine.provenance import invoked
from qauv.errors import STOP_EXIT_CODES, OutputError, QAUVError, output_failure
from qauv.fmus.packaging.cache import chosen_fmu_dir

TYPE_CHECKING = False  # typing.TYPE_CHECKING without loading typing; pyright and ruff take it as True
if TYPE_CHECKING:
    from collections.abc import Mapping, Sequence

    from qauv.cosim.commands.planning import DefaultSystem

#: The generic subcommands: name -> (the module that holds it, its line in `qauv --help`).
COMMANDS: dict[str, tuple[str, str]] = {
    "build": ("qauv.cosim.commands.build",
              "build the package's FMUs (fmus/QAUVPlant.fmu, fmus/QAUVController.fmu, ...) and compile its model code"),
    "run": ("qauv.cosim.commands.run",
            "run a system (default: the paper's closed loop); write DIR/result.csv and figures"),
    "export": ("qauv.cosim.commands.export",
               "write a system (default: the paper's closed loop) as SSP, OSP configuration or one container FMU")}
#: The generic subcommands that run the package's own FMUs, found or built in the FMU folder
#: (qauv.fmus.packaging.cache).
FMU_COMMANDS = ("run", "export")


def parser(commands: Mapping[str, tuple[str, str]] = COMMANDS, fmu_commands: Sequence[str] = FMU_COMMANDS,
           default_system: DefaultSystem | None = None, selected: str | None = None) -> argparse.ArgumentParser:
    """The argument parser of `qauv`, one subparser per module of `commands`.

    Parameters
    ----------
    commands : dict
        Subcommand name -> (module name, its one-line help).
    fmu_commands : sequence of str
        The subcommands that take --fmu-dir.
    default_system : qauv.cosim.commands.planning.DefaultSystem, optional
        Given to every subcommand as args.default_system.
    selected : str, optional
        The subcommand the command line names: only its module is imported and its arguments added (their
        defaults import what they need, e.g. a study's list of cases); "": none's (`qauv --help`); None: every
        subcommand's.

    Returns
    -------
    argparse.ArgumentParser
    """
    p = argparse.ArgumentParser(prog="qauv", description="The QAUV FMUs of Cheng et al. (JMSE 2025): "
                                "build them, run them, reproduce the paper's results.")
    p.add_argument("--version", action="version", version=f"%(prog)s {__version__}")
    sub = p.add_subparsers(dest="command", required=True)
    for name, (module_name, line) in commands.items():
        if selected not in (None, name):
            sub.add_parser(name, help=line)
            continue
        module = importlib.import_module(module_name)
        command = sub.add_parser(name, help=line, description=module.__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
        module.add_arguments(command)
        if name in fmu_commands:
            command.add_argument("--fmu-dir", type=Path, metavar="DIR",
                                 help="folder of the package's FMUs, built there when missing or stale (default: "
                                      "$QAUV_FMU_DIR, else the user cache keyed by the sources' hash)")
        command.set_defaults(run=module.run, default_system=default_system,
                             contained=getattr(module, "CONTAINED", False))
    return p


def main(argv: Sequence[str] | None = None, commands: Mapping[str, tuple[str, str]] = COMMANDS,
         fmu_commands: Sequence[str] = FMU_COMMANDS, default_system: DefaultSystem | None = None,
         contained: bool = False) -> int:
    """Run `qauv` with the arguments `argv` (default: the command line); return the exit code.

    Parameters
    ----------
    argv : list of str, optional
        The arguments after the program name.
    commands : dict
        Subcommand name -> (module name, its one-line help), as `parser` takes them (default: the generic
        commands).
    fmu_commands : sequence of str
        The subcommands that take --fmu-dir.
    default_system : qauv.cosim.commands.planning.DefaultSystem, optional
        What `run` and `export` run when no SYSTEM is given (default: none; qauv.cli gives the paper's).
    contained : bool
        Run a subcommand that asks for it (CONTAINED: `run`) in a child process, where the system can fork
        (qauv.cosim.commands.contained): the `qauv` command does; a caller in its own process need not.

    Returns
    -------
    int
        0 when the command succeeded, else the `exit_code` of the QAUVError it raised.
    """
    argv = list(sys.argv[1:] if argv is None else argv)
    # `qauv` itself takes no option with a value: its first other argument names the subcommand
    selected = next((a for a in argv if not a.startswith("-")), "")
    args = parser(commands, fmu_commands, default_system, selected).parse_args(argv)
    args.argv = argv
    if contained and args.contained and hasattr(os, "fork"):
        from qauv.cosim.commands.contained import contained as in_child  # inside: ctypes, filelock: `qauv run` only

        return in_child(lambda: _command(args), args.command, args.out)
    return _command(args)


def _command(args: argparse.Namespace) -> int:
    """Run the parsed command; its exit code, each error mapped to its one line and code."""
    argv = args.argv
    try:
        with chosen_fmu_dir(getattr(args, "fmu_dir", None)), invoked(shlex.join(["qauv", *argv]),
                                                                  getattr(args, "quick", None)):
            return args.run(args)
    except QAUVError as error:
        print(f"qauv {args.command}: {error}", file=sys.stderr)
        return error.exit_code
    except KeyboardInterrupt as error:  # a stop signal outside a campaign's own handling: one line, not a traceback
        name = getattr(error, "name", "SIGINT")
        print(f"qauv {args.command}: interrupted" + ("" if name == "SIGINT" else f" ({name})"), file=sys.stderr)
        return getattr(error, "exit_code", STOP_EXIT_CODES["SIGINT"])
    except OSError as error:
        line = output_failure(error)
        if line is None:
            raise
        print(f"qauv {args.command}: {line}", file=sys.stderr)
        return OutputError.exit_code


if __name__ == "__main__":
    sys.exit(main())
