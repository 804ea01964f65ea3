"""The subcommands of `qauv` (see cosim.cli): each module has add_arguments(parser) and run(args); its one-line help
is in cosim.cli.COMMANDS."""
