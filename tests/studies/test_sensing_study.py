"""The sensing study: its metrics are those of the plant's true states, and sensing.csv reads back as the rows."""
import numpy as np
import pandas as pd
import pytest

from qauv.controller import ReferenceParameters
from qauv.sensors import named_suite
from qauv.studies.scenario import INITIAL_STATE
from qauv.studies.sensing import study as sensing_study
from qauv.studies.sensing.loop import sensing_loop
from qauv.studies.sensing.study import CONTROLLERS, EXACT, METRICS, case, default_cases, study


def test_the_steady_error_is_the_true_one_not_the_estimates():
    """8 s (steady from 4 s): the study's steady error is the mean true |eta1 - eta1_d| of the same run."""
    run = sensing_loop(INITIAL_STATE, 800, 0.01, CONTROLLERS["type4"], sensors=named_suite("default"))
    reference = ReferenceParameters().trajectory()
    true = [np.linalg.norm(run.truth[k, :3] - reference(t)[:3]) for k, t in enumerate(run.times) if t >= 4.0]
    estimated = [np.linalg.norm(run.estimate[k, :3] - reference(t)[:3]) for k, t in enumerate(run.times) if t >= 4.0]
    metrics = case("type4", "default", stop_time=8.0)
    assert metrics["steady_error"] == pytest.approx(np.mean(true), rel=1e-12)
    assert metrics["steady_error"] != pytest.approx(np.mean(estimated), rel=1e-6)


def test_sensing_csv_reads_back_as_the_rows(tmp_path):
    rows = study(tmp_path, [("baseline", "no-fixes", "still"), ("type3", "default", "current 0.1 m/s")], 4.0)
    # pandas 2 reads every float back exactly with round_trip only; pandas 3 does by default (and deprecates it)
    exact = {"float_precision": "round_trip"} if int(pd.__version__.split(".")[0]) < 3 else {}
    frame = pd.read_csv(tmp_path / "sensing.csv", **exact)
    assert list(frame.columns) == ["controller", "suite", "water", *METRICS]
    assert frame.to_dict("records") == rows


def test_repeated_controllers_and_suites_options_are_all_kept(tmp_path, monkeypatch):
    """--controllers a --controllers b as --controllers a b, and the defaults only without the option."""
    ran = []
    monkeypatch.setattr(sensing_study, "study", lambda out, cases, stop_time: ran.append(cases))
    assert sensing_study.main([str(tmp_path), "--controllers", "type3", "--controllers", "baseline",
                               "--suites", "default", "--suites", EXACT]) == 0
    assert ran.pop() == [("type3", "default", "still"), ("baseline", "default", "still"),
                         ("type3", "default", "current 0.1 m/s"), ("baseline", "default", "current 0.1 m/s"),
                         ("type3", EXACT, "still"), ("baseline", EXACT, "still")]
    assert sensing_study.main([str(tmp_path), "--suites", EXACT]) == 0
    assert ran.pop() == [(c, EXACT, "still") for c in CONTROLLERS]
    assert sensing_study.main([str(tmp_path)]) == 0
    assert ran.pop() == default_cases()
