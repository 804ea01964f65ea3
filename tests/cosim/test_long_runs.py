"""Runs of hours: result.csv on a coarser output grid, the summary and figures from every step, the progress line.

`qauv run` keeps no row in memory: its figures come from decimated data
(tests/studies/test_figure_data.py) and its summary from every row as the run goes
(qauv.studies.tracking.TrackingSummary); its result.csv is the master's own,
byte for byte.
"""
import json
import math
import re

import numpy as np
import pytest

from qauv.cli import main
from qauv.cosim.engine.master import Master
from qauv.cosim.engine.plan import make_plan
from qauv.cosim.engine.results import Result, read_result
from qauv.cosim.engine.row_sinks import EveryNth, Observed, rows_per_output
from qauv.cosim.progress import MissionProgress, clock
from qauv.errors import ConfigurationError
from qauv.studies.scenario import paper_system
from qauv.studies.tracking import TrackingSummary, tracking

SUMMARY = re.compile(r"max \|e_x\| (\S+) m, \|e_y\| (\S+) m, \|e_z\| (\S+) m; steady-state error (\S+) m")


class Recorder:
    """A writer that keeps what it is given."""

    def __init__(self):
        self.rows, self.strings, self.closed = [], [], False

    def write(self, rows, strings=()):
        self.rows.append(np.array(rows))
        self.strings += list(strings)

    def close(self):
        self.closed = True


def summary_numbers(text):
    return SUMMARY.search(text.strip().splitlines()[-1]).groups()


def test_qauv_run_writes_the_masters_own_result_csv_and_summary(workdir, capsys):
    assert main(["run", "--stop-time", "30", "--out", "out"]) == 0
    summary = summary_numbers(capsys.readouterr().out)
    Master(make_plan(paper_system(fmu_dir=workdir / "fmus", stop_time=30.0))).run(workdir / "plain" / "result.csv")
    assert (workdir / "out" / "result.csv").read_bytes() == (workdir / "plain" / "result.csv").read_bytes()
    t = tracking(read_result(workdir / "plain" / "result.csv"))
    assert summary == tuple(f"{v:.3f}" for v in (*t.max_error, t.steady_error))


def test_output_interval_thins_result_csv_but_not_the_summary(workdir, capsys):
    assert main(["run", "--stop-time", "30", "--out", "every"]) == 0
    every = capsys.readouterr().out
    assert main(["run", "--stop-time", "30", "--output-interval", "0.5", "--out", "coarse"]) == 0
    coarse = capsys.readouterr().out
    lines = (workdir / "every" / "result.csv").read_text().splitlines()
    assert (workdir / "coarse" / "result.csv").read_text().splitlines() == lines[:1] + lines[1::50]
    assert read_result(workdir / "coarse" / "result.csv").time[-1] == 30.0
    assert json.loads((workdir / "coarse" / "run.json").read_text())["output_interval"] == 0.5
    assert summary_numbers(coarse) == summary_numbers(every)  # the metrics see every step
    assert (workdir / "coarse" / "errors.png").stat().st_size > 0


@pytest.mark.parametrize("interval", ["0.015", "0", "-1", "nan"])
def test_an_output_interval_off_the_step_is_refused(workdir, capsys, interval):
    assert main(["run", "--stop-time", "1", "--output-interval", interval, "--out", "out"]) == 2
    assert f"output interval = {float(interval)!r} s: expected a positive whole multiple of the communication " \
           "step 0.01 s" in capsys.readouterr().err
    assert not (workdir / "out" / "result.csv").exists()


def test_rows_per_output():
    assert rows_per_output(1.0, 0.01) == 100 and rows_per_output(0.01, 0.01) == 1 and rows_per_output(0.3, 0.1) == 3
    with pytest.raises(ConfigurationError, match="0.25 s: expected a positive whole multiple"):
        rows_per_output(0.25, 0.1)


def test_every_nth_keeps_the_grid_and_the_last_row_with_their_strings():
    recorder = Recorder()
    thinned = EveryNth(recorder, 4)
    rows = np.arange(11.0)[:, None] * [1.0, 10.0]
    for block in (rows[:3], rows[3:9], rows[9:]):
        first = int(block[0, 0])
        thinned.write(block, [f"s{k}" for k in range(first, first + len(block))])
    thinned.close()
    assert np.vstack(recorder.rows)[:, 0].tolist() == [0, 4, 8, 10]
    assert recorder.strings == ["s0", "s4", "s8", "s10"] and recorder.closed


def test_every_nth_writes_the_last_row_once_when_it_is_on_the_grid():
    recorder = Recorder()
    thinned = EveryNth(recorder, 5)
    thinned.write(np.arange(11.0)[:, None])
    thinned.close()
    assert np.vstack(recorder.rows)[:, 0].tolist() == [0, 5, 10]


def test_observed_closes_every_observer_and_the_file_when_one_fails_and_raises_its_error():
    class Failing(Recorder):
        def close(self):
            super().close()
            raise RuntimeError("observer")

    recorder, first, last = Recorder(), Failing(), Recorder()
    with pytest.raises(RuntimeError, match="observer"):
        Observed(recorder, [first, last]).close()
    assert first.closed and last.closed and recorder.closed


def test_tracking_summary_of_blocks_is_tracking_of_the_whole():
    """Blocks of 999 rows against the whole: the controller's errors, and the plant's own against a reference."""
    rng = np.random.default_rng(1)
    n = 25001
    names = ["time", "controller.e_x", "controller.e_y", "controller.e_z", "plant.x", "plant.y", "plant.z"]
    whole = Result(names, ["s"] + ["m"] * 6, np.column_stack([0.01 * np.arange(n), rng.normal(size=(n, 6))]))
    reference = lambda t: (math.cos(t), math.sin(t), 0.1 * t)  # noqa: E731
    summary = TrackingSummary(names, whole.units, 0.0, 250.0, reference=reference)
    for start in range(0, n, 999):
        summary.write(whole.data[start:start + 999])
    expected, got = tracking(whole, reference=reference), summary.tracking()
    assert got.transient_end == expected.transient_end == 100.0
    assert got.max_error == expected.max_error and got.max_error_after == expected.max_error_after
    assert got.steady_error == pytest.approx(expected.steady_error, rel=1e-12)
    assert got.true_steady_error == pytest.approx(expected.true_steady_error, rel=1e-12)
    assert expected.true_steady_error != pytest.approx(expected.steady_error, rel=1e-3)
    assert tracking(whole).true_steady_error is None


def test_mission_progress_shows_simulated_time_wall_time_and_eta(monkeypatch):
    shown = []
    now = [100.0]
    monkeypatch.setattr("qauv.cosim.progress.time.monotonic", lambda: now[0])
    progress = MissionProgress(lambda fraction, detail: shown.append((fraction, detail)), 0.0, 86400.0)
    now[0] = 130.0
    progress(0.25)
    now[0] = 130.1
    progress(0.26)  # within the redraw period: not drawn
    assert shown == [(0.25, "t = 21600 of 86400 s, wall 0:30, ETA 1:30")]
    assert clock(3725) == "1:02:05" and clock(float("inf")) == "?"
