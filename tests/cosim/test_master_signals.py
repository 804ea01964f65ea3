"""The master with FMUs of other kinds: every variable type, inputs from constants and tables, termination.

Signals (tests/c_fmu_sources/signals.c) holds, after initialization and after each step
from t, values computed from its inputs at t: r_out = 2 r_in, i_out = i_in +
steps, e_out = e_in, b_out = not b_in, s_out = label + s_in, clock = time;
r_direct = 3 r_in + i_in feeds through. The same runs go through fmpy's
simulate_fmu and the C host where they can.
"""
import json
import math
import sys

import numpy as np
import pandas
import pytest
from c_fmus import SOURCES, build_c_fmu
from fmi_host import host_binary, run_c_host
from fmpy import extract, simulate_fmu
from fmpy.validation import validate_fmu

from qauv.cli import main
from qauv.cosim.engine.master import run_system
from qauv.cosim.engine.plan import coerce, make_plan
from qauv.cosim.engine.results import read_result
from qauv.cosim.engine.system import Component, Connection, System
from qauv.errors import ConfigurationError
from qauv.plant import STATE_NAMES
from qauv.studies.scenario import INITIAL_STATE

H = 0.05


@pytest.fixture(scope="module")
def signals_fmu(tmp_path_factory):
    return build_c_fmu("signals", tmp_path_factory.mktemp("signals"))


def write_table(path, header, rows):
    path.write_text(",".join(header) + "\n" + "".join(",".join(map(repr, row)) + "\n" for row in rows))
    return path


def test_signals_is_a_valid_fmu(signals_fmu):
    assert validate_fmu(str(signals_fmu)) == []


def test_every_type_is_connected_set_and_recorded(signals_fmu, tmp_path):
    """a (inputs from constants and a held table) feeds b (Gauss-Seidel, a first) with every type."""
    table = write_table(tmp_path / "r.csv", ["time", "r_in", "b_in"], [[0.0, 1.0, 1], [0.1, 2.5, 1], [0.2, -4.0, 1]])
    a = Component("a", signals_fmu, {"i_in": "5", "label": 'say "hi", '},
                  inputs={"e_in": "high", "s_in": "x"}, input_table=table, interpolation="hold")
    b = Component("b", signals_fmu, inputs={"e_in": 2})
    links = [Connection("a", "r_out", "b", "r_in"), Connection("a", "e_out", "b", "i_in"),
             Connection("a", "b_out", "b", "b_in"), Connection("a", "s_out", "b", "s_in")]
    system = System([a, b], links, stop_time=0.3, step=H)
    run_system(system, tmp_path / "result.csv")
    frame = pandas.read_csv(tmp_path / "result.csv", keep_default_na=False)
    t = H * np.arange(7)
    r_in = np.where(t < 0.1 - 1e-9, 1.0, np.where(t < 0.2 - 1e-9, 2.5, -4.0))
    sampled = np.concatenate([[0], np.arange(6)])  # row k holds what the inputs were at the step start
    steps = np.arange(7)
    expected = {
        "a.r_out": 2 * r_in[sampled], "a.r_direct": 3 * r_in[sampled] + 5,
        "a.clock": np.concatenate([[0.0], t[:-1] + H]),  # the FMU's own t + h
        "a.i_out": 5 + steps, "a.steps": steps, "a.e_out": [3] * 7, "a.b_out": [0] * 7,
        "a.s_out": ['say "hi", x'] * 7,
        "b.r_out": 4 * r_in[sampled], "b.i_out": 3 + steps, "b.e_out": [2] * 7, "b.b_out": [1] * 7,
        "b.s_out": ['got say "hi", x'] * 7, "b.r_direct": 6 * r_in[sampled] + 3,
    }
    for name, values in expected.items():
        assert list(frame[name]) == list(values), name
    assert frame["a.i_out"].dtype == np.int64 and frame["a.b_out"].dtype == np.int64
    types = {c["name"]: c["type"] for c in json.loads((tmp_path / "run.json").read_text())["columns"]}
    assert (types["a.e_out"], types["a.b_out"], types["a.s_out"]) == ("Enumeration", "Boolean", "String")
    result = read_result(tmp_path / "result.csv")
    assert list(result["b.s_out"]) == expected["b.s_out"] and list(result["a.i_out"]) == list(5 + steps)


