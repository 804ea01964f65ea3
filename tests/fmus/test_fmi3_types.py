"""FMI 3.0 variable types in the master (docs/fmi3.md §3): Float32, Int8, Int64, UInt64 and Enumeration variables
connected, set, fed from input tables and recorded with exact values, through real FMI calls of the C test FMU
tests/c_fmu_sources/signals3.c (alone, twice, and beside the FMI 2.0 one); each refusal with its one line; the end of a
run on terminateSimulation and on an early return the master did not allow."""
import json
import re

import fmpy
import numpy as np
import pandas
import pytest
from c_fmus import SOURCES, build_c_fmu

from qauv.cosim.engine.master import Master, run_system
from qauv.cosim.engine.plan import make_plan
from qauv.cosim.engine.results import read_result
from qauv.cosim.engine.system import Component, Connection, System
from qauv.errors import ConfigurationError, SimulationError

#: The outputs of signals3 of the types this file is about.
NEW = ("i64_out", "u64_out", "i8_out", "f32_out", "e_out")
I64_IN, U64_IN = 2**53 + 1, 2**63 + 1  # signals3's start values: no float64 holds either
F32 = np.float32


@pytest.fixture(scope="module")
def signals3(tmp_path_factory):
    return build_c_fmu("signals3", tmp_path_factory.mktemp("signals3"))


@pytest.fixture(scope="module")
def signals2(tmp_path_factory):
    return build_c_fmu("signals", tmp_path_factory.mktemp("signals"))


def _frame(path):
    return pandas.read_csv(path, keep_default_na=False)


def _outputs(i64_in, i64_step, u64_in, i8_in, f32_in, e_in, steps):
    """signals3's outputs after `steps` steps from constant inputs, in exact Python arithmetic (signals3.c)."""
    i8 = -i8_in if i8_in != -128 else -128
    return {"i64_out": i64_in + i64_step * steps, "u64_out": (u64_in + steps) % 2**64, "i8_out": i8,
            "f32_out": float(F32(f32_in) / F32(3)), "e_out": e_in}


def test_fmi3_types_pass_a_connection_exactly_and_result_csv_keeps_every_digit(signals3, tmp_path):
    """a (constant inputs, Int64 beyond 2^53, UInt64 wrapping past 2^64) feeds b, Jacobi: b's outputs at row k
    follow from a's at row k - 1 by signals3's formulas; pandas reads the Int64 columns as int64, the UInt64 ones
    as uint64, and the rows kept in memory are the file's."""
    a = Component("a", signals3, {"i64_step": -(2**40 + 1)},
                  inputs={"i64_in": 2**62 + 1, "u64_in": 2**64 - 3, "i8_in": 127, "f32_in": 0.1, "e_in": "far"})
    b = Component("b", signals3, {"i64_step": 3})
    links = [Connection("a", f"{kind}_out", "b", f"{kind}_in") for kind in ("i64", "u64", "i8", "f32", "e")]
    system = System([a, b], links, coupling="jacobi", stop_time=0.5, step=0.05,
                    record=[f"{i}.{n}" for i in "ab" for n in NEW])
    run = Master(make_plan(system)).run(tmp_path / "result.csv", keep=True)
    frame = _frame(tmp_path / "result.csv")
    assert run.rows == len(frame) == 11
    assert str(frame["a.i64_out"].dtype) == str(frame["b.i64_out"].dtype) == "int64"
    assert str(frame["a.u64_out"].dtype) == "uint64"
    for k in range(11):
        expected = _outputs(2**62 + 1, -(2**40 + 1), 2**64 - 3, 127, 0.1, 5000000000, max(k - 1, 0))
        for name in NEW:
            assert frame[f"a.{name}"][k] == expected[name], (k, name)
    for k in range(2, 11):
        source = {name: int(frame[f"a.{name}"][k - 1]) for name in NEW if name != "f32_out"}
        expected = _outputs(source["i64_out"], 3, source["u64_out"], source["i8_out"], frame["a.f32_out"][k - 1],
                            source["e_out"], k - 1)
        for name in NEW:
            assert frame[f"b.{name}"][k] == expected[name], (k, name)
    assert frame["a.u64_out"][10] == 6 and frame["a.u64_out"][1] == 2**64 - 3  # wrapped after 3 steps
    for name in ("a.i64_out", "b.i64_out", "a.u64_out", "b.u64_out"):  # values no float64 holds
        assert any(int(float(v)) != int(v) for v in frame[name]), name
    read = read_result(tmp_path / "result.csv")
    for name in ("a.i64_out", "b.i64_out", "a.u64_out", "b.u64_out", "a.e_out", "b.i8_out", "b.f32_out"):
        assert np.array_equal(run.result[name], frame[name].to_numpy()), name
        assert np.array_equal(read[name], frame[name].to_numpy()), name
    assert run.result["a.u64_out"].dtype == np.uint64 and read["b.i64_out"].dtype == np.int64


