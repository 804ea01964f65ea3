"""The writers of a run's rows: result.csv through a child process, any other sink process, and the rows kept
in memory; and the end of a run that an FMU's call does not let stop (`abandon_run`).

The rows are formatted by a child process (`qauv.cosim.engine.csv_sink.main`, SinkProcess) fed
with raw float64 rows (and String cells) through a pipe, so that the master's
core is left to the FMUs. Every row handed to `ResultWriter.write` is in the
file once `close` returns, also when the master stops on an error.
"""
from __future__ import annotations

import contextlib
import csv
import fcntl
import os
import subprocess
import sys
import threading
import traceback
from pathlib import Path
from typing import TYPE_CHECKING, Any, BinaryIO, NoReturn

import numpy as np

from qauv.cosim.engine import csv_sink, interrupts
from qauv.cosim.engine.blas import one_thread_env
from qauv.cosim.engine.results import Result, write_run_info
from qauv.errors import OutputError

if TYPE_CHECKING:
    from collections.abc import Callable, Iterable, Mapping, Sequence
    from os import PathLike

    from numpy.typing import NDArray

    from qauv.cosim.engine.row_sinks import RowWriter

#: Pipe capacity asked for (bytes): Linux's default maximum for an unprivileged process.
PIPE_BYTES = 1 << 20
#: csv_sink column letters whose float64 cells carry the bits of an int64 (l) or uint64 (u) value.
BITS = {"l": np.int64, "u": np.uint64}
#: Frame header of the pipe to csv_sink and the other sink processes: number of rows, bytes of String cells.
FRAME = csv_sink.FRAME


class SinkProcess:
    """A writer process fed with row blocks through a pipe; `close()` waits until it has written them all.

    `main(*args)` is the writer, a module-level function: it reads `setup` (bytes) first, then frames
    (FRAME: the number of rows and of String bytes, the rows as float64, the String cells separated by
    NUL) from its stdin until its input ends, and ends with sys.exit's code on failure. It runs in a fork
    of this process where this process has one thread (it has imported the writer's modules already: no
    interpreter to start and no module to import, most of a writer's cost on a short run), else in a
    new interpreter that imports it. Either way in a session of its own: Ctrl-C at the terminal reaches
    the master only, which stops between two chunks of steps and closes this writer, so that every row
    handed to it is written. `path`: the file it writes, for messages.
    """

    def __init__(self, main: Callable[..., None], args: Sequence[str], path: str | PathLike[str],
                 setup: bytes = b"") -> None:
        self.path = Path(path)
        self._spawned: subprocess.Popen[bytes] | None = None  # the new interpreter, whose wait() reaps it
        if threading.active_count() == 1:
            self.stdin, self.stderr, self.pid = _forked(main, args)
        else:
            code = f"import sys; from {main.__module__} import {main.__name__}; {main.__name__}(*sys.argv[1:])"
            spawned = subprocess.Popen([sys.executable, "-c", code, *args], stdin=subprocess.PIPE,
                                       stderr=subprocess.PIPE, env=one_thread_env(), start_new_session=True,
                                       pass_fds=interrupts.report_fds())
            assert spawned.stdin is not None and spawned.stderr is not None  # pipes (stdin=PIPE, stderr=PIPE)
            self.stdin, self.stderr, self.pid = spawned.stdin, spawned.stderr, spawned.pid
            self._spawned = spawned
        # a pipe that holds a whole chunk lets the master write it without waiting for the formatting; where
        # the system refuses that size (pipe-max-size, a container's limits) the default pipe only waits more
        try:
            fcntl.fcntl(self.stdin.fileno(), getattr(fcntl, "F_SETPIPE_SZ", 1031), PIPE_BYTES)
        except OSError:
            pass
        if setup:
            self._send(setup)

    def write(self, rows: NDArray[np.float64], strings: Sequence[str] = ()) -> None:
        """Append a (rows, width) float64 block (l and u columns: the values' bits); `strings`: the String cells,
        row by row (no NUL in them)."""
        block = np.ascontiguousarray(rows, dtype=np.float64)
        text = "\0".join(strings).encode("utf-8") if len(strings) else b""
        # an ndarray is a buffer: numpy's stubs lack __buffer__
        self._send(FRAME.pack(len(block), len(text)), memoryview(block).cast("B"), text)  # pyright: ignore[reportArgumentType]

    def _send(self, *parts: bytes | memoryview) -> None:
        try:
            for part in parts:
                self.stdin.write(part)
            self.stdin.flush()
        except BrokenPipeError:
            self.close()

    def close(self) -> None:
        """Wait for every row to be written; OSError if the writer process failed."""
        if self.stdin.closed:
            return
        try:
            self.stdin.close()
        except BrokenPipeError:
            pass
        with self.stderr:
            error = self.stderr.read().decode(errors="replace").strip()
        code = self._wait()
        if code == csv_sink.FULL_EXIT:
            raise OutputError(error.splitlines()[-1])
        if code != 0:
            raise OSError(f"writing {self.path} failed: {error.splitlines()[-1] if error else 'no message'}")

    def _wait(self) -> int:
        """The writer's exit code, once it has ended."""
        if self._spawned is not None:
            return self._spawned.wait()
        return os.waitstatus_to_exitcode(os.waitpid(self.pid, 0)[1])


