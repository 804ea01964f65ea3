"""The study subcommands of `qauv` (see qauv.cli): each module has add_arguments(parser) and run(args); its one-line
help is in qauv.cli.COMMANDS."""
