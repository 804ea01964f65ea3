"""Our FMUs in the external tools of docs/compliance.md: the FMI Compliance Checker, fmusim and OMSimulator.

Each tool is the file named by QAUV_FMUCHECK, QAUV_FMUSIM or QAUV_OMSIMULATOR, else `fmuCheck.linux64`,
`fmusim` or `OMSimulator` on PATH;
a test whose tool is not there skips, naming it. The tools run as `env -i PATH=/usr/bin:/bin` would run
them (no Python variable, no virtual environment, the system's `python3` first on PATH), and their rows
are compared with the master's run of the same FMU (`qauv run X.fmu`): the same experiment by two hosts.

The communication step is 2**-6 s, so that a host that adds steps up (the checker) or multiplies them
(fmusim, the master) reaches the same times and passes the same step sizes, bit for bit.
"""
import os
import shutil
import subprocess

import numpy as np
import pandas as pd
import pytest

from qauv.cosim.cli import main
from qauv.cosim.engine.master import run_system
from qauv.cosim.engine.results import read_result
from qauv.cosim.engine.system import Component, System

H = 2.0 ** -6  # s
STOP = 10.0  # s, 640 steps
THRUST = {"F1": 12.0, "F2": -7.5, "F3": 30.0, "F4": 25.0}  # N, held for the whole run
#: The environment of `env -i PATH=/usr/bin:/bin`: what a tool sees when its user has no Python set up.
BARE = {"PATH": "/usr/bin:/bin"}


def external_tool(variable, program):
    """Path of an external tool: $variable if set (an executable file), else `program` on PATH, else a skip."""
    configured = os.environ.get(variable)
    if configured:
        if not (os.path.isfile(configured) and os.access(configured, os.X_OK)):
            pytest.fail(f"{variable}={configured!r}: expected the path of an executable file")
        return configured
    found = shutil.which(program)
    if found is None:
        pytest.skip(f"{program} not found: set {variable} or put it on PATH (docs/compliance.md §1-§2)")
    return found


@pytest.fixture(scope="session")
def fmucheck():
    """The FMI Compliance Checker (before any FMU is built for a test that would skip)."""
    return external_tool("QAUV_FMUCHECK", "fmuCheck.linux64")


@pytest.fixture(scope="session")
def fmusim():
    """fmusim (before any FMU is built for a test that would skip)."""
    return external_tool("QAUV_FMUSIM", "fmusim")


@pytest.fixture(scope="session")
def omsimulator():
    """OMSimulator's command line (before any FMU is built for a test that would skip)."""
    return external_tool("QAUV_OMSIMULATOR", "OMSimulator")


def master_rows(fmu, out, inputs=None):
    """The master's result of `fmu` alone for STOP s at H, its inputs at start values but `inputs` (held)."""
    name = fmu.stem
    settings = [f"--set={name}.{k}={v!r}" for k, v in (inputs or {}).items()]
    assert main(["run", str(fmu), "--stop-time", repr(STOP), "--step", repr(H), *settings, "--out", str(out)]) == 0
    result = read_result(out / "result.csv")
    prefix = f"{name}."
    return pd.DataFrame({("time" if n == "time" else n.removeprefix(prefix)): result.data[:, i]
                         for i, n in enumerate(result.names)})


def assert_rows_equal(theirs, ours, tool, digits=None):
    """Every column of `theirs` equals `ours` bit for bit (or as `ours` prints with `digits` significant digits)."""
    assert len(theirs) == len(ours) == round(STOP / H) + 1, (tool, len(theirs), len(ours))
    moving = 0
    for column in theirs.columns:
        mine = ours[column].to_numpy(float)
        if digits is not None:
            mine = np.array([float(f"{v:.{digits}g}") for v in mine])
        assert np.array_equal(theirs[column].to_numpy(float), mine), (tool, column)
        moving += int(np.ptp(mine) > 0)
    return moving


# ---- §1 the FMI Compliance Checker ----------------------------------------------------------------------------

