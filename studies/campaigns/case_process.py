"""Each case of a campaign in a process of its own beside its Dask worker, so that an FMU that hangs, crashes
or exhausts memory ends that process, never the worker (docs/campaigns.md, "Fault model").

A worker keeps one case process (CaseProcess, a fresh `python -m qauv.studies.campaigns.case_process`) and hands it
one case at a time over a pipe; the FMUs run there, in their own interpreter. The worker waits for the case
within its wall-time limit (`--case-timeout S`, else derived from the case's own pace: FLOOR seconds until
its first chunk of steps is done, then FACTOR times the whole run's time projected from the chunks done so
far). A case past its limit is a CaseTimeout: its process is killed and the next case gets a new one. A case
whose process dies (a segfault, `os._exit`, the memory killer) is a CaseCrashed, for the campaign to run
once more alone (qauv.studies.campaigns.campaign.collect). After any case that did not end ok the process is replaced
too, so that what a failing FMU left behind (memory it kept after a MemoryError, threads) never meets the
next case. The case process ends when its worker does (it watches its parent).
"""
from __future__ import annotations

import importlib
import os
import pickle
import select
import signal
import struct
import subprocess
import sys
import threading
import time
from collections.abc import Callable
from typing import Any

#: Seconds a case may run before its first chunk of steps is done, and the least limit it gets (s).
FLOOR = 60.0
#: A case's limit, once it has a pace: this many times its projected wall time.
FACTOR = 10.0
#: Seconds a new case process may take to start (its imports), before any case's limit runs.
START = 300.0
#: What a case process imports before it says it is ready, so that no case's limit pays for them.
PRELOAD = ("qauv.studies.campaigns.sweep", "qauv.cosim.engine.master")
_LENGTH = struct.Struct("!Q")


class CaseTimeout(Exception):
    """A case did not end within its wall-time limit; its process was killed."""


class CaseCrashed(Exception):
    """A case's process died while running it (the message says how)."""


def case_limit(elapsed: float, fraction: float, limit: float | None = None) -> float:
    """The wall-time limit of a case (s): `limit` when given, else from its pace.

    Parameters
    ----------
    elapsed : float
        Seconds since the case started.
    fraction : float
        Share of its steps done in that time (0 before its first chunk).
    limit : float, optional
        The fixed limit (`--case-timeout`), s.

    Returns
    -------
    float
        FLOOR until the first chunk, then max(FLOOR, FACTOR · elapsed / fraction).
    """
    if limit is not None:
        return limit
    return FLOOR if fraction <= 0 else max(FLOOR, FACTOR * elapsed / fraction)


