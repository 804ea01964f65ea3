"""`qauv run --mcap`: DIR/run.mcap, the run as a ROS 2 recording (docs/ros2.md), written beside the simulation.

`McapSink` is an observer of the master (qauv.cosim.engine.master.Master.run):
it starts this module as a process (`python -m qauv.studies.ros2.recording
PATH`) and feeds it the run's row blocks through a pipe, as result.csv's
writer is fed (qauv.cosim.engine.result_writers.SinkProcess). The process writes
the topics of qauv.studies.ros2.topics whose columns the run has, a block
of rows at a time (qauv.studies.ros2.blocks), in zstd-compressed chunks of
about 1 MiB: a chunk is on disk at the end of the block that fills it, and
the file is finished (its summary and footer written) when
the input ends, which the master makes happen at the stop time, on an
FMU's failure and on Ctrl-C. Time stamps (header stamps and log times) are
the simulation times of the rows in ns. The run's run.json content, as at its
start, is the MCAP metadata record `qauv.run`.

Rates: every `every`-th row of the run (1: every communication point); the
markers at most every `MARKER_PERIOD` s, because the 3-D view needs no more
and they are the largest messages.
"""
import json
import struct
import sys

import numpy as np

from qauv.cosim.engine.csv_sink import FRAME, FULL_EXIT  # not result_writers: the writer process needs no more
from qauv.errors import ConfigurationError, output_failure

#: Seconds between two /qauv/markers messages at least.
MARKER_PERIOD = 0.1
#: Uncompressed bytes of a chunk.
CHUNK_BYTES = 1 << 20
#: How the process's setup (JSON) is framed: its length first.
SETUP = struct.Struct("<Q")


def rows_between(step, rate):
    """How many rows of a run of communication step `step` (s) lie between two recorded ones at `rate` (Hz; None:
    every row)."""
    if rate is None:
        return 1
    if not (np.isfinite(rate) and rate > 0):
        raise ConfigurationError(f"--mcap-rate {rate!r}: expected a rate in Hz > 0")
    return max(1, int(round(1.0 / (rate * step))))


def vehicle_geometry(plan):
    """{x0, y0, alpha, F_max, delta} of the plan's instances `plant` (and `controller`: delta), or None without a
    plant; lengths in m, alpha in rad, F_max in N."""
    names = [i.name for i in plan.instances]
    if "plant" not in names:
        return None
    plant = plan.instance("plant")
    try:
        geometry = {n: float(plant.parameter_value(n)) for n in ("x0", "y0", "alpha", "F_max")}
    except KeyError:
        return None
    from qauv.controller.gains import ControllerGains

    controller = plan.instance("controller") if "controller" in names else None
    geometry["delta"] = float(controller.parameter_value("delta")) if controller is not None and \
        "delta" in controller.variables else ControllerGains().delta
    return geometry


def reference_path(plan, period=1.0):
    """[(x, y, z)] in NED (m): the scenario's reference trajectory every `period` s of the plan's run, or [] when the
    system has none that the study knows (qauv.studies.scenario.scenario_reference)."""
    from qauv.studies.scenario import scenario_reference

    try:
        reference = scenario_reference(plan)
    except (ConfigurationError, KeyError):
        return []
    times = np.arange(plan.start_time, plan.stop_time + period / 2, period)
    return [tuple(float(v) for v in reference(t)[:3]) for t in times]


def offered_qos(latched):
    """The channel metadata `offered_qos_profiles` of rosbag2 (YAML, Humble's integer form): reliable, and volatile
    or, `latched`, transient local, so that `ros2 bag play` offers /tf_static and /qauv/path, written once, to
    subscribers that join later (RViz's tf listener asks for transient local on /tf_static)."""
    forever = "\n    sec: 2147483647\n    nsec: 4294967295"
    return (f"- history: 3\n  depth: 0\n  reliability: 1\n  durability: {1 if latched else 2}\n"
            f"  deadline:{forever}\n  lifespan:{forever}\n  liveliness: 1\n"
            f"  liveliness_lease_duration:{forever}\n  avoid_ros_namespace_conventions: false")


