"""SSP export and import: the archive fmpy reads, the System read back, `qauv run` on it, bad input."""
import math
import xml.etree.ElementTree as ET
import zipfile

import pytest
from fmpy.ssp.ssd import read_ssd

from qauv.cli import main
from qauv.cosim.engine.plan import make_plan
from qauv.cosim.formats.ssp import NS, SSD_NAME, read_ssp, write_ssp
from qauv.studies.scenario import paper_system

CONTROLLER = {"controller_type": 2, "use_signum": False, "delta": -0.1}


@pytest.fixture(scope="module")
def system(plant_fmu, controller_fmu):
    """The paper's closed loop with controller settings of three types, 20 s."""
    return paper_system(controller=CONTROLLER, fmu_dir=plant_fmu.parent, stop_time=20.0)


@pytest.fixture(scope="module")
def archive(system, tmp_path_factory):
    return write_ssp(make_plan(system), tmp_path_factory.mktemp("ssp") / "qauv.ssp")


def _ssd(archive):
    with zipfile.ZipFile(archive) as z:
        return ET.fromstring(z.read(SSD_NAME))


def _q(tag):
    prefix, local = tag.split(":")
    return f"{{{NS[prefix]}}}{local}"


def test_fmpy_reads_components_connectors_connections_and_parameters(archive):
    ssd = read_ssd(str(archive))  # validates SystemStructure.ssd against the SSP 1.0 schema
    elements = {e.name: e for e in ssd.system.elements}
    assert {n: e.source for n, e in elements.items()} == {"plant": "resources/QAUVPlant.fmu",
                                                          "controller": "resources/QAUVController.fmu"}
    kinds = {n: {c.name: c.kind for c in e.connectors} for n, e in elements.items()}
    assert [kinds["plant"][n] for n in ("F1", "x", "r", "F4_applied", "m", "x_init", "n_substeps")] == \
        ["input", "output", "output", "output", "parameter", "parameter", "parameter"]
    assert [kinds["controller"][n] for n in ("psi", "x_d", "F1", "e_x", "delta", "controller_type")] == \
        ["input", "input", "output", "output", "parameter", "parameter"]
    links = {(c.startElement, c.startConnector, c.endElement, c.endConnector) for c in ssd.system.connections}
    states = ("x", "y", "z", "phi", "theta", "psi", "u", "v", "w", "p", "q", "r")
    assert links == ({("controller", f"F{i}", "plant", f"F{i}") for i in range(1, 5)}
                     | {("plant", s, "controller", s) for s in states})
    values = {n: {p.name: (p.type, p.value, p.unit) for b in e.parameterBindings for s in b.parameterValues
                  for p in s.parameters} for n, e in elements.items()}
    assert values["plant"] == {"x_init": ("Real", "40.0", "m"), "y_init": ("Real", "0.0", "m"),
                               "z_init": ("Real", "0.0", "m"), "psi_init": ("Real", repr(math.pi / 2), "rad")}
    assert values["controller"] == {"controller_type": ("Integer", "2", None),
                                    "use_signum": ("Boolean", "false", None), "delta": ("Real", "-0.1", "m")}


def test_connector_types_units_and_default_experiment(archive, system):
    root = _ssd(archive)
    connectors = {(c.get("name"), k.get("name")): k[0] for c in root.iter(_q("ssd:Component"))
                  for k in c.iter(_q("ssd:Connector"))}
    assert (connectors["plant", "x"].tag, connectors["plant", "x"].get("unit")) == (_q("ssc:Real"), "m")
    assert connectors["plant", "r"].get("unit") == "rad/s"
    assert connectors["controller", "F1"].get("unit") == "N"
    assert connectors["plant", "n_substeps"].tag == _q("ssc:Integer")
    assert connectors["controller", "use_signum"].tag == _q("ssc:Boolean")
    units = {u.get("name"): u.find(_q("ssc:BaseUnit")).attrib for u in root.iter(_q("ssc:Unit"))}
    assert units["N"] == {"kg": "1", "m": "1", "s": "-2"} and units["rad/s"] == {"rad": "1", "s": "-1"}
    experiment = root.find(_q("ssd:DefaultExperiment"))
    assert (experiment.get("startTime"), experiment.get("stopTime")) == ("0.0", "20.0")
    assert experiment.find(f".//{_q('osp:FixedStepAlgorithm')}").get("baseStepSize") == "0.01"
    record = " ".join(f"{i}.{v}" for i, v in make_plan(system).record)
    assert experiment.find(f".//{_q('qauv:Master')}").attrib == {"coupling": "gauss-seidel",
                                                                 "order": "controller plant", "record": record}


