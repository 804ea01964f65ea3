"""`qauv run --mcap`: the ROS 2 recording read back with rosbags (a reader the writer does not use), its frames
(REP 103 / REP 105) against the plant's kinematics, its time stamps against result.csv, and its refusals."""
import json
import math
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

rosbags = pytest.importorskip("rosbags")
from mcap.reader import make_reader  # noqa: E402
from mcap_ros2.decoder import DecoderFactory  # noqa: E402
from rosbags.rosbag2 import Reader  # noqa: E402
from rosbags.typesys import Stores, get_types_from_msg, get_typestore  # noqa: E402

from qauv.cli import main  # noqa: E402
from qauv.cosim.engine.results import read_result  # noqa: E402
from qauv.plant.kinematics import J1  # noqa: E402
from qauv.studies.ros2.encoding import FixedLayout, encoders, with_sequence  # noqa: E402
from qauv.studies.ros2.frames import C, D, enu_quaternion, enu_vector, euler_from_enu, flu_vector  # noqa: E402
from qauv.studies.ros2.msgdefs import MSGDEFS  # noqa: E402
from qauv.studies.ros2.recording import rows_between  # noqa: E402
from qauv.studies.ros2.topics import ARROW, TOPICS  # noqa: E402

TYPESTORE = get_typestore(Stores.ROS2_HUMBLE)


