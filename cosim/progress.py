"""A one-line progress bar on a terminal (stderr), for the master's progress(fraction) callback."""
import math
import sys
import time

#: Off a terminal (lines=True): a line per this share of the work done, or after this many seconds.
LINE_STEP, LINE_PERIOD = 0.05, 10.0


class ProgressBar:
    """Call with the fraction done (0..1) and an optional detail text; `close()` clears the line.

    Draws only on a terminal. With `lines`, off a terminal (CI, nohup) it writes
    a plain line instead, when the work done crosses a multiple of LINE_STEP or
    LINE_PERIOD seconds have passed since the last line.
    """

    def __init__(self, label="", stream=None, width=40, lines=False):
        stream = stream or sys.stderr
        self.label, self.stream, self.width = label, stream, width
        self.active = stream.isatty()
        self.lines = lines and not self.active
        self.length = 0
        self.last = None  # (fraction, time.monotonic()) of the last plain line

    def __call__(self, fraction, detail=""):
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

    def _line_due(self, fraction):
        if self.last is None:
            return True
        done, at = self.last
        return _step(fraction) != _step(done) or time.monotonic() - at >= LINE_PERIOD

    def close(self):
        if self.active:
            self.stream.write("\r" + " " * self.length + "\r")
            self.stream.flush()


def _step(fraction):
    """The number of whole LINE_STEPs in `fraction` (robust to its rounding)."""
    return math.floor(fraction / LINE_STEP + 1e-9)
