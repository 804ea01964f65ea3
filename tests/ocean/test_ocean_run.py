"""The paper's closed loop in an ocean current: `qauv run --ocean`, its figure, and the exports with
three FMUs (SSP, OSP in libcosim, container FMU) running as the master runs them."""
import sys

import numpy as np
import pytest
from fmpy import simulate_fmu

from qauv.cli import main
from qauv.cosim.engine.master import run_system
from qauv.cosim.engine.plan import make_plan
from qauv.cosim.engine.results import read_result
from qauv.cosim.formats.container import write_container
from qauv.cosim.formats.libcosim import run_libcosim
from qauv.cosim.formats.osp import write_osp
from qauv.ocean import current_velocity
from qauv.studies.scenario import paper_system

STATES = ("x", "y", "z", "phi", "theta", "psi", "u", "v", "w", "p", "q", "r")
CURRENT = ("current_north", "current_east", "current_down")
#: A current that varies: every part of the ocean model is exercised.
VARYING = {"V_c_mean": 0.2, "V_c_std": 0.05, "V_c_tau": 20.0, "beta_c_mean": 1.0, "beta_c_std": 0.3,
           "beta_c_tau": 30.0, "alpha_c": 0.05, "seed": 4}


@pytest.fixture(scope="module")
def varying(plant_fmu, controller_fmu, ocean_fmu):
    """The closed loop with the varying current, Jacobi coupling (as the exports run it), 30 s."""
    system = paper_system(fmu_dir=plant_fmu.parent, stop_time=30.0, ocean=VARYING)
    system.coupling = "jacobi"
    return system


@pytest.mark.skipif(sys.version_info < (3, 11), reason="libcosimpy has wheels for Python 3.11 and later only")
def test_libcosim_runs_the_osp_export_with_the_ocean_like_the_master(varying, tmp_path):
    """Both Jacobi from the same initialization: equal up to the rounding of libcosim's nanosecond clock."""
    master_csv = tmp_path / "master.csv"
    run_system(varying, master_csv)
    master = read_result(master_csv)
    names = [f"plant.{s}" for s in STATES[:6]] + [f"ocean.{c}" for c in CURRENT]
    run = run_libcosim(write_osp(make_plan(varying), tmp_path / "osp"), names)
    for name in names:
        assert np.abs(run[name] - master[name][1:]).max() < 1e-11, name
    assert np.ptp(master["ocean.current_north"]) > 0.01


def test_the_container_fmu_carries_the_ocean(varying, tmp_path):
    """The container's ocean gives the master's sequence exactly (it has no inputs); its plant differs
    from the master's by the container's first step without thrust only (see tests/cosim/test_container.py)."""
    master_csv = tmp_path / "master.csv"
    run_system(varying, master_csv)
    master = read_result(master_csv)
    container = write_container(make_plan(varying), tmp_path / "QAUVInCurrent.fmu")
    names = [f"plant.{s}" for s in STATES[:6]] + [f"ocean.{c}" for c in CURRENT]
    result = simulate_fmu(str(container), stop_time=30.0, step_size=0.01, output_interval=0.01, output=names)
    for name in names[6:]:
        assert np.array_equal(result[name], master[name]), name
    for name in names[:6]:
        assert np.abs(result[name] - master[name]).max() < 1e-3, name


@pytest.mark.slow
def test_run_with_a_constant_current_drives_the_plant_and_draws_the_current(workdir, capsys):
    assert main(["run", "--ocean", "--set", "ocean.V_c_mean=0.3", "--set", "ocean.beta_c_mean=1.57",
                 "--stop-time", "20", "--out", "current"]) == 0
    assert main(["run", "--stop-time", "20", "--out", "still"]) == 0
    assert "building" not in capsys.readouterr().err
    current, still = (read_result(workdir / d / "result.csv") for d in ("current", "still"))
    for name, value in zip(CURRENT, current_velocity(0.3, 1.57, 0.0)):
        assert np.all(current[f"ocean.{name}"] == value), name
    assert np.abs(current["plant.y"] - still["plant.y"]).max() > 0.1  # pushed east by the water
    assert (workdir / "current" / "current.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert not (workdir / "still" / "current.png").exists()


@pytest.mark.slow
def test_run_with_the_default_ocean_is_the_still_water_run_bit_for_bit(workdir):
    assert main(["run", "--ocean", "--stop-time", "10", "--out", "ocean"]) == 0
    assert main(["run", "--stop-time", "10", "--out", "still"]) == 0
    ocean, still = (read_result(workdir / d / "result.csv") for d in ("ocean", "still"))
    for name in still.names:
        assert np.array_equal(ocean[name], still[name]), name


def test_current_is_the_ocean_with_that_constant_current_in_degrees_from_north(workdir):
    assert main(["run", "--current", "0.12@135", "--stop-time", "2", "--out", "short"]) == 0
    assert main(["run", "--ocean", "--set", "ocean.V_c_mean=0.12", "--set", f"ocean.beta_c_mean={3 * np.pi / 4!r}",
                 "--stop-time", "2", "--out", "long"]) == 0
    short, long = (read_result(workdir / d / "result.csv") for d in ("short", "long"))
    assert short.names == long.names and all(np.array_equal(short[n], long[n]) for n in long.names)
    north, east, down = (short[f"ocean.{name}"] for name in CURRENT)  # toward the south-east, level
    assert np.allclose(north, -0.12 / np.sqrt(2)) and np.allclose(east, 0.12 / np.sqrt(2)) and np.all(down == 0)


@pytest.mark.parametrize("argv, message", [
    (["--current", "0.1@east"], "--current '0.1@east': expected SPEED[@DIRECTION]"),
    (["--current", "-0.1"], "--current '-0.1': expected SPEED[@DIRECTION], a speed >= 0 m/s"),
    (["--current", "0.1", "--set", "ocean.V_c_mean=0.2"],
     "--current 0.1 and --set ocean.V_c_mean=0.2: two values for ocean.V_c_mean (0.1, 0.2); expected one"),
])
def test_a_bad_current_is_refused_with_one_line(argv, message, workdir, capsys):
    assert main(["run", *argv, "--out", "out"]) == 2
    err = capsys.readouterr().err.splitlines()
    assert len(err) == 1 and message in err[0], err


@pytest.mark.parametrize("option", [["--ocean"], ["--current", "0.1"]], ids=lambda o: o[0])
def test_ocean_with_a_system_file_is_refused_with_one_line(workdir, capsys, option):
    (workdir / "plant.toml").write_text('[components.plant]\nfmu = "fmus/QAUVPlant.fmu"\n')
    assert main(["run", "plant.toml", *option, "--out", "out"]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and f"{option[0]} extends the paper's closed loop" in err, err


@pytest.mark.slow
def test_the_ssp_export_with_the_ocean_runs_as_the_system_itself(workdir):
    settings = ["--set", "ocean.V_c_mean=0.25", "--set", "ocean.V_c_std=0.05", "--set", "ocean.seed=3",
                "--stop-time", "10"]
    assert main(["export", "--ocean", "--ssp", "ocean.ssp"]) == 0
    assert main(["run", "--ocean", *settings, "--out", "direct"]) == 0
    assert main(["run", "ocean.ssp", *settings, "--out", "ssp"]) == 0
    direct, ssp = ((workdir / d / "result.csv").read_text() for d in ("direct", "ssp"))
    assert ssp == direct and "ocean.current_north" in direct.splitlines()[0]
