"""The sensing loop plant -> sensors -> navigation -> controller run by the master: the FMUs give the loop computed
in-process (qauv.studies.sensing.loop) bit for bit; `qauv run --sensing` runs it and refuses what it cannot run."""
import shutil

import numpy as np
import pytest

from qauv.cli import main
from qauv.controller import ReferenceParameters
from qauv.cosim.engine.master import Master
from qauv.cosim.engine.plan import make_plan
from qauv.cosim.engine.results import read_result
from qauv.navigation import STATES
from qauv.plant import STATE_NAMES
from qauv.sensors import SUITES, named_suite
from qauv.studies.scenario import INITIAL_STATE, paper_system
from qauv.studies.sensing.loop import sensing_loop

H = 0.01


@pytest.fixture(scope="module")
def sensing_fmus(plant_fmu, controller_fmu, sensors_fmu, navigation_fmu):
    assert len({f.parent for f in (plant_fmu, controller_fmu, sensors_fmu, navigation_fmu)}) == 1
    return plant_fmu.parent


@pytest.fixture
def sensing_workdir(tmp_path, monkeypatch, sensing_fmus):
    """A working directory whose fmus/ (QAUV_FMU_DIR) holds the four FMUs of the sensing loop, freshly built."""
    monkeypatch.setenv("QAUV_FMU_DIR", "fmus")
    (tmp_path / "fmus").mkdir()
    for name in ("QAUVPlant", "QAUVController", "QAUVSensors", "QAUVNavigation"):
        shutil.copy(sensing_fmus / f"{name}.fmu", tmp_path / "fmus")
    monkeypatch.chdir(tmp_path)
    return tmp_path


@pytest.mark.parametrize("suite", ["default", "dvl-dropout"])
def test_the_master_runs_the_loop_computed_in_process(sensing_fmus, suite):
    """15 s: the plant's true states, the filter's estimates and the commands of the FMUs under the master are the
    in-process loop's, bit for bit (row 0's command excepted: the controller leaves initialization before the
    filter has an estimate; its first step samples the filter's estimate at t = 0, as in-process)."""
    n = 1500
    system = paper_system({"controller_type": 4}, sensing_fmus, stop_time=n * H, sensing=dict(SUITES[suite]))
    result = Master(make_plan(system)).run(None).result
    from qauv.controller import ControllerGains

    run = sensing_loop(INITIAL_STATE, n, H, ControllerGains(controller_type=4), sensors=named_suite(suite))
    truth = np.column_stack([result[f"plant.{s}"] for s in STATE_NAMES])
    estimate = np.column_stack([result[f"navigation.{s}"] for s in STATES])
    np.testing.assert_array_equal(truth, run.truth)
    np.testing.assert_array_equal(estimate, run.estimate)
    np.testing.assert_array_equal(np.column_stack([result[f"navigation.std_{s}"] for s in STATES]), run.std)
    commands = np.column_stack([result[f"controller.F{i}"] for i in range(1, 5)])
    np.testing.assert_array_equal(commands[1:], run.commands[:-1])
    assert np.abs(estimate[1:, :2] - truth[1:, :2]).max() < 1.0  # the loop is closed on a working estimate


def test_qauv_run_sensing_writes_true_and_estimated_states_side_by_side(sensing_workdir, capsys):
    assert main(["run", "--sensing", "--type", "4", "--stop-time", "5", "--set", "sensors.seed=7",
                 "--out", "out"]) == 0
    result = read_result(sensing_workdir / "out" / "result.csv")
    for name in ("plant.x", "navigation.x", "navigation.std_x", "navigation.P_xy", "navigation.nis_usbl",
                 "sensors.usbl_x", "sensors.dvl_valid", "controller.F1"):
        assert name in result.names, name
    assert result.time[-1] == 5.0
    import json

    info = json.loads((sensing_workdir / "out" / "run.json").read_text())
    assert info["instances"]["sensors"]["parameters"]["seed"] == 7
    assert "sensing suite default" in info["system"]
    assert (sensing_workdir / "out" / "navigation.png").stat().st_size > 10_000, "the filter against the truth"
    # the summary line: the controller's errors (against its estimate), then the plant's own against the reference
    reference = ReferenceParameters().trajectory()
    after = result.time >= 2.5
    true = np.linalg.norm(np.column_stack([result[f"plant.{n}"] for n in "xyz"])[after]
                          - np.array([reference(t)[:3] for t in result.time[after]]), axis=1).mean()
    line = capsys.readouterr().out.splitlines()[-1]
    assert f"the plant's own steady-state error {true:.3f} m" in line, line
    assert f"steady-state error {true:.3f} m (mean" not in line  # the controller's own differs


def test_the_navigation_figures_errors_are_estimate_minus_truth_with_the_heading_wrapped():
    from qauv.cosim.engine.results import Result
    from qauv.studies.figures.series import SERIES

    names = ["time", "plant.x", "navigation.x", "plant.psi", "navigation.psi", "navigation.std_psi"]
    rows = np.array([[0.0, 1.0, 1.25, -3.1, 3.1, 0.01], [0.01, 2.0, 1.5, 0.2, 0.3, 0.02]])
    result = Result(names, [""] * len(names), rows)
    np.testing.assert_allclose(SERIES["navigation error x"](result), [0.25, -0.5])
    np.testing.assert_allclose(SERIES["navigation error psi"](result), [6.2 - 2 * np.pi, 0.1], atol=1e-12)
    np.testing.assert_allclose(SERIES["3 sigma psi"](result), [0.03, 0.06])