def test_warnings_go_on_with_the_rest_of_the_step(signals_fmu, tmp_path):
    """FMUs returning fmi2Warning from fmi2DoStep, fmi2GetReal and fmi2SetReal give the rows of a run without."""
    def run(name, warn_from):
        table = write_table(tmp_path / "r.csv", ["time", "r_in"], [[0.0, 1.0], [0.1, 2.5], [0.2, -4.0]])
        a = Component("a", signals_fmu, {"warn_from": warn_from, "i_in": 5}, inputs={"s_in": "x"},
                      input_table=table, interpolation="linear")
        b = Component("b", signals_fmu, {"warn_from": warn_from})
        links = [Connection("a", "r_out", "b", "r_in"), Connection("a", "i_out", "b", "i_in"),
                 Connection("a", "s_out", "b", "s_in")]
        run_system(System([a, b], links, stop_time=0.5, step=H), tmp_path / name)
        return pandas.read_csv(tmp_path / name, keep_default_na=False)

    warned, quiet = run("warned.csv", 0.12), run("quiet.csv", -1.0)
    assert list(warned["a.steps"]) == list(range(11))
    assert warned.equals(quiet)


def test_connections_between_types(signals_fmu):
    """Enumeration -> Integer is an fmi2Integer exchange; Real -> Integer and Boolean -> Integer are refused."""
    def plan(source):
        return make_plan(System([Component("a", signals_fmu), Component("b", signals_fmu)],
                                [Connection("a", source, "b", "i_in")]))
    assert plan("e_out").connections == [Connection("a", "e_out", "b", "i_in")]
    for source, kind in (("r_out", "Real"), ("b_out", "Boolean"), ("s_out", "String")):
        with pytest.raises(ConfigurationError, match=rf"types differ \({kind} -> Integer\)"):
            plan(source)


def test_a_linear_table_gives_what_fmpy_gives(signals_fmu, tmp_path):
    rows = [[0.0, 0.0], [0.13, 2.0], [0.4, -1.0], [0.5, 3.0]]
    table = write_table(tmp_path / "r.csv", ["time", "r_in"], rows)
    system = System([Component("s", signals_fmu, {"i_in": 2}, input_table=table)], stop_time=0.6, step=H)
    run_system(system, tmp_path / "result.csv")
    ours = read_result(tmp_path / "result.csv")
    signal = np.array([tuple(r) for r in rows], dtype=[("time", float), ("r_in", float)])
    theirs = simulate_fmu(str(signals_fmu), stop_time=0.6, step_size=H, output_interval=H, input=signal,
                          start_values={"i_in": 2}, output=["r_out", "r_direct", "i_out"])
    assert np.array_equal(ours.time, theirs["time"])
    for name in ("r_out", "r_direct", "i_out"):
        assert np.abs(ours[f"s.{name}"] - theirs[name]).max() <= 1e-12, name
    assert np.array_equal(ours["s.r_out"][1:], 2 * np.interp(ours.time[:-1], *np.array(rows).T))


def test_plant_alone_under_a_thrust_table_agrees_with_fmpy(plant_fmu, tmp_path, capsys):
    rows = [[0.0, 10.0, 10.0, 10.0, 10.0], [2.0, 30.0, -5.0, 12.0, 0.0], [3.5, -20.0, 25.0, 50.0, -8.0],
            [6.0, 0.0, 0.0, 0.0, 0.0]]
    header = ["time", "F1", "F2", "F3", "F4"]
    write_table(tmp_path / "thrust.csv", header, rows)
    parameters = ", ".join(f"{k} = {v!r}" for k, v in INITIAL_STATE.items())
    (tmp_path / "alone.toml").write_text(f'stop_time = 8.0\n[components.plant]\nfmu = "{plant_fmu}"\n'
                                         f'parameters = {{ {parameters} }}\ninputs = "thrust.csv"\n'
                                         'interpolation = "linear"\n')
    assert main(["run", str(tmp_path / "alone.toml"), "--out", str(tmp_path / "out")]) == 0
    assert capsys.readouterr().err.startswith("figures of the controller's outputs skipped: no instance 'controller'")
    assert {p.name for p in (tmp_path / "out").glob("*.png")} == {"velocities.png", "thrusts.png"}  # the plant's
    ours = read_result(tmp_path / "out" / "result.csv")
    signal = np.array([tuple(r) for r in rows], dtype=[(n, float) for n in header])
    theirs = simulate_fmu(str(plant_fmu), stop_time=8.0, step_size=0.01, output_interval=0.01, input=signal,
                          start_values=INITIAL_STATE, output=list(STATE_NAMES) + ["F3_applied"])
    assert len(ours.time) == len(theirs) == 801
    difference = max(np.abs(ours[f"plant.{n}"] - theirs[n]).max() for n in list(STATE_NAMES) + ["F3_applied"])
    assert difference <= 1e-12, f"master and fmpy differ by {difference}"
    assert ours["plant.F3_applied"].max() == 40.0, "the table's 50 N should saturate at F_max"


