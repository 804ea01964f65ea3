"""`qauv run` and `qauv paper`: outputs, refusals with exit code 2, FMU failures with exit code 1."""
import csv
import io
import os
import subprocess
import sys

import numpy as np
import pytest

from qauv.cli import main
from qauv.cosim.engine.results import read_result
from qauv.cosim.progress import ProgressBar
from qauv.studies.paper.cases import CASES


def plant_toml(path, plant_fmu, body=""):
    path.write_text(f'stop_time = 1.0\n{body}\n[components.plant]\nfmu = "{plant_fmu}"\n')
    return path


def test_default_run_writes_result_figures_and_the_summary_line(workdir, capsys):
    assert main(["run", "--stop-time", "20", "--out", "out"]) == 0
    out, err = capsys.readouterr()
    assert "building" not in err, "fresh FMUs in fmus/ must not be rebuilt"
    for name in ("result.csv", "path.png", "errors.png", "attitude.png", "velocities.png", "thrusts.png"):
        assert (workdir / "out" / name).stat().st_size > 0, name
    summary = out.strip().splitlines()[-1]
    for part in ("max |e_x|", "|e_y|", "|e_z|", "steady-state error", "s wall", "real-time factor"):
        assert part in summary, f"{part!r} missing from the summary line {summary!r}"
    assert read_result(workdir / "out" / "result.csv").time[-1] == 20.0


def test_type_and_set_reach_the_controller(workdir, capsys):
    assert main(["run", "--type", "2", "--set", "controller.delta=-0.1", "--set", "controller.use_signum=false",
                 "--stop-time", "30", "--coupling", "jacobi", "--step", "0.02", "--out", "out"]) == 0
    result = read_result(workdir / "out" / "result.csv")
    assert result.time[1] == 0.02 and result.time[-1] == 30.0
    # without the signum, delta < 0 turns the vehicle around: it starts backwards
    assert result["plant.u"][-1] < 0, "use_signum=false with delta=-0.1 did not reach the controller"


BAD = [
    (["--step", "0"], "step = 0.0 s: expected a communication step > 0"),
    (["--step", "-0.01"], "step = -0.01 s: expected a communication step > 0"),
    (["--stop-time", "-1"], "stop time = -1.0 s is not after start time = 0.0 s"),
    (["--stop-time", "1.005"], "is not a whole number of steps of 0.01 s"),
    (["--set", "plant.x=1"], "parameter plant.x: x is not a settable parameter or input (causality output"),
    (["--set", "plant.F1=1"], "input plant.F1 is connected and set (by a constant and controller.F1)"),
    (["--set", "plant.n_substeps=1.5"], "parameter plant.n_substeps = '1.5': expected a value of type Integer"),
    (["--set", "plant.m=heavy"], "parameter plant.m = 'heavy': expected a value of type Real"),
    (["--set", "controller.use_signum=maybe"], "controller.use_signum = 'maybe': expected a value of type Boolean"),
    (["--set", "plant.mass=41"], "parameter plant.mass: plant has no variable 'mass'"),
    (["--set", "vehicle.m=41"], "--set 'vehicle.m=41': no instance 'vehicle' (instances: plant, controller)"),
    (["--set", "ocean.V_c_mean=0.3"], "--set 'ocean.V_c_mean=0.3': no instance 'ocean' (instances: plant, "
                                      "controller); --ocean or --current adds instance ocean"),
    (["--set", "plant.m"], "--set 'plant.m': expected INSTANCE.NAME=VALUE"),
]


