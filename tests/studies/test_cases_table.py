"""cases.csv: a torn last line repaired through a temporary file and a rename (a crash in the repair
leaves the old file), rows synced in batches, the tally of ok, failed and not-run cases; and the plain
progress lines of a campaign off a terminal."""
import io
import os

import pytest

from qauv.cosim import progress
from qauv.cosim.progress import ProgressBar
from qauv.studies.campaigns import cases_table
from qauv.studies.campaigns.cases_table import SYNC_ROWS, CasesTable

COLUMNS = ["case", "seed", "max_error", "status", "wall_time", "worker"]


def write_rows(path, n, torn=""):
    table = CasesTable(path, COLUMNS)
    for k in range(n):
        table.append({"case": k, "seed": k, "max_error": 0.5 * k, "status": "ok" if k % 3 else "plant: failed"})
    table.close()
    with open(path, "a") as f:
        f.write(torn)


def test_a_torn_last_line_is_dropped_through_a_rename_and_the_rows_resume(tmp_path):
    path = tmp_path / "cases.csv"
    write_rows(path, 5, torn="5,5,0.2")
    before, inode = path.read_text(), path.stat().st_ino
    table = CasesTable(path, COLUMNS)
    table.close()
    assert path.read_text() == before[:before.rindex("\n") + 1]
    assert path.stat().st_ino != inode, "the repair rewrote the file in place"
    assert sorted(table.done) == [0, 1, 2, 3, 4]
    tally = table.tally(8)
    assert (tally.ok, tally.failed, tally.not_run) == (3, 2, 3)
    assert tally.line() == f"8 cases: 3 ok, 2 failed, 3 not run → {path}"
    assert [p.name for p in tmp_path.iterdir()] == ["cases.csv"], "a temporary file was left behind"


def test_a_crash_during_the_repair_leaves_the_old_file(tmp_path, monkeypatch):
    path = tmp_path / "cases.csv"
    write_rows(path, 4, torn="4,4,")
    before = path.read_bytes()

    def crash(*args):
        raise OSError("disk full")

    monkeypatch.setattr(cases_table.os, "replace", crash)
    with pytest.raises(OSError, match="disk full"):
        CasesTable(path, COLUMNS)
    assert path.read_bytes() == before
    assert [p.name for p in tmp_path.iterdir()] == ["cases.csv"]


def test_rows_are_synced_in_batches_and_at_close(tmp_path, monkeypatch):
    synced = []
    real = os.fsync
    monkeypatch.setattr(cases_table.os, "fsync", lambda fd: synced.append(fd) or real(fd))
    monkeypatch.setattr(cases_table.time, "monotonic", lambda: 0.0)  # no batch is due by time
    table = CasesTable(tmp_path / "cases.csv", COLUMNS)
    synced.clear()  # the header's file
    for k in range(2 * SYNC_ROWS + 1):
        table.append({"case": k, "status": "ok"})
    assert len(synced) == 2
    table.close()
    assert len(synced) == 3
    assert len((tmp_path / "cases.csv").read_text().splitlines()) == 2 * SYNC_ROWS + 2


def test_off_a_terminal_progress_is_a_plain_line_per_five_percent_or_period(monkeypatch):
    now = [0.0]
    monkeypatch.setattr(progress.time, "monotonic", lambda: now[0])
    stream = io.StringIO()
    bar = ProgressBar("s.toml ", stream=stream, lines=True)
    for k in range(201):  # 200 cases, a call after each, no time passing
        bar(k / 200, f"{k}/200 cases")
    lines = stream.getvalue().splitlines()
    assert lines == [f"s.toml {p}% {2 * p}/200 cases" for p in range(0, 101, 5)]
    stream.truncate(0), stream.seek(0)
    for _ in range(3):  # nothing done, time passing: a line per period
        now[0] += progress.LINE_PERIOD
        bar(1.0, "waiting")
    assert stream.getvalue().splitlines() == ["s.toml 100% waiting"] * 3
    quiet = io.StringIO()
    ProgressBar("s.toml ", stream=quiet)(0.5, "half")
    assert quiet.getvalue() == "", "without lines=True nothing is written off a terminal"


#: In a process whose files may grow to 2 kB (RLIMIT_FSIZE; CPython ignores SIGXFSZ, so a write past it is EFBIG):
#: rows appended until one does not fit; prints the error and the rows the table counted.
FILL = """
import resource, sys
from pathlib import Path
from qauv.errors import OutputError
from qauv.studies.campaigns.cases_table import CasesTable
resource.setrlimit(resource.RLIMIT_FSIZE, (2048, resource.getrlimit(resource.RLIMIT_FSIZE)[1]))
table = CasesTable(Path(sys.argv[1]), sys.argv[2].split(","))
try:
    for k in range(1000):
        table.append({"case": k, "seed": 10 * k, "max_error": 1 / 3 + k, "status": "ok", "wall_time": 0.25})
except OutputError as error:
    print(len(table.done), error, sep="\\n")
table.close()
"""


def test_a_row_that_does_not_fit_is_an_output_error_naming_the_file_with_the_rows_before_it_whole(tmp_path):
    import subprocess
    import sys

    import pandas as pd

    path = tmp_path / "cases.csv"
    run = subprocess.run([sys.executable, "-c", FILL, str(path), ",".join(COLUMNS)], capture_output=True, text=True,
                         timeout=120, check=True)
    n, message = run.stdout.splitlines()
    n = int(n)
    assert message == f"{path}: File too large; {n} rows on disk, the rest did not fit: free some space and run the " \
                      "same command to resume"
    assert path.stat().st_size <= 2048
    frame = pd.read_csv(path)
    assert frame["case"].tolist() == list(range(n)) and n > 10
    assert frame["seed"].tolist() == [10 * k for k in range(n)]
    assert path.read_text().endswith("\n"), "no part of the row that did not fit"
    table = CasesTable(path, COLUMNS)  # the same command resumes from those rows
    table.close()
    assert sorted(table.done) == list(range(n))