def test_a_constant_input_from_the_command_line(plant_fmu, tmp_path):
    """--set plant.F1=10 holds F1; with F2..F4 at their start 0 the applied thrust is (10, 0, 0, 0)."""
    (tmp_path / "alone.toml").write_text(f'stop_time = 1.0\nstep = 0.1\n[components.plant]\nfmu = "{plant_fmu}"\n')
    assert main(["run", str(tmp_path / "alone.toml"), "--set", "plant.F1=10", "--out", str(tmp_path)]) == 0
    result = read_result(tmp_path / "result.csv")
    assert list(result["plant.F1_applied"][1:]) == [10.0] * 10 and not result["plant.F2_applied"].any()
    assert json.loads((tmp_path / "run.json").read_text())["instances"]["plant"]["inputs"] == {"F1": 10.0}


def test_an_fmu_ending_the_run_keeps_every_row_and_its_last_time(signals_fmu, tmp_path, capsys, tmp_path_factory):
    """stop_at = 0.125 s at 0.05 s steps: rows 0, 0.05, 0.1 and the end at 0.125 s, as fmpy and the C host give."""
    toml = tmp_path / "system.toml"
    toml.write_text(f'stop_time = 1.0\n[components.s]\nfmu = "{signals_fmu}"\n'
                    'parameters = { stop_at = 0.125 }\ninputs = { r_in = 1.5 }\n')
    assert main(["run", str(toml), "--out", str(tmp_path / "out")]) == 0
    out, err = capsys.readouterr()
    assert "ended early: s ended the run at t = 0.125 s (fmi2Terminated): reached stop_at = 0.125 s" in out
    assert err.strip() == "figures skipped: no instance 'plant' (the QAUV plant)\ntracking errors skipped: " \
                          "no instance 'controller' (the QAUV controller)"
    ours = read_result(tmp_path / "out" / "result.csv")
    assert list(ours.time) == [0.0, 0.05, 0.1, 0.125]
    assert list(ours["s.clock"]) == list(ours.time) and list(ours["s.steps"]) == [0, 1, 2, 3]
    theirs = simulate_fmu(str(signals_fmu), stop_time=1.0, step_size=H, output_interval=H,
                          start_values={"stop_at": 0.125, "r_in": 1.5}, output=["clock", "steps", "r_out"])
    assert list(theirs["time"]) == list(ours.time)
    host = run_c_host(host_binary(tmp_path_factory), extract(str(signals_fmu), unzipdir=tmp_path / "x"), 0.0, H, 20,
                      inputs={"r_in": 1.5}, parameters={"stop_at": 0.125}, outputs=["clock", "steps", "r_out"])
    assert host.returncode == 0, host.log
    assert list(host.times) == list(ours.time)
    for name in ("clock", "steps", "r_out"):
        assert list(theirs[name]) == list(host.outputs[name]) == list(ours[f"s.{name}"]), name
    assert json.loads((tmp_path / "out" / "run.json").read_text())["ended"].startswith("s ended the run at t = 0.125")


def test_a_discarded_step_without_termination_is_an_error(signals_fmu, tmp_path, capsys):
    toml = tmp_path / "system.toml"
    toml.write_text(f'stop_time = 1.0\n[components.s]\nfmu = "{signals_fmu}"\nparameters = {{ discard_at = 0.1 }}\n')
    assert main(["run", str(toml), "--out", str(tmp_path / "out")]) == 1
    err = capsys.readouterr().err.strip().splitlines()
    assert err == ["qauv run: s: fmi2DoStep at t = 0.1 s returned discard: cannot step from t = 0.1 s past "
                   "discard_at = 0.1 s (fmi2Terminated is false)"], err
    assert list(read_result(tmp_path / "out" / "result.csv").time) == [0.0, 0.05, 0.1]


