"""The two ways a co-simulation can be refused or fail, with their exit codes."""


class ConfigurationError(ValueError):
    """The system description cannot run; checked before any FMU is loaded. Exit code 2."""

    exit_code = 2


class SimulationError(RuntimeError):
    """An FMU failed while loading, initializing or stepping. Exit code 1.

    The message names the instance, the FMI call, the time (s) and what the FMU logged.
    """

    exit_code = 1
