"""A one-line progress bar on a terminal (stderr), for the master's progress(fraction) callback."""
import sys


class ProgressBar:
    """Call with the fraction done (0..1); `close()` clears the line. Draws only on a terminal."""

    def __init__(self, label="", stream=None, width=40):
        stream = stream or sys.stderr
        self.label, self.stream, self.width = label, stream, width
        self.active = stream.isatty()

    def __call__(self, fraction):
        if self.active:
            filled = round(self.width * fraction)
            self.stream.write(f"\r{self.label}[{'#' * filled}{'.' * (self.width - filled)}] {fraction:4.0%}")
            self.stream.flush()

    def close(self):
        if self.active:
            self.stream.write("\r" + " " * (len(self.label) + self.width + 8) + "\r")
            self.stream.flush()
