"""`qauv compare` (docs/controllers.md §3): bad contestants refused before anything runs (exit 2); on a real
Dask LocalCluster, a quick league of Type 3, Type 4, the baseline and the example controller built by
pythonfmu's own builder agrees with `qauv sweep` of the same cases and with its own league.md, and resumes;
the example runs in `qauv run SYSTEM.toml` with the plant's figures; the campaigns' fault handling
(docs/campaigns.md): the output folder checked first, --wait-workers, the closing lines, SIGINT and resume."""
import math
import os
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from distributed import LocalCluster

from qauv.cli import main
from qauv.plant.limit import limit_speed
from qauv.studies.league.report import v_star_from_limit
from qauv.studies.metrics import METRICS
from qauv.studies.robustness.study import study_spec

EXAMPLE = Path(__file__).resolve().parents[2] / "examples" / "own_controller"


@pytest.fixture(scope="module")
def cluster():
    with LocalCluster(n_workers=2, threads_per_worker=1, processes=True, host="127.0.0.1",
                      dashboard_address="127.0.0.1:0") as cluster:
        yield cluster


@pytest.fixture(scope="module")
def example_fmu(tmp_path_factory):
    """examples/own_controller/OwnController.fmu as its guide builds it: `pythonfmu build -f own_controller.py`."""
    folder = tmp_path_factory.mktemp("own_controller")
    shutil.copy(EXAMPLE / "own_controller.py", folder)
    subprocess.run([sys.executable, "-m", "pythonfmu", "build", "-f", "own_controller.py"], cwd=folder, check=True,
                   capture_output=True)
    return folder / "OwnController.fmu"


@pytest.fixture
def league_dir(workdir, baseline_fmu, example_fmu):
    """The working directory with fmus/QAUVBaseline.fmu and examples/own_controller/ (its FMU built)."""
    shutil.copy(baseline_fmu, workdir / "fmus")
    (workdir / "examples" / "own_controller").mkdir(parents=True)
    for f in (EXAMPLE / "system.toml", example_fmu):
        shutil.copy(f, workdir / "examples" / "own_controller")
    return workdir


CONTESTANTS = ["type3=fmus/QAUVController.fmu:controller_type=3", "type4=fmus/QAUVController.fmu:controller_type=4",
               "baseline=fmus/QAUVBaseline.fmu", "mine=examples/own_controller/OwnController.fmu"]


