"""The FMUs as FMI 3.0 co-simulation FMUs (docs/fmi3.md): valid, the same interface and results as the
FMI 2.0 ones, the FMI 3.0 state machine, and the master running them alone and mixed with FMI 2.0 ones."""
import zipfile

import fmpy
import numpy as np
import pytest
from fmpy import read_model_description
from fmpy.fmi1 import FMICallException
from fmpy.fmi3 import FMU3Slave
from fmpy.validation import validate_fmu

from qauv.cosim.engine.fmu_files import read_model
from qauv.cosim.engine.master import run_system
from qauv.cosim.engine.plan import make_plan
from qauv.errors import ConfigurationError
from qauv.fmus.packaging.build import build_fmu
from qauv.studies.scenario import paper_system

NAMES = ("QAUVPlant", "QAUVController", "OceanCurrent")


@pytest.mark.parametrize("name", NAMES)
def test_fmpy_validates_the_fmi3_fmu_with_no_message(fmi3_dir, name):
    assert validate_fmu(str(fmi3_dir / f"{name}.fmu")) == []
    assert read_model_description(str(fmi3_dir / f"{name}.fmu")).fmiVersion == "3.0"


@pytest.mark.parametrize("name", NAMES)
def test_the_fmi3_interface_is_the_fmi2_one_plus_time(fmi3_dir, fmu_dir, name):
    two = read_model_description(str(fmu_dir / f"{name}.fmu"))
    three = read_model_description(str(fmi3_dir / f"{name}.fmu"))
    types = {"Real": "Float64", "Integer": "Int32", "Boolean": "Boolean", "String": "String"}

    def interface(md, fmi3):
        return {v.name: (v.valueReference, types[v.type] if not fmi3 else v.type, v.causality, v.variability,
                         v.initial, v.start, v.unit, v.description) for v in md.modelVariables}

    got = interface(three, True)
    time = got.pop("time")
    assert time[1:4] == ("Float64", "independent", "continuous") and time[6] == "s"
    assert time[0] == 1 + max(v.valueReference for v in two.modelVariables)
    assert got == interface(two, False)

    def dependencies(unknowns):
        return {u.variable.name: sorted(d.name for d in u.dependencies or ()) for u in unknowns}
    assert dependencies(three.outputs) == dependencies(two.outputs)
    assert dependencies(three.initialUnknowns) == dependencies(two.initialUnknowns)
    assert three.guid and three.coSimulation.modelIdentifier == name


def test_fmpy_simulates_fmi3_as_fmi2_bit_for_bit(fmi3_dir, fmu_dir):
    """A moving plant and a controller with Int32 and Boolean parameters set: every row equal."""
    cases = {"QAUVPlant": {"u_init": 0.7, "r_init": 0.05, "z_init": 1.5},
             "QAUVController": {"controller_type": 1, "use_signum": False, "reference": 3}}
    for name, start in cases.items():
        results = [fmpy.simulate_fmu(str(folder / f"{name}.fmu"), stop_time=2.0, output_interval=0.1,
                                     start_values=start) for folder in (fmu_dir, fmi3_dir)]
        assert results[0].dtype.names == results[1].dtype.names
        for column in results[0].dtype.names:
            assert np.array_equal(results[0][column], results[1][column]), (name, column)
        assert np.ptp(results[1][results[1].dtype.names[1]]) > 0  # not a trivial run


class _Instance:
    """An FMI 3.0 instance through fmpy, its log kept."""

    def __init__(self, fmu, tmp_path):
        self.log = []
        md = read_model_description(str(fmu))
        self.vr = {v.name: v.valueReference for v in md.modelVariables}
        self.slave = FMU3Slave(guid=md.guid, unzipDirectory=fmpy.extract(str(fmu), unzipdir=tmp_path),
                               modelIdentifier=md.coSimulation.modelIdentifier, instanceName="i")
        self.slave.instantiate(loggingOn=True, logMessage=lambda env, status, cat, msg: self.log.append(
            (status, msg.decode())))


def test_the_fmi3_state_machine_refuses_with_one_line_naming_the_call_and_state(fmi3_dir, tmp_path):
    fmu = _Instance(fmi3_dir / "QAUVPlant.fmu", tmp_path)
    with pytest.raises(Exception, match="fmi3DoStep"):
        fmu.slave.doStep(0.0, 0.01)
    assert "fmi3DoStep is not allowed in state Instantiated (FMI 3.0 co-simulation: allowed in StepMode)" in \
        fmu.log[-1][1]
    fmu.slave.enterInitializationMode(startTime=0.0)
    fmu.slave.exitInitializationMode()
    with pytest.raises(Exception, match="fmi3SetFloat64"):
        fmu.slave.setFloat64([fmu.vr["m"]], [1.0])
    assert "fmi3SetFloat64: m (parameter, fixed)" in fmu.log[-1][1] and "state StepMode" in fmu.log[-1][1]
    assert fmu.slave.getFloat64([fmu.vr["time"]]) == [0.0]
    fmu.slave.doStep(0.0, 0.25)
    assert fmu.slave.getFloat64([fmu.vr["time"], fmu.vr["x"]])[0] == 0.25
    fmu.slave.terminate()
    fmu.slave.freeInstance()