class CaseProcess:
    """A process that runs one case at a time for its worker; started at the first case, replaced as needed."""

    def __init__(self) -> None:
        self.process: subprocess.Popen[bytes] | None = None
        self.requests: int | None = None  # the pipe's ends in this process: requests to it, its replies
        self.replies: int | None = None
        self.ready = False

    def run(self, function: Callable[..., Any], args: tuple[Any, ...], limit: float | None = None) -> Any:
        """`function(*args, progress=callback)` in the case process; what it returns.

        Parameters
        ----------
        function : callable
            Importable by name (it is pickled); progress(fraction) reports its share of steps done.
        args : tuple
            Its picklable arguments.
        limit : float, optional
            Wall-time limit (s); default case_limit's, from the case's pace.

        Raises
        ------
        CaseTimeout
            The case ran past its limit; the process was killed.
        CaseCrashed
            The process died while running it.
        """
        requests, replies = self.start()
        self._wait_ready(replies)
        started = time.monotonic()
        _send(requests, (function, args))
        deadline = started + case_limit(0.0, 0.0, limit)
        while True:
            try:
                kind, value = _receive(replies, deadline)
            except TimeoutError:
                self.close()
                raise CaseTimeout(f"did not end within {deadline - started:.3g} s "
                                  f"({'--case-timeout' if limit is not None else 'the limit from its pace'}); "
                                  "its process was killed") from None
            except EOFError:
                raise CaseCrashed(f"its process {self._ending()}") from None
            if kind == "progress":
                deadline = started + case_limit(time.monotonic() - started, value, limit)
                continue
            if kind == "error":
                self.close()
                raise RuntimeError(value)
            return value

    def replace(self) -> None:
        """End the process and start another for the next case (its imports overlap what comes before it)."""
        self.close()
        self.start()

    def close(self) -> None:
        """Kill the process (and its process group: the FMUs' own children) and wait for it."""
        if self.process is None:
            return
        try:
            os.killpg(self.process.pid, signal.SIGKILL)
        except ProcessLookupError:
            pass
        self.process.wait()
        for fd in (self.requests, self.replies):
            if fd is not None:
                os.close(fd)
        self.process = self.requests = self.replies = None

    def start(self) -> tuple[int, int]:
        """Start the process, unless it runs; the ends of its pipes here (requests, replies)."""
        if self.process is None or self.process.poll() is not None or self.requests is None or self.replies is None:
            self.close()
            to_child, self.requests = os.pipe()
            self.replies, from_child = os.pipe()
            self.process = subprocess.Popen([sys.executable, "-m", "qauv.studies.campaigns.case_process",
                                             str(to_child), str(from_child)], pass_fds=(to_child, from_child),
                                            stdin=subprocess.DEVNULL, start_new_session=True)
            os.close(to_child)
            os.close(from_child)
            self.ready = False
        return self.requests, self.replies

    def _wait_ready(self, replies: int) -> None:
        """Wait for the process's imports (START s at most); CaseCrashed if it died or did not get there."""
        if self.ready:
            return
        try:
            _receive(replies, time.monotonic() + START)
        except (EOFError, TimeoutError):
            raise CaseCrashed(f"its process did not start within {START:g} s: it {self._ending()}") from None
        self.ready = True

    def _ending(self) -> str:
        """How the process ended ("ended with exit code 3", "was ended by signal 11 (SIGSEGV)"); it is closed."""
        assert self.process is not None  # it was started: its pipe told of its end
        try:
            code = self.process.wait(timeout=10)  # its pipe closes as it exits: it is about to be reaped
        except subprocess.TimeoutExpired:
            self.close()
            return "closed its pipe and was killed"
        self.close()
        if code < 0:
            return f"was ended by signal {-code} ({signal.Signals(-code).name})"
        return f"ended with exit code {code}"


def _send(fd: int, message: object) -> None:
    data = pickle.dumps(message)
    view = memoryview(_LENGTH.pack(len(data)) + data)
    while view:
        view = view[os.write(fd, view):]


def _receive(fd: int, deadline: float | None = None) -> Any:
    """The next message on `fd`; EOFError at its end, TimeoutError past `deadline` (time.monotonic())."""
    length = _LENGTH.unpack(_read(fd, _LENGTH.size, deadline))[0]
    return pickle.loads(_read(fd, length, deadline))


def _read(fd: int, n: int, deadline: float | None) -> bytes:
    chunks = []
    while n:
        if deadline is not None:
            wait = deadline - time.monotonic()
            if wait <= 0 or not select.select([fd], [], [], wait)[0]:
                raise TimeoutError
        chunk = os.read(fd, min(n, 1 << 20))
        if not chunk:
            raise EOFError
        chunks.append(chunk)
        n -= len(chunk)
    return b"".join(chunks)


def serve(requests: int, replies: int) -> None:
    """The case process: run each (function, args) that comes on `requests`, reply on `replies`, until EOF."""
    _end_with_parent()
    for name in PRELOAD:
        importlib.import_module(name)
    _send(replies, ("ready", None))
    while True:
        try:
            function, args = _receive(requests)
        except EOFError:
            return
        try:
            reply = ("done", function(*args, progress=lambda fraction: _send(replies, ("progress", fraction))))
        except Exception as error:  # a fault of the case's own code, not of its FMUs (those are its row)
            reply = ("error", one_line(error))
        _send(replies, reply)


def _end_with_parent(every: float = 1.0) -> None:
    """Exit when the worker that started this process is gone (checked every `every` s, in a thread)."""
    parent = os.getppid()

    def watch() -> None:
        while os.getppid() == parent:
            time.sleep(every)
        os._exit(1)

    threading.Thread(target=watch, daemon=True).start()


def one_line(error: BaseException) -> str:
    """The message of `error` on one line; its type first unless it is one of the project's errors (exit_code)."""
    text = " ".join(str(error).split())
    return text if hasattr(error, "exit_code") else f"{type(error).__name__}: {text}"


if __name__ == "__main__":
    serve(int(sys.argv[1]), int(sys.argv[2]))
