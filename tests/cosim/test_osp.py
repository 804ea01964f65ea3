"""OSP export: the configuration runs in libcosim like the master in Jacobi coupling; read back; bad input."""
import shutil
import sys
import xml.etree.ElementTree as ET
import zipfile

import numpy as np
import pytest

from qauv.cli import main
from qauv.cosim.engine.master import run_system
from qauv.cosim.engine.plan import make_plan
from qauv.cosim.engine.results import read_result
from qauv.cosim.formats.libcosim import run_libcosim
from qauv.cosim.formats.osp import FILE_NAME, NAMESPACE, read_osp, write_osp
from qauv.cosim.formats.ssp import write_ssp
from qauv.studies.scenario import paper_system

STOP = 60.0  # s of the paper's scenario: the start-up transient and the settled spiral
STATES = ("x", "y", "z", "phi", "theta", "psi")  # m, m, m, rad, rad, rad
#: Both run Jacobi coupling from the same initialization, so they agree to rounding: libcosim
#: keeps time in integer nanoseconds, and the FMUs see times that differ in the last bits.
BOUND = 1e-11  # m and rad


@pytest.fixture(scope="module")
def system(plant_fmu, controller_fmu):
    system = paper_system(fmu_dir=plant_fmu.parent, stop_time=STOP)
    system.coupling = "jacobi"
    system.record = [f"plant.{s}" for s in STATES]
    return system


@pytest.fixture(scope="module")
def config(system, tmp_path_factory):
    return write_osp(make_plan(system), tmp_path_factory.mktemp("osp"))


@pytest.fixture(scope="module")
def master(system, tmp_path_factory):
    path = tmp_path_factory.mktemp("master") / "result.csv"
    run_system(system, path)
    return read_result(path)


@pytest.mark.skipif(sys.version_info < (3, 11), reason="libcosimpy has wheels for Python 3.11 and later only")
@pytest.mark.parametrize("kind", ["osp", "ssp"])
def test_libcosim_runs_the_export_like_the_master_in_jacobi_coupling(kind, system, config, master, tmp_path):
    path = config if kind == "osp" else write_ssp(make_plan(system), tmp_path / "qauv.ssp")
    run = run_libcosim(path, [f"plant.{s}" for s in STATES])
    assert np.allclose(run["time"], master.time[1:], rtol=0, atol=1e-12)
    difference = {s: np.max(np.abs(run[f"plant.{s}"] - master[f"plant.{s}"][1:])) for s in STATES}
    largest = max(difference, key=difference.get)
    print(f"libcosim ({kind}) vs master (Jacobi), {STOP:g} s: "
          f"largest difference {difference[largest]:.2e} in {largest}")
    assert difference[largest] < BOUND, difference
    assert np.ptp(run["plant.y"]) > 30.0, "the vehicle should travel along the spiral"


def test_configuration_has_simulators_initial_values_and_connections(config, plant_fmu, controller_fmu):
    root = ET.parse(config).getroot()
    q = lambda tag: f"{{{NAMESPACE}}}{tag}"  # noqa: E731
    assert (root.tag, root.get("version")) == (q("OspSystemStructure"), "0.1")
    assert [root.findtext(q(t)) for t in ("StartTime", "EndTime", "BaseStepSize", "Algorithm")] == \
        ["0.0", "60.0", "0.01", "fixedStep"]
    simulators = {s.get("name"): s for s in root.iter(q("Simulator"))}
    assert {n: (s.get("source"), s.get("stepSize")) for n, s in simulators.items()} == \
        {"plant": ("QAUVPlant.fmu", "0.01"), "controller": ("QAUVController.fmu", "0.01")}
    initial = {v.get("variable"): (v[0].tag, v[0].get("value")) for v in simulators["plant"].iter(q("InitialValue"))}
    assert initial["x_init"] == (q("Real"), "40.0") and initial["psi_init"] == (q("Real"), "1.5707963267948966")
    pairs = [tuple((v.get("simulator"), v.get("name")) for v in c) for c in root.iter(q("VariableConnection"))]
    assert (("controller", "F2"), ("plant", "F2")) in pairs and (("plant", "r"), ("controller", "r")) in pairs
    assert len(pairs) == 16
    assert (config.parent / "QAUVPlant.fmu").read_bytes() == plant_fmu.read_bytes()
    assert (config.parent / "QAUVController.fmu").read_bytes() == controller_fmu.read_bytes()