def fmu_check(checker, fmu, tmp_path, inputs=None, interface=None):
    """Run the checker on `fmu` for STOP s at H, every step an output row, through `interface` ("me", "cs"; None:
    the checker's choice); (exit code, log, rows)."""
    log, rows = tmp_path / "fmucheck.log", tmp_path / "fmucheck.csv"
    args = [checker, "-h", repr(H), "-s", repr(STOP), "-n", "0", "-l", "4", "-e", str(log), "-o", str(rows),
            "-t", str(tmp_path), *(("-k", interface) if interface else ())]
    if inputs:
        # a row at every communication point: the checker interpolates linearly between rows, exactly only there
        table = tmp_path / "inputs.csv"
        times = np.arange(round(STOP / H) + 1) * H
        pd.DataFrame({"time": times, **{k: np.full(len(times), v) for k, v in inputs.items()}}).to_csv(
            table, index=False, float_format="%.17g")
        args += ["-i", str(table)]
    run = subprocess.run([*args, str(fmu)], capture_output=True, text=True, env=BARE, timeout=300)
    text = log.read_text() if log.exists() else run.stderr
    return run.returncode, text, pd.read_csv(rows) if rows.exists() and run.returncode == 0 else None


FMI2_FMUS = [("plant_fmu", THRUST), ("controller_fmu", None), ("ocean_fmu", None), ("baseline_fmu", None)]


def assert_checked_clean(code, log, rows):
    """The checker's exit code 0, no warning, error or fatal line in its log, its summary's zero counts, rows."""
    assert code == 0, log
    flagged = [line for line in log.splitlines() if line.startswith(("[WARNING]", "[ERROR]", "[FATAL]"))]
    assert flagged == [], log
    summary = log[log.index("FMU check summary:"):]
    assert "FMU reported:\n\t0 warning(s) and error(s)" in summary, summary
    assert "Checker reported:\n\t0 Warning(s)\n\t0 Error(s)" in summary, summary
    assert rows is not None


@pytest.mark.parametrize("fixture, inputs", FMI2_FMUS, ids=[f for f, _ in FMI2_FMUS])
def test_the_compliance_checker_reports_no_error_and_no_warning(fmucheck, fixture, inputs, request, tmp_path):
    fmu = request.getfixturevalue(fixture)
    code, log, rows = fmu_check(fmucheck, fmu, tmp_path, inputs, interface="cs")  # the plant offers both
    assert_checked_clean(code, log, rows)
    moving = assert_rows_equal(rows, master_rows(fmu, tmp_path / "master", inputs), "fmuCheck")
    assert moving >= (10 if fixture in ("plant_fmu", "controller_fmu") else 0), moving


def test_the_compliance_checker_integrates_the_model_exchange_plant_as_the_master_does(fmucheck, plant_fmu,
                                                                                        tmp_path):
    """fmuCheck -k me (forward Euler at H, its steps added up: exact at a power of two) and the master's euler at
    H on the plant's Model Exchange interface: clean, and the same rows bit for bit."""
    code, log, rows = fmu_check(fmucheck, plant_fmu, tmp_path, THRUST, interface="me")
    assert_checked_clean(code, log, rows)
    system = System([Component("plant", plant_fmu, inputs=THRUST, interface="model-exchange",
                               solver={"name": "euler"})], stop_time=STOP, step=H)
    result = run_system(system, None).result
    ours = pd.DataFrame({("time" if n == "time" else n.removeprefix("plant.")): np.asarray(result[n])
                         for n in result.names})
    assert assert_rows_equal(rows, ours, "fmuCheck -k me") >= 10


# ---- §2 fmusim ------------------------------------------------------------------------------------------------

