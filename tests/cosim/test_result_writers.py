"""The writer processes of a run (qauv.cosim.engine.result_writers.SinkProcess): a fork of the master's process where
it has one thread, a new interpreter where it has more; the same file either way, and a failure reported alike.

Each case runs in a process of its own, whose threads are the case's: a test process may hold threads that
earlier tests left."""
import csv
import json
import subprocess
import sys

import pandas
import pytest

ROWS = [[0.0, 1.5, -2.0], [0.1, 1e-7, 3.0], [0.2, 123456789.25, -0.0]]

CASE = """
import json, os, sys, threading
from pathlib import Path
from qauv.cosim.engine.csv_sink import FRAME
from qauv.cosim.engine.result_writers import ResultWriter
folder, n_threads, case = Path(sys.argv[1]), int(sys.argv[2]), sys.argv[3]
release = threading.Event()
for _ in range(n_threads - 1):
    threading.Thread(target=release.wait, daemon=True).start()
writer = ResultWriter(folder / "result.csv", ["time", "x", "y"], "rrr")
release.set()
forked = Path(f"/proc/{writer.pid}/cmdline").read_bytes() == Path("/proc/self/cmdline").read_bytes()
report = {"forked": forked}
if case == "rows":
    writer.write(json.loads(sys.argv[4]))
    writer.close()
elif case == "two writers":  # the second's fork would keep the first's input open: the first would never end
    second = ResultWriter(folder / "second.csv", ["time"], "r")
    closing = threading.Thread(target=writer.close, daemon=True)
    closing.start()
    closing.join(timeout=20)
    report["first ended"] = not closing.is_alive()
    second.close()
elif case == "failure":
    writer.write([[0.0, 1.0, 2.0]])
    writer._send(FRAME.pack(5, 0))  # a block announced, never sent
    try:
        writer.close()
    except OSError as error:
        report["error"] = str(error)
print(json.dumps(report))
"""


def run_case(tmp_path, n_threads, case, *args):
    done = subprocess.run([sys.executable, "-c", CASE, str(tmp_path), str(n_threads), case, *args],
                          capture_output=True, text=True, timeout=120)
    assert done.returncode == 0, done.stderr
    return json.loads(done.stdout)


@pytest.mark.parametrize("n_threads", [1, 2])
def test_the_writer_is_a_fork_with_one_thread_and_a_new_interpreter_with_more(n_threads, tmp_path):
    assert run_case(tmp_path, n_threads, "rows", json.dumps(ROWS)) == {"forked": n_threads == 1}
    header, *rows = csv.reader((tmp_path / "result.csv").open())
    assert header == ["time", "x", "y"] and [[float(v) for v in row] for row in rows] == ROWS


def test_a_forked_writer_holds_no_other_writers_pipe(tmp_path):
    assert run_case(tmp_path, 1, "two writers") == {"forked": True, "first ended": True}


@pytest.mark.parametrize("n_threads", [1, 2])
def test_a_writer_that_fails_says_why_in_one_line_and_keeps_the_rows_before(n_threads, tmp_path):
    report = run_case(tmp_path, n_threads, "failure")
    assert report["forked"] == (n_threads == 1)
    assert report["error"] == (f"writing {tmp_path / 'result.csv'} failed: {tmp_path / 'result.csv'}: input ended "
                               "inside a block of 5 rows")
    assert pandas.read_csv(tmp_path / "result.csv").values.tolist() == [[0.0, 1.0, 2.0]]
