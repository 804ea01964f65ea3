"""The study subcommands of `qauv` (see qauv.cli): each module has HELP, add_arguments(parser), run(args)."""
