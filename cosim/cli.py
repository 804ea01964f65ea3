"""The `qauv` command line: one subcommand per module of `cosim.commands`.

Each module has HELP (one line), add_arguments(parser) and run(args) -> exit
code; it imports what it needs inside run(), so that `qauv --help` stays fast.
ConfigurationError (a system that cannot run) exits with 2, SimulationError
(an FMU failed) with 1, each with one line on stderr.
"""
import argparse
import importlib
import sys

from qauv.cosim.errors import ConfigurationError, SimulationError

#: Subcommand names, each the module qauv.cosim.commands.<name>.
COMMANDS = ("build", "run", "paper", "linearize", "export")


def parser():
    p = argparse.ArgumentParser(prog="qauv", description="The QAUV FMUs of Cheng et al. (JMSE 2025): "
                                "build them, run them, reproduce the paper's results.")
    sub = p.add_subparsers(dest="command", required=True)
    for name in COMMANDS:
        module = importlib.import_module(f"qauv.cosim.commands.{name}")
        command = sub.add_parser(name, help=module.HELP, description=module.__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
        module.add_arguments(command)
        command.set_defaults(run=module.run)
    return p


def main(argv=None):
    argv = list(sys.argv[1:] if argv is None else argv)
    args = parser().parse_args(argv)
    args.argv = argv
    try:
        return args.run(args)
    except (ConfigurationError, SimulationError) as error:
        print(f"qauv {args.command}: {error}", file=sys.stderr)
        return error.exit_code


if __name__ == "__main__":
    sys.exit(main())
