"""A one-line progress bar on a terminal (stderr), for the master's progress(fraction) callback."""
import sys


class ProgressBar:
    """Call with the fraction done (0..1) and an optional detail text; `close()` clears the line.

    Draws only on a terminal.
    """

    def __init__(self, label="", stream=None, width=40):
        stream = stream or sys.stderr
        self.label, self.stream, self.width = label, stream, width
        self.active = stream.isatty()
        self.length = 0

    def __call__(self, fraction, detail=""):
        if self.active:
            filled = round(self.width * fraction)
            line = f"{self.label}[{'#' * filled}{'.' * (self.width - filled)}] {fraction:4.0%} {detail}".rstrip()
            self.stream.write("\r" + line.ljust(self.length))
            self.stream.flush()
            self.length = len(line)

    def close(self):
        if self.active:
            self.stream.write("\r" + " " * self.length + "\r")
            self.stream.flush()
