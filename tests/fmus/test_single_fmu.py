"""`qauv run X.fmu`: one FMU as a system, its unconnected inputs from start values, --set or --inputs."""
import numpy as np
import pytest
from fmpy import simulate_fmu

from qauv.cli import main
from qauv.cosim.engine.results import read_result
from qauv.plant import STATE_NAMES
from qauv.studies.scenario import INITIAL_STATE


def test_inputs_at_their_start_values_leave_the_neutral_vehicle_at_rest(plant_fmu, tmp_path, capsys):
    """F1..F4 and the current start at 0: a neutral vehicle at rest, level, stays where it is."""
    assert main(["run", str(plant_fmu), "--stop-time", "2", "--set", "QAUVPlant.z_init=5",
                 "--out", str(tmp_path)]) == 0
    result = read_result(tmp_path / "result.csv")
    assert result.time[-1] == 2.0 and result.names[1].startswith("QAUVPlant.")
    for name in STATE_NAMES:
        assert np.all(result[f"QAUVPlant.{name}"] == (5.0 if name == "z" else 0.0)), name


def test_a_thrust_table_gives_what_fmpy_gives(plant_fmu, tmp_path, capsys):
    header = ["time", "F1", "F2", "F3", "F4"]
    rows = [[0.0, 10.0, 10.0, 10.0, 10.0], [1.0, 30.0, -5.0, 12.0, 0.0], [2.5, -20.0, 25.0, 50.0, -8.0]]
    (tmp_path / "thrust.csv").write_text(",".join(header) + "\n" + "".join(",".join(map(repr, r)) + "\n" for r in rows))
    settings = [f"--set=QAUVPlant.{k}={v!r}" for k, v in INITIAL_STATE.items()]
    assert main(["run", str(plant_fmu), "--stop-time", "3", "--step", "0.01", *settings,
                 "--inputs", str(tmp_path / "thrust.csv"), "--out", str(tmp_path / "out")]) == 0
    ours = read_result(tmp_path / "out" / "result.csv")
    signal = np.array([tuple(r) for r in rows], dtype=[(n, float) for n in header])
    theirs = simulate_fmu(str(plant_fmu), stop_time=3.0, step_size=0.01, output_interval=0.01, input=signal,
                          start_values=INITIAL_STATE, output=list(STATE_NAMES) + ["F3_applied"])
    assert len(ours.time) == len(theirs) == 301
    for name in list(STATE_NAMES) + ["F3_applied"]:
        assert np.abs(ours[f"QAUVPlant.{name}"] - theirs[name]).max() <= 1e-12, name
    assert ours["QAUVPlant.F3_applied"].max() == 40.0, "the table's 50 N saturates at F_max"


def test_a_constant_input_from_set(plant_fmu, tmp_path, capsys):
    assert main(["run", str(plant_fmu), "--stop-time", "0.1", "--set", "QAUVPlant.F2=-12.5",
                 "--out", str(tmp_path)]) == 0
    result = read_result(tmp_path / "result.csv")
    assert list(result["QAUVPlant.F2_applied"][1:]) == [-12.5] * 10
    assert not result["QAUVPlant.F1_applied"].any()


@pytest.mark.parametrize("inputs, message", [
    ("QAUVPlnt=thrust.csv", "--inputs 'QAUVPlnt=thrust.csv': no instance 'QAUVPlnt'; did you mean 'QAUVPlant'?"),
    ("missing.csv", "missing.csv"),
])
def test_bad_inputs_are_refused(plant_fmu, tmp_path, capsys, inputs, message):
    assert main(["run", str(plant_fmu), "--stop-time", "1", "--inputs", inputs, "--out", str(tmp_path)]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and message in err, err


def test_inputs_without_an_instance_need_a_single_fmu(workdir, capsys):
    assert main(["run", "--inputs", "thrust.csv", "--out", "out"]) == 2
    assert "--inputs 'thrust.csv': expected INSTANCE=FILE.csv (instances: plant, controller)" in \
        capsys.readouterr().err