def test_the_master_gives_fmpys_rows_for_every_fmi3_type(signals3, tmp_path):
    """signals3 alone with constant inputs (Int64 values whose bits are float64 NaNs, UInt64 beyond 2^63): every
    output of the master's result.csv equals fmpy.simulate_fmu's, value for value."""
    start = {"i64_in": -1, "i64_step": -1, "i8_in": -128, "f32_in": 1.0, "e_in": 2, "r_in": 0.25, "i_in": 7}
    inputs = {k: v for k, v in start.items() if k != "i64_step"}
    system = System([Component("a", signals3, {"i64_step": -1}, inputs=inputs)], None, stop_time=1.0, step=0.05)
    run_system(system, tmp_path / "result.csv")
    frame = _frame(tmp_path / "result.csv")
    reference = fmpy.simulate_fmu(str(signals3), stop_time=1.0, step_size=0.05, output_interval=0.05,
                                  start_values=start)
    names = [n for n in reference.dtype.names if n != "time"]
    assert set(NEW) <= set(names) and len(frame) == len(reference) == 21
    for name in names:
        assert [int(x) if isinstance(x, (int, np.integer)) else float(x) for x in frame[f"a.{name}"]] == \
            reference[name].tolist(), name
    assert list(frame["a.i64_out"][1:4]) == [-1, -2, -3] and frame["a.u64_out"][0] == U64_IN


def test_a_mixed_fmi2_fmi3_system_exchanges_the_types_both_versions_share_and_records_the_fmi3_ones(
        signals2, signals3, tmp_path):
    """FMI 2.0 Enumeration and Integer into FMI 3.0 Int32, FMI 3.0 Int32 into FMI 2.0 Integer, Real and Float64
    both ways, recorded beside signals3's Int64, UInt64, Int8, Float32 and Enumeration outputs."""
    two = Component("two", signals2, {}, inputs={"e_in": "high"})
    three = Component("three", signals3, {"i64_step": 2**33})
    links = [Connection("two", "e_out", "three", "i_in"), Connection("three", "i_out", "two", "i_in"),
             Connection("two", "r_out", "three", "r_in"), Connection("three", "r_out", "two", "r_in")]
    run_system(System([two, three], links, coupling="gauss-seidel", stop_time=0.5, step=0.05), tmp_path / "r.csv")
    frame = _frame(tmp_path / "r.csv")
    assert list(frame["two.e_out"][1:]) == [3] * 10
    assert list(frame["three.i_out"][1:]) == [3 + k for k in range(10)]  # e_out at the step start + steps
    assert list(frame["three.i64_out"]) == [I64_IN + 2**33 * max(k - 1, 0) for k in range(11)]
    assert list(frame["three.u64_out"]) == [U64_IN + max(k - 1, 0) for k in range(11)]
    assert str(frame["three.u64_out"].dtype) == "uint64" and set(frame["three.e_out"]) == {1}
    info = json.loads((tmp_path / "run.json").read_text())
    assert {c["name"]: c["type"] for c in info["columns"]}["three.f32_out"] == "Float32"


@pytest.fixture(scope="module")
def odd(tmp_path_factory):
    """signals3 with a second enumeration type on e_in, a Binary output and a Float64 array output and input."""
    xml = (SOURCES / "signals3.xml").read_text()
    xml = xml.replace("<TypeDefinitions>", '<TypeDefinitions>\n    <EnumerationType name="Gear"><Item name="low" '
                      'value="1"/></EnumerationType>')
    xml = xml.replace('name="e_in" valueReference="21" declaredType="Mode"',
                      'name="e_in" valueReference="21" declaredType="Gear"')
    xml = xml.replace("  </ModelVariables>", '    <Binary name="blob" valueReference="30" causality="output" '
                      'variability="discrete"/>\n    <Float64 name="pair" valueReference="31" causality="output" '
                      'variability="discrete"><Dimension start="2"/></Float64>\n    <Float64 name="pair_in" '
                      'valueReference="32" causality="input" variability="discrete" start="0 0"><Dimension '
                      'start="2"/></Float64>\n  </ModelVariables>')
    return build_c_fmu("signals3", tmp_path_factory.mktemp("odd"), xml)