@pytest.mark.parametrize("arguments, message", BAD, ids=[" ".join(a) for a, _ in BAD])
def test_bad_arguments_are_refused_before_anything_runs(workdir, capsys, arguments, message):
    assert main(["run", *arguments, "--out", "out"]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and message in err, err
    assert not (workdir / "out").exists(), "a refused system must not start a run"


BAD_SYSTEMS = [
    ('[components.plant]\nfmu = "missing.fmu"\n', "instance plant: FMU file {dir}/missing.fmu does not exist"),
    ('stoptime = 3\n[components.plant]\nfmu = "{plant}"\n', "unknown key 'stoptime'"),
    ('stop_time = "long"\n[components.plant]\nfmu = "{plant}"\n', "stop_time = 'long': expected a number (s)"),
    ('[components.plant\n', "{dir}/system.toml: "),
    ('coupling = "newton"\n[components.plant]\nfmu = "{plant}"\n',
     "coupling 'newton': expected one of jacobi, gauss-seidel"),
    ('order = ["plant", "controller"]\n[components.plant]\nfmu = "{plant}"\n',
     "order ['plant', 'controller']: expected each"),
    ('record = ["plant.xx"]\n[components.plant]\nfmu = "{plant}"\n', "record 'plant.xx': no such variable"),
    ('[components.plant]\nfmu = "{plant}"\n[[connections]]\nfrom = "ghost.x"\nto = "plant.F1"\n',
     "connection ghost.x -> plant.F1: no instance 'ghost' (instances: plant)"),
    ('[components.plant]\nfmu = "{plant}"\n[[connections]]\nfrom = "plant.xx"\nto = "plant.F1"\n',
     "connection plant.xx -> plant.F1: plant has no variable 'xx'"),
    ('[components.plant]\nfmu = "{plant}"\n[[connections]]\nfrom = "plant.x"\nto = "plant.y"\n',
     "connection plant.x -> plant.y: plant.y is an output, expected an input"),
    ('[components.plant]\nfmu = "{plant}"\n[[connections]]\nfrom = "plant.F1"\nto = "plant.F2"\n',
     "connection plant.F1 -> plant.F2: plant.F1 is an input, expected an output"),
    ('[components.plant]\nfmu = "{plant}"\n[[connections]]\nfrom = "plant.x"\nto = "plant.F1"\n'
     '[[connections]]\nfrom = "plant.y"\nto = "plant.F1"\n', "input plant.F1 is connected twice"),
    ('[components.plant]\nfmu = "{plant}"\n[[connections]]\nfrom = "plant.x"\n', "connection `to` = None"),
    ('[components.plant]\nfmu = "{plant}"\nparameters = {{ m = true }}\n',
     "parameter plant.m = True: expected a value of type Real"),
]


@pytest.mark.parametrize("text, message", BAD_SYSTEMS, ids=[m.split(":")[0][:40] for _, m in BAD_SYSTEMS])
def test_bad_system_files_are_refused_before_anything_runs(tmp_path, plant_fmu, capsys, text, message):
    path = tmp_path / "system.toml"
    path.write_text(text.format(plant=plant_fmu))
    assert main(["run", str(path), "--out", str(tmp_path / "out")]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and message.format(dir=tmp_path) in err, err
    assert not (tmp_path / "out").exists()


def test_unknown_system_file_kind(tmp_path, capsys):
    assert main(["run", str(tmp_path / "system.json")]) == 2
    assert "unknown kind '.json'" in capsys.readouterr().err


def test_fmu_failing_mid_run_keeps_every_row_before_it(tmp_path, plant_fmu, capsys):
    """Pitching up fast: the plant refuses the step that crosses 89 deg (Euler-angle singularity)."""
    path = plant_toml(tmp_path / "system.toml", plant_fmu)
    path.write_text(path.read_text() + "parameters = { theta_init = 1.5, q_init = 5.0 }\n")
    assert main(["run", str(path), "--out", str(tmp_path / "out")]) == 1
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1, err
    assert err.startswith("qauv run: plant: fmi2DoStep at t = 0.01 s returned error: "), err
    assert "Euler-angle singularity" in err, err
    result = read_result(tmp_path / "out" / "result.csv")
    assert list(result.time) == [0.0, 0.01], "rows up to the failing step"
    assert result["plant.theta"][0] == 1.5 and abs(result["plant.theta"][1]) < np.radians(89)


def test_fmu_refusing_a_parameter_at_initialization(tmp_path, plant_fmu, capsys):
    path = plant_toml(tmp_path / "system.toml", plant_fmu)
    path.write_text(path.read_text() + "parameters = { m = -40.0 }\n")
    assert main(["run", str(path), "--out", str(tmp_path / "out")]) == 2, "refused before the first step"
    err = capsys.readouterr().err.strip()
    assert "plant: fmi2ExitInitializationMode at t = 0 s returned error" in err and "m = -40.0" in err, err
    with open(tmp_path / "out" / "result.csv", newline="") as f:
        assert len(list(csv.reader(f))) == 1, "a run that never started has the header row only"


@pytest.mark.slow
def test_paper_makes_every_figure_and_the_summary(workdir, capsys):
    assert main(["paper", "--stop-time", "10", "--out", "paper"]) == 0
    figures = ["fig6_path", "fig7_errors", "fig8_attitude", "fig9_velocities", "fig10_thrusts", "fig11_yaw",
               "fig12_antiwindup"]
    for name in figures:
        assert (workdir / "paper" / f"{name}.png").stat().st_size > 0, name
    with open(workdir / "paper" / "summary.csv", newline="") as f:
        rows = list(csv.DictReader(f))
    assert [r["run"] for r in rows] == [c.name for c in CASES]
    by_name = {r["run"]: r for r in rows}
    assert by_name["type2"]["controller_type"] == "2"
    assert by_name["delta_neg_no_signum"]["use_signum"] == "False"
    assert float(by_name["rate_004pi"]["ref_omega"]) == pytest.approx(0.004 * np.pi)
    for r in rows:  # the summary reports what the run's result.csv holds
        result = read_result(workdir / "paper" / "runs" / r["run"] / "result.csv")
        e = np.abs(np.column_stack([result[f"controller.e_{a}"] for a in "xyz"]))
        after = result.time >= float(r["transient_end"])
        for k, a in enumerate("xyz"):
            assert float(r[f"max_abs_e_{a}"]) == e[:, k].max(), (r["run"], a)
            assert float(r[f"max_abs_e_{a}_after_transient"]) == e[after, k].max(), (r["run"], a)
        assert float(r["steady_error"]) == pytest.approx(np.linalg.norm(e[after], axis=1).mean(), rel=1e-15)


class _Terminal(io.StringIO):
    def __init__(self, tty):
        super().__init__()
        self.tty = tty

    def isatty(self):
        return self.tty


@pytest.mark.parametrize("tty", [True, False])
def test_progress_bar_only_on_a_terminal(tty):
    stream = _Terminal(tty)
    bar = ProgressBar(stream=stream, width=10)
    bar(0.5)
    assert ("[#####.....]  50%" in stream.getvalue()) == tty
    bar.close()
    assert stream.getvalue().endswith("\r") == tty


def test_version_is_the_package_version(capsys):
    import qauv

    with pytest.raises(SystemExit) as stop:
        main(["--version"])
    assert stop.value.code == 0 and capsys.readouterr().out.strip() == f"qauv {qauv.__version__}"


def test_build_of_an_unknown_fmu_is_one_line_and_exit_code_1(tmp_path, capsys):
    assert main(["build", "QAUVBoat", "--out", str(tmp_path)]) == 1
    err = capsys.readouterr().err
    assert err.startswith("qauv build: unknown FMU 'QAUVBoat'") and err.count("\n") == 1, err


@pytest.mark.parametrize("argv", [["--help"], ["run", "--help"]])
def test_the_command_line_is_parsed_before_the_heavy_imports(argv):
    """Parsing adds only the named subcommand's arguments: `qauv run` starts its figure worker before numpy and
    fmpy load (qauv.studies.figures.worker), and `qauv --help` answers at once."""
    code = ("import sys\nfrom qauv.cli import main\ntry:\n    main(sys.argv[1:])\nexcept SystemExit:\n    pass\n"
            "print(sorted(m for m in ('numpy', 'fmpy', 'matplotlib', 'qauv.studies.paper.sensitivity',"
            " 'qauv.studies.league.contest') if m in sys.modules), file=sys.stderr)")
    done = subprocess.run([sys.executable, "-c", code, *argv], capture_output=True, text=True, check=True)
    loaded = done.stderr.strip().splitlines()[-1]
    assert loaded == "[]", f"qauv {' '.join(argv)} loaded {loaded}"
    assert "usage: qauv" in done.stdout


def test_a_run_leaves_matplotlib_to_its_figure_worker(tmp_path, plant_fmu, controller_fmu):
    """`qauv run` draws its figures in the worker: the command's own process, which simulates, never imports
    matplotlib or PIL (0.2 s of CPU before the simulation could start); --animate would."""
    code = ("import sys\nfrom qauv.cli import main\nassert main(sys.argv[1:]) == 0\n"
            "print(sorted(m for m in ('matplotlib', 'PIL') if m in sys.modules), file=sys.stderr)")
    done = subprocess.run([sys.executable, "-c", code, "run", "--stop-time", "1", "--out", str(tmp_path)],
                          capture_output=True, text=True, check=True,
                          env={**os.environ, "QAUV_FMU_DIR": str(plant_fmu.parent)})
    assert (tmp_path / "errors.png").is_file()
    assert done.stderr.strip().splitlines()[-1] == "[]"


@pytest.mark.parametrize("given", [None, "3"])
def test_the_blas_pool_is_one_thread_unless_the_user_sized_it(given):
    pools = ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS")
    env = {k: v for k, v in os.environ.items() if k not in pools}
    if given:
        env["OPENBLAS_NUM_THREADS"] = given
    code = ("import os\nfrom qauv.cli import main\ntry:\n    main(['--version'])\nexcept SystemExit:\n    pass\n"
            "print(os.environ['OPENBLAS_NUM_THREADS'], os.environ['OMP_NUM_THREADS'])")
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True, env=env)
    assert done.stdout.split()[-2:] == [given or "1", "1"]