def _forked(main: Callable[..., None], args: Sequence[str]) -> tuple[BinaryIO, BinaryIO, int]:
    """Start main(*args) in a fork of this process: (its stdin to write, its stderr to read, its pid)."""
    data_in, data_out = os.pipe()
    errors_in, errors_out = os.pipe()
    pid = os.fork()
    if pid == 0:
        _run_forked(main, args, data_in, errors_out)
    os.close(data_in)
    os.close(errors_out)
    return os.fdopen(data_out, "wb"), os.fdopen(errors_in, "rb"), pid


def _run_forked(main: Callable[..., None], args: Sequence[str], stdin: int, stderr: int) -> NoReturn:
    """The fork's side: main(*args) on the pipes `stdin` and `stderr`, in a session of its own, with no other file
    of this process open (another writer's pipe left open here would never reach its end), then os._exit with
    its code: no clean-up of the parent's runs here."""
    code = 1
    try:
        os.setsid()
        os.dup2(stdin, 0)
        os.dup2(stderr, 2)
        keep = set(interrupts.report_fds()) | {0, 1, 2}
        for fd in [int(name) for name in os.listdir("/proc/self/fd")]:
            if fd not in keep:
                with contextlib.suppress(OSError):  # the listing's own descriptor, closed already
                    os.close(fd)
        sys.stdin = open(0, closefd=False)  # not the parent's stdin with what it may have buffered  # noqa: SIM115
        sys.stderr = open(2, "w", closefd=False)  # noqa: SIM115
        main(*args)
        code = 0
    except SystemExit as end:  # sys.exit(code) or sys.exit(message), as a script's end
        code = end.code if isinstance(end.code, int) else 1
        if isinstance(end.code, str):
            print(end.code, file=sys.stderr)
    except BaseException:  # noqa: BLE001 (reported as a script's uncaught exception is, then exit code 1)
        traceback.print_exc()
    finally:
        with contextlib.suppress(BaseException):
            sys.stderr.flush()
        os._exit(code)


class ResultWriter(SinkProcess):
    """Writes the header now and row blocks in order; `close()` waits until all are on disk.

    `kinds`: the csv_sink letter of each column (time: "r"; value_types.ValueType.csv).
    """

    def __init__(self, path: str | PathLike[str], names: Sequence[str], kinds: str) -> None:
        path = Path(path)
        path.parent.mkdir(parents=True, exist_ok=True)
        with open(path, "w", newline="") as f:
            csv.writer(f, lineterminator="\n").writerow(names)
        self.width = len(names)
        super().__init__(csv_sink.main, [str(path), kinds], path)


class MemoryWriter:
    """Keeps the row blocks of a run in memory (ResultWriter's interface); `result()` gives them back.

    For callers that need the numbers: a sweep case that keeps no result.csv
    computes its metrics from them, with no writer process beside it; `qauv run`
    draws its figures from them instead of reading result.csv back. `then`: a
    ResultWriter that gets every block too (the file), or None.
    """

    def __init__(self, names: Iterable[str], units: Iterable[str], kinds: str, then: RowWriter | None = None) -> None:
        self.names, self.units, self.kinds = list(names), list(units), kinds
        self.blocks: list[NDArray[np.float64]] = []
        self.strings: list[str] = []
        self.then = then

    def write(self, rows: NDArray[np.float64], strings: Sequence[str] = ()) -> None:
        """Keep a copy of a (rows, width) float64 block and its String cells (row by row); pass them on."""
        self.blocks.append(np.array(rows, dtype=np.float64))
        self.strings.extend(strings)
        if self.then is not None:
            self.then.write(rows, strings)

    def close(self) -> None:
        """Close the file writer, if any."""
        if self.then is not None:
            self.then.close()

    def result(self) -> Result:
        """The rows written so far as a Result."""
        data = np.vstack(self.blocks) if self.blocks else np.zeros((0, len(self.names)))
        columns = [n for n, kind in zip(self.names, self.kinds) if kind == "s"]
        text = {name: self.strings[i::len(columns)] for i, name in enumerate(columns)}
        exact = {}
        for j, (name, kind) in enumerate(zip(self.names, self.kinds)):
            if kind in BITS:
                exact[name] = data[:, j].view(BITS[kind]).copy()
                data[:, j] = exact[name]
        return Result(self.names, self.units, data, text, exact)


def abandon_run(stopped: interrupts.Stopped, writer: RowWriter, result_path: str | PathLike[str] | None,
                info: Mapping[str, Any]) -> NoReturn:
    """End the process after a stop signal that an FMU's call did not return from (the watchdog's last step).

    The rows handed to `writer` (every chunk before the one in progress) are written, run.json (beside
    `result_path`, from `info`) says how the run ended, one line goes to stderr, and the exit code is
    128 + the signal's number.
    """
    ended = (f"interrupted ({stopped.name}): an FMU's call did not return within {2 * interrupts.GRACE:g} s; the "
             "rows of the chunk of steps in progress are lost")
    try:
        writer.close()
        if result_path is not None:
            write_run_info(result_path, {**info, "ended": ended})
    except OSError as error:
        ended += f"; {error}"
    print(ended, file=sys.stderr, flush=True)
    interrupts.exit_process(stopped.exit_code)
