"""DIR/cases.csv: one row per finished case, appended and flushed as the cases finish.

Columns: case (index), seed (its derived seed), the swept parameters as
"instance.parameter", the metrics (cosim.studies.metrics.METRICS), status ("ok"
or the one-line error), wall_time (s) and worker. Numbers are written in
Python's shortest round-trip form, so a case reruns exactly from its row; a
failed case leaves its metrics empty. Reopening the file for the same columns
resumes it: the rows there are done, a last line cut short by an interruption
is dropped.
"""
import csv
import io
import math

from qauv.cosim.studies.metrics import METRICS
from qauv.cosim.studies.sweep_spec import ConfigurationError


def columns(spec):
    """The header of cases.csv for a SweepSpec."""
    return ["case", "seed", *spec.swept, *METRICS, "status", "wall_time", "worker"]


class CasesTable:
    """cases.csv at `path` opened for appending rows with `columns`; `done` holds the case indices there."""

    def __init__(self, path, columns):
        self.path, self.columns = path, list(columns)
        self.done = self._resume() if path.exists() else set()
        if not path.exists():
            path.write_text(_line(self.columns))
        self.file = open(path, "a", newline="")  # noqa: SIM115 (open for the life of the table, closed by close())

    def append(self, values):
        """Write one row from {column: value} (missing columns empty) and flush it to the file."""
        self.file.write(_line([_text(values.get(name)) for name in self.columns]))
        self.file.flush()
        self.done.add(values["case"])

    def close(self):
        self.file.close()

    def _resume(self):
        text = self.path.read_text()
        complete = text[:text.rfind("\n") + 1]
        if complete != text:
            self.path.write_text(complete)
        rows = list(csv.reader(complete.splitlines()))
        if not rows or rows[0] != self.columns:
            raise ConfigurationError(f"{self.path} has other columns than this sweep's "
                                     f"({', '.join(self.columns)}): use another output folder")
        return {int(row[0]) for row in rows[1:] if row}


def _text(value):
    if value is None or (isinstance(value, float) and math.isnan(value)):
        return ""
    if isinstance(value, bool):
        return "true" if value else "false"
    return repr(value) if isinstance(value, float) else str(value)


def _line(fields):
    buffer = io.StringIO()
    csv.writer(buffer, lineterminator="\n").writerow(fields)
    return buffer.getvalue()