def test_the_communication_step_reaches_the_sensors(sensing_workdir):
    assert main(["run", "--sensing", "--stop-time", "1", "--step", "0.02", "--out", "out"]) == 0
    result = read_result(sensing_workdir / "out" / "result.csv")
    assert result.time[1] == 0.02
    assert result["sensors.dvl_new"].sum() == 11  # 10 Hz: t = 0, 0.1, ..., 1.0 s


@pytest.mark.parametrize("arguments, message", [
    (["--sensing", "fog"], "--sensing 'fog': no such suite (expected one of default, no-fixes"),
    (["--sensing", "--step", "0.03"], "parameter ahrs_period = 0.02: expected a multiple of the communication step"),
])
def test_what_the_loop_cannot_run_is_refused(sensing_workdir, capsys, arguments, message):
    code = main(["run", *arguments, "--stop-time", "0.3", "--out", "out"])
    err = capsys.readouterr().err
    assert code in (1, 2) and message in err, err


def test_sensing_with_a_system_file_is_refused(sensing_workdir, capsys):
    (sensing_workdir / "s.toml").write_text('stop_time = 1.0\n[components.plant]\nfmu = "fmus/QAUVPlant.fmu"\n')
    assert main(["run", "s.toml", "--sensing", "--out", "out"]) == 2
    assert "--sensing with system file s.toml" in capsys.readouterr().err


def test_qauv_export_sensing_writes_the_loop_that_qauv_run_sensing_runs(sensing_workdir, capsys):
    """The SSP archive of `qauv export --sensing`, run by `qauv run`, gives `qauv run --sensing`'s rows."""
    assert main(["export", "--sensing", "--ssp", "loop.ssp"]) == 0
    assert main(["run", "loop.ssp", "--stop-time", "2", "--out", "exported"]) == 0
    assert main(["run", "--sensing", "--stop-time", "2", "--out", "direct"]) == 0
    exported, direct = (read_result(sensing_workdir / folder / "result.csv") for folder in ("exported", "direct"))
    for name in ("plant.x", "plant.psi", "navigation.x", "sensors.usbl_x", "controller.F1"):
        np.testing.assert_array_equal(exported[name], direct[name], err_msg=name)


def test_a_sweep_under_sensing_runs_each_case_as_qauv_run_sensing(sensing_workdir, capsys):
    """[system] sensing = "default", two sensor seeds, the cases' results kept: each is the result.csv of `qauv run
    --sensing` with its seed, bit for bit, and the two seeds' differ."""
    import pandas as pd

    (sensing_workdir / "s.toml").write_text('stop_time = 4.0\nstep = 0.01\nt_steady = 2.0\nkeep = "all"\n'
                                            '[system]\nsensing = "default"\n[grid]\n"sensors.seed" = [3, 4]\n')
    assert main(["sweep", "s.toml", "--out", "swept", "--workers", "1"]) == 0
    table = pd.read_csv(sensing_workdir / "swept" / "cases.csv")
    assert (table["status"] == "ok").all()
    kept = {}
    for case, seed in zip(table["case"], table["sensors.seed"]):
        kept[seed] = read_result(sensing_workdir / "swept" / "cases" / str(case) / "result.csv")
        assert main(["run", "--sensing", "--stop-time", "4", "--set", f"sensors.seed={seed}",
                     "--out", f"run{seed}"]) == 0
        direct = read_result(sensing_workdir / f"run{seed}" / "result.csv")
        for name in ("plant.x", "plant.y", "plant.psi", "navigation.x", "sensors.gyro_r", "controller.F1"):
            np.testing.assert_array_equal(kept[seed][name], direct[name], err_msg=f"seed {seed}: {name}")
    assert not np.array_equal(kept[3]["navigation.x"], kept[4]["navigation.x"]), "the seed reaches the sensors"


@pytest.mark.parametrize("body, message", [
    ('[system]\nsensing = "fog"\n', "system.sensing = 'fog': expected a sensing suite, one of default"),
    ('[system]\nsensing = 1\n', "system.sensing = 1: expected a sensing suite, one of default"),
])
def test_a_sweep_spec_with_an_unknown_suite_is_refused(sensing_workdir, capsys, body, message):
    (sensing_workdir / "s.toml").write_text(f"stop_time = 4.0\n{body}")
    assert main(["sweep", "s.toml", "--out", "swept"]) == 2
    assert message in capsys.readouterr().err


def test_the_studies_take_the_sensing_loop(sensing_workdir):
    """--sensing reaches every study of `qauv robustness` and every league spec of `qauv compare`, and a sweep.toml
    written from such a spec reads back to it."""
    from qauv.studies.campaigns.sweep_spec import base_system, loads_spec, spec_toml
    from qauv.studies.league.contest import league_specs
    from qauv.studies.robustness.study import checked_studies

    specs = checked_studies(["thruster_lag", "model"], quick=True, sensing="default")
    assert {spec.sensing for spec in specs.values()} == {"default"}
    assert {c.name for c in base_system(specs["model"]).components} >= {"sensors", "navigation"}
    assert loads_spec(spec_toml(specs["model"]), "again") == specs["model"]
    assert {spec.sensing for spec in league_specs(["current", "model"], quick=True, sensing="default").values()} \
        == {"default"}
    assert {spec.sensing for spec in league_specs(["current"], quick=True).values()} == {None}
