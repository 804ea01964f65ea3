"""Validation against the paper: validation.md of `qauv paper` and the sensitivity study, on short runs.

The expected numbers and comparisons are recomputed here from the runs'
result.csv (read_result) and the sweeps' cases.csv, by other routes than the
package's criterion functions.
"""
import math
import re
import shutil

import numpy as np
import pandas as pd
import pytest

from qauv.cli import main
from qauv.cosim.engine.results import read_result
from qauv.studies.paper import validation
from qauv.studies.paper.sensitivity import sensitivity_lines, study_specs
from qauv.studies.paper.sensitivity_campaign import run_sensitivity
from qauv.studies.paper.validation_docs import update_docs, with_section

STOP = 30.0  # s: long enough for roll and the commands to settle, short for a test


@pytest.fixture(scope="module")
def paper(tmp_path_factory, plant_fmu, controller_fmu):
    """A working directory after `qauv paper --stop-time STOP --out paper`, and what it printed."""
    root = tmp_path_factory.mktemp("paper")
    (root / "fmus").mkdir()
    for fmu in (plant_fmu, controller_fmu):
        shutil.copy(fmu, root / "fmus")
    with pytest.MonkeyPatch.context() as patch:
        patch.chdir(root)
        patch.setenv("QAUV_FMU_DIR", "fmus")
        assert main(["paper", "--stop-time", str(STOP), "--out", "paper"]) == 0
    return root


def cells(line):
    """The cells of a Markdown table row (escaped \\| stays inside its cell)."""
    return [c.strip() for c in re.split(r"(?<!\\)\|", line.strip())[1:-1]]


def run(root, name):
    return read_result(root / "paper" / "runs" / name / "result.csv")


def settles_after(time, signal, bound):
    """The earliest sample time from which |signal| < bound to the end (reversed running maximum)."""
    tail_max = np.maximum.accumulate(np.abs(signal)[::-1])[::-1]
    inside = np.flatnonzero(tail_max < bound)
    return time[inside[0]] if inside.size else math.inf


@pytest.mark.slow
def test_validation_md_puts_table2_beside_our_maxima_with_their_ratio(paper, capsys):
    text = (paper / "paper" / "validation.md").read_text()
    rows = [cells(line) for line in text.splitlines() if line.startswith("| Type ")]
    assert len(rows) == 9
    for controller, axis, paper_value, ours, ratio in rows:
        k, a = int(controller[-1]), axis[len("max \\|")]
        expected = np.abs(run(paper, f"type{k}")[f"controller.e_{a}"]).max()
        assert float(ours) == pytest.approx(expected, abs=5e-4), (controller, axis)
        assert float(ratio) == pytest.approx(expected / float(paper_value), abs=5e-3), (controller, axis)
    # the largest relative difference over the nine numbers, from the table's own columns
    distance = max(abs(float(o) - float(p)) / float(p) for _, _, p, o, _ in rows)
    stated = float(re.search(r"Largest relative difference over the nine numbers: ([0-9]+\.[0-9]+)", text).group(1))
    assert stated == pytest.approx(distance, abs=0.01)


@pytest.mark.slow
def test_each_claim_is_judged_as_the_runs_show_it(paper):
    text = (paper / "paper" / "validation.md").read_text()
    claims = {c[0]: c[-1] for c in map(cells, text.splitlines()) if c and c[-1] in ("yes", "no")}
    assert len(claims) == len(validation.CLAIMS)
    r = {k: run(paper, f"type{k}") for k in (1, 2, 3)}
    m = {k: [np.abs(r[k][f"controller.e_{a}"]).max() for a in "xyz"] for k in r}
    best_yz = all(m[3][i] < m[1][i] and m[3][i] < m[2][i] for i in (1, 2))
    assert claims["Table 2"] == ("yes" if best_yz else "no")
    roll = {k: settles_after(r[k].time, r[k]["plant.phi"], validation.ROLL_BOUND) for k in r}
    assert claims["Fig. 8a"] == ("yes" if roll[3] < roll[1] < roll[2] else "no")
    commands_within = all(
        np.all(np.abs(np.column_stack([r[k][f"controller.F{i}"] for i in range(1, 5)]))[r[k].time >= 20.0] <= 40.0)
        for k in r)
    assert claims["Fig. 10a–c"] == ("yes" if commands_within else "no")
    yaw = {n: math.remainder(np.mean((run(paper, n)["plant.psi"] - run(paper, n)["controller.psi_ref"])[
        run(paper, n).time >= STOP / 2]), 2 * math.pi) for n in ("type3", "delta_neg_signum", "delta_neg_no_signum")}
    signum = (abs(yaw["type3"]) < 0.1 and abs(yaw["delta_neg_signum"]) < 0.1
              and abs(abs(yaw["delta_neg_no_signum"]) - math.pi) < 0.1)
    assert claims["Fig. 11"] == ("yes" if signum else "no")