@pytest.mark.parametrize("source, target, message", [
    ("a.i_out", "b.i64_in", "types differ (Int32 -> Int64)"),
    ("a.f32_out", "b.r_in", "types differ (Float32 -> Float64)"),
    ("a.i64_out", "b.e_in", "types differ (Int64 -> Enumeration)"),
    ("a.u64_out", "b.i64_in", "types differ (UInt64 -> Int64)"),
    ("a.i8_out", "b.i_in", "types differ (Int8 -> Int32)"),
    ("two.e_out", "b.e_in", "types differ (FMI 2.0 Enumeration -> FMI 3.0 Enumeration)"),
    ("two.i_out", "b.i64_in", "types differ (FMI 2.0 Integer -> FMI 3.0 Int64)"),
    ("a.e_out", "odd.e_in", "enumeration types differ (Mode -> Gear)"),
    ("odd.blob", "b.s_in", "FMI 3.0 Binary connections are not supported (only Float64, Float32, Int8"),
    ("odd.pair", "b.r_in", "FMI 3.0 Float64 array connections are not supported"),
])
def test_connections_the_master_does_not_make_are_refused_with_one_line_naming_both_ends(
        signals2, signals3, odd, source, target, message):
    components = [Component("a", signals3, {}), Component("b", signals3, {}), Component("two", signals2, {}),
                  Component("odd", odd, {})]
    connection = Connection(*source.split("."), *target.split("."))
    with pytest.raises(ConfigurationError) as refused:
        make_plan(System(components, [connection], stop_time=1.0, step=0.05))
    line = str(refused.value)
    assert line.startswith(f"connection {source} -> {target}: {message}") and "\n" not in line
    if message.startswith("types differ"):
        assert line.endswith("the master connects variables of one type and does not convert (docs/fmi3.md §3)")


def test_binary_and_array_variables_are_left_out_of_the_record_and_refused_by_name(odd):
    fmu = odd
    plan = make_plan(System([Component("odd", fmu, {})], None, stop_time=1.0, step=0.05))
    assert [n for _, n in plan.record if n in ("blob", "pair")] == [] and ("odd", "i64_out") in plan.record
    with pytest.raises(ConfigurationError, match=r"^record 'odd\.pair': only scalar Float64, Float32, .*Enumeration"
                                                 r", Boolean, String variables are recorded$"):
        make_plan(System([Component("odd", fmu, {})], None, stop_time=1.0, step=0.05, record=["odd.pair"]))
    with pytest.raises(ConfigurationError, match=r"^input odd\.pair_in: pair_in is a Float64 array, which the master "
                                                 r"does not set \(scalars only, docs/fmi3.md §3\)$"):
        make_plan(System([Component("odd", fmu, {"pair_in": 1.0})], None, stop_time=1.0, step=0.05))


@pytest.mark.parametrize("setting, value, message", [
    ("i8_in", 128, "input a.i8_in = 128: out of the range of Int8 (-128 .. 127)"),
    ("u64_in", -1, "input a.u64_in = -1: out of the range of UInt64 (0 .. 18446744073709551615)"),
    ("u64_in", 2**64, "input a.u64_in = 18446744073709551616: out of the range of UInt64"),
    ("i64_step", 2**63, "parameter a.i64_step = 9223372036854775808: out of the range of Int64 (-9223372036854775808 "
                        ".. 9223372036854775807)"),
    ("i64_step", 1.5, "parameter a.i64_step = 1.5: expected a value of type Int64"),
    ("f32_in", 1e39, "input a.f32_in = 1e+39: expected a value of type Float32"),
    ("e_in", "medium", "input a.e_in = 'medium': expected a value of type Enumeration"),
])
def test_values_outside_their_fmi3_type_are_refused_with_one_line(signals3, setting, value, message):
    with pytest.raises(ConfigurationError) as refused:
        make_plan(System([Component("a", signals3, {setting: value})], None, stop_time=1.0, step=0.05))
    assert str(refused.value).startswith(message) and "\n" not in str(refused.value)