def test_fmi3_features_outside_fixed_step_co_simulation_are_refused(fmi3_dir, tmp_path):
    fmu = _Instance(fmi3_dir / "OceanCurrent.fmu", tmp_path)
    with pytest.raises(FMICallException, match="fmi3EnterEventMode failed with status 3 \\(error\\)"):
        fmu.slave.enterEventMode()
    assert fmu.log[-1][1] == "i: fmi3EnterEventMode refused: this FMU has no event mode (hasEventMode=\"false\")"
    with pytest.raises(FMICallException, match="fmi3GetInt64"):
        fmu.slave.getInt64([0])
    assert "no Int64 variables" in fmu.log[-1][1]
    fmu.slave.freeInstance()
    events = FMU3Slave(guid=fmu.slave.guid, unzipDirectory=fmu.slave.unzipDirectory, modelIdentifier="OceanCurrent",
                       instanceName="e")
    log = []
    with pytest.raises(Exception, match="Failed to instantiate"):
        events.instantiate(eventModeUsed=True, logMessage=lambda env, status, cat, msg: log.append(msg.decode()))
    assert len(log) == 1 and "eventModeUsed = true" in log[0]


def _run(system, path):
    run = run_system(system, path)
    return run, np.genfromtxt(path, delimiter=",", names=True)


@pytest.mark.parametrize("mixed", [False, True], ids=["fmi3", "fmi3 plant, fmi2 controller"])
def test_the_closed_loop_of_fmi3_fmus_equals_the_fmi2_run_bit_for_bit(fmi3_dir, fmu_dir, tmp_path, mixed):
    controller = {"controller_type": 2, "use_signum": False, "delta": -0.1}
    reference = paper_system(controller=controller, fmu_dir=fmu_dir, stop_time=10.0)
    system = paper_system(controller=controller, fmu_dir=fmi3_dir, stop_time=10.0)
    if mixed:
        system.components[[c.name for c in system.components].index("controller")].fmu = \
            fmu_dir / "QAUVController.fmu"
    versions = {i.name: i.model.fmiVersion for i in make_plan(system).instances}
    assert versions == ({"controller": "2.0", "plant": "3.0"} if mixed else {"controller": "3.0", "plant": "3.0"})
    (_, two), (run, three) = _run(reference, tmp_path / "two.csv"), _run(system, tmp_path / "three.csv")
    assert run.rows == 1001 and two.dtype.names == three.dtype.names
    for column in two.dtype.names:
        assert np.array_equal(two[column], three[column]), column
    assert np.ptp(three["plantx"]) > 1.0


def test_an_fmi3_fmu_with_clocks_is_refused_with_one_line(fmi3_dir, tmp_path):
    with zipfile.ZipFile(fmi3_dir / "OceanCurrent.fmu") as z:
        xml = z.read("modelDescription.xml").decode()
    clocked = tmp_path / "clocked.fmu"
    with zipfile.ZipFile(clocked, "w") as z:
        z.writestr("modelDescription.xml", xml.replace(
            "<ModelVariables>", '<ModelVariables>\n    <Clock name="tick" valueReference="999" causality="input" '
            'variability="discrete" intervalVariability="constant" intervalDecimal="1"/>'))
    with pytest.raises(ConfigurationError, match=r"^instance c: .*clocked.fmu has clocks, which fixed-step "
                                                 r"co-simulation does not run \(docs/fmi3.md §3\)$"):
        read_model("c", clocked)


def test_building_an_unknown_fmi_version_is_refused(tmp_path):
    from qauv.errors import BuildError
    with pytest.raises(BuildError, match="fmi_version = 4: expected one of 2, 3"):
        build_fmu("QAUVPlant", tmp_path, fmi_version=4)


def test_a_c_host_with_no_python_runs_the_fmi3_controller_as_fmpy_runs_the_fmi2_one(fmi3_dir, controller_fmu,
                                                                                    tmp_path_factory):
    """Float64 inputs, Int32, Boolean and Float64 parameters, Float64 outputs: the same numbers."""
    from fmi_host import host_binary, run_c_host, run_fmpy

    inputs = {"x": 30.0, "y": -10.0, "psi": 0.1, "u": 0.2}
    parameters = {"delta": -0.3, "use_antiwindup": False, "controller_type": 2}
    outputs = ("F1", "F2", "F3", "F4", "xi_1")
    three = fmpy.extract(str(fmi3_dir / "QAUVController.fmu"), unzipdir=tmp_path_factory.mktemp("host3"))
    two = fmpy.extract(str(controller_fmu), unzipdir=tmp_path_factory.mktemp("host2"))
    c_run = run_c_host(host_binary(tmp_path_factory, 3), three, 0.0, 0.01, 50, inputs, parameters, outputs)
    py_run = run_fmpy(two, 0.0, 0.01, 50, inputs, parameters, outputs)
    assert c_run.returncode == 0, c_run.log
    for name in outputs:
        assert np.array_equal(c_run.outputs[name], py_run.outputs[name]), name
    assert np.ptp(c_run.outputs["F1"]) > 0