@pytest.mark.parametrize("contestants, message", [
    (["a=missing.fmu"], "contestant a: FMU file missing.fmu does not exist (export it there from the tool that "
                        "makes it; `qauv build` writes the package's own)"),
    (["a=QAUVControler.fmu"], "FMU file QAUVControler.fmu does not exist; did you mean 'QAUVController.fmu', one of "
                              "the package's own (found by name)?"),
    (["plant=fmus/QAUVPlant.fmu"], "contestant plant (fmus/QAUVPlant.fmu): no Real output F1"),
    (["t=fmus/QAUVController.fmu:gain=2"], "contestant t (fmus/QAUVController.fmu): QAUVController has no parameter "
                                           "'gain'"),
    (["t=fmus/QAUVController.fmu:controller_type=three"], "contestant t parameter controller_type = 'three': "
                                                          "expected a value of type Integer"),
    (["x=fmus/QAUVController.fmu", "x=fmus/QAUVBaseline.fmu"], "--controller x: two contestants with one name"),
    (["fmus/QAUVController.fmu"], "expected NAME=PATH.fmu[:PARAM=VALUE,...]"),
    (["t=fmus/QAUVController.fmu:delta"], "setting 'delta': expected PARAM=VALUE"),
])
def test_bad_contestants_are_refused_with_one_line_before_anything_runs(league_dir, capsys, contestants, message):
    args = [a for c in contestants for a in ("--controller", c)]
    assert main(["compare", *args, "--quick", "--out", "out"]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and message in err, err
    assert not (league_dir / "out").exists()


def test_quick_with_a_stop_time_is_refused_before_anything_runs(tmp_path, monkeypatch, capsys):
    """--quick would override --stop-time: one line naming both, nothing made."""
    monkeypatch.chdir(tmp_path)
    assert main(["compare", "--quick", "--stop-time", "4", "--out", "out"]) == 2
    assert capsys.readouterr().err.splitlines() == [
        "qauv compare: --quick with --stop-time 4: --quick sets 10-s runs; give one of them"]
    assert not list(tmp_path.iterdir())


def test_a_league_refuses_its_output_folder_and_a_cluster_without_workers_with_one_line(league_dir, capsys):
    (league_dir / "taken").write_text("a file")
    assert main(["compare", "--quick", "--out", "taken/league"]) == 2
    assert capsys.readouterr().err.strip() == "qauv compare: --out taken/league: taken is a file, expected a folder"
    with LocalCluster(n_workers=0, processes=True, host="127.0.0.1", dashboard_address="127.0.0.1:0") as empty:
        address = empty.scheduler_address
        assert main(["compare", "--quick", "--scheduler", address, "--wait-workers", "1", "--out", "league"]) == 2
    assert capsys.readouterr().err.strip() == (f"qauv compare: --scheduler {address}: no worker joined within 1 s "
                                               "(--wait-workers); start workers with `dask worker ADDRESS`")
    assert all(len(f.read_text().splitlines()) == 1 for f in (league_dir / "league").glob("*/*/cases.csv"))


def test_v_star_is_where_the_peak_thrust_crosses_F_max(tmp_path):
    """Peak thrust 20 + 100 v N (zero roll) and 20 + 50 v N (free roll): 40 N at 0.2 and 0.4 m/s."""
    speed = np.arange(0.0, 0.55, 0.05)
    pd.DataFrame({"speed": speed, "peak_thrust_zero_roll": 20 + 100 * speed,
                  "peak_thrust_free_roll": 20 + 50 * speed}).to_csv(tmp_path / "limit.csv", index=False)
    v_star = v_star_from_limit(tmp_path / "limit.csv", 40.0)
    assert v_star["zero roll"] == pytest.approx(0.2, abs=1e-12) and v_star["free roll"] == pytest.approx(0.4, abs=1e-12)
    assert v_star_from_limit(tmp_path / "limit.csv", 100.0) == {"zero roll": None, "free roll": None}


#: The quick current study as `qauv sweep` spells it: current.toml's speeds and directions thinned to the first,
#: middle and last of each, 10-s runs, steady state from 5 s; Type 3.
QUICK_CURRENT = """stop_time = 10.0
step = 0.01
t_steady = 5.0
[system]
ocean = true
[settings]
"controller.controller_type" = 3
"ocean.V_c_std" = 0.0
"ocean.beta_c_std" = 0.0
"ocean.alpha_c" = 0.0
"ocean.V_c_min" = 0.0
"ocean.V_c_max" = 1.0
[grid]
"ocean.V_c_mean" = [0.0, 0.2, 0.5]
"ocean.beta_c_mean" = [0.0, 2.356194490192345, 5.497787143782138]
"""


def report_rows(report, study):
    """{contestant: cells} of the ranking table of `study` in league.md."""
    section = report.split(f"## {study}:")[1].split("\n## ")[0]
    rows = [line.strip("|").split(" | ") for line in section.splitlines() if line.startswith("| ")][1:]
    return {cells[1].strip(): [c.strip() for c in cells] for cells in rows}


def expected_break_speed(cases):
    held = None
    for speed, group in cases.groupby("ocean.V_c_mean"):
        if not ((group["status"] == "ok") & (group["steady_error"] <= 0.15)
                & (group["saturation_fraction"] <= 0.05)).all():
            break
        held = speed
    return "none" if held is None else f"{held:.4g}"


@pytest.mark.slow
def test_a_quick_league_agrees_with_qauv_sweep_and_its_report_and_resumes(league_dir, cluster, capsys):
    address = cluster.scheduler_address
    names = ["type3", "type4", "baseline", "mine"]
    args = ["compare", *[a for c in CONTESTANTS for a in ("--controller", c)], "--quick", "--scheduler", address,
            "--out", "league"]
    assert main(args) == 0
    out = league_dir / "league"
    league = pd.read_csv(out / "league.csv")
    # each sweep's closing line, then the league's total
    printed = capsys.readouterr().out.splitlines()
    closing = [line for line in printed if " cases: " in line]
    assert closing == [f"{9 if study == 'current' else 4} cases: {9 if study == 'current' else 4} ok, 0 failed, 0 not "
                       f"run → league/{name}/{study}/cases.csv" for name in names for study in ("current", "model")] \
        + ["52 cases: 52 ok, 0 failed, 0 not run → league/league.csv"]
    names = ["type3", "type4", "baseline", "mine"]
    assert league["contestant"].unique().tolist() == names and league["study"].unique().tolist() == ["current",
                                                                                                    "model"]
    for column in (*METRICS, "ocean.V_c_mean", "plant.m"):
        assert pd.api.types.is_float_dtype(league[column]), column
    per = league.groupby(["contestant", "study"]).size()
    assert (per.xs("current", level="study") == 9).all() and (per.xs("model", level="study") == 4).all()
    assert (league["status"] == "ok").all()
    # the same cases and seeds for every contestant
    for study in ("current", "model"):
        cases = league[league["study"] == study]
        drawn = cases.drop(columns=["contestant", "study", *METRICS, "status", "wall_time", "worker"])
        first = drawn[cases["contestant"] == "type3"].reset_index(drop=True)
        for name in names[1:]:
            other = drawn[cases["contestant"] == name].reset_index(drop=True).dropna(axis=1, how="all")
            pd.testing.assert_frame_equal(other, first[other.columns])

    # Type 3's current cases are those of `qauv sweep` of the same spec, number for number
    (league_dir / "quick_current.toml").write_text(QUICK_CURRENT)
    assert main(["sweep", "quick_current.toml", "--out", "sweep", "--scheduler", address]) == 0
    sweep = pd.read_csv(league_dir / "sweep" / "cases.csv").sort_values("case").reset_index(drop=True)
    ours = league[(league["contestant"] == "type3") & (league["study"] == "current")].reset_index(drop=True)
    for column in ("case", "seed", "ocean.V_c_mean", "ocean.beta_c_mean", *METRICS):
        assert ours[column].tolist() == sweep[column].tolist(), column

    # league.md: its numbers are those of league.csv, its order the ranking; its facts name the FMUs that ran
    report = (out / "league.md").read_text()
    facts = [line.split(":")[0].removeprefix("> ") for line in report.splitlines() if line.endswith(".")
             and "SHA-256" in line]
    assert sorted(facts) == sorted(["plant", "ocean", *names]), facts
    assert "version None" not in report
    for study in ("current", "model"):
        rows = report_rows(report, study)
        assert set(rows) == set(names)
        for name in names:
            cases = league[(league["contestant"] == name) & (league["study"] == study)]
            cells = rows[name]
            assert cells[2:8] == [str(len(cases)), "0", f"{cases['steady_error'].median():.4g}",
                                  f"{cases['steady_error'].max():.4g}", f"{cases['saturation_fraction'].max():.4g}",
                                  f"{cases['thrust_integral'].median():.4g}"], (study, name)
            if study == "current":
                assert cells[8] == expected_break_speed(cases), name
        medians = [float(rows[n][4]) for n in sorted(rows, key=lambda n: int(rows[n][0]))]
        assert medians == sorted(medians)
    # V* without --limit: computed as `qauv limit` computes it
    v_star = f"zero roll {limit_speed():.4g} m/s, free roll {limit_speed(free_roll=True):.4g} m/s."
    assert v_star in report, report
    assert (out / "league_current.png").stat().st_size > 0 and (out / "league_model.png").stat().st_size > 0

    # resumable: a case lost to an interruption runs again, the others are not rerun
    cases_csv = out / "baseline" / "current" / "cases.csv"
    lines = cases_csv.read_text().splitlines(keepends=True)
    cases_csv.write_text("".join(lines[:-2]) + lines[-2][:10])  # the last case gone, the one before cut short
    before = league.set_index(["contestant", "study", "case"]).sort_index()
    capsys.readouterr()
    assert main(args) == 0
    after = pd.read_csv(out / "league.csv").set_index(["contestant", "study", "case"]).sort_index()
    pd.testing.assert_frame_equal(after[list(METRICS)], before[list(METRICS)])
    rerun = (after["worker"] != before["worker"]) | (after["wall_time"] != before["wall_time"])
    assert rerun.sum() <= 2 and rerun[rerun].index.get_level_values("contestant").unique().tolist() in ([],
                                                                                                        ["baseline"])
    # another league in that folder is refused
    assert main(["compare", "--controller", CONTESTANTS[0], "--quick", "--out", "league"]) == 2
    assert "holds another league" in capsys.readouterr().err


def test_the_example_runs_in_qauv_run_with_the_plants_figures(league_dir, capsys):
    assert main(["run", "examples/own_controller/system.toml", "--stop-time", "20", "--out", "own"]) == 0
    out = league_dir / "own"
    assert {p.name for p in out.glob("*.png")} == {"velocities.png", "thrusts.png"}
    result = pd.read_csv(out / "result.csv")
    assert {"plant.x", "controller.F1", "plant.F1_applied"} <= set(result.columns) and len(result) == 2001
    # it follows the spiral it knows (eq. (52)): after 20 s within 2 m of it horizontally, from 0 m at the start
    angle = 0.01 * math.pi * result["time"]
    error = np.hypot(result["plant.x"] - 40 * np.cos(angle), result["plant.y"] - 40 * np.sin(angle))
    assert error.iloc[0] < 1e-12 and error.iloc[-1] < 2.0
    assert "figures of the controller's outputs skipped" in capsys.readouterr().err


@pytest.mark.slow
def test_sigint_in_a_league_is_one_line_naming_the_sweep_and_the_same_command_finishes_it(league_dir):
    command = [sys.executable, "-m", "qauv.cli", "compare", "--controller", CONTESTANTS[0], "--study", "model",
               "--stop-time", "200", "--workers", "1", "--out", "league"]
    # 64 runs of 200 s (not --quick's 4 of 10 s), so that the interrupt lands while cases remain
    n = study_spec("model").samples
    cases = league_dir / "league" / "type3" / "model" / "cases.csv"
    done = lambda: max(0, len(cases.read_text().splitlines()) - 1) if cases.exists() else 0  # noqa: E731
    run = subprocess.Popen(command, cwd=league_dir, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                           start_new_session=True)
    while done() < 1 and run.poll() is None:
        time.sleep(0.1)
    os.killpg(run.pid, signal.SIGINT)  # as Ctrl-C does: to the command and its local cluster's processes
    _, err = run.communicate(timeout=240)
    assert run.returncode == 130, err
    assert err.strip().splitlines()[-1] == (f"qauv compare: type3/model: interrupted: {done()} of {n} cases done; "
                                            "run the same command to resume"), err
    assert "Traceback" not in err, err
    finished = subprocess.run(command, cwd=league_dir, capture_output=True, text=True, timeout=240)
    assert finished.returncode == 0, finished.stderr
    totals = [line for line in finished.stdout.splitlines() if line.endswith("→ league/league.csv")]
    assert len(totals) == 1 and totals[0].startswith(f"{n} cases: "), finished.stdout
    assert totals[0].endswith(" failed, 0 not run → league/league.csv"), totals
    assert len(pd.read_csv(league_dir / "league" / "league.csv")) == n
