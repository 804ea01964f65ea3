"""A one-line progress bar on a terminal (stderr), for the master's progress(fraction) callback."""
from __future__ import annotations

import math
import sys
import time

TYPE_CHECKING = False  # typing.TYPE_CHECKING without loading typing; pyright and ruff take it as True
if TYPE_CHECKING:
    from typing import TextIO

#: Off a terminal (lines=True): a line per this share of the work done, or after this many seconds.
LINE_STEP, LINE_PERIOD = 0.05, 10.0


class ProgressBar:
    """Call with the fraction done (0..1) and an optional detail text; `close()` clears the line.

    Draws only on a terminal. With `lines`, off a terminal (CI, nohup) it writes
    a plain line instead, when the work done crosses a multiple of LINE_STEP or
    LINE_PERIOD seconds have passed since the last line.
    """

    def __init__(self, label: str = "", stream: TextIO | None = None, width: int = 40, lines: bool = False) -> None:
        out = stream or sys.stderr
        self.label, self.stream, self.width = label, out, width
        self.active = out.isatty()
        self.lines = lines and not self.active
        self.length = 0
        self.last: tuple[float, float] | None = None  # (fraction, time.monotonic()) of the last plain line

    def __call__(self, fraction: float, detail: str = "") -> None:
        if self.active:
            filled = round(self.width * fraction)
            line = f"{self.label}[{'#' * filled}{'.' * (self.width - filled)}] {fraction:4.0%} {detail}".rstrip()
            self.stream.write("\r" + line.ljust(self.length))
            self.stream.flush()
            self.length = len(line)
        elif self.lines and self._line_due(fraction):
            self.stream.write(f"{self.label}{fraction:.0%} {detail}".rstrip() + "\n")
            self.stream.flush()
            self.last = (fraction, time.monotonic())

    def _line_due(self, fraction: float) -> bool:
        if self.last is None:
            return True
        done, at = self.last
        return _step(fraction) != _step(done) or time.monotonic() - at >= LINE_PERIOD

    def close(self) -> None:
        if self.active:
            self.stream.write("\r" + " " * self.length + "\r")
            self.stream.flush()


def _step(fraction: float) -> int:
    """The number of whole LINE_STEPs in `fraction` (robust to its rounding)."""
    return math.floor(fraction / LINE_STEP + 1e-9)


class MissionProgress:
    """The master's progress(fraction) as a bar line with the simulated time, the wall time and an ETA.

    `bar`: a ProgressBar; start, stop: the run's start and stop times (s). The
    ETA assumes the rest runs at the mean rate so far (the cost of a step does
    not grow over a run). Redraws at most every `period` s of wall time.
    """

    def __init__(self, bar: ProgressBar, start: float, stop: float, period: float = 0.2) -> None:
        self.bar, self.start, self.stop, self.period = bar, start, stop, period
        self.began = time.monotonic()
        self.drawn = -math.inf

    def __call__(self, fraction: float) -> None:
        now = time.monotonic()
        if now - self.drawn < self.period and fraction < 1:
            return
        self.drawn = now
        wall = now - self.began
        eta = wall * (1 - fraction) / fraction if fraction > 0 else math.inf
        simulated = self.start + fraction * (self.stop - self.start)
        self.bar(fraction, f"t = {simulated:.0f} of {self.stop:g} s, wall {clock(wall)}, ETA {clock(eta)}")


def clock(seconds: float) -> str:
    """`seconds` as h:mm:ss (m:ss under an hour); '?' when not finite."""
    if not math.isfinite(seconds):
        return "?"
    minutes, s = divmod(round(seconds), 60)
    hours, minutes = divmod(minutes, 60)
    return f"{hours}:{minutes:02d}:{s:02d}" if hours else f"{minutes}:{s:02d}"
