"""QAUVBridge.fmu (docs/hardware-in-the-loop.md): a valid FMU whose closed loop with `qauv serve-controller` in a
second process, over real UDP sockets on loopback, gives the direct closed loop's result.csv bit for bit; a peer
that misses deadlines and a hostile peer are counted and never change an applied thrust."""
import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from fmpy.validation import validate_fmu

from qauv.cosim.engine.master import Master
from qauv.cosim.engine.plan import make_plan
from qauv.cosim.engine.realtime import Pacer
from qauv.cosim.engine.results import last_row, read_result
from qauv.cosim.engine.system import Component
from qauv.fmus.packaging.build import build_fmu
from qauv.fmus.slaves import wire
from qauv.fmus.slaves.qauv_bridge import COUNTERS
from qauv.studies.run.report import bridge_lines
from qauv.studies.scenario import paper_system

PEERS = Path(__file__).resolve().parents[1] / "bridge_peers.py"
THRUSTS = [f"controller.F{i}" for i in range(1, 5)]


@pytest.fixture(scope="module")
def bridge_fmu(fmu_dir):
    return build_fmu("QAUVBridge", fmu_dir)


def start_peer(command):
    """A peer process started with `command`; (process, its UDP port) once it says it serves."""
    process = subprocess.Popen(command, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    line = process.stdout.readline()
    assert line.startswith("serving"), (line, process.stderr.read() if process.poll() is not None else "")
    return process, int(line.rsplit(":", 1)[1])


def serve_controller(*options):
    return start_peer([sys.executable, "-m", "qauv.cli", "serve-controller", "--bind", "127.0.0.1:0", "--once",
                       *options])


def finish(process):
    """The peer's remaining stdout once it has exited 0 (the bridge's BYE ends it)."""
    out, err = process.communicate(timeout=30)
    assert process.returncode == 0, err
    return out


def bridged_system(plant_fmu, bridge_fmu, stop_time, step, **parameters):
    """The paper's closed loop with QAUVBridge.fmu in the controller's place (instance `controller`)."""
    system = paper_system(stop_time=stop_time, step=step, fmu_dir=Path(plant_fmu).parent)
    system.components = [c if c.name == "plant" else Component("controller", bridge_fmu, parameters)
                         for c in system.components]
    return system


def run(system, folder, realtime=None):
    """Run `system` into folder/result.csv (run.json beside it), paced at `realtime` times real time when given;
    the rows read back."""
    folder.mkdir(parents=True, exist_ok=True)
    master = Master(make_plan(system))
    master.pacer = None if realtime is None else Pacer(realtime)
    master.run(folder / "result.csv")
    return read_result(folder / "result.csv")


def test_the_bridge_fmu_is_valid_and_declares_its_counters(bridge_fmu):
    assert validate_fmu(str(bridge_fmu)) == []
    from fmpy import read_model_description

    variables = {v.name: v for v in read_model_description(str(bridge_fmu)).modelVariables}
    assert all(variables[n].type == "Integer" and variables[n].causality == "output" for n in COUNTERS)
    assert variables["bind_host"].type == "String" and variables["bind_host"].start == "127.0.0.1"
    assert variables["allow_remote"].start == "false"


def test_the_wire_format_round_trips_ieee_bits_and_refuses_what_is_not_a_message():
    values = (0.1, -0.0, 5e-324, 1.7976931348623157e308, float("nan"))
    kind, step, back = wire.unpack(wire.pack(wire.STEP, 2**40, values))
    assert (kind, step) == (wire.STEP, 2**40)
    assert np.array_equal(np.array(back).view(np.int64), np.array(values).view(np.int64))
    good = wire.pack(wire.REPLY, 3, (1.0, 2.0, 3.0, 4.0))
    assert len(good) == 20 + 32 and good[:4] == b"QAUV" and good[4:6] == b"\x01\x00"  # little-endian version 1
    for bad in (good[:19], good + b"\0", b"QAUW" + good[4:], good[:4] + b"\x02\x00" + good[6:],
                good[:6] + b"\x09\x00" + good[8:]):
        assert wire.unpack(bad) is None
    assert not wire.finite(back) and wire.finite(back[:4])


def test_a_bridge_bound_elsewhere_than_loopback_is_refused_unless_allowed(plant_fmu, bridge_fmu, tmp_path):
    from qauv.errors import InitializationError

    with pytest.raises(InitializationError, match="bind_host = '0.0.0.0': not a loopback address"):
        run(bridged_system(plant_fmu, bridge_fmu, 0.1, 0.05, bind_host="0.0.0.0"), tmp_path)


@pytest.mark.parametrize("controller, parameters, options", [
    ("QAUVController", {}, []),
    pytest.param("QAUVController", {"controller_type": 2, "delta": -0.1}, ["--type", "2", "--set", "delta=-0.1"],
                 marks=pytest.mark.slow),
    pytest.param("QAUVBaseline", {}, ["--controller", "QAUVBaseline"], marks=pytest.mark.slow)])
def test_through_the_bridge_and_serve_controller_the_closed_loop_is_the_direct_ones_bit_for_bit(
        controller, parameters, options, plant_fmu, bridge_fmu, tmp_path, request):
    stop, h = 2.0, 0.01
    direct = paper_system(parameters, stop_time=stop, step=h, fmu_dir=Path(plant_fmu).parent)
    fmu = request.getfixturevalue("baseline_fmu" if controller == "QAUVBaseline" else "controller_fmu")
    direct.components = [Component(c.name, fmu, c.parameters) if c.name == "controller" else c
                         for c in direct.components]
    a = run(direct, tmp_path / "direct")
    peer, port = serve_controller(*options)
    try:
        b = run(bridged_system(plant_fmu, bridge_fmu, stop, h, peer_port=port, deadline=5.0), tmp_path / "bridged")
    finally:
        out = finish(peer)
    assert "served 1 run(s), 200 steps" in out
    common = [c for c in a.names if c in b.names]
    assert len(common) == 1 + 12 + 4 + 4  # time, the plant's states and applied thrusts, the commands F1..F4
    assert len(a.time) == len(b.time) == 201
    for column in common:
        assert np.array_equal(a[column], b[column]), column
    assert np.ptp(a["controller.F1"]) > 1  # the controller acts: equal columns are not two idle runs
    assert b["controller.applied"][-1] == 201 and b["controller.missed"][-1] == 0


@pytest.mark.skipif(sys.version_info < (3, 11), reason="libcosimpy has wheels for Python 3.11 and later only")
def test_in_libcosim_the_bridge_with_serve_controller_runs_the_loop_as_the_master_runs_the_direct_one(
        plant_fmu, controller_fmu, bridge_fmu, tmp_path):
    """The same bridge in another host: the OSP export of the bridged loop in libcosim, against the master's direct
    loop in Jacobi coupling (libcosim's), to the rounding of libcosim's times in integer nanoseconds
    (tests/cosim/test_osp.py)."""
    from qauv.cosim.formats.libcosim import run_libcosim
    from qauv.cosim.formats.osp import write_osp

    stop, h = 5.0, 0.01
    direct = paper_system(stop_time=stop, step=h, fmu_dir=Path(plant_fmu).parent)
    direct.coupling = "jacobi"
    a = run(direct, tmp_path / "direct")
    peer, port = serve_controller()
    try:
        bridged = bridged_system(plant_fmu, bridge_fmu, stop, h, peer_port=port, deadline=5.0)
        bridged.coupling = "jacobi"
        states = [f"plant.{s}" for s in ("x", "y", "z", "phi", "theta", "psi")]
        b = run_libcosim(write_osp(make_plan(bridged), tmp_path / "osp"), states + THRUSTS)
    finally:
        out = finish(peer)  # libcosim terminates the bridge: its BYE ends the peer
    assert "served 1 run(s), 500 steps" in out
    assert np.allclose(b["time"], a.time[1:], rtol=0, atol=1e-12) and len(b["time"]) == 500
    for name in states:
        assert np.max(np.abs(b[name] - a[name][1:])) < 1e-11, name  # m, rad
    for name in THRUSTS:
        assert np.max(np.abs(b[name] - a[name][1:])) < 1e-10, name  # N, of thrusts of some 10 N
    assert np.ptp(a["controller.F1"]) > 1


@pytest.mark.slow
@pytest.mark.parametrize("hold_last", [True, False])
def test_a_peer_that_sleeps_past_the_deadline_every_10th_step_has_exactly_those_steps_missed_and_held(
        hold_last, plant_fmu, bridge_fmu, tmp_path):
    deadline, h = 0.5, 0.05
    peer, port = start_peer([sys.executable, str(PEERS), "sleepy", str(1.5 * deadline)])
    try:
        rows = run(bridged_system(plant_fmu, bridge_fmu, 2.0, h, peer_port=port, deadline=deadline,
                                  hold_last=hold_last), tmp_path, realtime=1.0)
    finally:
        report = json.loads(finish(peer).splitlines()[-1])
    assert report["steps"] == 40
    pacing = json.loads((tmp_path / "run.json").read_text())["realtime"]
    # paced at real time: a missed step waits out the deadline, so it ends at least deadline - h late
    assert pacing["steps"] == 40 and pacing["overruns"] >= 4 and pacing["worst_lateness_s"] >= deadline - h
    assert rows["controller.missed"][0] == 0  # the INIT's reply came in time
    missed = np.diff(rows["controller.missed"])  # row k + 1: after step k
    assert list(np.flatnonzero(missed)) == [9, 19, 29, 39] and set(missed) == {0, 1}
    thrusts = np.column_stack([rows[c] for c in THRUSTS])
    for k in (9, 19, 29, 39):
        # the last good command held, or zero
        assert np.array_equal(thrusts[k + 1], thrusts[k] if hold_last else np.zeros(4))
        assert not np.array_equal(thrusts[k], np.zeros(4))
        assert k == 39 or not np.array_equal(thrusts[k + 2], thrusts[k + 1])  # then the peer's again
    # each late reply arrives while the bridge waits for the next step: counted, not applied
    assert (rows["controller.applied"][-1], rows["controller.wrong_step"][-1]) == (41 - 4, 3)
    assert np.isfinite(rows.data).all() and len(rows.time) == 41


@pytest.mark.slow
def test_a_hostile_peer_never_changes_an_applied_thrust_and_each_of_its_datagrams_is_counted(
        plant_fmu, bridge_fmu, tmp_path):
    stop, h = 1.0, 0.05
    honest, port = serve_controller()
    try:
        a = run(bridged_system(plant_fmu, bridge_fmu, stop, h, peer_port=port, deadline=5.0), tmp_path / "honest")
    finally:
        finish(honest)
    hostile, port = start_peer([sys.executable, str(PEERS), "hostile"])
    system = bridged_system(plant_fmu, bridge_fmu, stop, h, peer_port=port, deadline=5.0)
    try:
        b = run(system, tmp_path / "hostile")
    finally:
        report = json.loads(finish(hostile).splitlines()[-1])
    for column in [c for c in a.names if c in THRUSTS or not c.startswith("controller.")]:
        assert np.array_equal(a[column], b[column]), column
    n = 20  # steps; requests: n + 1 with the INIT
    assert {c: int(b[f"controller.{c}"][-1]) for c in COUNTERS} == {
        "applied": n + 1, "missed": 0, "malformed": 2 * (n + 1), "non_finite": n + 1, "wrong_step": n + 1,
        "duplicated": n, "foreign": 3 * (n + 1)}  # the last reply's duplicate comes after the run
    assert report["flood_received"] == 0 and report["steps"] == n
    assert bridge_lines(make_plan(system), last_row(tmp_path / "hostile" / "result.csv")) == [  # qauv run's
        "bridge controller: 21 of 21 requests answered in time, 0 missed (the last command held); refused: "
        "42 malformed, 21 non finite, 20 duplicated, 21 wrong step, 63 foreign"]


def test_the_bridges_interface_table_in_the_docs_matches_the_fmu(bridge_fmu):
    from qauv.fmus.packaging.interface_doc import with_tables

    page = Path(__file__).resolve().parents[2] / "docs" / "hardware-in-the-loop.md"
    assert with_tables(page.read_text(), [bridge_fmu]) == page.read_text(), \
        "run python -m qauv.fmus.packaging.interface_doc docs/hardware-in-the-loop.md fmus/QAUVBridge.fmu"


def test_the_standard_library_example_peer_closes_the_loop_with_its_own_law(plant_fmu, bridge_fmu, tmp_path):
    """examples/bridge_peer/peer.py, its own copy of the wire format, on the bridge's default peer port."""
    import socket

    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as probe:
        try:
            probe.bind(("127.0.0.1", 47470))
        except OSError:
            pytest.skip("port 47470, the example's, is in use")
    example = Path(__file__).resolve().parents[2] / "examples" / "bridge_peer" / "peer.py"
    peer = subprocess.Popen([sys.executable, "-I", str(example)], stderr=subprocess.PIPE, text=True)
    try:
        _wait_until_bound(47470, peer)
        rows = run(bridged_system(plant_fmu, bridge_fmu, 1.0, 0.05, deadline=5.0), tmp_path)
    finally:
        assert peer.wait(timeout=30) == 0, peer.stderr.read()  # BYE ends it
    assert rows["controller.missed"][-1] == 0 and rows["controller.applied"][-1] == 21
    u = np.concatenate([[0.0], rows["plant.u"][:-1]])  # the surge speed each command was computed on
    expected = np.clip(40.0 * (0.5 - u), -20.0, 20.0)
    for i in range(1, 5):
        assert np.array_equal(rows[f"controller.F{i}"], expected), i
    assert rows["plant.u"][-1] > 0.1  # the law drives the vehicle


def test_qauv_run_of_the_example_system_paced_prints_the_bridges_counters_and_the_pacing(
        plant_fmu, bridge_fmu, tmp_path, capsys):
    """examples/bridge_peer/system.toml (its FMU paths pointed at this session's builds) through `qauv run
    --realtime` with serve-controller as the peer: the line of the bridge's counters is its last row's."""
    from qauv.cli import main

    example = Path(__file__).resolve().parents[2] / "examples" / "bridge_peer" / "system.toml"
    text = example.read_text().replace("../../fmus/QAUVPlant.fmu", plant_fmu.as_posix())
    text = text.replace("../../fmus/QAUVBridge.fmu", bridge_fmu.as_posix())
    assert text.count(str(Path(plant_fmu).parent)) == 2
    (tmp_path / "system.toml").write_text(text)
    peer, port = serve_controller()
    try:
        code = main(["run", str(tmp_path / "system.toml"), "--stop-time", "1", "--step", "0.05", "--set",
                     f"controller.peer_port={port}", "--set", "controller.deadline=5", "--out",
                     str(tmp_path / "out"), "--realtime", "10"])
    finally:
        assert "served 1 run(s), 20 steps" in finish(peer)
    assert code == 0
    out = capsys.readouterr().out
    rows = read_result(tmp_path / "out" / "result.csv")
    assert {c: int(rows[f"controller.{c}"][-1]) for c in COUNTERS} == {
        "applied": 21, "missed": 0, "malformed": 0, "non_finite": 0, "duplicated": 0, "wrong_step": 0, "foreign": 0}
    assert ("bridge controller: 21 of 21 requests answered in time, 0 missed (the last command held); refused: "
            "0 malformed, 0 non finite, 0 duplicated, 0 wrong step, 0 foreign\n") in out
    assert "real time x10: achieved x" in out
    assert json.loads((tmp_path / "out" / "run.json").read_text())["realtime"]["steps"] == 20


def _wait_until_bound(port, process):
    """Return once something has bound UDP port `port` on loopback (`process`, which must still run)."""
    import socket
    import time

    end = time.monotonic() + 30
    while time.monotonic() < end:
        assert process.poll() is None, process.stderr.read()
        with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as probe:
            try:
                probe.bind(("127.0.0.1", port))
            except OSError:
                return
        time.sleep(0.02)
    raise AssertionError(f"nothing bound port {port}")


@pytest.mark.slow
def test_the_standalone_bridge_is_valid_and_with_no_python_on_the_machine_gives_the_normal_bridges_commands(
        bridge_fmu, standalone_fmu_dir, tmp_path_factory):
    from fmi_host import host_binary, run_c_host
    from fmpy import extract
    from other_hosts import without_python

    own = build_fmu("QAUVBridge", standalone_fmu_dir, standalone=True)
    assert validate_fmu(str(own)) == []
    host = host_binary(tmp_path_factory)
    states = {"x": 40.0, "psi": 1.5707963267948966, "u": 0.2}
    outputs = ("F1", "F2", "F3", "F4", "applied", "missed")
    runs = []
    for fmu, wrap in ((bridge_fmu, None), (own, without_python)):
        peer, port = serve_controller()
        try:
            runs.append(run_c_host(host, extract(str(fmu), unzipdir=tmp_path_factory.mktemp("bridge")), 0.0, 0.01,
                                   50, states, {"peer_port": port, "deadline": 5.0}, outputs, wrap=wrap))
        finally:
            finish(peer)
        assert runs[-1].returncode == 0, runs[-1].log
    normal, standalone = runs
    for name in outputs:
        assert np.array_equal(normal.outputs[name], standalone.outputs[name]), name
    assert normal.outputs["applied"][-1] == 51 and normal.outputs["missed"][-1] == 0
    assert np.ptp(normal.outputs["F1"]) > 0  # the peer's controller acts


def test_the_fmi3_bridge_is_valid_and_gives_the_fmi2_bridges_commands_with_serve_controller(bridge_fmu, tmp_path):
    """qauv build --fmi-version 3 builds the bridge too (docs/fmi3.md): the same peer, the same commands."""
    from fmpy import simulate_fmu

    fmi3 = build_fmu("QAUVBridge", tmp_path, fmi_version=3)
    assert validate_fmu(str(fmi3)) == []
    outputs = ["F1", "F2", "F3", "F4", "applied", "missed"]
    runs = []
    for fmu in (bridge_fmu, fmi3):
        peer, port = serve_controller()
        try:
            runs.append(simulate_fmu(str(fmu), stop_time=0.5, output_interval=0.01, output=outputs,
                                     start_values={"peer_port": port, "deadline": 5.0, "x": 40.0, "u": 0.2}))
        finally:
            assert "served 1 run(s), 50 steps" in finish(peer)
    for name in outputs:
        assert np.array_equal(runs[0][name], runs[1][name]), name
    assert runs[1]["applied"][-1] == 51 and runs[1]["missed"][-1] == 0 and np.ptp(runs[1]["F1"]) > 1


@pytest.mark.parametrize("options, message", [
    (["--bind", "0.0.0.0:0"], "bind host = '0.0.0.0': not a loopback address; pass --allow-remote"),
    (["--bind", "127.0.0.1"], "--bind '127.0.0.1': expected HOST:PORT"),
    (["--bridge", "localhost"], "--bridge 'localhost': expected an IPv4 address such as 127.0.0.1"),
    (["--set", "nope=1"], "QAUVController parameter 'nope': no such parameter"),
    (["--set", "delta=x"], "parameter delta = 'x': expected a float")])
def test_serve_controller_refuses_bad_options_in_one_line_before_it_serves(options, message, capsys):
    from qauv.cli import main

    assert main(["serve-controller", *options]) == 2
    err = capsys.readouterr().err
    assert err.startswith("qauv serve-controller: ") and message in err and err.count("\n") == 1, err


def test_ctrl_c_stops_serve_controller_with_exit_code_130_in_one_line():
    import signal

    peer, _ = serve_controller()
    peer.send_signal(signal.SIGINT)
    out, err = peer.communicate(timeout=30)
    assert peer.returncode == 130 and err == "qauv serve-controller: interrupted\n", err
