"""The errors the `qauv` command reports, each with the exit code it maps to.

Exit codes, every one defined here (docs/commands.md lists them, tested against this module): 0 done; 1 an
FMU failed or could not be built (SimulationError, BuildError); 2 refused before anything ran
(ConfigurationError, InitializationError); 3 a campaign's cases not run (CasesNotRun); 4 an output did not
fit or may not be written (OutputError); SIGNAL_EXIT_BASE + N a stop signal N (STOP_EXIT_CODES: 130 SIGINT,
143 SIGTERM, 129 SIGHUP; qauv.cosim.engine.interrupts.Stopped, Interrupted for a campaign).

Library code raises them with a one-line message naming the value at fault and
what was expected; only `qauv.cosim.cli.main` turns them into an exit code, and
prints `qauv COMMAND: message` on stderr. Model-level errors (such as
`qauv.plant.ParameterError`) stay standard-library exceptions inside the model
packages, which run inside the FMUs; library code that calls the models turns
them into one of these where a command needs it.
"""
from __future__ import annotations

import errno

TYPE_CHECKING = False  # typing.TYPE_CHECKING without loading typing; pyright and ruff take it as True
if TYPE_CHECKING:
    from os import PathLike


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


class OutputError(QAUVError, OSError):
    """An output file could not be written: the disk or the quota is full, the file too large, or this user may not
    write it (its permissions, a read-only file system). Exit code 4.

    The message names the file; what fitted is kept (result.csv: every complete row) and run.json
    says how the run ended.
    """

    exit_code = 4


#: The exit code of a command ended by a stop signal: 128 + its number (SIGINT 130, SIGTERM 143, SIGHUP 129).
SIGNAL_EXIT_BASE = 128
#: {signal name: exit code} of the signals that stop a command as Ctrl-C does.
STOP_EXIT_CODES = {"SIGINT": SIGNAL_EXIT_BASE + 2, "SIGTERM": SIGNAL_EXIT_BASE + 15, "SIGHUP": SIGNAL_EXIT_BASE + 1}


class CasesNotRun(QAUVError):
    """Some cases of a campaign were not run (infrastructure); the message is the closing line, `tally` the
    campaign's Tally. Exit code 3."""

    exit_code = 3

    def __init__(self, message: str, tally: object = None) -> None:
        super().__init__(message)
        self.tally = tally


class Interrupted(QAUVError):
    """SIGINT during a campaign: the rows so far are on disk; the same command resumes. Exit code 130."""

    exit_code = STOP_EXIT_CODES["SIGINT"]
#: The errors of an output that does not fit (errno names): a full disk, a full quota, a file past its size limit.
FULL = ("ENOSPC", "EDQUOT", "EFBIG")
#: The errors of an output this user may not write (errno names): its permissions, an immutable file, a read-only
#: file system.
UNWRITABLE = ("EACCES", "EPERM", "EROFS")


def output_failure(error: OSError, path: str | PathLike[str] | None = None) -> str | None:
    """The one line of an OSError `error` raised writing an output, or None when it is not one (its errno is
    neither in FULL nor in UNWRITABLE): the file (the error's, else `path`), the system's reason and what to do."""
    name = errno.errorcode.get(error.errno) if error.errno is not None else None
    where = error.filename or path
    reason = f"{where}: {error.strerror}" if where else str(error.strerror or error)
    if name in FULL:
        return f"{reason}: free some space or write elsewhere (--out)"
    if name in UNWRITABLE:
        return f"{reason}: this user may not write it; write elsewhere (--out) or change its permissions"
    return None