@pytest.mark.slow
def test_qauv_paper_prints_validation_md(tmp_path, monkeypatch, capsys, plant_fmu, controller_fmu):
    (tmp_path / "fmus").mkdir()
    for fmu in (plant_fmu, controller_fmu):
        shutil.copy(fmu, tmp_path / "fmus")
    monkeypatch.chdir(tmp_path)
    assert main(["paper", "--stop-time", "2", "--fmu-dir", "fmus", "--out", "paper"]) == 0
    text = (tmp_path / "paper" / "validation.md").read_text()
    assert "| Type 3 | max \\|z_e\\| | 0.19 |" in text and text in capsys.readouterr().out


def test_settle_time_of_a_decaying_exponential():
    t = np.linspace(0.0, 10.0, 10001)
    assert validation.settle_time(t, 2 * np.exp(-t), 0.02) == pytest.approx(math.log(100), abs=1e-3)
    assert validation.settle_time(t, 0.001 * np.ones_like(t), 0.01) == 0.0
    assert validation.settle_time(t, np.sin(t) + 2, 1.0) == math.inf


def test_distance_and_ordering_of_table2_itself_and_of_a_perturbed_copy():
    table = dict(validation.TABLE2)
    assert validation.table2_distance(table) == 0.0 and validation.ordering_holds(table)
    twice = {k: tuple(2 * v if (k, i) == (2, 2) else v for i, v in enumerate(e)) for k, e in table.items()}
    assert validation.table2_distance(twice) == 1.0 and validation.ordering_holds(twice)
    swapped = {1: table[3], 2: table[2], 3: table[1]}
    assert not validation.ordering_holds(swapped)


def test_the_step_study_is_one_sweep_per_step_and_stop_times_are_replaced():
    specs = study_specs("step", stop_time=8.0)
    assert [spec.step for _, spec in specs] == [0.001, 0.002, 0.005, 0.01]
    assert [folder for folder, _ in specs] == ["h_0.001", "h_0.002", "h_0.005", "h_0.01"]
    assert all(spec.stop_time == 8.0 and spec.t_steady == 4.0 for _, spec in specs)


def test_docs_sections_are_replaced_between_their_markers(tmp_path):
    doc = tmp_path / "validation.md"
    doc.write_text("# Title\nmine\n<!-- generated:validation -->\nold\n<!-- /generated:validation -->\nmore\n"
                   "<!-- generated:sensitivity -->\n<!-- /generated:sensitivity -->\nend\n")
    (tmp_path / "run").mkdir()
    (tmp_path / "run" / "validation.md").write_text("# Run title\n\n## Table\nrows\n")
    (tmp_path / "run" / "figures").mkdir()
    (tmp_path / "run" / "figures" / "sensitivity_x.png").write_bytes(b"png")
    (tmp_path / "run" / "sensitivity.md").write_text("study\n")
    update_docs(doc, tmp_path / "run" / "validation.md", tmp_path / "run" / "sensitivity.md")
    assert doc.read_text() == ("# Title\nmine\n<!-- generated:validation -->\n### Table\nrows\n"
                               "<!-- /generated:validation -->\nmore\n<!-- generated:sensitivity -->\nstudy\n"
                               "<!-- /generated:sensitivity -->\nend\n")
    assert (tmp_path / "figures" / "sensitivity_x.png").read_bytes() == b"png"
    with pytest.raises(ValueError, match="no <!-- generated:other -->"):
        with_section("text", "other", "body")


