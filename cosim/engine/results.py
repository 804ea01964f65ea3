"""result.csv and run.json: written as the run goes, read back for figures and checks.

result.csv: a header row of column names (`time`, then `instance.variable`),
then one row per communication point, numbers only: Reals in their shortest
round-trip form (reading them back gives the exact values the FMUs produced;
an FMI 3.0 Float32 as the float64 it widens to exactly), Integers and
Enumerations as integers (an FMI 3.0 Int64 or UInt64 exactly, also beyond
2^53: `pandas.read_csv` reads such a column as int64, uint64 above 2^63),
Booleans as 0 or 1, and Strings (the only non-numbers) always quoted.
`pandas.read_csv(path)` and, without String columns,
`numpy.loadtxt(path, delimiter=",", skiprows=1)` read it (the latter as
floats).

run.json beside it: each column's unit and type, and the run's provenance
(see `qauv.cosim.engine.master`); `read_result` takes the units from there.

The rows are formatted by a child process (`qauv.cosim.engine.csv_sink`, run as a script) fed
with raw float64 rows (and String cells) through a pipe, so that the master's
core is left to the FMUs. Every row handed to `ResultWriter.write` is in the
file once `close` returns, also when the master stops on an error.
"""
import csv
import fcntl
import json
import struct
import subprocess
import sys
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from qauv.cosim.engine import csv_sink
from qauv.cosim.engine.blas import one_thread_env
from qauv.errors import OutputError

#: Pipe capacity asked for (bytes): Linux's default maximum for an unprivileged process.
PIPE_BYTES = 1 << 20
#: csv_sink column letters whose float64 cells carry the bits of an int64 (l) or uint64 (u) value.
BITS = {"l": np.int64, "u": np.uint64}
#: run.json column types read back exactly as integers (an FMI 3.0 Enumeration is an Int64).
EXACT_TYPES = {"Int64": np.int64, "UInt64": np.uint64, "Enumeration": np.int64}
#: Name of the provenance file beside result.csv.
RUN_INFO = "run.json"
#: Frame header of the pipe to csv_sink: number of rows, bytes of String cells.
FRAME = struct.Struct("<QQ")


def unit_of(variable):
    """The unit an FMI variable declares, directly or through its type.

    Parameters
    ----------
    variable : fmpy.model_description.ScalarVariable
        A variable of an fmpy ModelDescription.

    Returns
    -------
    str
        The unit's name, '' for none.
    """
    if variable.unit:
        return variable.unit
    declared = variable.declaredType
    return getattr(declared, "unit", None) or ""


def run_info_path(result_path):
    """Where a result file's run.json lies.

    Parameters
    ----------
    result_path : path-like
        The result.csv.

    Returns
    -------
    pathlib.Path
        run.json in the same folder.
    """
    return Path(result_path).with_name(RUN_INFO)


def write_run_info(result_path, info):
    """Write the units, types and provenance of a run beside its result file.

    Parameters
    ----------
    result_path : path-like
        The result.csv.
    info : dict
        JSON-serialisable: "columns" (name, unit, type of each column) and the provenance.

    Returns
    -------
    pathlib.Path
        The run.json written.
    """
    path = run_info_path(result_path)
    data = (json.dumps(info, indent=1) + "\n").encode()
    try:  # rewritten in place: on a full disk the file's own blocks still take the run's ending
        with open(path, "r+b") as f:
            f.write(data)
            f.truncate()
    except FileNotFoundError:
        path.write_bytes(data)
    return path


class SinkProcess:
    """A writer process fed with row blocks through a pipe; `close()` waits until it has written them all.

    `command`: the process's argv; it reads `setup` (bytes) first, then frames
    (FRAME: the number of rows and of String bytes, the rows as float64, the
    String cells separated by NUL) until its input ends. `path`: the file it
    writes, for messages.
    """

    def __init__(self, command, path, setup=b""):
        self.path = Path(path)
        # its own session: Ctrl-C at the terminal reaches the master only, which stops between two chunks of steps
        # and closes this writer, so that every row handed to it is written
        self.sink = subprocess.Popen(command, stdin=subprocess.PIPE, stderr=subprocess.PIPE, env=one_thread_env(),
                                     start_new_session=True)
        # a pipe that holds a whole chunk lets the master write it without waiting for the formatting; where
        # the system refuses that size (pipe-max-size, a container's limits) the default pipe only waits more
        try:
            fcntl.fcntl(self.sink.stdin.fileno(), getattr(fcntl, "F_SETPIPE_SZ", 1031), PIPE_BYTES)
        except OSError:
            pass
        if setup:
            self._send(setup)

    def write(self, rows, strings=()):
        """Append a (rows, width) float64 block (l and u columns: the values' bits); `strings`: the String cells,
        row by row (no NUL in them)."""
        block = np.ascontiguousarray(rows, dtype=np.float64)
        text = "\0".join(strings).encode("utf-8") if len(strings) else b""
        self._send(FRAME.pack(len(block), len(text)), memoryview(block).cast("B"), text)

    def _send(self, *parts):
        try:
            for part in parts:
                self.sink.stdin.write(part)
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
        with self.sink.stderr:
            error = self.sink.stderr.read().decode(errors="replace").strip()
        if self.sink.wait() == csv_sink.FULL_EXIT:
            raise OutputError(error.splitlines()[-1])
        if self.sink.wait() != 0:
            raise OSError(f"writing {self.path} failed: {error.splitlines()[-1] if error else 'no message'}")


