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
import json
import os
import signal
import sys
import time
import traceback
from contextlib import contextmanager

from qauv.cosim.engine import interrupts
from qauv.errors import STOP_EXIT_CODES, SimulationError

#: Linux's prctl option that signals a process when its parent ends.
_PR_SET_PDEATHSIG = 1


def contained(body, name, out):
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


def _read_to_end(fd):
    """Everything read from the pipe `fd` until every process that holds its other end has ended; closes it."""
    data = b""
    with open(fd, "rb", buffering=0) as pipe:
        while chunk := pipe.read(64):
            data += chunk
    return data


def _run_child(body, reported, command):
    """The child: body() under the command's name and pid; never returns."""
    from qauv.cosim.commands import output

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


def _end_with(command):
    """Have this child signalled SIGTERM when the command's process ends (Linux), or end now if it has."""
    if sys.platform.startswith("linux"):
        import ctypes

        ctypes.CDLL(None, use_errno=True).prctl(_PR_SET_PDEATHSIG, int(signal.SIGTERM), 0, 0, 0)
    if os.getppid() != command:
        os._exit(STOP_EXIT_CODES["SIGTERM"])


@contextmanager
def _passed_on(child):
    """Within the block, the stop signals this process does not ignore are passed on to `child`."""
    def forward(signum, frame):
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


def _ended_by_fmu(code, name, out, started):
    """The command's line and run.json's ending for a child that ended without reporting (exit `code`, negative:
    killed by that signal); 1."""
    how = f"was killed by {signal.Signals(-code).name}" if code < 0 else f"exited with code {code}"
    line = f"the run's process {how} before the run ended: an FMU ended it (a crash, its own exit, or the " \
           "system's memory killer)"
    kept = _rows_kept(out / "result.csv", started)
    if kept is not None:
        line += f"; result.csv holds {kept}"
    _mark(out, started, line)
    print(f"qauv {name}: {line}", file=sys.stderr)
    return SimulationError.exit_code


def _rows_kept(result, started):
    """What the run's result.csv holds, in words, or None when it is not this run's."""
    from qauv.cosim.engine.results import last_row

    if not _written_since(result, started):
        return None
    row = last_row(result)
    return f"the rows up to t = {row['time']:g} s (those of the chunk of steps in progress are lost)" if row else \
        "its header only (the rows of the chunk of steps in progress are lost)"


def _mark(out, started, line):
    """run.json's ending `crashed: line`, when run.json is this run's and has none (under the folder's lock)."""
    from qauv.cosim.commands.output import folder_lock
    from qauv.cosim.engine.results import write_run_info
    from qauv.errors import ConfigurationError

    path = out / "run.json"
    if not _written_since(path, started):
        return
    try:
        info = json.loads(path.read_text())
        if "ended" in info:
            return
        with folder_lock(out, "run"):
            write_run_info(out / "result.csv", {**info, "ended": f"crashed: {line}"})
    except (OSError, ValueError, ConfigurationError):  # gone, not JSON, or a new run holds the folder
        pass


def _written_since(path, started):
    """Whether `path` exists and was written at or after `started` (time.time()): this run's file."""
    try:
        return path.stat().st_mtime >= started
    except OSError:
        return False