def test_omsimulator_annotation_gives_a_fixed_step_co_simulation_system(archive, system):
    """OMSimulator's command line takes the system type and step only from org.openmodelica (docs/fmi3.md §4)."""
    root = _ssd(archive)
    system_annotations = [a for a in root.find(_q("ssd:System")).find(_q("ssd:Annotations"))
                          if a.get("type") == "org.openmodelica"]
    assert len(system_annotations) == 1
    masters = list(system_annotations[0].iter(_q("oms:FixedStepMaster")))
    assert [float(m.get("stepSize")) for m in masters] == [make_plan(system).step]
    assert not list(root.iter(_q("oms:VariableStepSolver")))
    experiment = root.find(_q("ssd:DefaultExperiment"))
    information = [a for a in experiment.iter(_q("ssc:Annotation")) if a.get("type") == "org.openmodelica"]
    assert len(information) == 1 and information[0].find(f".//{_q('oms:SimulationInformation')}") is not None
    plan = make_plan(system)
    assert (float(experiment.get("startTime")), float(experiment.get("stopTime"))) == (plan.start_time,
                                                                                        plan.stop_time)


def test_archive_holds_the_fmus_unchanged(archive, plant_fmu, controller_fmu):
    with zipfile.ZipFile(archive) as z:
        assert sorted(z.namelist()) == [SSD_NAME, "resources/QAUVController.fmu", "resources/QAUVPlant.fmu"]
        assert z.read("resources/QAUVPlant.fmu") == plant_fmu.read_bytes()
        assert z.read("resources/QAUVController.fmu") == controller_fmu.read_bytes()


def _instances(plan):
    return [(i.name, i.fmu.read_bytes(), [(v.name, value) for v, value in i.parameters]) for i in plan.instances]


def test_read_back_is_the_system_written(system, archive, tmp_path):
    read, written = read_ssp(archive, tmp_path), make_plan(system)
    assert _instances(read) == _instances(written)
    assert read.connections == written.connections
    keys = ("start_time", "stop_time", "step", "n_steps", "coupling", "order", "record")
    assert [getattr(read, k) for k in keys] == [getattr(written, k) for k in keys]


@pytest.mark.slow
def test_qauv_run_of_the_exported_default_system_gives_the_same_result(workdir):
    assert main(["export", "--ssp", "qauv.ssp"]) == 0
    assert main(["run", "--stop-time", "20", "--out", "default"]) == 0
    assert main(["run", "qauv.ssp", "--stop-time", "20", "--out", "ssp"]) == 0
    default, ssp = ((workdir / d / "result.csv").read_text() for d in ("default", "ssp"))
    assert len(default.splitlines()) == 1 + 2001
    assert ssp == default


def _rewrite(archive, target, edit=None, drop=()):
    """Copy SSP `archive` to `target` with SystemStructure.ssd passed through edit(text) and members dropped."""
    with zipfile.ZipFile(archive) as src, zipfile.ZipFile(target, "w") as dst:
        for name in src.namelist():
            if name == SSD_NAME and edit:
                dst.writestr(name, edit(src.read(name).decode()))
            elif name not in drop:
                dst.writestr(name, src.read(name))
    return target


def _one_line_error(capsys, *expected):
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and all(text in err for text in expected), err


def _rename_f3_input(text):
    return text.replace('name="F3" kind="input"', 'name="F7" kind="input"').replace('endConnector="F3"',
                                                                                   'endConnector="F7"')


@pytest.mark.parametrize("edit, drop, expected", [
    (None, ("resources/QAUVPlant.fmu",), ("component 'plant'", "FMU 'resources/QAUVPlant.fmu' is not in the archive")),
    (lambda s: s.replace('name="x_init"', 'name="x_start"'), (), ("plant.x_start", "no variable 'x_start'")),
    (lambda s: s.replace('endConnector="F3"', 'endConnector="F7"'), (),
     ("controller.F3 -> plant.F7", "no connector 'F7'")),
    (_rename_f3_input, (), ("controller.F3 -> plant.F7", "plant has no variable 'F7'")),
], ids=["missing FMU", "unknown parameter", "undeclared connector", "unknown variable"])
def test_bad_archive_is_refused_with_one_line(archive, tmp_path, capsys, edit, drop, expected):
    bad = _rewrite(archive, tmp_path / "bad.ssp", edit, drop)
    assert main(["run", str(bad)]) == 2
    _one_line_error(capsys, "qauv run:", str(bad), *expected)


def test_export_to_a_path_that_cannot_be_written_is_refused_with_one_line(workdir, capsys):
    (workdir / "plain_file").write_text("not a folder")
    target = workdir / "plain_file" / "qauv.ssp"
    assert main(["export", "--ssp", str(target)]) == 2
    _one_line_error(capsys, "qauv export:", f"cannot write {target}")
    assert not target.parent.is_dir()


# -- a Model Exchange instance (docs/model-exchange.md §3) ------------------------------------------------------

SOLVERS = [{"name": "rk4"}, {"name": "euler", "step": 0.0025}, {"name": "cvode", "tolerance": 1e-8}]


def _model_exchange_system(plant_fmu, solver):
    system = paper_system(fmu_dir=plant_fmu.parent, stop_time=2.0)
    plant = next(c for c in system.components if c.name == "plant")
    plant.interface, plant.solver = "model-exchange", dict(solver)
    return system


