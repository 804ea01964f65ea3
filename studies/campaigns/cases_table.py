"""DIR/cases.csv: one row per finished case, appended and flushed as the cases finish.

Columns: case (index), seed (its derived seed), the swept parameters as
"instance.parameter", the metrics (qauv.studies.metrics.METRICS), status ("ok"
or the one-line error), wall_time (s) and worker. Numbers are written in
Python's shortest round-trip form, so a case reruns exactly from its row; a
failed case leaves its metrics empty. A row that does not fit (a full disk or
quota) is cut off whole and is a qauv.errors.OutputError naming the file. Reopening the file for the same columns
resumes it: the rows there are done, a last line cut short by an interruption
is dropped. Rows are flushed as they come and synced to the disk in batches
(every SYNC_ROWS rows or SYNC_SECONDS, and at close); the file is only ever
rewritten whole through a temporary file and a rename, so a crash leaves
either the old or the new file, never an empty or torn one.
"""
from __future__ import annotations

import csv
import errno
import io
import math
import os
import time
from collections.abc import Iterable, Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

from qauv.cosim.commands.output import replace_atomically
from qauv.cosim.engine.csv_sink import append_lines
from qauv.errors import FULL, ConfigurationError, OutputError
from qauv.studies.metrics import METRICS

if TYPE_CHECKING:
    from qauv.studies.campaigns.sweep_spec import SweepSpec

#: The table's name in a campaign's folder (DIR/cases.csv).
CASES_FILE = "cases.csv"
SYNC_ROWS, SYNC_SECONDS = 32, 5.0


def columns(spec: SweepSpec) -> list[str]:
    """The header of cases.csv for a SweepSpec."""
    return ["case", "seed", *spec.swept, *METRICS, "status", "wall_time", "worker"]


class CasesTable:
    """cases.csv at `path` opened for appending rows with `columns`; `done` holds {case index: status} there."""

    def __init__(self, path: Path, columns: Iterable[str]) -> None:
        self.path, self.columns = path, list(columns)
        self.done: dict[int, str] = self._resume() if path.exists() else {}
        if not path.exists():
            replace_atomically(path, _line(self.columns))
        self.file = open(path, "ab", buffering=0)  # noqa: SIM115 (open for the life of the table, closed by close())
        self.unsynced, self.synced_at = 0, time.monotonic()

    def append(self, values: Mapping[str, Any]) -> None:
        """Write one row from {column: value} (missing columns empty), flush it, sync a batch to the disk.

        Raises
        ------
        qauv.errors.OutputError
            The row did not fit; the file holds the rows before it.
        """
        try:
            append_lines(self.file, _line([_text(values.get(name)) for name in self.columns]).encode())
        except OSError as error:
            if error.errno is None or errno.errorcode.get(error.errno) not in FULL:
                raise
            raise OutputError(f"{self.path}: {error.strerror}; {len(self.done)} rows on disk, the rest did not fit: "
                              "free some space and run the same command to resume") from None
        self.done[values["case"]] = values["status"]
        self.unsynced += 1
        if self.unsynced >= SYNC_ROWS or time.monotonic() - self.synced_at >= SYNC_SECONDS:
            self.sync()

    @property
    def failed(self) -> int:
        """The number of done cases whose status is not "ok"."""
        return sum(status != "ok" for status in self.done.values())

    def tally(self, total: int) -> Tally:
        """The Tally of a campaign of `total` cases, from the rows so far."""
        return Tally(total, len(self.done) - self.failed, self.failed, self.path)

    def sync(self) -> None:
        """Sync the rows written so far to the disk."""
        os.fsync(self.file.fileno())
        self.unsynced, self.synced_at = 0, time.monotonic()

    def close(self) -> None:
        """Sync and close the file."""
        if not self.file.closed:
            self.sync()
            self.file.close()

    def _resume(self) -> dict[int, str]:
        text = self.path.read_text()
        complete = text[:text.rfind("\n") + 1]
        if complete != text:
            replace_atomically(self.path, complete)
        rows = list(csv.reader(complete.splitlines()))
        if not rows or rows[0] != self.columns:
            raise ConfigurationError(f"{self.path} has other columns than this sweep's "
                                     f"({', '.join(self.columns)}): use another output folder")
        status = self.columns.index("status")
        return {int(row[0]): row[status] for row in rows[1:] if row}


@dataclass
class Tally:
    """How the `total` cases of one cases.csv ended: `ok`, `failed` (rows) and the rest not run."""

    total: int
    ok: int
    failed: int
    path: Path

    @property
    def not_run(self) -> int:
        return self.total - self.ok - self.failed

    def line(self) -> str:
        """`N cases: K ok, F failed, R not run → DIR/cases.csv`."""
        return f"{self.total} cases: {self.ok} ok, {self.failed} failed, {self.not_run} not run → {self.path}"

    __str__ = line

    def __add__(self, other: Tally) -> Tally:
        """The Tally of two campaigns together, at this one's path (e.g. a league's league.csv)."""
        return Tally(self.total + other.total, self.ok + other.ok, self.failed + other.failed, self.path)


def _text(value: object) -> str:
    if value is None or (isinstance(value, float) and math.isnan(value)):
        return ""
    if isinstance(value, bool):
        return "true" if value else "false"
    return repr(value) if isinstance(value, float) else str(value)


def _line(fields: Iterable[str]) -> str:
    buffer = io.StringIO()
    csv.writer(buffer, lineterminator="\n").writerow(fields)
    return buffer.getvalue()
