"""`qauv linearize`: summary, linear.json and plots, for the model and for the plant FMU."""
import json
import math
import re

import numpy as np

from qauv.cli import main
from qauv.plant import VehicleParameters
from qauv.plant import linear as lin
from qauv.plant.thrusters import coupling_beta


def read(out):
    return json.loads((out / "linear.json").read_text())


def test_model_route_writes_the_matrices_the_api_returns(tmp_path, capsys):
    assert main(["linearize", "--speed", "1.5", "--depth", "20", "--out", str(tmp_path)]) == 0
    text = capsys.readouterr().out
    # thrust drives q' = Fbar4 / m5 and r' = beta Fbar4 / m6, so m5 q' - m6 r' / beta gets none of it:
    # the unit direction (1, -c) with c = m6 / (beta m5) over (q, r)
    P = VehicleParameters()
    m5, m6 = P.masses[4], P.masses[5]
    c = m6 / (coupling_beta(P.alpha, P.x0, P.y0) * m5)
    assert "controllability rank 12 of 12" in text and "not reached by thrust" in text, text
    assert "underactuated, not uncontrollable" in text, "the rank and the unreached accelerations are not reconciled"
    assert f"q - {c:.3f} r" in text, (c, text)
    data = read(tmp_path)
    linear, point = lin.linearize(1.5, 20.0, 0.0)
    for name in ("A", "B", "C", "D"):
        np.testing.assert_array_equal(np.array(data[name]), getattr(linear, name), err_msg=name)
    assert data["states"] == list(linear.state_labels) and data["inputs"] == ["F1", "F2", "F3", "F4"]
    assert data["operating_point"]["states"]["z"] == 20.0 and data["operating_point"]["speed"] == 1.5
    cruise = -P.X_u * 1.5 / (4 * math.cos(P.alpha))  # each thruster: d1 U / (4 cos alpha)
    assert all(abs(f - cruise) < 1e-9 for f in data["operating_point"]["thrusts"].values()), data["operating_point"]
    for plot in ("bode.png", "poles.png"):
        assert (tmp_path / plot).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n", plot


def test_fmu_route_writes_the_discrete_model(tmp_path, capsys, plant_fmu):
    assert main(["linearize", "--fmu", str(plant_fmu), "--yaw-rate", "0.1", "--out", str(tmp_path)]) == 0
    text = capsys.readouterr().out
    assert "FMU vs model" in text and "steady turn" in text, text
    data = read(tmp_path)
    assert data["discrete"]["dt"] == 0.01 and np.array(data["discrete"]["A"]).shape == (12, 12)
    assert data["operating_point"]["states"]["r"] == 0.1


def test_fmu_route_finds_our_plant_by_name_without_a_build_step(tmp_path, monkeypatch, capsys, plant_fmu):
    """--fmu fmus/QAUVPlant.fmu in a folder with no fmus/: the FMU folder's, with a note, and the same matrices."""
    monkeypatch.setenv("QAUV_FMU_DIR", str(plant_fmu.parent))
    monkeypatch.chdir(tmp_path)
    assert main(["linearize", "--fmu", "fmus/QAUVPlant.fmu", "--out", "named"]) == 0
    assert "fmus/QAUVPlant.fmu: not there; using the package's own" in capsys.readouterr().err
    assert main(["linearize", "--fmu", str(plant_fmu), "--out", "direct"]) == 0
    assert read(tmp_path / "named")["discrete"] == read(tmp_path / "direct")["discrete"]


def test_infeasible_speed_is_one_line_and_exit_code_2(tmp_path, capsys):
    assert main(["linearize", "--speed", "7", "--out", str(tmp_path)]) == 2
    error = capsys.readouterr().err
    assert error.startswith("qauv linearize: trim at U = 7.0 m/s") and "infeasible" in error, error
    assert error.count("\n") == 1 and not (tmp_path / "linear.json").exists()


def test_summary_columns_line_up_and_no_value_prints_as_negative_zero(tmp_path, capsys):
    """At cruise the trim's zero roll and sway come out of the solver as tiny negative numbers."""
    assert main(["linearize", "--out", str(tmp_path)]) == 0
    lines = capsys.readouterr().out.splitlines()
    assert not [line for line in lines if re.search(r"-0\.0+(?![0-9])", line)], lines
    header = next(k for k, line in enumerate(lines) if "eigenvalue" in line)
    rows = lines[header + 1:header + 11]
    wn_end, zeta_end = lines[header].index("wn (rad/s)") + len("wn (rad/s)"), len(lines[header])
    for row in rows:
        assert row[wn_end - 1].isdigit() and row[wn_end] == " " and len(row) == zeta_end, (lines[header], row)
    decimals = [re.match(r"\s*-?\d+\.\d+", row).end() for row in rows]
    assert len(set(decimals)) == 1, f"the real parts do not line up: {rows}"
