"""Containment of what runs inside a campaign (docs/campaigns.md, "Fault model"): the case process beside each
worker, its wall-time limit, its replacement after a crash, and a league on a real Dask LocalCluster of two
worker processes whose contestants (built by pythonfmu's own builder, tests/hostile_fmus.py) hang, crash,
raise, output NaN and exhaust memory: it ends within its limits, with league.csv and league.md, every case a
row, the honest contestant ranked and the others listed with their reasons."""
import math
import os
import re
import signal
import subprocess
import sys
import time
from pathlib import Path

import pandas as pd
import pytest
from hostile_fmus import build_hostile

from qauv.studies.campaigns.case_process import FACTOR, FLOOR, CaseCrashed, CaseProcess, CaseTimeout, case_limit

HERE = Path(__file__).resolve().parent  # this module, which the case process imports by name, and beside it
TESTS = HERE.parent  # the tests' shared helpers (hostile_fmus), which it imports


def test_a_cases_limit_is_the_option_else_the_floor_until_it_has_a_pace_then_a_multiple_of_it():
    assert case_limit(3.0, 0.5, limit=7.5) == 7.5
    assert case_limit(0.0, 0.0) == FLOOR
    assert case_limit(1.0, 0.5) == FLOOR  # 2 s projected: the floor
    assert case_limit(20.0, 0.1) == pytest.approx(FACTOR * 200.0)


# what the case process runs (by name: the process imports this module from PYTHONPATH)
def answer(value, progress):
    progress(1.0)
    return {"status": "ok", "value": value, "pid": os.getpid()}


def sleep_forever(progress):
    time.sleep(3600)


def exit_with(code, progress):
    os._exit(code)


def segfault(progress):
    os.kill(os.getpid(), signal.SIGSEGV)


@pytest.fixture
def cases(monkeypatch):
    monkeypatch.setenv("PYTHONPATH", os.pathsep.join([str(HERE), str(TESTS), os.environ.get("PYTHONPATH", "")]))
    process = CaseProcess()
    yield process
    process.close()


def test_the_case_process_returns_times_out_and_names_how_it_died(cases):
    import test_containment as here

    first = cases.run(here.answer, (1,))
    assert first["value"] == 1 and first["pid"] != os.getpid()
    assert cases.run(here.answer, (2,))["pid"] == first["pid"], "one process for the cases that end ok"
    started = time.monotonic()
    with pytest.raises(CaseTimeout, match=r"did not end within 1 s \(--case-timeout\); its process was killed"):
        cases.run(here.sleep_forever, (), limit=1.0)
    assert time.monotonic() - started < 1.0 + 30.0
    with pytest.raises(CaseCrashed, match="its process ended with exit code 7"):
        cases.run(here.exit_with, (7,))
    with pytest.raises(CaseCrashed, match=r"its process was ended by signal 11 \(SIGSEGV\)"):
        cases.run(here.segfault, ())
    assert cases.run(here.answer, (3,))["pid"] != first["pid"], "a new process after the crashes"


@pytest.fixture(scope="module")
def hostile(tmp_path_factory):
    folder = tmp_path_factory.mktemp("hostile")
    return {fault: build_hostile(fault, folder) for fault in ("hang", "crash", "raise", "nan", "memory")}


LIMIT = 20.0  # s, --case-timeout of the league: several times an honest case on a loaded machine


@pytest.mark.slow
def test_a_league_of_hostile_contestants_ends_with_every_case_a_row_and_its_report(workdir, hostile):
    contestants = ["type3=fmus/QAUVController.fmu:controller_type=3",
                   *(f"hostile-{fault}={path}" for fault, path in hostile.items())]
    command = [sys.executable, "-m", "qauv.cli", "compare", *[a for c in contestants for a in ("--controller", c)],
               "--study", "model", "--quick", "--case-timeout", f"{LIMIT:g}", "--workers", "2", "--out", "league",
               "--limit", str(write_limit(workdir))]
    started = time.monotonic()
    run = subprocess.run(command, capture_output=True, text=True, timeout=900)
    took = time.monotonic() - started
    assert run.returncode == 0, run.stderr[-3000:]
    assert "Traceback" not in run.stderr and "Compute Failed" not in run.stderr, run.stderr[-3000:]
    table = pd.read_csv(workdir / "league" / "league.csv")
    n = table.loc[table["contestant"] == "type3", "case"].nunique()
    assert n >= 2 and len(table) == n * len(contestants), "every case of every contestant is a row"
    status = {name: group["status"].tolist() for name, group in table.groupby("contestant")}
    assert status["type3"] == ["ok"] * n
    timeout = f"timeout: did not end within {LIMIT:g} s (--case-timeout)"
    assert all(s.startswith(timeout) for s in status["hostile-hang"]), status["hostile-hang"]
    assert status["hostile-crash"] == ["crashed its case process each time it ran, also alone (CaseCrashed: its "
                                       "process ended with exit code 3)"] * n
    assert all("RuntimeError('the contestant gave up')" in s for s in status["hostile-raise"]), status["hostile-raise"]
    assert all("input F1 = nan" in s for s in status["hostile-nan"]), status["hostile-nan"]
    assert all("MemoryError" in s for s in status["hostile-memory"]), status["hostile-memory"]
    hung = table.loc[table["contestant"] == "hostile-hang", "wall_time"]
    assert (hung >= LIMIT).all() and (hung <= LIMIT + 30).all(), hung.tolist()
    # the cases ran on two workers two at a time: the hung ones cost about n/2 limits, not a hang
    assert took < 600, took
    report = (workdir / "league" / "league.md").read_text()
    assert "| 1 | type3 | " in report
    for fault in hostile:  # its reasons, the commonest first, counted (a MemoryError's figures vary by case)
        head = f"- hostile-{fault}: not ranked, none of its {n} cases ran to the end: "
        line = next((line for line in report.splitlines() if line.startswith(head)), None)
        assert line is not None, fault
        counts = [int(k) for k in re.findall(r"(?:^|; )(\d+) × ", line[len(head):])]
        more = re.search(r"; and (\d+) more$", line)
        assert counts and sum(counts) + (int(more.group(1)) if more else 0) == n, line
    ok = table[table["contestant"] == "type3"]
    assert all(math.isfinite(v) for v in ok["steady_error"]), "the honest contestant's metrics"


def write_limit(folder):
    """A limit.csv as `qauv limit` writes it (two speeds), so that the league does not compute V*."""
    path = folder / "limit.csv"
    path.write_text("speed,peak_thrust_zero_roll,peak_thrust_free_roll\n0.0,1.0,1.0\n2.0,100.0,100.0\n")
    return path
