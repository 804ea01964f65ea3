"""The subcommands of `qauv` (see cosim.cli): each module has HELP, add_arguments(parser), run(args)."""