def rotation(q):
    """The rotation matrix of a unit quaternion (x, y, z, w)."""
    x, y, z, w = q
    return np.array([[1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
                     [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
                     [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)]])


def wrapped(a):
    return (np.asarray(a) + np.pi) % (2 * np.pi) - np.pi


# --- frames ------------------------------------------------------------------------------------------------------

@pytest.mark.parametrize("psi, forward", [(0.0, (0, 1, 0)), (np.pi / 2, (1, 0, 0)), (np.pi, (0, -1, 0)),
                                          (-np.pi / 2, (-1, 0, 0))])
def test_heading_by_hand(psi, forward):
    """Heading north (psi = 0) points the FLU x axis along ENU +y (north), east along +x; FLU z stays up."""
    R = rotation(enu_quaternion(0.0, 0.0, psi))
    assert np.allclose(R[:, 0], forward, atol=1e-15) and np.allclose(R[:, 2], (0, 0, 1), atol=1e-15)


def test_pitch_and_roll_by_hand():
    """Nose up (theta > 0 in NED) raises FLU x; starboard down (phi > 0) raises FLU y (left)."""
    assert rotation(enu_quaternion(0.0, 0.3, 0.0))[2, 0] == pytest.approx(math.sin(0.3))
    assert rotation(enu_quaternion(0.3, 0.0, 0.0))[2, 1] == pytest.approx(math.sin(0.3))


def test_enu_rotation_is_c_r_ned_d_of_the_plants_kinematics():
    """Two routes: the quaternion's matrix and C J1(phi, theta, psi) D, with J1 from qauv.plant.kinematics."""
    rng = np.random.default_rng(3)
    for phi, theta, psi in rng.uniform((-3, -1.5, -10), (3, 1.5, 10), (50, 3)):
        expected = C @ np.array(J1(phi, theta, psi)) @ D
        assert np.allclose(rotation(enu_quaternion(phi, theta, psi)), expected, atol=1e-14)


def test_round_trip_of_the_attitude_and_vectors():
    rng = np.random.default_rng(4)
    angles = rng.uniform((-3.1, -1.5, -20), (3.1, 1.5, 20), (1000, 3))
    back = euler_from_enu(enu_quaternion(*angles.T))
    for a, b in zip(angles.T, back):
        assert np.max(np.abs(wrapped(a - b))) < 1e-12
    v = rng.normal(size=(10, 3))
    assert np.array_equal(enu_vector(enu_vector(v)), v) and np.array_equal(flu_vector(flu_vector(v)), v)
    assert np.array_equal(enu_vector(v), v @ C.T) and np.array_equal(flu_vector(v), v @ D.T)


@pytest.mark.parametrize("type_name", sorted(MSGDEFS))
def test_each_schema_defines_its_types_as_ros_2_humble_does(type_name):
    """Every type a schema defines (the message and those it uses, each once) has the constants and fields of
    rosbags' own ROS 2 Humble definitions."""
    defined = get_types_from_msg(MSGDEFS[type_name], type_name)
    assert type_name in defined
    for name, fields in defined.items():
        assert fields == TYPESTORE.fielddefs[name], name
    assert MSGDEFS[type_name].count("\nMSG: ") == len(defined) - 1, "each used type once"


# --- encoding ----------------------------------------------------------------------------------------------------

@pytest.mark.parametrize("topic", TOPICS, ids=lambda t: t.name)
def test_block_encoding_equals_mcap_ros2s_own(topic):
    """The template repeated with numpy gives, byte for byte, what mcap_ros2 encodes message by message."""
    vehicle = {"x0": 0.4, "y0": 0.2, "alpha": math.pi / 6, "F_max": 40.0, "delta": 0.1}
    rng = np.random.default_rng(5)
    columns = {name: rng.normal(size=4) for name in topic.columns}
    values = topic.values(columns, vehicle)
    kinds = topic.kinds(values.shape[1])
    values[:, [k == "f4" for k in kinds]] = values[:, [k == "f4" for k in kinds]].astype(np.float32)
    encode = encoders(topic.type, MSGDEFS[topic.type])[topic.type]
    layout = FixedLayout(encode, lambda v, s, n: topic.make(v, {"sec": s, "nanosec": n}, vehicle), kinds)
    sec, nanosec = np.array([0, 1, 7, 600]), np.array([0, 10_000_000, 999_999_999, 5])
    blocks = layout.encode(values, sec, nanosec)
    for k in range(4):
        message = topic.make(values[k].tolist(), {"sec": int(sec[k]), "nanosec": int(nanosec[k])}, vehicle)
        assert blocks[k].tobytes() == encode(message)


@pytest.mark.parametrize("frame", ["world", "w", "base_link"])
def test_a_sequence_of_fixed_messages_equals_mcap_ros2s_own(frame):
    """A nav_msgs/Path of poses from the elements' block bytes, byte for byte mcap_ros2's encoding of the whole
    message; with frame ids that put the elements at other alignments than alone too (the message encoded whole)."""
    codecs = encoders("nav_msgs/msg/Path", MSGDEFS["nav_msgs/msg/Path"])

    def make(v, sec, nanosec):
        return {"header": {"stamp": {"sec": sec, "nanosec": nanosec}, "frame_id": frame},
                "pose": {"position": dict(zip("xyz", v[:3])), "orientation": dict(zip("xyzw", v[3:]))}}

    layout = FixedLayout(codecs["geometry_msgs/PoseStamped"], make, ["f8"] * 7)
    values = np.random.default_rng(3).normal(size=(5, 7))
    sec, nanosec = np.arange(5), 1000 * np.arange(5)
    message = {"header": {"stamp": {"sec": 9, "nanosec": 8}, "frame_id": frame}}
    whole = codecs["nav_msgs/msg/Path"]({**message, "poses": [make(v.tolist(), int(a), int(b))
                                                              for v, a, b in zip(values, sec, nanosec)]})
    assert with_sequence(codecs["nav_msgs/msg/Path"], message, "poses", layout, make, values, sec, nanosec) == whole


# --- a recorded run ----------------------------------------------------------------------------------------------

@pytest.fixture(scope="module")
def recorded(tmp_path_factory, plant_fmu, controller_fmu, ocean_fmu, user_cache):
    """`qauv run --ocean --mcap` for 3 s (markers every 0.1 s)."""
    out = tmp_path_factory.mktemp("mcap")
    with pytest.MonkeyPatch.context() as mp:
        mp.setenv("QAUV_FMU_DIR", str(plant_fmu.parent))
        mp.setenv("XDG_CACHE_HOME", str(user_cache))
        assert main(["run", "--ocean", "--stop-time", "3", "--mcap", "--out", str(out)]) == 0
    return out


def messages(path):
    """{topic: [(log time ns, message)]} of an MCAP file, decoded by rosbags with its own Humble types."""
    found = {}
    with Reader(Path(path)) as reader:
        for connection, timestamp, raw in reader.messages():
            found.setdefault(connection.topic, []).append(
                (timestamp, TYPESTORE.deserialize_cdr(raw, connection.msgtype)))
    return found


def test_every_topic_decodes_and_the_sensing_topics_wait_for_their_columns(recorded):
    found = messages(recorded / "run.mcap")
    assert set(found) == {"/qauv/odometry", "/tf", "/tf_static", "/qauv/reference", "/qauv/path",
                          "/qauv/thrusters/command", "/qauv/thrusters/force", "/qauv/tracking_error",
                          "/qauv/current", "/qauv/markers"}
    with Reader(recorded / "run.mcap") as reader:
        types = {c.topic: c.msgtype for c in reader.connections}
    assert types["/qauv/odometry"] == "nav_msgs/msg/Odometry" and types["/qauv/markers"] == \
        "visualization_msgs/msg/MarkerArray"


def test_odometry_round_trips_the_state_and_stamps_match_result_csv(recorded):
    result = read_result(recorded / "result.csv")
    odometry = messages(recorded / "run.mcap")["/qauv/odometry"]
    times = np.array([t for t, _ in odometry])
    assert np.array_equal(times, np.round(result.time * 1e9).astype(np.int64)), "one message per row, its time"
    stamps = np.array([m.header.stamp.sec * 10**9 + m.header.stamp.nanosec for _, m in odometry])
    assert np.array_equal(stamps, times)
    pose = np.array([[m.pose.pose.position.x, m.pose.pose.position.y, m.pose.pose.position.z] for _, m in odometry])
    q = np.array([[getattr(m.pose.pose.orientation, a) for a in "xyzw"] for _, m in odometry])
    linear = np.array([[getattr(m.twist.twist.linear, a) for a in "xyz"] for _, m in odometry])
    angular = np.array([[getattr(m.twist.twist.angular, a) for a in "xyz"] for _, m in odometry])
    column = lambda n: result[f"plant.{n}"]  # noqa: E731
    # ENU (east, north, up) and FLU (forward, left, up): swaps and sign flips, exact
    assert np.array_equal(pose, np.column_stack([column("y"), column("x"), -column("z")]))
    assert np.array_equal(linear, np.column_stack([column("u"), -column("v"), -column("w")]))
    assert np.array_equal(angular, np.column_stack([column("p"), -column("q"), -column("r")]))
    for name, angle in zip(("phi", "theta", "psi"), euler_from_enu(q)):
        assert np.max(np.abs(wrapped(angle - column(name)))) < 1e-12, name
    assert {m.header.frame_id for _, m in odometry} == {"world"} and {m.child_frame_id for _, m in odometry} == \
        {"base_link"}


def test_the_other_topics_carry_their_columns(recorded):
    result = read_result(recorded / "result.csv")
    found = messages(recorded / "run.mcap")
    force = np.array([m.data for _, m in found["/qauv/thrusters/force"]])
    assert np.array_equal(force, np.column_stack([result[f"plant.F{i}_applied"] for i in (1, 2, 3, 4)]))
    command = np.array([m.data for _, m in found["/qauv/thrusters/command"]])
    assert np.array_equal(command, np.column_stack([result[f"controller.F{i}"] for i in (1, 2, 3, 4)]))
    error = np.array([[m.vector.x, m.vector.y, m.vector.z] for _, m in found["/qauv/tracking_error"]])
    assert np.array_equal(error, np.column_stack([result["controller.e_y"], result["controller.e_x"],
                                                  -result["controller.e_z"]]))
    current = np.array([[m.vector.x, m.vector.y, m.vector.z] for _, m in found["/qauv/current"]])
    assert np.array_equal(current, np.column_stack([result["ocean.current_east"], result["ocean.current_north"],
                                                    -result["ocean.current_down"]]))
    (_, tf_static), = found["/tf_static"]
    assert [t.child_frame_id for t in tf_static.transforms] == [f"thruster_{i}" for i in (1, 2, 3, 4)]
    # thruster 1 front-starboard (x0, y0, 0) FRD = (x0, -y0, 0) FLU, pushing along (cos a, 0, sin a) FRD
    t1 = tf_static.transforms[0].transform
    assert (t1.translation.x, t1.translation.y, t1.translation.z) == (0.4, -0.2, 0.0)
    axis = rotation([getattr(t1.rotation, a) for a in "xyzw"])[:, 0]
    assert np.allclose(axis, flu_vector((math.cos(math.pi / 6), 0, math.sin(math.pi / 6))), atol=1e-15)
    (_, path), = found["/qauv/path"]
    assert len(path.poses) == 4, "the reference every 1 s of the 3-s run"
    reference = found["/qauv/reference"]
    first = reference[0][1].pose.position
    assert (first.x, first.y, first.z) == (result["controller.y_ref"][0], result["controller.x_ref"][0],
                                           -result["controller.z_ref"][0])


def test_markers_every_tenth_of_a_second_with_thrust_arrows(recorded):
    result = read_result(recorded / "result.csv")
    markers = messages(recorded / "run.mcap")["/qauv/markers"]
    assert [t for t, _ in markers] == [k * 100_000_000 for k in range(31)]
    _, last = markers[-1]
    assert [m.id for m in last.markers] == list(range(6))
    for i, arrow in enumerate(last.markers[2:], start=1):
        F = result[f"plant.F{i}_applied"][-1]
        assert arrow.header.frame_id == f"thruster_{i}" and arrow.points[1].x == ARROW * F / 40.0
        assert arrow.color.r == pytest.approx(min(abs(F) / 40.0, 1.0), abs=1e-7)
        assert arrow.color.r + arrow.color.g == pytest.approx(1.0, abs=1e-6)


def test_the_schemas_in_the_file_decode_as_rosbags_types(recorded):
    """mcap_ros2's decoder reads the schemas the file carries: each topic's first message decodes to the same
    numbers as rosbags' own definitions give."""
    with open(recorded / "run.mcap", "rb") as f:
        reader = make_reader(f, decoder_factories=[DecoderFactory()])
        first = {}
        for schema, channel, message, decoded in reader.iter_decoded_messages():
            first.setdefault(channel.topic, (schema.name, message.data, decoded))
        metadata = {m.name: m.metadata for m in reader.iter_metadata()}
    for topic, (name, raw, decoded) in first.items():
        theirs = TYPESTORE.deserialize_cdr(raw, name)
        assert _same(decoded, theirs), topic
    info = {key: json.loads(value) for key, value in metadata["qauv.run"].items()}
    assert info["step"] == 0.01 and info["columns"][0]["name"] == "time"


def _same(ours, theirs):
    """Whether mcap_ros2's decoded message `ours` holds the values of rosbags' `theirs`, field by field (the names of
    mcap_ros2's __slots__: rosbags' dataclasses count the types' constants among their fields)."""
    if isinstance(ours, (bool, int, float, str)):
        return ours == theirs
    if isinstance(ours, (list, tuple, bytes)):
        return len(ours) == len(theirs) and all(_same(a, b) for a, b in zip(ours, theirs))
    return all(_same(getattr(ours, name), getattr(theirs, name)) for name in ours.__slots__)


def test_a_rate_thins_every_topic(tmp_path, plant_fmu, controller_fmu):
    with pytest.MonkeyPatch.context() as mp:
        mp.setenv("QAUV_FMU_DIR", str(plant_fmu.parent))
        assert main(["run", "--stop-time", "1", "--mcap", "--mcap-rate", "20", "--out", str(tmp_path)]) == 0
    found = messages(tmp_path / "run.mcap")
    assert [t for t, _ in found["/qauv/odometry"]] == [k * 50_000_000 for k in range(21)]
    assert len(found["/qauv/markers"]) == 11
    assert rows_between(0.01, 30.0) == 3 and rows_between(0.01, 1000.0) == 1


def test_a_failing_run_leaves_a_finished_recording(tmp_path, plant_fmu, capsys):
    """The plant refuses its second step: the recording holds the rows before it and reads to its end."""
    path = tmp_path / "system.toml"
    path.write_text(f'stop_time = 1.0\n[components.plant]\nfmu = "{plant_fmu}"\n'
                    "parameters = { theta_init = 1.5, q_init = 5.0 }\n[output]\nmcap = true\n")
    assert main(["run", str(path), "--out", str(tmp_path / "out")]) == 1
    found = messages(tmp_path / "out" / "run.mcap")
    assert [t for t, _ in found["/qauv/odometry"]] == [0, 10_000_000]
    assert "/qauv/reference" not in found, "no controller: no reference columns"


@pytest.mark.parametrize("arguments, message", [
    (["--mcap-rate", "0"], "--mcap-rate 0.0: expected a finite number > 0"),
    (["--animate", "--animate-speed", "-1"], "--animate-speed -1.0: expected a finite number > 0"),
    (["--animate", "--animate-fps", "nan"], "--animate-fps nan: expected a finite number > 0"),
])
def test_bad_rates_are_refused_in_one_line(tmp_path, capsys, arguments, message):
    assert main(["run", "--mcap", *arguments, "--out", str(tmp_path)]) == 2
    assert capsys.readouterr().err.strip() == f"qauv run: {message}"
    assert not (tmp_path / "result.csv").exists()


def test_an_unknown_output_key_and_an_unwritable_folder_are_refused(tmp_path, plant_fmu, capsys):
    path = tmp_path / "system.toml"
    path.write_text(f'[components.plant]\nfmu = "{plant_fmu}"\n[output]\nmcaps = true\n')
    assert main(["run", str(path), "--out", str(tmp_path / "out")]) == 2
    err = capsys.readouterr().err.strip()
    assert err == f"qauv run: {path} [output]: unknown key 'mcaps'; did you mean 'mcap'?; expected one of animate, " \
                  "animate_fps, animate_speed, mcap, mcap_rate", err
    path.write_text(f'[components.plant]\nfmu = "{plant_fmu}"\n[output]\nmcap = 1\n')
    assert main(["run", str(path), "--out", str(tmp_path / "out")]) == 2
    assert capsys.readouterr().err.strip().endswith("[output] mcap = 1: expected true or false")
    (tmp_path / "file").write_text("")
    assert main(["run", "--mcap", "--out", str(tmp_path / "file" / "out")]) == 2
    assert "is a file, expected a folder" in capsys.readouterr().err


def test_a_sweep_spec_keeps_each_cases_recording(tmp_path, plant_fmu, controller_fmu):
    """mcap = true in a spec: a kept case writes run.mcap (qauv.studies.campaigns.case_run); refused without kept
    cases."""
    from qauv.errors import ConfigurationError
    from qauv.studies.campaigns.case_run import run_case
    from qauv.studies.campaigns.sweep_spec import parse_spec, spec_toml
    from qauv.studies.scenario import paper_system

    grid = {"grid": {"controller.k_phi": [1.0]}}
    spec = parse_spec({"keep": "failed", "mcap": True, **grid})
    assert spec.mcap and "mcap = true" in spec_toml(spec) and "mcap" not in spec_toml(parse_spec(grid))
    with pytest.raises(ConfigurationError, match="mcap = true with keep = 'none'"):
        parse_spec({"mcap": True, **grid})
    with pytest.raises(ConfigurationError, match="mcap = 'yes': expected true or false"):
        parse_spec({"keep": "all", "mcap": "yes", **grid})
    outcome = run_case(paper_system(fmu_dir=plant_fmu.parent, stop_time=0.5), tmp_path, 0.1, mcap=True)
    assert outcome["status"] == "ok"
    odometry = messages(tmp_path / "run.mcap")["/qauv/odometry"]
    assert [t for t, _ in odometry] == [k * 10_000_000 for k in range(51)]


def test_the_foxglove_layout_names_topics_the_recording_writes():
    layout = json.loads((Path(__file__).parents[2] / "docs" / "foxglove-layout.json").read_text())
    named = set()
    for config in layout["configById"].values():
        named |= set(config.get("topics", {}))
        named |= {p["value"].split(".")[0] for p in config.get("paths", [])}
        named |= {config["topicPath"]} if "topicPath" in config else set()
    assert named and named <= {t.name for t in TOPICS} | {"/qauv/path", "/tf_static"}, named
    assert set(json.dumps(layout["layout"]).split('"')) >= set(layout["configById"]), "every panel is placed"


def test_the_sensing_topics_from_their_columns(tmp_path):
    """A run with the sensing loop's columns (`qauv run --sensing`'s names, random values) gets the IMU, DVL,
    pressure and estimate topics, in FLU and ENU, decoded by rosbags; the estimate's variances (its standard
    deviations squared) on its covariances' diagonals, north and east swapped."""
    from qauv.studies.ros2.topics import DVL, ESTIMATE, ESTIMATE_STD, IMU, PRESSURE, STATE
    from qauv.studies.ros2.writer import Recording

    names = ["time", *STATE, *IMU, *DVL, *PRESSURE, *ESTIMATE, *ESTIMATE_STD]
    rng = np.random.default_rng(8)
    rows = rng.normal(size=(5, len(names)))
    rows[:, 0] = 0.01 * np.arange(5)
    column = dict(zip(names, rows.T))
    with open(tmp_path / "run.mcap", "wb") as out:
        recording = Recording(out, {"names": names, "info": {"step": 0.01}, "every": 1, "vehicle": None,
                                    "path": [], "step": 0.01})
        recording.write(rows)
        recording.finish()
    found = messages(tmp_path / "run.mcap")
    assert set(found) == {"/qauv/odometry", "/tf", "/qauv/imu", "/qauv/dvl", "/qauv/pressure",
                          "/qauv/estimate/odometry"}
    assert all(len(m) == 5 for m in found.values())
    frd = lambda names: np.column_stack([column[n] for n in names]) * (1, -1, -1)  # noqa: E731
    imu = found["/qauv/imu"]
    assert np.array_equal([[getattr(m.angular_velocity, a) for a in "xyz"] for _, m in imu], frd(IMU[:3]))
    assert np.array_equal([[getattr(m.linear_acceleration, a) for a in "xyz"] for _, m in imu], frd(IMU[3:]))
    assert {m.orientation_covariance[0] for _, m in imu} == {-1.0} and {m.header.frame_id for _, m in imu} == \
        {"base_link"}
    assert np.array_equal([[getattr(m.twist.twist.linear, a) for a in "xyz"] for _, m in found["/qauv/dvl"]],
                          frd(DVL))
    assert np.array_equal([m.fluid_pressure for _, m in found["/qauv/pressure"]],
                          101325.0 + 1025.0 * 9.81 * column["sensors.depth"])
    estimate = found["/qauv/estimate/odometry"]
    assert np.array_equal([[m.pose.pose.position.x, m.pose.pose.position.y] for _, m in estimate],
                          np.column_stack([column["navigation.y"], column["navigation.x"]]))
    pose = np.array([np.diag(np.reshape(m.pose.covariance, (6, 6))) for _, m in estimate])
    twist = np.array([np.diag(np.reshape(m.twist.covariance, (6, 6))) for _, m in estimate])
    variance = lambda *n: np.column_stack([column[f"navigation.std_{a}"] ** 2 for a in n])  # noqa: E731
    assert np.array_equal(pose, variance("y", "x", "z", "phi", "theta", "psi"))
    assert np.array_equal(twist, variance("u", "v", "w", "p", "q", "r"))
    assert np.count_nonzero([m.pose.covariance for _, m in estimate]) == 5 * 6


def test_ros_roll_pitch_yaw_are_phi_minus_theta_and_a_quarter_turn_less_psi():
    """The ROS Euler angles (fixed axes X, Y, Z of ENU: R = Rz(yaw) Ry(pitch) Rx(roll)) of the converted attitude:
    roll = phi, pitch = -theta, yaw = pi/2 - psi, which is why the estimate's attitude variances carry over."""
    rng = np.random.default_rng(9)
    for phi, theta, psi in rng.uniform((-3, -1.5, -10), (3, 1.5, 10), (50, 3)):
        R = rotation(enu_quaternion(phi, theta, psi))
        roll, pitch, yaw = math.atan2(R[2, 1], R[2, 2]), -math.asin(R[2, 0]), math.atan2(R[1, 0], R[0, 0])
        assert np.allclose(wrapped(np.array([roll, pitch, yaw]) - (phi, -theta, np.pi / 2 - psi)), 0, atol=1e-12)


@pytest.mark.skipif(not hasattr(os, "killpg"), reason="sends SIGINT to a process group")
def test_ctrl_c_leaves_a_finished_recording_of_every_row(tmp_path, plant_fmu, controller_fmu):
    """SIGINT to the command's process group, as Ctrl-C sends it: the run stops between two chunks of steps, and
    run.mcap is finished with one odometry message per row of result.csv."""
    env = {**os.environ, "QAUV_FMU_DIR": str(plant_fmu.parent)}
    run = subprocess.Popen([sys.executable, "-m", "qauv.cli", "run", "--stop-time", "6000", "--mcap", "--out",
                            str(tmp_path)], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=env,
                           start_new_session=True)
    deadline = time.monotonic() + 120
    while not ((tmp_path / "run.mcap").exists() and (tmp_path / "run.mcap").stat().st_size > 2_000_000):
        assert run.poll() is None and time.monotonic() < deadline, "the run did not get under way"
        time.sleep(0.05)
    os.killpg(run.pid, signal.SIGINT)
    _, err = run.communicate(timeout=60)
    assert run.returncode == 130 and err.strip().splitlines() == ["qauv run: interrupted"], err
    times = read_result(tmp_path / "result.csv").time
    odometry = [t for t, _ in messages(tmp_path / "run.mcap")["/qauv/odometry"]]
    assert 2000 <= len(times) < 600_000 and odometry == np.round(times * 1e9).astype(np.int64).tolist()


def test_once_written_topics_are_offered_transient_local(recorded):
    """The QoS that `ros2 bag play` offers, from each channel's offered_qos_profiles (as rosbags parses them):
    /tf_static and /qauv/path, written once, transient local; the streams volatile; all reliable."""
    from rosbags.interfaces import QosDurability, QosReliability

    with Reader(recorded / "run.mcap") as reader:
        qos = {c.topic: c.ext.offered_qos_profiles for c in reader.connections}
    assert all(len(q) == 1 and q[0].reliability == QosReliability.RELIABLE for q in qos.values())
    latched = {topic for topic, q in qos.items() if q[0].durability == QosDurability.TRANSIENT_LOCAL}
    assert latched == {"/tf_static", "/qauv/path"}
    assert {q[0].durability for topic, q in qos.items() if topic not in latched} == {QosDurability.VOLATILE}


def test_a_sensing_run_records_its_own_sensor_columns(tmp_path, plant_fmu, controller_fmu, sensors_fmu,
                                                      navigation_fmu, user_cache, monkeypatch):
    """`qauv run --sensing --mcap`: the sensing topics of the real loop's columns, at result.csv's stamps: the
    pressure from the depth sensor's reading, the IMU's rates in FLU, the estimate's position in ENU."""
    monkeypatch.setenv("QAUV_FMU_DIR", str(plant_fmu.parent))
    assert main(["run", "--sensing", "--stop-time", "1", "--mcap", "--out", str(tmp_path)]) == 0
    result = read_result(tmp_path / "result.csv")
    found = messages(tmp_path / "run.mcap")
    stamps = np.round(result.time * 1e9).astype(np.int64)
    for topic in ("/qauv/pressure", "/qauv/imu", "/qauv/dvl", "/qauv/estimate/odometry"):
        assert [t for t, _ in found[topic]] == stamps.tolist(), topic
    pressure = [m.fluid_pressure for _, m in found["/qauv/pressure"]]
    assert np.array_equal(pressure, 101325.0 + 1025.0 * 9.81 * result["sensors.depth"])
    assert np.array_equal([m.angular_velocity.z for _, m in found["/qauv/imu"]], -result["sensors.gyro_r"])
    east_north = [[m.pose.pose.position.x, m.pose.pose.position.y] for _, m in found["/qauv/estimate/odometry"]]
    assert np.array_equal(east_north, np.column_stack([result["navigation.y"], result["navigation.x"]]))
    from qauv.sensors.parameters import SensorParameters

    sensor = SensorParameters()
    error = np.abs(result["sensors.depth"] - result["plant.z"]).max()
    held = np.abs(result["plant.w"]).max() * sensor.depth_period  # the reading is held between its samples
    assert 0 < error < 5 * sensor.depth_std + sensor.depth_resolution / 2 + held, "a noisy reading of the depth"