def test_the_experiment_comes_from_the_default_experiments_when_the_system_is_silent(signals_fmu, tmp_path):
    """Signals declares 0-2 s at 0.05 s; a copy declares 0.5-3 s at 0.02 s: earliest start, latest stop, finest step."""
    xml = (SOURCES / "signals.xml").read_text()
    other = build_c_fmu("signals", tmp_path, xml.replace('startTime="0" stopTime="2" stepSize="0.05"',
                                                         'startTime="0.5" stopTime="3" stepSize="0.02"'))
    alone = make_plan(System([Component("a", signals_fmu)]))
    assert (alone.start_time, alone.stop_time, alone.step, alone.n_steps) == (0.0, 2.0, 0.05, 40)
    both = make_plan(System([Component("a", signals_fmu), Component("b", other)]))
    assert (both.start_time, both.stop_time, both.step, both.n_steps) == (0.0, 3.0, 0.02, 150)
    given = make_plan(System([Component("a", signals_fmu), Component("b", other)], step=0.1, stop_time=1.0))
    assert (given.start_time, given.stop_time, given.step) == (0.0, 1.0, 0.1)
    (tmp_path / "bare").mkdir()
    experiment = '<DefaultExperiment startTime="0" stopTime="2" stepSize="0.05"/>'
    bare = build_c_fmu("signals", tmp_path / "bare", xml.replace(experiment, ""))
    with pytest.raises(ConfigurationError, match="no stop_time: the system gives none and no FMU's DefaultExperiment"):
        make_plan(System([Component("a", bare)]))


@pytest.mark.parametrize("body, message", [
    ('inputs = "missing.csv"', "input table {dir}/missing.csv does not exist"),
    ('inputs = "t.csv"\ninterpolation = "cubic"', "interpolation = 'cubic': expected one of linear, hold"),
    ('inputs = "t.csv"\nparameters = { r_in = 1.0 }', "input s.r_in is set twice (by a constant and the input table"),
    ('inputs = { r_out = 1.0 }', "input s.r_out: r_out is not an input (causality output)"),
    ('inputs = { b_in = 2 }', "input s.b_in = 2: expected a value of type Boolean"),
])
def test_bad_inputs_are_refused_before_anything_runs(signals_fmu, tmp_path, capsys, body, message):
    write_table(tmp_path / "t.csv", ["time", "r_in"], [[0.0, 1.0], [1.0, 2.0]])
    toml = tmp_path / "system.toml"
    toml.write_text(f'[components.s]\nfmu = "{signals_fmu}"\n{body}\n')
    assert main(["run", str(toml), "--out", str(tmp_path / "out")]) == 2
    err = capsys.readouterr().err.strip()
    assert message.format(dir=tmp_path) in err and len(err.splitlines()) == 1, err
    assert not (tmp_path / "out").exists()


def test_a_boolean_takes_true_false_1_0_in_any_case_and_nothing_else(signals_fmu):
    b_in = make_plan(System([Component("s", signals_fmu)])).instance("s").variables["b_in"]
    given = [True, False, "TRUE", "False", "1", "0", 1, 0]
    assert [coerce(b_in, value, "input s.b_in") for value in given] == [True, False] * 4
    for value in ("yes", "", 2, 1.0, None):
        with pytest.raises(ConfigurationError) as refused:
            coerce(b_in, value, "input s.b_in")
        assert str(refused.value) == f"input s.b_in = {value!r}: expected a value of type Boolean"


def test_a_table_whose_times_go_back_is_refused(signals_fmu, tmp_path):
    table = write_table(tmp_path / "t.csv", ["time", "r_in"], [[0.0, 1.0], [0.5, 2.0], [0.5, 3.0], [0.25, 4.0]])
    with pytest.raises(ConfigurationError, match=r"t.csv, row 5: time 0.25 s is before 0.5 s: expected increasing"):
        make_plan(System([Component("s", signals_fmu, input_table=table)]))


@pytest.mark.parametrize("interpolation, expected", [
    # t:        0    0.25  0.5 - 1e-3      0.5  0.75  1.0  2.0
    ("linear", [1.0, 1.5, 2.0 - 2e-3, 3.0, 3.5, 4.0, 4.0]),
    ("hold", [1.0, 1.0, 1.0, 3.0, 3.0, 4.0, 4.0]),
])
def test_two_rows_at_one_time_make_a_step_where_the_later_row_wins(tmp_path, interpolation, expected):
    """Before the step the earlier row is approached (linear) or held; from its time on, the later row's value."""
    from types import SimpleNamespace

    from qauv.cosim.engine.input_table import read_input_table

    path = write_table(tmp_path / "t.csv", ["time", "r_in"], [[0.0, 1.0], [0.5, 2.0], [0.5, 3.0], [1.0, 4.0]])
    table = read_input_table(path, interpolation, {"r_in": SimpleNamespace(name="r_in", type="Real")}.get)
    times = [0.0, 0.25, 0.5 - 1e-3, 0.5, 0.75, 1.0, 2.0]
    assert table.at(times)[0].tolist() == pytest.approx(expected, abs=1e-12)


