"""The sensing study: its metrics are those of the plant's true states, and sensing.csv reads back as the rows."""
import numpy as np
import pandas as pd
import pytest

from qauv.controller import ReferenceParameters
from qauv.sensors import named_suite
from qauv.studies.scenario import INITIAL_STATE
from qauv.studies.sensing import study as sensing_study
from qauv.studies.sensing.loop import sensing_loop
from qauv.studies.sensing.study import CONTROLLERS, EXACT, METRICS, WHITE, case, default_cases, study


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
    assert sensing_study.main([str(tmp_path), "--suites", WHITE, "--controllers", "type4"]) == 0
    assert ran.pop() == [("type4", WHITE, "still"), ("type4", WHITE, "current 0.1 m/s")]
    assert sensing_study.main([str(tmp_path)]) == 0
    assert ran.pop() == default_cases()


def test_white_noise_reaches_the_controller_and_not_the_plant_or_the_filter():
    """20 s: the noise of WHITE saturates Type 3 from the first seconds, not Type 4. At the first point the plant
    and the filter beside the loop are those of the exact case, and the command is not."""
    assert case("type3", WHITE, stop_time=20.0)["saturation_fraction"] > 0.5
    assert case("type4", WHITE, stop_time=20.0)["saturation_fraction"] < 0.05
    noisy = sensing_loop(INITIAL_STATE, 1, 0.01, CONTROLLERS["type3"], sensors=named_suite("default"),
                         feedback="truth", feedback_noise={"x": 0.01})
    exact = sensing_loop(INITIAL_STATE, 1, 0.01, CONTROLLERS["type3"], sensors=named_suite("default"),
                         feedback="truth")
    assert (noisy.truth[0] == exact.truth[0]).all() and (noisy.estimate[0] == exact.estimate[0]).all()
    assert (noisy.commands[0] != exact.commands[0]).any()
