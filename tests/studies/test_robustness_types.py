"""`--set` on the robustness studies and sweeps, `qauv robustness --types`, and the break speed."""
import pandas as pd
import pytest

from qauv.cli import main
from qauv.studies.robustness.comparison import break_speed
from qauv.studies.robustness.study import checked_studies


def test_set_reaches_every_study(workdir):
    specs = checked_studies(["model", "thruster_lag"], quick=True, settings=["controller.controller_type=4"])
    assert all(spec.settings["controller.controller_type"] == 4 for spec in specs.values())


@pytest.mark.parametrize("setting, named", [("controller.nope=1", "nope"), ("controller.controller_type=abc", "abc"),
                                            ("controller_type=4", "INSTANCE.NAME=VALUE")])
def test_a_bad_setting_is_refused_before_anything_runs(workdir, capsys, setting, named):
    assert main(["robustness", "--study", "model", "--quick", "--set", setting, "--out", "out"]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and named in err, err
    assert not (workdir / "out").exists()


def test_sweep_refuses_a_setting_its_spec_already_has(workdir, capsys):
    (workdir / "spec.toml").write_text('stop_time = 1.0\nt_steady = 0.5\n[settings]\n"controller.delta" = 0.2\n'
                                       '[grid]\n"controller.K1_1" = [1.0, 2.0]\n')
    assert main(["sweep", "spec.toml", "--set", "controller.delta=0.3", "--out", "out"]) == 2
    assert "controller.delta" in capsys.readouterr().err
    assert main(["sweep", "spec.toml", "--set", "controller.K1_1=3", "--out", "out"]) == 2
    assert "controller.K1_1" in capsys.readouterr().err


def cases(rows):
    """A current study's cases from (speed, steady_error, saturation_fraction, status) rows."""
    return pd.DataFrame(rows, columns=["ocean.V_c_mean", "steady_error", "saturation_fraction", "status"])


def test_break_speed_is_the_last_speed_every_direction_holds():
    held = [(0.0, 0.1, 0.0, "ok"), (0.0, 0.1, 0.0, "ok"), (0.1, 0.14, 0.04, "ok"), (0.1, 0.15, 0.05, "ok")]
    assert break_speed(cases(held + [(0.2, 0.1, 0.06, "ok"), (0.3, 0.1, 0.0, "ok")])) == 0.1  # later ones don't count
    assert break_speed(cases(held + [(0.2, 0.16, 0.0, "ok")])) == 0.1
    assert break_speed(cases(held + [(0.2, None, None, "failed: x")])) == 0.1
    assert break_speed(cases(held)) == 0.1
    assert break_speed(cases([(0.0, 0.2, 0.0, "ok")] + held[2:])) is None


@pytest.mark.slow
def test_types_run_each_study_per_type_and_compare_them(workdir):
    assert main(["robustness", "--study", "thruster_lag", "--quick", "--types", "3", "4", "--workers", "2",
                 "--out", "out"]) == 0
    lag = {t: pd.read_csv(workdir / "out" / f"type{t}" / "thruster_lag" / "cases.csv") for t in (3, 4)}
    assert all(len(c) == 5 and (c["status"] == "ok").all() for c in lag.values())
    assert "Type 4" in (workdir / "out" / "type4" / "robustness.md").read_text()
    comparison = (workdir / "out" / "comparison.md").read_text()
    for t in (3, 4):
        at = lag[t][lag[t]["plant.T_thruster"] == 0.2].iloc[0]
        assert f"steady {at['steady_error']:.3f} m, saturation {at['saturation_fraction']:.3f}" in comparison
    assert lag[3]["max_error"].tolist() != lag[4]["max_error"].tolist()  # the types differ