class ResultWriter(SinkProcess):
    """Writes the header now and row blocks in order; `close()` waits until all are on disk.

    `kinds`: the csv_sink letter of each column (time: "r"; value_types.ValueType.csv).
    """

    def __init__(self, path, names, kinds):
        path = Path(path)
        path.parent.mkdir(parents=True, exist_ok=True)
        with open(path, "w", newline="") as f:
            csv.writer(f, lineterminator="\n").writerow(names)
        self.width = len(names)
        # run by path, so that it imports numpy and orjson only, not qauv
        super().__init__([sys.executable, csv_sink.__file__, str(path), kinds], path)


class Writers:
    """Hands every block to each of `writers` (ResultWriter's interface); `close()` closes them all, then raises
    the first one's OSError."""

    def __init__(self, writers):
        self.writers = list(writers)

    def write(self, rows, strings=()):
        """Hand the block to each writer."""
        for writer in self.writers:
            writer.write(rows, strings)

    def close(self):
        """Close every writer; OSError: the first that failed."""
        errors = []
        for writer in self.writers:
            try:
                writer.close()
            except OSError as error:
                errors.append(error)
        if errors:
            raise errors[0]


class MemoryWriter:
    """Keeps the row blocks of a run in memory (ResultWriter's interface); `result()` gives them back.

    For callers that need the numbers: a sweep case that keeps no result.csv
    computes its metrics from them, with no writer process beside it; `qauv run`
    draws its figures from them instead of reading result.csv back. `then`: a
    ResultWriter that gets every block too (the file), or None.
    """

    def __init__(self, names, units, kinds, then=None):
        self.names, self.units, self.kinds = list(names), list(units), kinds
        self.blocks, self.strings, self.then = [], [], then

    def write(self, rows, strings=()):
        """Keep a copy of a (rows, width) float64 block and its String cells (row by row); pass them on."""
        self.blocks.append(np.array(rows, dtype=np.float64))
        self.strings.extend(strings)
        if self.then is not None:
            self.then.write(rows, strings)

    def close(self):
        """Close the file writer, if any."""
        if self.then is not None:
            self.then.close()

    def result(self):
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


class MissingColumn(KeyError):
    """A column the result does not have; the message names it (and the columns there are)."""

    def __str__(self):
        return str(self.args[0])


@dataclass
class Result:
    """A result file in memory: column names, units, the (rows, columns) numbers and the String columns.

    String columns are NaN in `data`; `text` holds them by name. Int64 and UInt64 columns (and FMI 3.0
    Enumerations) are in `data` as the nearest float64; `exact` holds their values by name.
    """

    names: list
    units: list
    data: np.ndarray
    text: dict = field(default_factory=dict)
    exact: dict = field(default_factory=dict)

    def __getitem__(self, name):
        """The column `name` (e.g. 'plant.x'; an exact one as int64 or uint64); MissingColumn naming the columns
        there are."""
        if name in self.text:
            return np.array(self.text[name], dtype=object)
        if name in self.exact:
            return self.exact[name]
        try:
            return self.data[:, self.names.index(name)]
        except ValueError:
            raise MissingColumn(f"no column {name!r} in the result (columns: {', '.join(self.names)})") from None

    def __contains__(self, name):
        return name in self.names

    @property
    def time(self):
        return self.data[:, 0]


def read_result(path):
    """Read a result.csv back, with the units of the run.json beside it.

    Parameters
    ----------
    path : path-like
        A result.csv as the master writes it: a header row of names, then numbers
        (Booleans 0/1; String columns quoted).

    Returns
    -------
    Result
        names, units ('' where unknown or without a run.json), data (rows x columns,
        float; NaN in String columns) and the String columns' text.
    """
    with open(path, newline="") as f:
        names = next(csv.reader(f))
    info = run_info_path(path)
    columns = json.loads(info.read_text())["columns"] if info.exists() else []
    units = {c["name"]: c["unit"] for c in columns}
    strings = [c["name"] for c in columns if c["type"] == "String"]
    integers = {c["name"]: EXACT_TYPES[c["type"]] for c in columns if c["type"] in EXACT_TYPES}
    units = [units.get(name, "") for name in names]
    if not strings:
        data = np.loadtxt(path, delimiter=",", skiprows=1, ndmin=2).reshape(-1, len(names))
        exact = {name: np.loadtxt(path, delimiter=",", skiprows=1, ndmin=1, usecols=names.index(name),
                                  dtype=dtype).reshape(-1) for name, dtype in integers.items() if name in names}
        return Result(names, units, data, exact=exact)
    with open(path, newline="") as f:
        rows = list(csv.reader(f))[1:]
    text = {name: [row[names.index(name)] for row in rows] for name in strings}
    exact = {name: np.array([int(row[names.index(name)]) for row in rows], dtype=dtype)
             for name, dtype in integers.items() if name in names}
    data = np.array([[np.nan if name in text else float(cell) for name, cell in zip(names, row)] for row in rows])
    return Result(names, units, data.reshape(-1, len(names)), text, exact)


def last_row(path):
    """{column: value} of the last row of a result.csv, read from the file's end (a run may be hours long).

    Parameters
    ----------
    path : Path
        The result.csv; its last row must lie within its last MiB.

    Returns
    -------
    dict
        Numbers as floats, other cells as their text; {} for a file with a header only.
    """
    with open(path, "rb") as f:
        header = next(csv.reader([f.readline().decode()]))
        f.seek(0, 2)
        size = f.tell()
        f.seek(max(0, size - (1 << 20)))
        lines = f.read().decode(errors="replace").splitlines()
    if len(lines) < 2 or lines[-1].startswith(header[0]):
        return {}
    row = next(csv.reader([lines[-1]]))

    def value(text):
        try:
            return float(text)
        except ValueError:
            return text
    return {name: value(text) for name, text in zip(header, row)}