@pytest.mark.parametrize("solver", SOLVERS, ids=[s["name"] for s in SOLVERS])
def test_a_model_exchange_instance_is_its_own_strongly_coupled_system(plant_fmu, controller_fmu, solver, tmp_path):
    """The plant in a system of its name holding the one FMU component (implementation ModelExchange), the system's
    connectors its outputs and connected inputs, OMSimulator's solver annotation and the master's."""
    archive = write_ssp(make_plan(_model_exchange_system(plant_fmu, solver)), tmp_path / "me.ssp")
    ssd = read_ssd(str(archive))  # valid against the SSP 1.0 schema
    nested = next(e for e in ssd.system.elements if e.name == "plant")
    assert [(type(e).__name__, e.name) for e in nested.elements] == [("Component", "plant")]
    connected = {c.endConnector for c in ssd.system.connections if c.endElement == "plant"}
    outputs = {k.name for k in nested.elements[0].connectors if k.kind == "output"}
    assert {k.name for k in nested.connectors} == outputs | connected and "current_north" not in connected
    root = _ssd(archive)
    node = root.find(f"{_q('ssd:System')}/{_q('ssd:Elements')}/{_q('ssd:System')}")
    assert node.find(f"{_q('ssd:Elements')}/{_q('ssd:Component')}").get("implementation") == "ModelExchange"
    oms = node.find(f".//{_q('oms:VariableStepSolver')}")
    assert oms.get("description") == ("euler" if solver["name"] == "euler" else "cvode")
    assert float(oms.get("maximumStepSize")) == solver.get("step", 0.01)
    assert node.find(f".//{_q('qauv:Solver')}").get("name") == solver["name"]


@pytest.mark.parametrize("solver", SOLVERS, ids=[s["name"] for s in SOLVERS])
def test_a_model_exchange_instance_reads_back_and_runs_as_written(plant_fmu, controller_fmu, solver, tmp_path):
    from qauv.cosim.engine.master import Master

    written = make_plan(_model_exchange_system(plant_fmu, solver))
    read = read_ssp(write_ssp(written, tmp_path / "me.ssp"), tmp_path / "unpacked")
    assert {i.name: i.solver for i in read.instances} == {i.name: i.solver for i in written.instances}
    assert read.connections == written.connections
    ours, back = Master(written).run(None).result, Master(read).run(None).result
    assert ours.names == back.names
    assert all(list(ours[n]) == list(back[n]) for n in ours.names)


def _omsimulator_only(text):
    """The archive as OMSimulator would write it: its solver annotation, not the master's."""
    start = text.index('<ssc:Annotation type="org.qauv-fmi.master">\n            <qauv:Solver')
    return text[:start] + text[text.index("</ssc:Annotation>", start) + len("</ssc:Annotation>"):]


@pytest.mark.parametrize("solver, expected", [
    ({"name": "euler", "step": 0.0025}, {"name": "euler", "step": 0.0025}),
    ({"name": "cvode", "tolerance": 1e-8}, {"name": "cvode", "step": 0.01, "tolerance": 1e-8}),
])
def test_omsimulators_solver_annotation_is_read_where_the_masters_is_missing(plant_fmu, controller_fmu, solver,
                                                                              expected, tmp_path):
    archive = write_ssp(make_plan(_model_exchange_system(plant_fmu, solver)), tmp_path / "me.ssp")
    theirs = _rewrite(archive, tmp_path / "theirs.ssp", _omsimulator_only)
    read = {i.name: i.solver for i in read_ssp(theirs, tmp_path / "unpacked").instances}["plant"]
    assert (read.name, read.step, read.tolerance) == (expected["name"], expected["step"],
                                                      expected.get("tolerance", read.tolerance))


def _second_component(text):
    """A copy of the controller inside the plant's nested system."""
    start = text.index('<ssd:Component name="controller"')
    component = text[start:text.index("</ssd:Component>", start) + len("</ssd:Component>")]
    inner = text.index("<ssd:Elements>", text.index('<ssd:System name="plant">')) + len("<ssd:Elements>")
    return text[:inner] + component.replace('name="controller"', 'name="copy"') + text[inner:]


@pytest.mark.parametrize("edit, expected", [
    (_second_component, "nested system 'plant': expected one FMU component of the same name"),
    (lambda s: s.replace('<ssd:Connection startElement="plant" startConnector="x" endConnector="x"',
                         '<ssd:Connection startElement="plant" startConnector="x" endConnector="y"'),
     "expected the system's connectors to the component's of the same name only"),
], ids=["two components", "crossed connection"])
def test_a_nested_system_other_than_a_model_exchange_instance_is_refused_with_one_line(plant_fmu, controller_fmu,
                                                                                        tmp_path, capsys, edit,
                                                                                        expected):
    archive = write_ssp(make_plan(_model_exchange_system(plant_fmu, {"name": "rk4"})), tmp_path / "me.ssp")
    bad = _rewrite(archive, tmp_path / "bad.ssp", edit)
    assert main(["run", str(bad)]) == 2
    _one_line_error(capsys, "qauv run:", str(bad), expected)
