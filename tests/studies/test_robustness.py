"""`qauv robustness`: the shipped studies are refused exactly when the FMUs lack their variables;
a smoke run writes robustness.md from the numbers in its cases.csv."""

import pandas as pd
import pytest
from fmpy import read_model_description

from qauv.cli import main
from qauv.errors import ConfigurationError
from qauv.studies.robustness.study import STUDIES, checked_studies, study_spec


def test_studies_are_refused_exactly_when_the_fmus_lack_their_variables(workdir, capsys):
    plant = {v.name for v in read_model_description(str(workdir / "fmus" / "QAUVPlant.fmu")).modelVariables}
    ocean = (workdir / "fmus" / "OceanCurrent.fmu").exists()
    needs = {"current": ocean, "gauss_markov": ocean, "model": True, "thruster_lag": "T_thruster" in plant}
    assert set(needs) == set(STUDIES)
    for name, runnable in needs.items():
        code = main(["robustness", "--study", name, "--quick", "--out", "out"]) if not runnable else None
        if runnable:
            assert list(checked_studies([name], quick=True)) == [name]
        else:
            err = capsys.readouterr().err.strip()
            assert code == 2 and len(err.splitlines()) == 1 and f"study {name}: " in err, err
            assert ("ocean" in err) if name != "thruster_lag" else ("T_thruster" in err), err
    assert not (workdir / "out").exists()


def test_quick_with_a_stop_time_is_refused_before_anything_runs(tmp_path, monkeypatch, capsys):
    """--quick would override --stop-time: one line naming both, nothing made; the library's study_spec alike."""
    monkeypatch.chdir(tmp_path)
    assert main(["robustness", "--quick", "--stop-time", "4", "--out", "out"]) == 2
    assert capsys.readouterr().err.splitlines() == [
        "qauv robustness: --quick with --stop-time 4: --quick sets 10-s runs; give one of them"]
    assert not list(tmp_path.iterdir())
    with pytest.raises(ConfigurationError, match=r"^--quick with --stop-time 4\.5: --quick sets 10-s runs; give "
                                                 "one of them$"):
        study_spec("model", stop_time=4.5, quick=True)
    assert study_spec("model", stop_time=4.5).stop_time == 4.5 and study_spec("model", quick=True).stop_time == 10.0


@pytest.mark.slow
def test_quick_model_study_reports_its_own_numbers(workdir):
    assert main(["robustness", "--study", "model", "--quick", "--workers", "2", "--out", "out"]) == 0
    cases = pd.read_csv(workdir / "out" / "model" / "cases.csv")
    assert len(cases) == 4 and (cases["status"] == "ok").all() and cases["plant.m"].between(32, 48).all()
    report = (workdir / "out" / "robustness.md").read_text()
    for metric in ("max_error", "steady_error", "thrust_integral"):
        assert f"{cases[metric].median():.4g} / {cases[metric].max():.4g}" in report, metric
    broken = int((cases["max_steady_error"] > 0.2).sum())
    assert (f"max_steady_error > 0.2: {broken} of 4 cases" if broken else "max_steady_error > 0.2: no case") in report
