"""Time tables of input values for unconnected FMU inputs (`inputs = "thrust.csv"` in a system file).

The CSV file has a header row `time,<input>,<input>,...` and then numbers
(Booleans as 0 or 1), times strictly increasing, in s. At a communication
point t the master sets each input to the table's value at t:

- "linear": Real columns interpolated linearly between the rows around t;
- "hold": the value of the last row with time <= t (Integer, Boolean and
  Enumeration columns are always held);
- before the first row the first row's values, after the last the last's.

fmpy's `Input` does the same for continuous Real inputs (linear) and discrete
ones (hold), so a table gives the same run in both.
"""
import csv
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from qauv.errors import ConfigurationError

INTERPOLATIONS = ("linear", "hold")
#: Times within this fraction (of max(1, |t|)) of a table time count as that time for "hold".
_TIME_TOLERANCE = 1e-9


@dataclass
class InputTable:
    """The columns of one instance's input table: `times` (rows,), `values` (rows, columns)."""

    path: Path
    interpolation: str
    variables: list  # fmpy ModelVariable per column
    times: np.ndarray
    values: np.ndarray

    @property
    def names(self):
        return tuple(v.name for v in self.variables)

    def at(self, t):
        """The (len(t), columns) input values at the times `t` (s)."""
        t = np.asarray(t, dtype=float)
        held = np.searchsorted(self.times, t + _TIME_TOLERANCE * np.maximum(1.0, np.abs(t)), side="right") - 1
        result = self.values[np.maximum(held, 0)]
        if self.interpolation == "linear":
            for j, variable in enumerate(self.variables):
                if variable.type == "Real":
                    result[:, j] = np.interp(t, self.times, self.values[:, j])
        return result


def read_input_table(path, interpolation, variable_of):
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
    table = np.array(data, dtype=float)
    times = table[:, 0]
    if not np.all(np.diff(times) > 0):
        k = int(np.argmax(np.diff(times) <= 0))
        raise ConfigurationError(f"input table {path}, row {k + 3}: time {float(times[k + 1])!r} s is not after "
                                 f"{float(times[k])!r} s: expected strictly increasing times")
    return InputTable(path, interpolation, variables, times, table[:, 1:])


def _number(path, row, column, text, variable):
    try:
        value = float(text)
    except ValueError:
        value = None
    kind = "Real" if variable is None else variable.type
    if (value is None or not np.isfinite(value)
            or (kind in ("Integer", "Enumeration") and value != int(value))
            or (kind == "Boolean" and value not in (0.0, 1.0))):
        expected = {"Boolean": "0 or 1", "Integer": "an integer", "Enumeration": "an integer"}.get(kind, "a number")
        raise ConfigurationError(f"input table {path}, row {row}, column {column.strip()}: {text!r}: "
                                 f"expected {expected}")
    return value