def fmusim_rows(fmusim, fmu, tmp_path, inputs=None, interface=("cs",)):
    """fmusim's run of `fmu` for STOP s at H, the inputs at start values but `inputs`: rows, log. `interface`:
    its --interface-type and options (("me", "--solver", "euler"): Model Exchange, forward Euler at H)."""
    out, log = tmp_path / "fmusim.csv", tmp_path / "fmusim.log"
    starts = [a for k, v in (inputs or {}).items() for a in ("--start-value", k, repr(v))]
    run = subprocess.run([fmusim, "--interface-type", *interface, "--stop-time", repr(STOP), "--output-interval",
                          repr(H), *starts, "--log-file", str(log), "--output-file", str(out), str(fmu)],
                         capture_output=True, text=True, env=BARE, timeout=300)
    text = (log.read_text() if log.exists() else "") + run.stdout + run.stderr
    assert run.returncode == 0, text
    return pd.read_csv(out), text


@pytest.mark.parametrize("fmi_version", [2, 3])
@pytest.mark.parametrize("name, inputs", [("QAUVPlant", THRUST), ("QAUVController", None)])
def test_fmusim_gives_the_master_s_rows(fmusim, name, inputs, fmi_version, request, tmp_path):
    """fmusim writes 16 significant digits: the master's values printed so equal its values bit for bit."""
    if fmi_version == 2:
        fmu = request.getfixturevalue({"QAUVPlant": "plant_fmu", "QAUVController": "controller_fmu"}[name])
    else:
        fmu = request.getfixturevalue("fmi3_dir") / f"{name}.fmu"
    theirs, log = fmusim_rows(fmusim, fmu, tmp_path, inputs)
    assert "error" not in log.lower() and "warning" not in log.lower(), log
    ours = master_rows(fmu, tmp_path / "master", inputs)
    assert set(theirs.columns) <= set(ours.columns), sorted(set(theirs.columns) - set(ours.columns))
    assert len(theirs.columns) > 10, theirs.columns
    assert assert_rows_equal(theirs, ours, f"fmusim FMI {fmi_version}", digits=16) >= 10


@pytest.mark.parametrize("fmi_version", [2, 3])
def test_fmusim_integrates_the_model_exchange_plant_as_the_master_does(fmusim, fmi_version, plant_fmu, request,
                                                                       tmp_path):
    """fmusim --interface-type me --solver euler (forward Euler at the output interval) and the master's euler
    at H on the plant's Model Exchange interface (docs/model-exchange.md): no message, and the master's values
    printed with 16 significant digits equal fmusim's bit for bit."""
    from qauv.cosim.engine.master import run_system
    from qauv.cosim.engine.system import Component, System

    fmu = plant_fmu if fmi_version == 2 else request.getfixturevalue("fmi3_dir") / "QAUVPlant.fmu"
    theirs, log = fmusim_rows(fmusim, fmu, tmp_path, THRUST, interface=("me", "--solver", "euler"))
    assert "error" not in log.lower() and "warning" not in log.lower(), log
    system = System([Component("plant", fmu, dict(THRUST), interface="model-exchange", solver={"name": "euler"})],
                    start_time=0.0, stop_time=STOP, step=H)
    result = run_system(system, None).result
    ours = pd.DataFrame({n: np.asarray(result[f"plant.{n}" if n != "time" else n], dtype=float)
                         for n in theirs.columns})
    assert len(theirs.columns) == 17, theirs.columns  # time, the 12 states, the 4 applied thrusts
    assert assert_rows_equal(theirs, ours, f"fmusim Model Exchange FMI {fmi_version}", digits=16) >= 12


# ---- §4 OMSimulator -------------------------------------------------------------------------------------------

def omsimulator_run(omsimulator, archive, stop):
    """OMSimulator's command line on the SSP `archive` for `stop` s: (exit code, output, its CSV with each
    communication time's first row, the step's result)."""
    result = archive.with_name(f"{archive.stem}_res.csv")
    run = subprocess.run([omsimulator, f"--stopTime={stop!r}", f"--resultFile={result.name}", archive.name],
                         cwd=archive.parent, capture_output=True, text=True, env=BARE, timeout=300)
    rows = pd.read_csv(result) if result.exists() else None
    if rows is not None:
        t = rows["time"].to_numpy()
        rows = rows[~np.r_[False, t[1:] == t[:-1]]].reset_index(drop=True)
    return run.returncode, run.stdout + run.stderr, rows


