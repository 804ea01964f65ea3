"""The stop signals of a run: SIGINT (Ctrl-C), SIGTERM and SIGHUP, each stopping it between two chunks of steps,
and a watchdog for an FMU that does not return.

Within `stops_between_chunks` a stop signal only marks the run stopped; check() raises Stopped at the next
chunk's end, after its rows are written (exit code 128 + the signal's number: 130, 143, 129). The signal
also reaches a watchdog thread (through the interpreter's wakeup file descriptor, which the C-level handler
writes even while the main thread is inside an FMU). When the run has not stopped GRACE seconds later, an
FMU's call has not returned: the watchdog signals the main thread again, and this time the handler raises
Stopped where the main thread is, so that an FMU running Python there (a pythonfmu FMU, ours) fails its call
and the master writes every row up to that step. An FMU that runs no Python (a C loop that never returns)
cannot be ended that way: GRACE seconds later the watchdog calls `abandon(stopped)`, which writes what can
be written and ends the process.
"""
from __future__ import annotations

import os
import select
import signal
import sys
import threading
from contextlib import contextmanager

from qauv.errors import SIGNAL_EXIT_BASE

TYPE_CHECKING = False  # typing.TYPE_CHECKING without loading typing; pyright and ruff take it as True
if TYPE_CHECKING:
    from collections.abc import Callable, Iterator, Sequence
    from types import FrameType
    from typing import NoReturn

#: The signals that stop a run, as SIGINT does.
STOP_SIGNALS = (signal.SIGINT, signal.SIGTERM, signal.SIGHUP)
#: Seconds the watchdog waits for the run to stop, before each of its two steps.
GRACE = 2.0
#: In the child process of a contained command (qauv.cosim.commands.contained): the pipe on which it reports its
#: exit code to the command's process before it ends (exit_process); None elsewhere.
EXIT_REPORT: int | None = None


def report_fds() -> tuple[int, ...]:
    """The file descriptors a writer process keeps open (subprocess's pass_fds): EXIT_REPORT's, so that a contained
    command waits for the writer's last rows even when its own process ended without reporting."""
    return () if EXIT_REPORT is None else (EXIT_REPORT,)


def exit_process(code: int) -> NoReturn:
    """End this process now with exit code `code` (os._exit, after flushing stdout and stderr), reporting the
    code first where a contained command's process waits for it (EXIT_REPORT): an end it chose, not a crash."""
    for stream in (sys.stdout, sys.stderr):
        try:
            stream.flush()
        except (OSError, ValueError):
            pass
    if EXIT_REPORT is not None:
        os.write(EXIT_REPORT, bytes([code & 0xFF]))
    os._exit(code)


class Stopped(KeyboardInterrupt):
    """A stop signal ended the run; `signum` names it, `exit_code` is 128 + its number."""

    def __init__(self, signum: int) -> None:
        super().__init__(signal.Signals(signum).name)
        self.signum = signum
        self.exit_code = SIGNAL_EXIT_BASE + signum

    @property
    def name(self) -> str:
        """The signal's name, e.g. 'SIGTERM'."""
        return signal.Signals(self.signum).name


@contextmanager
def stops_between_chunks(abandon: Callable[[Stopped], object] | None = None) -> Iterator[Callable[[], None]]:
    """Within the block the stop signals only mark the run stopped; yields check(), which raises Stopped once one came.

    Parameters
    ----------
    abandon : callable, optional
        abandon(Stopped) when an FMU's call did not return after a signal and after the watchdog's own; it
        should write what it can and end the process (it is called in the watchdog's thread).

    Outside the main thread, and for a signal whose handler is not the default one (an application's own),
    nothing changes. The block's end raises Stopped too when one came.
    """
    came: list[int] = []
    settled = threading.Event()

    def check() -> None:
        if came:
            settled.set()
            raise Stopped(came[0])

    def handler(signum: int, frame: FrameType | None) -> None:
        if came and hung.is_set():  # the watchdog's second signal: stop where the main thread is
            settled.set()
            raise Stopped(came[0])
        if not came:
            came.append(signum)

    ours = [s for s in STOP_SIGNALS if signal.getsignal(s) in (signal.default_int_handler, signal.SIG_DFL)] \
        if threading.current_thread() is threading.main_thread() else []
    if not ours:
        yield check
        return
    hung = threading.Event()
    previous = {s: signal.signal(s, handler) for s in ours}
    wake, woken = os.pipe()
    stop, stopped = os.pipe()
    for fd in (wake, woken):
        os.set_blocking(fd, False)
    old_fd = signal.set_wakeup_fd(woken, warn_on_full_buffer=False)
    watchdog = threading.Thread(target=_watch, args=(wake, stop, ours, came, settled, hung, abandon), daemon=True)
    watchdog.start()
    try:
        yield check
    finally:
        settled.set()
        signal.set_wakeup_fd(old_fd)
        os.write(stopped, b"x")
        watchdog.join()
        for s, h in previous.items():
            # a contained command's child that is stopping ignores the copies of the signal still on their way
            # (the terminal's to the process group and the command's own, passed on): they must not interrupt
            # the writing of the rows and run.json
            signal.signal(s, signal.SIG_IGN if came and EXIT_REPORT is not None else h)
        for fd in (wake, woken, stop, stopped):
            os.close(fd)
    check()


def _watch(wake: int, stop: int, ours: Sequence[int], came: list[int], settled: threading.Event,
           hung: threading.Event, abandon: Callable[[Stopped], object] | None) -> None:
    """The watchdog: on a stop signal, GRACE s for the run to stop; then signal the main thread; then abandon."""
    while True:
        ready = select.select([wake, stop], [], [])[0]
        if stop in ready:
            return
        signums = [s for s in os.read(wake, 64) if s in ours]
        if signums:
            break
    if not came:
        came.append(signums[0])  # the main thread has not run the handler yet: it is inside an FMU
    if settled.wait(GRACE):
        return
    hung.set()
    signal.pthread_kill(threading.main_thread().ident, came[0])  # pyright: ignore[reportArgumentType] (set: it runs)
    if settled.wait(GRACE) or abandon is None:
        return
    abandon(Stopped(came[0]))