def test_a_system_file_and_set_give_exact_values_beyond_2_to_the_53(signals3, tmp_path, capsys):
    from qauv.cli import main

    system = tmp_path / "system.toml"
    system.write_text(f'stop_time = 0.2\nstep = 0.05\n[components.a]\nfmu = "{signals3}"\n'
                      'parameters = { i64_step = 9007199254740993 }\n'
                      'inputs = { u64_in = "18446744073709551615", e_in = "far" }\n')
    assert main(["run", str(system), "--set", "a.i64_in=-9223372036854775807", "--out", str(tmp_path / "out")]) == 0
    frame = _frame(tmp_path / "out" / "result.csv")
    assert list(frame["a.i64_out"]) == [-(2**63 - 1) + (2**53 + 1) * max(k - 1, 0) for k in range(5)]
    assert list(frame["a.u64_out"][:3]) == [2**64 - 1, 2**64 - 1, 0] and set(frame["a.e_out"]) == {5000000000}
    capsys.readouterr()
    assert main(["run", str(system), "--set", "a.i8_in=-129", "--out", str(tmp_path / "bad")]) == 2
    assert "input a.i8_in = -129: out of the range of Int8 (-128 .. 127)" in capsys.readouterr().err


def test_an_input_table_feeds_fmi3_types_exactly(signals3, tmp_path):
    """Int64 and UInt64 columns beyond 2^53 held exactly; Float32 interpolated linearly (then rounded to float32 by
    fmi3SetFloat32); the Enumeration held."""
    table = tmp_path / "inputs.csv"
    table.write_text("time,i64_in,u64_in,i8_in,f32_in,e_in\n"
                     f"0,{2**60 + 1},{2**64 - 1},-7,0,1\n0.2,{-(2**60) - 3},{2**63 + 5},100,2,5000000000\n")
    component = Component("a", signals3, {}, input_table=table, interpolation="linear")
    run_system(System([component], None, stop_time=0.4, step=0.05), tmp_path / "result.csv")
    frame = _frame(tmp_path / "result.csv")
    held = [k * 0.05 < 0.2 - 1e-9 for k in range(9)]  # the input at row k's step start, t = (k - 1) h
    for k in range(1, 9):
        first = held[k - 1]
        steps = k - 1
        assert frame["a.i64_out"][k] == (2**60 + 1 if first else -(2**60) - 3) + steps, k
        assert frame["a.u64_out"][k] == (((2**64 - 1) + steps) % 2**64 if first else 2**63 + 5 + steps), k
        assert frame["a.i8_out"][k] == (7 if first else -100), k
        assert frame["a.e_out"][k] == (1 if first else 5000000000), k
        assert frame["a.f32_out"][k] == float(F32(np.interp(steps * 0.05, [0, 0.2], [0, 2])) / F32(3)), k
    assert frame["a.f32_out"][3] != frame["a.f32_out"][2] != frame["a.f32_out"][1]  # a ramp, not held


@pytest.mark.parametrize("cell, message", [
    ("200", "'200': out of the range of Int8 (-128 .. 127)"), ("1.5", "'1.5': expected an integer"),
])
def test_an_input_table_cell_outside_its_fmi3_type_is_refused_with_one_line(signals3, tmp_path, cell, message):
    table = tmp_path / "inputs.csv"
    table.write_text(f"time,i8_in\n0,{cell}\n")
    component = Component("a", signals3, {}, input_table=table)
    pattern = rf"^input table .*inputs.csv, row 2, column i8_in: {re.escape(message)}$"
    with pytest.raises(ConfigurationError, match=pattern):
        make_plan(System([component], None, stop_time=1.0, step=0.05))


def test_an_early_return_the_master_did_not_allow_fails_the_run_after_writing_the_rows_before_it(signals3, tmp_path):
    """The master instantiates with earlyReturnAllowed = false (docs/fmi3.md §3): an FMU that returns early all the
    same fails the run with one line; the rows before that step are on disk and run.json says so."""
    system = System([Component("a", signals3, {"early_at": 0.52})], None, stop_time=2.0, step=0.05)
    with pytest.raises(SimulationError) as failed:
        run_system(system, tmp_path / "result.csv")
    assert str(failed.value) == ("a: fmi3DoStep at t = 0.5 s returned ok: returned early at t = 0.52 s although "
                                 "early return was not allowed (earlyReturnAllowed = false)")
    frame = _frame(tmp_path / "result.csv")
    assert list(frame["time"].round(12)) == [round(0.05 * k, 12) for k in range(11)]
    assert list(frame["a.i64_out"][1:]) == [I64_IN + k for k in range(10)]
    assert json.loads((tmp_path / "run.json").read_text())["ended"].startswith("failed: a: fmi3DoStep at t = 0.5 s")