@pytest.fixture(scope="module")
def signals3_fmu(tmp_path_factory):
    """tests/c_fmu_sources/signals3.c: an FMI 3.0 C test FMU with Float64, Int32, Boolean and String inputs and
    outputs."""
    from c_fmus import build_c_fmu
    return build_c_fmu("signals3", tmp_path_factory.mktemp("signals3"))


def test_an_fmi3_c_fmu_exchanges_every_type_with_an_fmi2_one(signals3_fmu, tmp_path):
    """b (FMI 2.0 signals, constant inputs) feeds a (FMI 3.0 signals3), Jacobi: row k of a holds its outputs from
    b's at row k - 1 (r_out = 2 r_in, i_out = i_in + steps, b_out = not b_in, s_out = label + s_in)."""
    import pandas
    from c_fmus import build_c_fmu

    from qauv.cosim.engine.system import Component, Connection, System

    assert validate_fmu(str(signals3_fmu)) == []
    signals = build_c_fmu("signals", tmp_path)
    b = Component("b", signals, {"label": "b:"}, inputs={"r_in": 1.5, "i_in": 2, "b_in": True, "s_in": "x"})
    a = Component("a", signals3_fmu, {"label": "a:"})
    links = [Connection("b", f"{kind}_out", "a", f"{kind}_in") for kind in ("r", "i", "b", "s")]
    run = run_system(System([b, a], links, coupling="jacobi", stop_time=0.5, step=0.05), tmp_path / "result.csv")
    frame = pandas.read_csv(tmp_path / "result.csv", keep_default_na=False)
    assert run.rows == 11 and run.ended_by is None
    steps = np.arange(1, 11)
    assert list(frame["a.steps"][1:]) == list(steps)
    assert list(frame["a.r_out"][1:]) == list(2 * frame["b.r_out"][:-1])
    assert list(frame["a.i_out"][1:]) == list(frame["b.i_out"][:-1] + steps - 1)
    assert list(frame["a.b_out"][1:]) == list(1 - frame["b.b_out"][:-1])
    assert list(frame["a.s_out"][1:]) == ["a:" + s for s in frame["b.s_out"][:-1]]
    assert set(frame["b.b_out"]) == {0} and set(frame["a.b_out"][1:]) == {1} and frame["a.r_out"].iloc[-1] == 6.0


@pytest.mark.parametrize("stop_at, rows, status", [(0.52, 12, "discard"), (0.5, 11, "ok")])
def test_terminate_simulation_ends_the_run_at_the_last_successful_time(signals3_fmu, tmp_path, stop_at, rows,
                                                                       status):
    """fmi3DoStep with terminateSimulation (returning ok at the step's end, discard inside it): one last row
    at lastSuccessfulTime and a normal end, as fmi2Terminated (docs/fmi3.md §3)."""
    from qauv.cosim.engine.system import Component, System

    system = System([Component("a", signals3_fmu, {"stop_at": stop_at})], None, stop_time=2.0, step=0.05)
    run = run_system(system, tmp_path / "result.csv")
    times = np.genfromtxt(tmp_path / "result.csv", delimiter=",", names=True)["time"]
    assert run.rows == rows == len(times) and times[-1] == stop_at
    assert run.ended_by.instance == "a" and "terminateSimulation" in str(run.ended_by)


def test_qauv_build_fmi_version_3_writes_an_fmi3_fmu_and_refuses_other_versions(fmi3_dir, tmp_path, capsys):
    from qauv.cli import main

    assert main(["build", "--fmi-version", "3", "--out", str(tmp_path), "OceanCurrent"]) == 0
    assert read_model_description(str(tmp_path / "OceanCurrent.fmu")).fmiVersion == "3.0"
    assert f"wrote {tmp_path / 'OceanCurrent.fmu'}" in capsys.readouterr().out
    with pytest.raises(SystemExit) as exit_:
        main(["build", "--fmi-version", "4", "--out", str(tmp_path), "OceanCurrent"])
    assert exit_.value.code == 2 and "--fmi-version: invalid choice: 4" in capsys.readouterr().err


@pytest.mark.parametrize("what", ["OSP export", "the container FMU"])
def test_exports_of_fmi2_fmus_only_refuse_an_fmi3_fmu_with_one_line(fmi3_dir, tmp_path, what):
    from qauv.cosim.formats.container import write_container
    from qauv.cosim.formats.osp import write_osp

    write = {"OSP export": write_osp, "the container FMU": write_container}[what]
    plan = make_plan(paper_system(fmu_dir=fmi3_dir, stop_time=1.0))
    with pytest.raises(ConfigurationError, match=rf"^{what}: instance \w+ is an FMI 3.0 FMU .*holds FMI 2.0 FMUs "
                                                 r"only \(docs/fmi3.md §3\)$"):
        write(plan, tmp_path / "export")
    assert not (tmp_path / "export").exists()