def _instances(plan):
    return [(i.name, i.fmu.read_bytes(), [(v.name, value) for v, value in i.parameters]) for i in plan.instances]


def test_read_back_is_the_system_written(system, config):
    read, written = read_osp(config.parent), make_plan(system)
    assert _instances(read) == _instances(written)
    assert read.connections == written.connections
    assert (read.start_time, read.stop_time, read.step, read.coupling) == (0.0, STOP, 0.01, "jacobi")


def _without_input_starts(fmu, target, names=("F1", "F2", "F3", "F4")):
    """A copy of FMU `fmu` at `target` whose inputs `names` declare no start value (allowed where connected)."""
    with zipfile.ZipFile(fmu) as src, zipfile.ZipFile(target, "w") as dst:
        for name in src.namelist():
            data = src.read(name)
            if name == "modelDescription.xml":
                root = ET.fromstring(data)
                inputs = [v for v in root.iter("ScalarVariable")
                          if v.get("causality") == "input" and v.get("name") in names]
                for v in inputs:
                    v[0].attrib.pop("start")
                data = ET.tostring(root, encoding="UTF-8", xml_declaration=True)
            dst.writestr(name, data)
    return target, [v.get("name") for v in inputs]


def test_connected_inputs_without_start_values_read_back(plant_fmu, controller_fmu, tmp_path):
    (tmp_path / "fmus").mkdir()
    shutil.copy(controller_fmu, tmp_path / "fmus")
    _, inputs = _without_input_starts(plant_fmu, tmp_path / "fmus" / plant_fmu.name)
    written = make_plan(paper_system(fmu_dir=tmp_path / "fmus", stop_time=1.0))
    plant = written.instance("plant")
    assert inputs == ["F1", "F2", "F3", "F4"] and all(plant.variables[n].start is None for n in inputs)
    read = read_osp(write_osp(written, tmp_path / "osp"))
    assert read.connections == written.connections
    assert [i.name for i in read.instances] == ["plant", "controller"]


def _copy(config, target, edit=None, drop=()):
    """Copy the configuration folder to `target`, the XML through edit(text), without the files in `drop`."""
    shutil.copytree(config.parent, target, ignore=lambda folder, names: [n for n in names if n in drop])
    if edit:
        (target / FILE_NAME).write_text(edit((target / FILE_NAME).read_text()))
    return target / FILE_NAME


@pytest.mark.parametrize("edit, drop, expected", [
    (None, ("QAUVController.fmu",), ("simulator 'controller'", "FMU 'QAUVController.fmu' does not exist")),
    (lambda s: s.replace('variable="psi_init"', 'variable="heading"'), (), ("plant.heading", "no variable 'heading'")),
    (lambda s: s.replace('simulator="plant" name="q"', 'simulator="plant" name="q_rate"'), (),
     ("plant.q_rate -> controller.q", "plant has no variable 'q_rate'")),
], ids=["missing FMU", "unknown parameter", "unknown variable"])
def test_bad_configuration_is_refused_with_one_line(config, tmp_path, capsys, edit, drop, expected):
    bad = _copy(config, tmp_path / "bad", edit, drop)
    assert main(["run", str(bad)]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and all(t in err for t in ("qauv run:", str(bad), *expected)), err


def test_export_into_a_folder_that_cannot_be_made_is_refused_with_one_line(tmp_path, capsys, monkeypatch,
                                                                            plant_fmu, controller_fmu):
    (tmp_path / "fmus").mkdir()
    for fmu in (plant_fmu, controller_fmu):
        shutil.copy2(fmu, tmp_path / "fmus" / fmu.name)
    monkeypatch.chdir(tmp_path)
    (tmp_path / "taken").write_text("a file, not a folder")
    assert main(["export", "--osp", "taken", "--fmu-dir", "fmus"]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1, err
    assert "qauv export: cannot write taken/QAUVPlant.fmu: taken is not a folder" in err, err