def test_docs_without_validate_is_refused(tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    assert main(["paper", "--docs", "validation.md"]) == 2
    assert "--docs validation.md: needs --validate" in capsys.readouterr().err


@pytest.mark.slow
def test_sensitivity_tables_follow_the_cases(tmp_path, monkeypatch, plant_fmu, controller_fmu):
    """The kappa study on 5-s runs: its rows are the cases' maxima, ordering and distance recomputed."""
    (tmp_path / "fmus").mkdir()
    for fmu in (plant_fmu, controller_fmu):
        shutil.copy(fmu, tmp_path / "fmus")
    monkeypatch.chdir(tmp_path)
    monkeypatch.setenv("QAUV_FMU_DIR", "fmus")
    paths = run_sensitivity(tmp_path / "out", ["kappa"], stop_time=5.0, workers=2)
    cases = pd.read_csv(tmp_path / "out" / "kappa" / "cases.csv")
    assert (cases["status"] == "ok").all() and len(cases) == 15
    for name in ("kappa_r", "kappa_w", "kappa_p"):  # linked: the four together
        assert (cases[f"controller.{name}"] == cases["controller.kappa_u"]).all()
    text = paths[0].read_text()
    rows = {c[0]: c for c in map(cells, text.splitlines()) if c and c[0].startswith("κ = ")}
    assert len(rows) == 5
    paper = validation.TABLE2
    distances = {}
    for kappa, group in cases.groupby("controller.kappa_u"):
        e = {int(r["controller.controller_type"]): [r[f"max_abs_e_{a}"] for a in "xyz"] for _, r in group.iterrows()}
        row = rows[f"κ = {kappa:g}"]
        for k in (1, 2, 3):
            assert [float(v) for v in row[k].split(",")] == pytest.approx(e[k], abs=5e-4)
        order = all(e[3][i] < e[1][i] < e[2][i] for i in (1, 2))
        assert row[4] == ("yes" if order else "no")
        distances[kappa] = max(abs(e[k][i] - paper[k][i]) / paper[k][i] for k in e for i in range(3))
        assert float(row[5]) == pytest.approx(distances[kappa], abs=0.005)
    best = min(distances, key=distances.get)
    assert f"Closest to Table 2: study kappa, κ = {best:g} (largest relative difference {distances[best]:.2f})" in text
    assert (tmp_path / "out" / "figures" / "sensitivity_kappa.png").stat().st_size > 0


@pytest.mark.parametrize("lengths, says", [([600.0], "Every run 600 s."),
                                           ([20.0], "Every run 20 s, shorter than the paper's 600 s: a smoke run")])
def test_sensitivity_report_states_the_length_of_its_runs(lengths, says):
    errors = {k: tuple(validation.TABLE2[k]) for k in (1, 2, 3)}
    first = sensitivity_lines({"kappa": [("κ = 0.02", errors)]}, lengths)[0]
    assert first.startswith(says), first
    assert ("shorter" in first) == (lengths != [600.0])
    assert validation.run_length(lengths) == first, "validation.md states its runs' length in the same words"


def test_the_campaign_and_each_run_record_their_facts(paper):
    """run.json beside summary.csv, each case's run.json and validation.md carry the facts of one campaign."""
    import hashlib
    import json

    campaign = json.loads((paper / "paper" / "run.json").read_text())
    assert campaign["command"] == f"qauv paper --stop-time {STOP} --out paper"
    assert campaign["system"] == "the paper's Section 5 campaign" and "quick" in campaign and not campaign["quick"]
    assert sorted(campaign["fmus"]) == ["controller", "plant"]
    for facts in campaign["fmus"].values():
        assert facts["sha256"] == hashlib.sha256((paper / facts["file"]).read_bytes()).hexdigest()
    case = json.loads((paper / "paper" / "runs" / "type3" / "run.json").read_text())
    assert case["command"] == campaign["command"]
    assert case["system"] == "the paper's closed loop, case type3 of its Section 5 campaign"
    assert case["fmus"] == campaign["fmus"]
    text = (paper / "paper" / "validation.md").read_text()
    assert f"> Generated {campaign['started_utc']} on {campaign['host']} by `{campaign['command']}`" in text
    assert "A quick (smoke) run" not in text
