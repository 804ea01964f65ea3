"""Real-time pacing (`qauv run --realtime`, qauv.cosim.engine.realtime): absolute deadlines on a monotonic clock, so
an overrun is caught up and never shifts the later deadlines; pacing changes no number; Ctrl-C stops a paced run
within a step."""
import json
import os
import signal
import subprocess
import sys
import time

import numpy as np
import pytest

from qauv.cli import main
from qauv.cosim.engine.master import Master
from qauv.cosim.engine.plan import make_plan
from qauv.cosim.engine.realtime import Pacer, summary
from qauv.cosim.engine.results import read_result
from qauv.errors import ConfigurationError
from qauv.studies.scenario import paper_system


class FakeClock:
    """A clock that moves only when slept on, or by a step's work (`work`)."""

    def __init__(self):
        self.now = 100.0

    def clock(self):
        return self.now

    def sleep(self, seconds):
        assert seconds > 0
        self.now += seconds

    def work(self, seconds):
        self.now += seconds


def test_an_overrun_is_caught_up_on_the_original_grid_of_deadlines():
    fake = FakeClock()
    pacer = Pacer(2.0, fake.clock, fake.sleep)
    wait = pacer.start(0.1)  # a slot of 0.05 s of wall clock per step
    ends = []
    for k, work in enumerate((0.01, 0.01, 0.12, 0.01, 0.01, 0.01), start=1):
        fake.work(work)
        wait(k)
        ends.append(fake.now - 100.0)
    # step 3 ends 0.07 s late, step 4 still 0.03 s late; step 5 is on the grid again: no drift
    assert ends == pytest.approx([0.05, 0.10, 0.22, 0.23, 0.25, 0.30])
    stats = pacer.statistics()
    assert (stats["steps"], stats["overruns"]) == (6, 2)
    assert stats["worst_lateness_s"] == pytest.approx(0.07)
    assert stats["mean_lateness_s"] == pytest.approx(0.10 / 6)
    assert stats["achieved_factor"] == pytest.approx(2.0)  # 0.6 s simulated in 0.3 s
    assert "achieved x2.0000" in summary(stats) and "2 of 6 steps overran" in summary(stats)


@pytest.mark.parametrize("factor", [0, -1.0, float("nan"), float("inf")])
def test_a_factor_that_is_not_a_positive_number_is_refused(factor):
    with pytest.raises(ConfigurationError, match="realtime factor"):
        Pacer(factor)


def test_a_paced_run_gives_the_unpaced_rows_bit_for_bit_and_is_never_ahead_of_the_clock(
        plant_fmu, controller_fmu, tmp_path):
    system = paper_system(stop_time=1.0, step=0.01, fmu_dir=plant_fmu.parent)
    for name in ("free", "paced"):
        (tmp_path / name).mkdir()
    Master(make_plan(system)).run(tmp_path / "free" / "result.csv")
    master = Master(make_plan(system))
    master.pacer = Pacer(4.0)
    run = master.run(tmp_path / "paced" / "result.csv")
    free, paced = (read_result(tmp_path / name / "result.csv") for name in ("free", "paced"))
    assert free.names == paced.names and len(paced.time) == 101
    for column in free.names:
        assert np.array_equal(free[column], paced[column]), column
    assert "realtime" not in json.loads((tmp_path / "free" / "run.json").read_text())
    stats = json.loads((tmp_path / "paced" / "run.json").read_text())["realtime"]
    assert stats["steps"] == 100 and stats["factor"] == 4.0
    assert 0 < stats["achieved_factor"] <= 4.0 * (1 + 1e-9)  # the last step waits for its deadline
    assert run.wall_time >= 1.0 / 4.0
    assert 0 <= stats["mean_lateness_s"] <= stats["worst_lateness_s"]


def test_qauv_run_realtime_prints_the_pacing_line_and_writes_it_to_run_json(plant_fmu, tmp_path, capsys):
    assert main(["run", str(plant_fmu), "--stop-time", "0.5", "--step", "0.05", "--out", str(tmp_path),
                 "--realtime", "20"]) == 0
    assert "real time x20: achieved x" in capsys.readouterr().out
    stats = json.loads((tmp_path / "run.json").read_text())["realtime"]
    assert stats["steps"] == 10 and stats["factor"] == 20.0


@pytest.mark.slow
def test_ctrl_c_stops_a_paced_run_within_a_step_with_its_rows_and_statistics(plant_fmu, tmp_path):
    run = subprocess.Popen([sys.executable, "-m", "qauv.cli", "run", str(plant_fmu), "--stop-time", "600",
                            "--step", "0.1", "--out", str(tmp_path), "--realtime"],
                           stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, start_new_session=True)
    deadline = time.monotonic() + 120
    while not ((tmp_path / "run.json").exists() and (tmp_path / "result.csv").exists()):
        assert run.poll() is None and time.monotonic() < deadline, "the run did not get under way"
        time.sleep(0.05)
    time.sleep(1.5)
    os.killpg(run.pid, signal.SIGINT)
    sent = time.monotonic()
    out, err = run.communicate(timeout=60)
    assert run.returncode == 130 and err.strip().splitlines() == ["qauv run: interrupted"], err
    assert time.monotonic() - sent < 5.0  # a step of 0.1 s, not a chunk of 1000 steps (100 s)
    info = json.loads((tmp_path / "run.json").read_text())
    assert info["ended"] == "interrupted (SIGINT)" and info["realtime"]["steps"] >= 5
    rows = read_result(tmp_path / "result.csv").time
    assert len(rows) == info["realtime"]["steps"] + 1 and rows[-1] < 600
