"""What the commands check before anything runs, and what they leave behind.

Output folders are checked first (one line, exit code 2, nothing printed or
run); a misspelt name gets the closest known one; a refusal at initialization
exits 2 like any refused input; a failed run leaves no figure of an earlier run.
"""
import csv
import re
from pathlib import Path

import pytest

from qauv import errors
from qauv.cli import main
from qauv.cosim.engine.names import did_you_mean, with_article
from qauv.fmus.packaging.cache import fmu_dir
from qauv.studies.run.report import FIGURES

SPEC = 'stop_time = 1.0\nt_steady = 0.5\n[grid]\n"controller.delta" = [0.1, 0.2]\n'
#: Each command with the arguments it needs before --out.
COMMANDS = {"run": ["run", "--stop-time", "0.05"], "linearize": ["linearize"], "sweep": ["sweep", "spec.toml"],
            "robustness": ["robustness", "--quick"], "paper": ["paper", "--stop-time", "0.05"]}


@pytest.mark.parametrize("command", COMMANDS)
@pytest.mark.parametrize("out", ["taken", "taken/sub"])
def test_an_output_folder_that_is_a_file_is_refused_first(command, out, tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    (tmp_path / "spec.toml").write_text(SPEC)
    (tmp_path / "taken").write_text("a file\n")
    assert main([*COMMANDS[command], "--out", out]) == 2
    captured = capsys.readouterr()
    assert captured.err.splitlines() == [f"qauv {command}: --out {out}: taken is a file, expected a folder"]
    assert captured.out == "", "nothing may run (or print its analysis) before the output folder is checked"
    assert not (tmp_path / "fmus").exists() and not fmu_dir().exists(), \
        "no FMU is built for a command that cannot write its results"


def test_an_output_folder_the_system_will_not_let_us_write_is_refused(tmp_path, monkeypatch, capsys):
    """As root every folder is writable by its mode bits: the answer of os.access is what the check reads."""
    import qauv.cosim.commands.output as output

    monkeypatch.chdir(tmp_path)
    (tmp_path / "locked").mkdir()
    monkeypatch.setattr(output.os, "access", lambda path, mode: Path(path).resolve() != tmp_path / "locked")
    assert main(["linearize", "--out", "locked/new"]) == 2
    err = capsys.readouterr().err.splitlines()
    assert err == ["qauv linearize: --out locked/new: locked cannot be written, expected a writable folder"], err
    assert not (tmp_path / "locked" / "new").exists(), "a refused command makes no folder"


def test_a_failed_run_leaves_no_figure_of_an_earlier_run(workdir, capsys):
    assert main(["run", "--stop-time", "0.05", "--out", "out"]) == 0
    drawn = {p.name for p in (workdir / "out").glob("*.png")}
    assert drawn and drawn <= set(FIGURES), f"figures {drawn - set(FIGURES)} are not in run_report.FIGURES"
    # pitching up fast: the plant refuses its first step (the Euler-angle singularity)
    assert main(["run", "--stop-time", "0.05", "--set", "plant.theta_init=1.5", "--set", "plant.q_init=5",
                 "--out", "out"]) == 1
    assert not list((workdir / "out").glob("*.png")), "the failed run drew none of the figures left in its folder"
    with open(workdir / "out" / "result.csv", newline="") as f:
        assert [row[0] for row in csv.reader(f)] == ["time", "0.0", "0.01"], "the rows up to the failing step"


def test_paper_study_without_validate_is_refused(tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    assert main(["paper", "--study", "kappa", "--out", "out"]) == 2
    err = capsys.readouterr().err.splitlines()
    assert err == ["qauv paper: --study kappa: needs --validate (the studies are its sensitivity study)"], err
    assert not (tmp_path / "out").exists()


def test_paper_quick_with_a_stop_time_is_refused(tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    assert main(["paper", "--quick", "--stop-time", "4", "--out", "out"]) == 2
    err = capsys.readouterr().err.splitlines()
    assert err == ["qauv paper: --quick with --stop-time 4: --quick sets 20-s runs; give one of them"], err
    assert not (tmp_path / "out").exists() and not fmu_dir().exists(), "nothing is built for a refused command"


@pytest.mark.parametrize("setting, message", [
    ("controller.dleta=0.1", "controller has no variable 'dleta'; did you mean 'delta'?"),
    ("contrller.delta=0.1", "no instance 'contrller'; did you mean 'controller'? (instances: plant, controller)"),
    ("plant.F_mx=30", "plant has no variable 'F_mx'; did you mean 'F_max'?"),
])
def test_a_misspelt_name_gets_the_closest_known_one(setting, message, workdir, capsys):
    assert main(["run", "--set", setting, "--out", "out"]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and message in err, err


@pytest.mark.parametrize("argv, message", [
    (["run", "--type", "3", "--set", "controller.controller_type=4"],
     "qauv run: --type 3 and --set controller.controller_type=4: two values for controller.controller_type (3, 4); "
     "expected one"),
    (["run", "--set", "controller.delta=0.1", "--set", "controller.delta=-0.1"],
     "qauv run: --set controller.delta=0.1 and --set controller.delta=-0.1: two values for controller.delta "
     "(0.1, -0.1); expected one"),
    (["robustness", "--types", "3", "4", "--set", "controller.controller_type=4"],
     "qauv robustness: --set controller.controller_type=4 and --types 3: two values for controller.controller_type "
     "(4, 3); expected one"),
])
def test_two_values_for_one_name_are_refused_before_anything_runs(argv, message, workdir, capsys):
    assert main([*argv, "--out", "out"]) == 2
    assert capsys.readouterr().err.splitlines() == [message]
    assert not (workdir / "out" / "result.csv").exists()


def test_one_name_given_twice_with_one_value_runs(workdir):
    argv = ["run", "--type", "4", "--set", "controller.controller_type=4", "--set", "plant.F_max=40",
            "--set", "plant.F_max=40.0", "--stop-time", "0.05", "--out", "out"]
    assert main(argv) == 0
    assert (workdir / "out" / "result.csv").read_text().count("\n") == 7  # the header and t = 0, 0.01, .., 0.05 s


def test_a_misspelt_connection_end_gets_the_closest_known_one(tmp_path, plant_fmu, capsys):
    path = tmp_path / "system.toml"
    path.write_text(f'[components.plant]\nfmu = "{plant_fmu}"\n[[connections]]\nfrom = "plant.theeta"\n'
                    'to = "plant.F1"\n')
    assert main(["run", str(path), "--out", str(tmp_path / "out")]) == 2
    assert "plant has no variable 'theeta'; did you mean 'theta'?" in capsys.readouterr().err


def test_did_you_mean_only_for_a_close_name():
    assert did_you_mean("kappa_x", ["kappa_u", "kappa_r", "delta"]) in ("; did you mean 'kappa_u'?",
                                                                         "; did you mean 'kappa_r'?")
    assert did_you_mean("mass", ["m", "Ix", "W"]) == ""
    # a name that begins others is suggested before a close one: V_c is no misspelt V_c_tau
    assert did_you_mean("V_c_me", ["V_c_tau", "V_c_mean", "alpha_c"]) == "; did you mean 'V_c_mean'?"
    assert did_you_mean("V_c", ["V_c_tau", "V_c_mean", "V_c_sigma", "alpha_c"]) == \
        "; did you mean one of 'V_c_mean', 'V_c_sigma', 'V_c_tau'?"
    assert did_you_mean("x", []) == ""
    assert [with_article(w) for w in ("input", "output", "parameter", "local")] == \
        ["an input", "an output", "a parameter", "a local"]


def test_a_parameter_refused_at_initialization_exits_2_like_one_refused_by_the_command(workdir, capsys):
    assert main(["run", "--set", "controller.controller_type=7", "--out", "out"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "controller: fmi2ExitInitializationMode at t = 0 s returned error" in err[0], err
    with pytest.raises(SystemExit) as refused:  # the same refusal through --type, by argparse
        main(["run", "--type", "7", "--out", "out"])
    assert refused.value.code == 2


def test_a_new_nested_output_folder_is_made_once_the_command_runs(tmp_path, capsys):
    assert main(["linearize", "--out", str(tmp_path / "a" / "b")]) == 0
    assert {p.name for p in (tmp_path / "a" / "b").iterdir()} == {"linear.json", "bode.png", "poles.png"}


def test_the_documented_exit_codes_are_those_qauv_errors_defines():
    import re
    import signal

    from qauv import errors

    classes = [c for c in vars(errors).values() if isinstance(c, type) and issubclass(c, errors.QAUVError)]
    defined = {0} | {c.exit_code for c in classes} | set(errors.STOP_EXIT_CODES.values())
    text = (Path(__file__).parents[2] / "docs" / "commands.md").read_text()
    documented = {int(n) for item in re.findall(r"^- \*\*([0-9, ]+)\*\*", text, re.M) for n in item.split(",")}
    assert documented == defined
    assert errors.STOP_EXIT_CODES == {name: 128 + signal.Signals[name] for name in ("SIGINT", "SIGTERM", "SIGHUP")}


def test_the_campaigns_exit_code_table_has_the_codes_of_qauv_errors():
    """docs/campaigns.md's table: 0 and the codes of the errors a campaign ends with."""
    text = (Path(__file__).parents[2] / "docs" / "campaigns.md").read_text()
    section = text.split("\n## Exit codes\n", 1)[1].split("\n## ", 1)[0]
    documented = [int(code) for code in re.findall(r"^\| (\d+) \|", section, re.M)]
    assert documented == [0, *(c.exit_code for c in (errors.BuildError, errors.ConfigurationError, errors.CasesNotRun,
                                                      errors.OutputError, errors.Interrupted))], documented