def test_omsimulator_integrates_the_model_exchange_plant_of_an_ssp_as_the_master_does(omsimulator, plant_fmu,
                                                                                       tmp_path):
    """`write_ssp` puts a Model Exchange instance in a strongly coupled system (docs/model-exchange.md §3):
    OMSimulator runs it with its CVode (SUNDIALS 5.4), the master with fmpy's, both at rtol 1e-8, under the
    constant thrust: no error, and every state within 1e-5 of the master's, relative to the largest magnitude
    of its group of three (positions, angles, velocities, rates), as fmpy's CVode against the co-simulation
    plant (tests/cosim/test_model_exchange.py)."""
    from qauv.cosim.engine.plan import make_plan
    from qauv.cosim.formats.ssp import write_ssp
    from qauv.plant import STATE_NAMES

    system = System([Component("plant", plant_fmu, inputs=THRUST, interface="model-exchange",
                               solver={"name": "cvode", "tolerance": 1e-8})], stop_time=STOP, step=0.01)
    plan = make_plan(system)
    archive = write_ssp(plan, tmp_path / "alone.ssp")
    code, output, theirs = omsimulator_run(omsimulator, archive, STOP)
    assert code == 0 and "0 errors" in output, output
    ours = run_system(system, None).result
    assert len(theirs) == len(ours["time"]) == 1001
    for group in range(4):
        names = STATE_NAMES[3 * group:3 * group + 3]
        scale = max(np.max(np.abs(np.asarray(ours[f"plant.{n}"]))) for n in names)
        for n in names:
            error = np.max(np.abs(theirs[f"alone.alone.plant.plant.{n}"].to_numpy() - np.asarray(ours[f"plant.{n}"])))
            assert error / scale < 1e-5, (n, error / scale)


def test_omsimulator_runs_the_closed_loop_with_the_model_exchange_plant(omsimulator, plant_fmu, controller_fmu,
                                                                        tmp_path):
    """The paper's loop exported with the plant as a Model Exchange FMU under euler at 1 ms: OMSimulator runs it
    with no error, and the plant ends where the master's Jacobi run of the same archive ends, to 1 cm: not closer,
    since OMSimulator's Euler steps are not the master's (the plant alone differs by up to 4e-4 relative after
    10 s) and its controller sees x = 0 m at t = 0 (the strongly coupled system's outputs are not passed on
    before initialization; docs/compliance.md §4), while a wrong coupling puts it metres off."""
    from qauv.cosim.engine.plan import make_plan
    from qauv.cosim.formats.ssp import write_ssp
    from qauv.studies.scenario import paper_system

    system = paper_system(fmu_dir=plant_fmu.parent, stop_time=STOP)
    plant = next(c for c in system.components if c.name == "plant")
    plant.interface, plant.solver = "model-exchange", {"name": "euler", "step": 0.001}
    archive = write_ssp(make_plan(system), tmp_path / "loop.ssp")
    code, output, theirs = omsimulator_run(omsimulator, archive, STOP)
    assert code == 0 and "0 errors" in output, output
    assert main(["run", str(archive), "--coupling", "jacobi", "--out", str(tmp_path / "ours")]) == 0
    ours = pd.read_csv(tmp_path / "ours" / "result.csv")
    assert len(theirs) == len(ours) == 1001
    end = [(theirs[f"loop.loop.plant.plant.{n}"].iloc[-1], ours[f"plant.{n}"].iloc[-1]) for n in ("x", "y", "z")]
    assert max(abs(a - b) for a, b in end) < 0.01, end
    assert theirs["loop.loop.plant.plant.psi"].iloc[-1] - theirs["loop.loop.plant.plant.psi"].iloc[0] > 0.3  # turning