def test_qauv_run_stops_where_an_fmi3_fmu_asks_to_terminate_and_says_so(signals3, tmp_path, capsys):
    """stop_at inside a step: fmi3DoStep returns discard with terminateSimulation; the last row is at
    lastSuccessfulTime with every output as the FMU left it, the exit code is 0 and the command says why."""
    from qauv.cli import main

    assert main(["run", str(signals3), "--set", "signals3.stop_at=0.52", "--stop-time", "2",
                 "--out", str(tmp_path)]) == 0
    out = capsys.readouterr().out
    assert "ended early: signals3 ended the run at t = 0.52 s (terminateSimulation): stop_at reached" in out
    frame = _frame(tmp_path / "result.csv")
    assert len(frame) == 12 and frame["time"].iloc[-1] == 0.52 and frame["time"].iloc[-2] == 0.5
    assert list(frame["signals3.i64_out"][-2:]) == [I64_IN + 9, I64_IN + 10]
    assert json.loads((tmp_path / "run.json").read_text())["ended"].startswith("signals3 ended the run at t = 0.52")


def test_an_ssp_export_carries_fmi3_types_and_reads_back_to_the_same_rows(signals3, tmp_path):
    """SSP 1.0 has Real and Integer only: Float32 and Int8 ... UInt64 connectors are written as those (each
    Enumeration with its type's name, which the schema requires); an Int64 parameter beyond 2^53 comes back
    exact, and the archive read back through fmpy's schema-validating reader runs to the same rows."""
    from qauv.cosim.formats.ssp import read_ssp, write_ssp

    a = Component("a", signals3, {"i64_step": 2**53 + 3, "early_at": 5.0})
    links = [Connection("a", f"{kind}_out", "b", f"{kind}_in") for kind in ("i64", "u64", "i8", "f32", "e")]
    plan = make_plan(System([a, Component("b", signals3, {})], links, coupling="jacobi", stop_time=0.2, step=0.05))
    back = read_ssp(write_ssp(plan, tmp_path / "types.ssp"))
    assert [(v.name, value) for v, value in back.instance("a").parameters] == [("i64_step", 2**53 + 3),
                                                                               ("early_at", 5.0)]
    rows = [Master(p).run(None).result for p in (plan, back)]
    assert rows[0].names == rows[1].names and np.array_equal(rows[0].data, rows[1].data)
    assert np.array_equal(rows[0]["b.i64_out"], rows[1]["b.i64_out"]) and rows[1]["b.i64_out"][-1] > 2**54


def test_csv_sink_writes_int64_and_uint64_cells_from_their_bits_also_where_the_bits_are_a_nan():
    """The writer process gets Int64/UInt64 cells as the 64 bits of a float64 (columns l, u): -1 and 2^63 - 1 are
    NaN patterns as float64, 2^64 - 1 too; each comes out as its integer."""
    from qauv.cosim.engine.csv_sink import format_block

    signed = np.array([-1, 2**63 - 1, -(2**63), 2**53 + 1], dtype=np.int64)
    unsigned = np.array([2**64 - 1, 0, 2**63 + 1, 7], dtype=np.uint64)
    block = np.zeros((4, 3))
    block[:, 0] = [0.0, 0.1, 0.2, 0.3]
    block[:, 1], block[:, 2] = signed.view(np.float64), unsigned.view(np.float64)
    assert np.isnan(block[:2, 1]).all()
    lines = format_block(block, "rlu").decode().splitlines()
    assert lines == [f"{t},{a},{b}" for t, a, b in zip(("0.0", "0.1", "0.2", "0.3"), signed.tolist(),
                                                        unsigned.tolist())]


def test_an_fmi3_fmu_with_neither_interface_is_refused_with_one_line(tmp_path):
    """An FMU without a CoSimulation or ModelExchange element is refused before anything runs; one for Model
    Exchange only is integrated by the master (docs/model-exchange.md §3)."""
    from qauv.cosim.engine.fmu_files import read_model
    from qauv.cosim.engine.interfaces import Solver, interface_of

    xml = (SOURCES / "signals3.xml").read_text()
    start = xml.index("<CoSimulation")
    without = xml[:start] + xml[xml.index("/>", start) + 2:]
    fmu = build_c_fmu("signals3", tmp_path, without)
    with pytest.raises(ConfigurationError, match=r"^instance m: .*signals3.fmu is not an FMI 2.0 or 3.0 "
                                                 r"co-simulation or Model Exchange FMU \(fmiVersion 3.0, "
                                                 r"co-simulation no, Model Exchange no\)$"):
        read_model("m", fmu)
    (tmp_path / "me").mkdir()
    fmu = build_c_fmu("signals3", tmp_path / "me",
                      xml[:start] + '<ModelExchange modelIdentifier="signals3"/>' + xml[xml.index("/>", start) + 2:])
    model = read_model("m", fmu)
    assert interface_of("m", fmu, model, None, {}) == Solver()
