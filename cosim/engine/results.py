"""result.csv: written as the run goes, read back for figures and checks.

Format: a header row of column names (`time`, then `instance.variable`), a
second header row with each column's unit (`s`, then the unit the FMU declares,
empty when it declares none), then one row per communication point. Numbers are
written in Python's shortest round-trip form, so reading them back gives the
exact values the FMUs produced.

The rows are formatted by a child process (`qauv.cosim.engine.csv_sink`) fed with raw
float64 rows through a pipe, so that the master's core is left to the FMUs.
Every row handed to `ResultWriter.write` is in the file once `close` returns,
also when the master stops on an error.
"""
import csv
import fcntl
import subprocess
import sys
from dataclasses import dataclass
from pathlib import Path

import numpy as np

#: Pipe capacity asked for (bytes): Linux's default maximum for an unprivileged process.
PIPE_BYTES = 1 << 20


def unit_of(variable):
    """The unit an fmpy ModelVariable declares (directly or through its type), '' for none."""
    if variable.unit:
        return variable.unit
    declared = variable.declaredType
    return getattr(declared, "unit", None) or ""


class ResultWriter:
    """Writes the header now and float64 row blocks in order; `close()` waits until all are on disk."""

    def __init__(self, path, names, units):
        self.path = Path(path)
        self.path.parent.mkdir(parents=True, exist_ok=True)
        with open(self.path, "w", newline="") as f:
            csv.writer(f, lineterminator="\n").writerows([names, units])
        self.width = len(names)
        self.sink = subprocess.Popen([sys.executable, "-m", "qauv.cosim.engine.csv_sink", str(self.path),
                                      str(self.width)],
                                     stdin=subprocess.PIPE, stderr=subprocess.PIPE)
        # a pipe that holds a whole chunk lets the master write it without waiting for the formatting
        fcntl.fcntl(self.sink.stdin.fileno(), getattr(fcntl, "F_SETPIPE_SZ", 1031), PIPE_BYTES)

    def write(self, rows):
        """Append a (rows, width) float64 block."""
        block = np.ascontiguousarray(rows, dtype=np.float64)
        try:
            self.sink.stdin.write(memoryview(block).cast("B"))
            self.sink.stdin.flush()
        except BrokenPipeError:
            self.close()

    def close(self):
        """Wait for every row to be written; OSError if the writer process failed."""
        if self.sink.stdin.closed:
            return
        try:
            self.sink.stdin.close()
        except BrokenPipeError:
            pass
        error = self.sink.stderr.read().decode(errors="replace").strip()
        if self.sink.wait() != 0:
            raise OSError(f"writing {self.path} failed: {error.splitlines()[-1] if error else 'no message'}")


@dataclass
class Result:
    """A result file in memory: column names, units and the (rows, columns) data."""

    names: list
    units: list
    data: np.ndarray

    def __getitem__(self, name):
        """The column `name` (e.g. 'plant.x'); KeyError naming the columns there are."""
        try:
            return self.data[:, self.names.index(name)]
        except ValueError:
            raise KeyError(f"no column {name!r} in the result (columns: {', '.join(self.names)})") from None

    def __contains__(self, name):
        return name in self.names

    @property
    def time(self):
        return self.data[:, 0]


def read_result(path):
    """The Result stored in the CSV file at `path`."""
    with open(path, newline="") as f:
        reader = csv.reader(f)
        names, units = next(reader), next(reader)
    data = np.loadtxt(path, delimiter=",", skiprows=2, ndmin=2)
    return Result(names, units, data.reshape(-1, len(names)))
