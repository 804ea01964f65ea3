"""The errors the `qauv` command reports, each with the exit code it maps to.

Library code raises them with a one-line message naming the value at fault and
what was expected; only `qauv.cosim.cli.main` turns them into an exit code, and
prints `qauv COMMAND: message` on stderr. Model-level errors (such as
`qauv.plant.ParameterError`) stay standard-library exceptions inside the model
packages, which run inside the FMUs; library code that calls the models turns
them into one of these where a command needs it.
"""


class QAUVError(Exception):
    """Base of the errors that `qauv` reports in one line; `exit_code` is the process's exit status."""

    exit_code = 1


class ConfigurationError(QAUVError, ValueError):
    """The input was refused before anything ran (a system, a file, an operating point). Exit code 2."""

    exit_code = 2


class SimulationError(QAUVError, RuntimeError):
    """An FMU failed while loading, initializing or stepping. Exit code 1.

    The message names the instance, the FMI call, the time (s) and what the FMU logged.
    """

    exit_code = 1


class BuildError(QAUVError, RuntimeError):
    """An FMU cannot be built on this machine; the message says what is missing. Exit code 1."""

    exit_code = 1


class InitializationError(SimulationError):
    """An FMU refused its parameters or inputs at initialization, before the first step. Exit code 2.

    Nothing ran, as for a ConfigurationError; it stays a SimulationError for code that
    treats every FMU failure alike (a sweep's failed case).
    """

    exit_code = 2
