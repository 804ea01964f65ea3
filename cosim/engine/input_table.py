"""Time tables of input values for unconnected FMU inputs (`inputs = "thrust.csv"` in a system file).

The CSV file has a header row `time,<input>,<input>,...` and then numbers
(Booleans as 0 or 1), times increasing, in s; two rows at the same time make a
step, the later row's values holding from that time on. At a communication
point t the master sets each input to the table's value at t:

- "linear": Real (Float64, Float32) columns interpolated linearly between
  the rows around t;
- "hold": the value of the last row with time <= t (integer, Boolean and
  Enumeration columns are always held, with their exact values: an Int64 or
  UInt64 column is read as integers, never through a float64);
- before the first row the first row's values, after the last the last's.

fmpy's `Input` does the same for continuous Real inputs (linear) and discrete
ones (hold), so a table gives the same run in both.
"""
from __future__ import annotations

import csv
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from qauv.cosim.engine.value_types import FMI2, FMI3
from qauv.errors import ConfigurationError

if TYPE_CHECKING:
    from collections.abc import Callable
    from os import PathLike

    from fmpy.model_description import ModelVariable
    from numpy.typing import ArrayLike, NDArray

#: Integer ranges by type name (an Enumeration: FMI 3.0's Int64; the FMU refuses what its own type cannot hold).
_RANGES = {name: (t.low, t.high) for name, t in {**FMI3, "Integer": FMI2["Integer"]}.items()
           if t.low is not None and t.high is not None}

INTERPOLATIONS = ("linear", "hold")
#: Times within this fraction (of max(1, |t|)) of a table time count as that time for "hold".
_TIME_TOLERANCE = 1e-9
#: Interpolated by "linear".
_REAL = ("Real", "Float64", "Float32")


@dataclass
class InputTable:
    """The columns of one instance's input table: `times` (rows,), `values` (rows, columns)."""

    path: Path
    interpolation: str
    variables: list  # fmpy ModelVariable per column
    times: np.ndarray
    values: np.ndarray  # float64; integer columns also exactly in `integers`
    integers: dict = field(default_factory=dict)  # column -> int64 (uint64 for UInt64) values

    @property
    def names(self) -> tuple[str, ...]:
        return tuple(v.name for v in self.variables)

    def at(self, t: ArrayLike) -> list[NDArray[Any]]:
        """The input values at the times `t` (s): one array per column, float64 or (integer columns) exact."""
        t = np.asarray(t, dtype=float)
        tolerance = _TIME_TOLERANCE * np.maximum(1.0, np.abs(t))
        held = np.maximum(np.searchsorted(self.times, t + tolerance, side="right") - 1, 0)
        at_row = np.abs(self.times[held] - t) <= tolerance  # at a row's time: that row (of a step, the later one)
        columns = []
        for j, variable in enumerate(self.variables):
            if self.interpolation == "linear" and variable.type in _REAL:
                columns.append(np.where(at_row, self.values[held, j], np.interp(t, self.times, self.values[:, j])))
            else:
                columns.append(self.integers[j][held] if j in self.integers else self.values[held, j])
        return columns


def read_input_table(path: str | PathLike[str], interpolation: str,
                     variable_of: Callable[[str], ModelVariable]) -> InputTable:
    """The InputTable in CSV file `path`; `variable_of(column name)` checks a column and gives its variable.

    Raises ConfigurationError naming the file, row and column of any problem.
    """
    path = Path(path)
    if interpolation not in INTERPOLATIONS:
        raise ConfigurationError(f"input table {path}: interpolation = {interpolation!r}: expected one of "
                                 f"{', '.join(INTERPOLATIONS)}")
    try:
        with open(path, newline="") as f:
            rows = list(csv.reader(f))
    except FileNotFoundError:
        raise ConfigurationError(f"input table {path} does not exist") from None
    except (OSError, UnicodeDecodeError, csv.Error) as error:
        raise ConfigurationError(f"input table {path}: {error}") from None
    if not rows or not rows[0] or rows[0][0].strip() != "time" or len(rows[0]) < 2:
        raise ConfigurationError(f"input table {path}: expected a header row `time,<input>,...`, "
                                 f"found {rows[0] if rows else 'an empty file'}")
    names = [name.strip() for name in rows[0][1:]]
    duplicate = next((n for n in names if names.count(n) > 1), None)
    if duplicate:
        raise ConfigurationError(f"input table {path}: column {duplicate!r} appears twice")
    variables = [variable_of(name) for name in names]
    data = []
    for number, row in enumerate(rows[1:], start=2):
        if len(row) != len(rows[0]):
            raise ConfigurationError(f"input table {path}, row {number}: {len(row)} values, expected {len(rows[0])}")
        data.append([_number(path, number, column, text, variable)
                     for column, text, variable in zip(rows[0], row, [None] + variables)])
    if not data:
        raise ConfigurationError(f"input table {path}: no rows after the header")
    table = np.array([[float(x) for x in row] for row in data], dtype=float)
    times = table[:, 0]
    if not np.all(np.diff(times) >= 0):
        k = int(np.argmax(np.diff(times) < 0))
        raise ConfigurationError(f"input table {path}, row {k + 3}: time {float(times[k + 1])!r} s is before "
                                 f"{float(times[k])!r} s: expected increasing times (equal ones for a step)")
    integers = {j: np.array([row[j + 1] for row in data], dtype=np.uint64 if v.type == "UInt64" else np.int64)
                for j, v in enumerate(variables) if _integer(v)}
    return InputTable(path, interpolation, variables, times, table[:, 1:], integers)


def _integer(variable):
    return variable is not None and variable.type not in _REAL + ("Boolean",)


def _number(path, row, column, text, variable):
    """The cell's value: a float, or an int for an integer column (exact, within the type's range)."""
    kind = "Real" if variable is None else variable.type
    try:
        value = float(text)
    except ValueError:
        value = None
    if value is not None and _integer(variable):
        try:
            value = int(text)
        except ValueError:  # 5.0, 1e3: integral floats
            value = int(value) if np.isfinite(value) and value == int(value) else None
        low, high = _RANGES.get(kind, (-np.inf, np.inf))
        if value is not None and not low <= value <= high:
            raise ConfigurationError(f"input table {path}, row {row}, column {column.strip()}: {text!r}: "
                                     f"out of the range of {kind} ({low} .. {high})")
    if (value is None or not np.isfinite(value)
            or (kind == "Boolean" and value not in (0.0, 1.0))):
        expected = "0 or 1" if kind == "Boolean" else "an integer" if _integer(variable) else "a number"
        raise ConfigurationError(f"input table {path}, row {row}, column {column.strip()}: {text!r}: "
                                 f"expected {expected}")
    return value