CONSTANTS = {"r_in": 1.5, "i_in": 4, "b_in": True}


@pytest.fixture
def exported(signals_fmu, tmp_path):
    """The signals FMU with constant inputs, run by the master, and its SSP and OSP exports."""
    from qauv.cosim.formats.osp import write_osp
    from qauv.cosim.formats.ssp import write_ssp

    system = System([Component("s", signals_fmu, inputs=CONSTANTS)], stop_time=0.3, step=0.1)
    run_system(system, tmp_path / "own.csv")
    plan = make_plan(system)
    return read_result(tmp_path / "own.csv"), write_ssp(plan, tmp_path / "s.ssp"), write_osp(plan, tmp_path / "osp")


def test_exports_carry_constant_inputs_as_start_values(exported, tmp_path):
    from qauv.cosim.engine.master import Master
    from qauv.cosim.formats.loading import load_system

    own, *exports = exported
    assert np.all(own["s.r_out"] == 3.0) and np.all(own["s.b_out"] == 0)
    for path in exports:
        plan = load_system(path)
        assert {v.name: value for v, value in plan.instances[0].inputs} == CONSTANTS, path
        Master(plan).run(tmp_path / "again.csv")
        again = read_result(tmp_path / "again.csv")
        assert all(np.array_equal(again[n], own[n]) for n in own.names), path


@pytest.mark.skipif(sys.version_info < (3, 11), reason="libcosimpy has wheels for Python 3.11 and later only")
def test_libcosim_applies_the_exported_constant_inputs(exported):
    """From the OSP export; an SSP archive without connections is refused first, since libcosim's SSP parser
    ends the process on one."""
    from qauv.cosim.formats.libcosim import run_libcosim

    own, ssp, osp = exported
    sampled = run_libcosim(osp, ["s.r_out", "s.r_direct"])
    assert np.all(sampled["s.r_out"] == 3.0) and np.all(sampled["s.r_direct"] == 3 * 1.5 + 4)
    with pytest.raises(ConfigurationError, match="libcosim cannot load an SSP archive without connections"):
        run_libcosim(ssp, ["s.r_out"])


def test_exports_refuse_input_tables_and_the_container_constant_inputs(signals_fmu, tmp_path):
    from qauv.cosim.formats.container import write_container
    from qauv.cosim.formats.ssp import write_ssp

    table = write_table(tmp_path / "t.csv", ["time", "r_in"], [[0.0, 1.0], [1.0, 2.0]])
    plan = make_plan(System([Component("s", signals_fmu, input_table=table)]))
    with pytest.raises(ConfigurationError, match=r"SSP export: instance s has inputs set by the master \(r_in\)"):
        write_ssp(plan, tmp_path / "s.ssp")
    plan = make_plan(System([Component("s", signals_fmu, inputs={"r_in": 1.0})]))
    with pytest.raises(ConfigurationError, match=r"the container FMU: instance s has inputs set by the master"):
        write_container(plan, tmp_path / "c.fmu")


def test_an_fmu_path_that_is_a_folder(tmp_path):
    message = f"instance p: FMU path {tmp_path} is a directory, expected an .fmu file"
    with pytest.raises(ConfigurationError, match=message):
        make_plan(System([Component("p", tmp_path)]))


def test_an_instance_named_plant_that_is_not_our_plant_gets_a_note(signals_fmu, tmp_path, capsys):
    toml = tmp_path / "system.toml"
    toml.write_text(f'stop_time = 0.1\n[components.plant]\nfmu = "{signals_fmu}"\n')
    assert main(["run", str(toml), "--out", str(tmp_path / "out")]) == 0
    err = capsys.readouterr().err.splitlines()
    assert err[0] == f"figures skipped: instance 'plant' is not the QAUV plant: it lacks the Real input F1 " \
                     f"and {len(STATE_NAMES) + 9} more", err
    assert not list((tmp_path / "out").glob("*.png"))
    assert math.isclose(read_result(tmp_path / "out" / "result.csv").time[-1], 0.1)
