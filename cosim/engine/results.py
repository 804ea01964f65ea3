"""result.csv and run.json: their format, and reading them back for figures and checks.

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
The writers of both, as the run goes, are in qauv.cosim.engine.result_writers.
"""
from __future__ import annotations

import csv
import json
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

if TYPE_CHECKING:
    from collections.abc import Mapping
    from os import PathLike

    import pandas as pd
    from fmpy.model_description import ModelVariable
    from numpy.typing import NDArray

#: run.json column types read back exactly as integers (an FMI 3.0 Enumeration is an Int64).
EXACT_TYPES = {"Int64": np.int64, "UInt64": np.uint64, "Enumeration": np.int64}
#: Name of the provenance file beside result.csv.
RUN_INFO = "run.json"


def unit_of(variable: ModelVariable) -> str:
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


def run_info_path(result_path: str | PathLike[str]) -> Path:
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


def write_run_info(result_path: str | PathLike[str], info: Mapping[str, Any]) -> Path:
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


class MissingColumn(KeyError):
    """A column the result does not have; the message names it (and the columns there are)."""

    def __str__(self) -> str:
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

    def __getitem__(self, name: str) -> NDArray[Any]:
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

    def __contains__(self, name: str) -> bool:
        return name in self.names

    @property
    def time(self) -> NDArray[np.float64]:
        return self.data[:, 0]

    def to_pandas(self) -> pd.DataFrame:
        """The rows as a pandas.DataFrame: a column per name (String columns as text, Int64 and UInt64 exact),
        the units in `frame.attrs["units"]` ({name: unit})."""
        import pandas as pd  # inside: only for this: the master and its observers never need pandas

        frame = pd.DataFrame({name: self[name] for name in self.names})
        frame.attrs["units"] = dict(zip(self.names, self.units))
        return frame


def read_result(path: str | PathLike[str]) -> Result:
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


def last_row(path: str | PathLike[str]) -> dict[str, float | str]:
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

    def value(text: str) -> float | str:
        try:
            return float(text)
        except ValueError:
            return text
    return {name: value(text) for name, text in zip(header, row)}