class McapSink:
    """An observer factory of Master.run that writes `path` (run.mcap): sink(columns) starts the writer process.

    Parameters
    ----------
    path : pathlib.Path
        The MCAP file.
    every : int
        Record every `every`-th row (rows_between).
    vehicle : dict or None
        vehicle_geometry(plan): the thruster frames and markers need it.
    path_points : list
        reference_path(plan): /qauv/path.
    """

    def __init__(self, path, every=1, vehicle=None, path_points=()):
        self.path, self.every, self.vehicle, self.path_points = path, every, vehicle, list(path_points)

    def __call__(self, columns):
        from qauv.cosim.engine.result_writers import SinkProcess

        self.path.parent.mkdir(parents=True, exist_ok=True)
        setup = json.dumps({"names": list(columns.names), "info": columns.info, "every": self.every,
                            "vehicle": self.vehicle, "path": self.path_points,
                            "step": columns.info.get("step")}).encode()
        return SinkProcess([sys.executable, "-m", "qauv.studies.ros2.recording", str(self.path)], self.path,
                           SETUP.pack(len(setup)) + setup)


class Recording:
    """The writer process's side: an open MCAP file, its channels, and the rows recorded so far."""

    def __init__(self, out, setup):
        from qauv.studies.ros2.blocks import BlockWriter
        from qauv.studies.ros2.topics import present

        self.names = setup["names"]
        self.index = {name: j for j, name in enumerate(self.names)}
        self.vehicle = setup["vehicle"]
        self.every = int(setup["every"])
        step = setup["step"] or MARKER_PERIOD
        self.marker_every = self.every * max(1, int(round(MARKER_PERIOD / (step * self.every))))
        self.writer = BlockWriter(out, chunk_size=CHUNK_BYTES, profile="ros2", library="qauv-fmi")
        self.writer.add_metadata("qauv.run", {key: json.dumps(value) for key, value in setup["info"].items()})
        self.schemas, self.encoders = {}, {}
        self.topics = [(topic, self._channel(topic.name, topic.type)) for topic in present(self.names, self.vehicle)]
        self.layouts = {}
        self.rows = 0
        self.first = setup["path"], None  # written with the first row's stamp: /qauv/path and /tf_static

    def _channel(self, topic, type_name, latched=False):
        """The channel id of `topic` (its schema registered once per type), with the QoS a recorder would have
        stored (offered_qos; `latched`: transient local, for a topic written once)."""
        from qauv.studies.ros2.encoding import encoders
        from qauv.studies.ros2.msgdefs import MSGDEFS

        if type_name not in self.schemas:
            self.schemas[type_name] = self.writer.register_schema(type_name, "ros2msg", MSGDEFS[type_name].encode())
            self.encoders.update(encoders(type_name, MSGDEFS[type_name]))  # its own and its fields' types
        return self.writer.register_channel(topic, "cdr", self.schemas[type_name],
                                            {"offered_qos_profiles": offered_qos(latched)})

    def _add_once(self, channel, ns, data):
        """One message at log time ns."""
        self.writer.add_rows([ns], [(channel, len(data), lambda out: np.copyto(out, np.frombuffer(data, np.uint8)))])

    def _once(self, ns, stamp):
        """/tf_static (base_link -> each thruster) and /qauv/path (the reference, once) at the first row."""
        from qauv.studies.ros2.encoding import FixedLayout, with_sequence
        from qauv.studies.ros2.frames import enu_quaternion, enu_vector
        from qauv.studies.ros2.topics import BODY, WORLD, pose_stamped, thruster_frames

        if self.vehicle is not None:
            transforms = [{"header": {"stamp": stamp, "frame_id": BODY}, "child_frame_id": frame,
                           "transform": {"translation": dict(zip("xyz", map(float, position))),
                                         "rotation": dict(zip("xyzw", map(float, q)))}}
                          for frame, position, q in thruster_frames(self.vehicle)]
            channel = self._channel("/tf_static", "tf2_msgs/msg/TFMessage", latched=True)
            self._add_once(channel, ns, self.encoders["tf2_msgs/msg/TFMessage"]({"transforms": transforms}))
        points = np.array(self.first[0], dtype=float).reshape(-1, 3)
        if len(points):
            heading = np.arctan2(*np.gradient(points[:, :2], axis=0)[:, ::-1].T) if len(points) > 1 else [0.0]
            values = np.column_stack([enu_vector(points), enu_quaternion(0.0, 0.0, np.asarray(heading))])
            channel = self._channel("/qauv/path", "nav_msgs/msg/Path", latched=True)

            def make(v, sec, nanosec):
                return pose_stamped(v, {"sec": sec, "nanosec": nanosec})

            layout = FixedLayout(self.encoders["geometry_msgs/PoseStamped"], make, ["f8"] * 7)
            sec, nanosec = np.full(len(values), stamp["sec"]), np.full(len(values), stamp["nanosec"])
            self._add_once(channel, ns, with_sequence(self.encoders["nav_msgs/msg/Path"],
                                                      {"header": {"stamp": stamp, "frame_id": WORLD}}, "poses",
                                                      layout, make, values, sec, nanosec))

    def write(self, rows):
        """Record the rows of a block that fall on the recording's rate."""
        from qauv.studies.ros2.encoding import FixedLayout

        counts = self.rows + np.arange(len(rows))
        self.rows += len(rows)
        chosen = counts % self.every == 0
        rows, counts = rows[chosen], counts[chosen]
        if not len(rows):
            return
        ns = np.round(rows[:, 0] * 1e9).astype(np.int64)
        if ns[0] < 0:
            raise ValueError(f"time {rows[0, 0]!r} s: a recording's time stamps start at 0 s or later")
        sec, nanosec = ns // 1_000_000_000, ns % 1_000_000_000
        if self.first[1] is None:
            self._once(int(ns[0]), {"sec": int(sec[0]), "nanosec": int(nanosec[0])})
            self.first = (), True
        columns = {name: rows[:, j] for name, j in self.index.items()}
        dense, sparse = [], []
        for topic, channel in self.topics:
            values = np.ascontiguousarray(topic.values(columns, self.vehicle), dtype=np.float64)
            if topic.name not in self.layouts:
                make = (lambda t: lambda v, s, n: t.make(v, {"sec": s, "nanosec": n}, self.vehicle))(topic)
                self.layouts[topic.name] = FixedLayout(self.encoders[topic.type], make, topic.kinds(values.shape[1]))
            layout = self.layouts[topic.name]
            if topic.markers:
                chosen = np.flatnonzero(counts % self.marker_every == 0)
                sparse.append((channel, chosen, layout.encode(values[chosen], sec[chosen], nanosec[chosen])))
            else:
                dense.append((channel, layout.size, lambda out, v=values, e=layout.encode: e(v, sec, nanosec, out)))
        self.writer.add_rows(ns, dense, sparse)

    def finish(self):
        """Write the last chunk, the summary and the footer."""
        self.writer.finish()


