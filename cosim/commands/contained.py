"""A command's work in a child process of its own, so that an FMU that ends its process cannot end the command.

`qauv run` loads the FMUs into its own process (fmpy, as any importer does): an FMU that calls exit, crashes
(a segfault) or is killed by the system's memory killer would take the command with it, leaving run.json
without its ending and no word on what happened. `contained(body, name, out)` forks first, before anything
is loaded: the child runs body() (the whole command, its error mapping included) and reports its exit code
on a pipe as it ends (qauv.cosim.engine.interrupts.exit_process); the command's process only waits, for the
child and for the writer processes it started, which hold the pipe too (result.csv's and run.mcap's: their
last rows are on disk before the command reads them). A child that ends without reporting was ended by an
FMU: the command says so in one line, marks run.json (when the run had begun) and exits with code 1, an FMU
failed. Stop signals sent to the command (SIGINT, SIGTERM, SIGHUP, those it does not ignore) are passed on
to the child, which stops as it would uncontained; a copy that also reached it through the process group
(the terminal's Ctrl-C) is ignored once it is stopping (qauv.cosim.engine.interrupts). A command killed
outright (SIGKILL) takes the child down with it (SIGTERM, Linux). The rows of the chunk of steps in
progress when the FMU ended the child are lost, as they are in memory (docs/commands.md).
"""
from __future__ import annotations

import ctypes
import json
import os
import signal
import sys
import time
import traceback
from contextlib import contextmanager

from qauv.cosim.commands import output
from qauv.cosim.engine import interrupts
from qauv.errors import STOP_EXIT_CODES, ConfigurationError, SimulationError

TYPE_CHECKING = False  # typing.TYPE_CHECKING without loading typing; pyright and ruff take it as True
if TYPE_CHECKING:
    from collections.abc import Callable, Iterator
    from pathlib import Path
    from types import FrameType
    from typing import NoReturn

#: Linux's prctl option that signals a process when its parent ends.
_PR_SET_PDEATHSIG = 1


def contained(body: Callable[[], int], name: str, out: Path) -> int:
    """body() -> exit code, run in a child process; its exit code, or 1 when an FMU ended the child.

    Parameters
    ----------
    body : callable
        The command's work, returning its exit code (0-255).
    name : str
        The subcommand, for the line that says an FMU ended it (`qauv NAME: ...`).
    out : pathlib.Path
        The output folder of the run (for its run.json and result.csv).

    Returns
    -------
    int
    """
    for stream in (sys.stdout, sys.stderr):
        stream.flush()
    report, reported = os.pipe()
    started, command = time.time(), os.getpid()
    child = os.fork()
    if child == 0:
        os.close(report)
        _run_child(body, reported, command)
    os.close(reported)
    with _passed_on(child):
        told = _read_to_end(report)  # the end: the child's and its writer processes' (they hold the pipe too)
        code = os.waitstatus_to_exitcode(os.waitpid(child, 0)[1])
    return told[0] if told else _ended_by_fmu(code, name, out, started)


def _read_to_end(fd: int) -> bytes:
    """Everything read from the pipe `fd` until every process that holds its other end has ended; closes it."""
    data = b""
    with open(fd, "rb", buffering=0) as pipe:
        while chunk := pipe.read(64):
            data += chunk
    return data


def _run_child(body: Callable[[], int], reported: int, command: int) -> NoReturn:
    """The child: body() under the command's name and pid; never returns."""
    _end_with(command)
    interrupts.EXIT_REPORT = reported
    output.COMMAND_PID = command
    code = 1
    try:
        code = body()
    except KeyboardInterrupt as error:  # a second copy of a stop signal, come while the first was reported
        code = getattr(error, "exit_code", STOP_EXIT_CODES["SIGINT"])
    except BaseException:  # what escapes the command's own error mapping: its traceback, as uncontained
        traceback.print_exc()
    interrupts.exit_process(code)


def _end_with(command: int) -> None:
    """Have this child signalled SIGTERM when the command's process ends (Linux), or end now if it has."""
    if sys.platform.startswith("linux"):
        ctypes.CDLL(None, use_errno=True).prctl(_PR_SET_PDEATHSIG, int(signal.SIGTERM), 0, 0, 0)
    if os.getppid() != command:
        os._exit(STOP_EXIT_CODES["SIGTERM"])


@contextmanager
def _passed_on(child: int) -> Iterator[None]:
    """Within the block, the stop signals this process does not ignore are passed on to `child`."""
    def forward(signum: int, frame: FrameType | None) -> None:
        try:
            os.kill(child, signum)
        except ProcessLookupError:
            pass

    passed = [s for s in interrupts.STOP_SIGNALS if signal.getsignal(s) is not signal.SIG_IGN]
    previous = {s: signal.signal(s, forward) for s in passed}
    try:
        yield
    finally:
        for s, handler in previous.items():
            signal.signal(s, handler)


def _ended_by_fmu(code: int, name: str, out: Path, started: float) -> int:
    """The command's line and run.json's ending for a child that ended without reporting (exit `code`, negative:
    killed by that signal); 1."""
    how = f"was killed by {signal.Signals(-code).name}" if code < 0 else f"exited with code {code}"
    line = _recorded(out, started, f"the run's process {how} before the run ended: an FMU ended it (a crash, its "
                                   "own exit, or the system's memory killer)")
    print(f"qauv {name}: {line}", file=sys.stderr)
    return SimulationError.exit_code


def _recorded(out: Path, started: float, line: str) -> str:
    """`line` and what the run's result.csv holds, in words (when it is this run's); written as run.json's ending
    `crashed: ...` when run.json is this run's and has none (under the folder's lock)."""
    from qauv.cosim.engine.results import last_row, write_run_info  # inside: numpy: the waiting process, after a crash

    result, path = out / "result.csv", out / "run.json"
    if _written_since(result, started):
        row = last_row(result)
        line += "; result.csv holds " + (
            f"the rows up to t = {row['time']:g} s (those of the chunk of steps in progress are lost)" if row else
            "its header only (the rows of the chunk of steps in progress are lost)")
    if not _written_since(path, started):
        return line
    try:
        info = json.loads(path.read_text())
        if "ended" not in info:
            with output.folder_lock(out, "run"):
                write_run_info(result, {**info, "ended": f"crashed: {line}"})
    except (OSError, ValueError, ConfigurationError):  # gone, not JSON, or a new run holds the folder
        pass
    return line


def _written_since(path: Path, started: float) -> bool:
    """Whether `path` exists and was written at or after `started` (time.time()): this run's file."""
    try:
        return path.stat().st_mtime >= started
    except OSError:
        return False
