"""QAUVBridge.fmu (docs/hardware-in-the-loop.md): a valid FMU whose closed loop with `qauv serve-controller` in a
second process, over real UDP sockets on loopback, gives the direct closed loop's result.csv bit for bit; a peer
that misses deadlines and a hostile peer are counted and never change an applied thrust."""
import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from fmpy.validation import validate_fmu

from qauv.cosim.engine.master import run_system
from qauv.cosim.engine.system import Component
from qauv.fmus.packaging.build import build_fmu
from qauv.fmus.slaves import wire
from qauv.fmus.slaves.qauv_bridge import COUNTERS
from qauv.studies.scenario import paper_system

PEERS = Path(__file__).resolve().parent / "bridge_peers.py"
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


def read(path):
    return pd.read_csv(path, float_precision="round_trip")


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
        run_system(bridged_system(plant_fmu, bridge_fmu, 0.1, 0.05, bind_host="0.0.0.0"), tmp_path / "r.csv")


def test_through_the_bridge_and_serve_controller_the_closed_loop_is_the_direct_ones_bit_for_bit(
        plant_fmu, controller_fmu, bridge_fmu, tmp_path):
    stop, h = 2.0, 0.01
    direct = paper_system(stop_time=stop, step=h, fmu_dir=Path(plant_fmu).parent)
    run_system(direct, tmp_path / "direct.csv")
    peer, port = serve_controller()
    try:
        run_system(bridged_system(plant_fmu, bridge_fmu, stop, h, peer_port=port, deadline=5.0),
                   tmp_path / "bridged.csv")
    finally:
        out = finish(peer)
    assert "served 1 run(s), 200 steps" in out
    a, b = read(tmp_path / "direct.csv"), read(tmp_path / "bridged.csv")
    common = [c for c in a.columns if c in b.columns]
    assert len(common) == 1 + 12 + 4 + 4  # time, the plant's states and applied thrusts, the commands F1..F4
    assert len(a) == len(b) == 201
    for column in common:
        assert np.array_equal(a[column].to_numpy(), b[column].to_numpy()), column
    assert np.ptp(a["controller.F1"]) > 1  # the controller acts: equal columns are not two idle runs
    assert b["controller.applied"].iloc[-1] == 201 and b["controller.missed"].iloc[-1] == 0


@pytest.mark.slow
def test_a_peer_that_sleeps_past_the_deadline_every_10th_step_has_exactly_those_steps_missed_and_held(
        plant_fmu, bridge_fmu, tmp_path):
    deadline = 0.2
    peer, port = start_peer([sys.executable, str(PEERS), "sleepy", str(1.5 * deadline)])
    try:
        run_system(bridged_system(plant_fmu, bridge_fmu, 2.0, 0.05, peer_port=port, deadline=deadline),
                   tmp_path / "r.csv")
    finally:
        report = json.loads(finish(peer).splitlines()[-1])
    assert report["steps"] == 40
    rows = read(tmp_path / "r.csv")
    missed = np.diff(rows["controller.missed"].to_numpy())  # row k + 1: after step k
    assert list(np.flatnonzero(missed)) == [9, 19, 29, 39] and set(missed) == {0, 1}
    thrusts = rows[THRUSTS].to_numpy()
    for k in (9, 19, 29, 39):
        assert np.array_equal(thrusts[k + 1], thrusts[k])  # the last good command held
        assert k == 39 or not np.array_equal(thrusts[k + 2], thrusts[k + 1])  # then the peer's again
    last = rows.iloc[-1]
    # each late reply arrives while the bridge waits for the next step: counted, not applied
    assert (last["controller.applied"], last["controller.wrong_step"]) == (41 - 4, 3)
    assert np.isfinite(rows.filter(like="plant.").to_numpy()).all()


@pytest.mark.slow
def test_a_hostile_peer_never_changes_an_applied_thrust_and_each_of_its_datagrams_is_counted(
        plant_fmu, bridge_fmu, tmp_path):
    stop, h = 1.0, 0.05
    honest, port = serve_controller()
    try:
        run_system(bridged_system(plant_fmu, bridge_fmu, stop, h, peer_port=port, deadline=5.0), tmp_path / "h.csv")
    finally:
        finish(honest)
    hostile, port = start_peer([sys.executable, str(PEERS), "hostile"])
    try:
        run_system(bridged_system(plant_fmu, bridge_fmu, stop, h, peer_port=port, deadline=5.0), tmp_path / "x.csv")
    finally:
        report = json.loads(finish(hostile).splitlines()[-1])
    a, b = read(tmp_path / "h.csv"), read(tmp_path / "x.csv")
    for column in [c for c in a.columns if c in THRUSTS or not c.startswith("controller.")]:
        assert np.array_equal(a[column].to_numpy(), b[column].to_numpy()), column
    n = 20  # steps; requests: n + 1 with the INIT
    assert dict(b.iloc[-1][[f"controller.{c}" for c in COUNTERS]].rename(lambda c: c.split(".")[1])) == {
        "applied": n + 1, "missed": 0, "malformed": 2 * (n + 1), "non_finite": n + 1, "wrong_step": n + 1,
        "duplicated": n, "foreign": 3 * (n + 1)}  # the last reply's duplicate comes after the run
    assert report["flood_received"] == 0 and report["steps"] == n