def main(path):
    """The writer process: the setup, then row blocks on stdin, into the MCAP file `path`; finished at the end of
    its input, also after an error in a block. A file that cannot be written (full, or not this user's to write)
    ends it with one line on stderr and csv_sink.FULL_EXIT, which SinkProcess.close raises as an OutputError."""
    source = sys.stdin.buffer
    (size,) = SETUP.unpack(source.read(SETUP.size))
    setup = json.loads(source.read(size))
    try:
        with open(path, "wb") as out:
            _record(source, Recording(out, setup), len(setup["names"]))
    except OSError as error:
        line = output_failure(error, path)
        if line is None:
            raise
        print(line, file=sys.stderr)
        sys.exit(FULL_EXIT)


def _record(source, recording, width):
    """Row blocks of `width` columns from `source` (FRAME-framed) into `recording`, finished at the end."""
    try:
        while True:
            header = source.read(FRAME.size)
            if len(header) < FRAME.size:
                break
            n, n_text = FRAME.unpack(header)
            data = source.read(8 * n * width)
            source.read(n_text)
            if len(data) < 8 * n * width:
                break
            recording.write(np.frombuffer(data, dtype=np.float64).reshape(n, width))
    finally:
        recording.finish()


if __name__ == "__main__":
    main(sys.argv[1])
