"""The writer process of `qauv run --mcap` (qauv.studies.ros2.recording.McapSink): the run's rows into DIR/run.mcap.

`main(PATH)` runs as a writer process (qauv.cosim.engine.result_writers.SinkProcess): its setup (JSON,
framed by SETUP) and then the run's row blocks on its stdin, as result.csv's writer
takes them (qauv.cosim.engine.csv_sink). It writes the topics of
qauv.studies.ros2.topics whose columns the run has, a block of rows at a
time (qauv.studies.ros2.blocks), in zstd-compressed chunks of CHUNK_BYTES:
a chunk is on disk at the end of the block that fills it, and the file is
finished (its summary and footer written) when the input ends. Time stamps
(header stamps and log times) are the simulation times of the rows in ns.
The markers are written at most every `MARKER_PERIOD` s, because the 3-D
view needs no more and they are the largest messages.
"""
from __future__ import annotations

import json
import sys
from typing import IO, TYPE_CHECKING, Any

import numpy as np

from qauv.cosim.engine.csv_sink import FRAME, FULL_EXIT, ReadAhead  # not result_writers: this process needs no more
from qauv.errors import output_failure
from qauv.studies.ros2 import SETUP
from qauv.studies.ros2.blocks import BlockWriter
from qauv.studies.ros2.encoding import FixedLayout, encoders, with_sequence
from qauv.studies.ros2.frames import enu_quaternion, enu_vector
from qauv.studies.ros2.msgdefs import MSGDEFS
from qauv.studies.ros2.topics import BODY, WORLD, pose_stamped, present, thruster_frames

if TYPE_CHECKING:
    from collections.abc import Sequence

    from numpy.typing import NDArray

    from qauv.studies.ros2.encoding import Encode
    from qauv.studies.ros2.topics import Columns, Message, Topic

#: Seconds between two /qauv/markers messages at least.
MARKER_PERIOD = 0.1
#: Uncompressed bytes of a chunk.
CHUNK_BYTES = 1 << 20


def offered_qos(latched: bool) -> str:
    """The channel metadata `offered_qos_profiles` of rosbag2 (YAML, Humble's integer form): reliable, and volatile
    or, `latched`, transient local, so that `ros2 bag play` offers /tf_static and /qauv/path, written once, to
    subscribers that join later (RViz's tf listener asks for transient local on /tf_static)."""
    forever = "\n    sec: 2147483647\n    nsec: 4294967295"
    return (f"- history: 3\n  depth: 0\n  reliability: 1\n  durability: {1 if latched else 2}\n"
            f"  deadline:{forever}\n  lifespan:{forever}\n  liveliness: 1\n"
            f"  liveliness_lease_duration:{forever}\n  avoid_ros_namespace_conventions: false")


class Recording:
    """The writer process's side: an open MCAP file, its channels, and the rows recorded so far."""

    def __init__(self, out: IO[bytes], setup: dict[str, Any]) -> None:
        self.names = setup["names"]
        self.index = {name: j for j, name in enumerate(self.names)}
        self.vehicle = setup["vehicle"]
        self.every = int(setup["every"])
        step = setup["step"] or MARKER_PERIOD
        self.marker_every = self.every * max(1, int(round(MARKER_PERIOD / (step * self.every))))
        self.writer = BlockWriter(out, chunk_size=CHUNK_BYTES, profile="ros2", library="qauv-fmi")
        self.writer.add_metadata("qauv.run", {key: json.dumps(value) for key, value in setup["info"].items()})
        self.schemas: dict[str, int] = {}
        self.encoders: dict[str, Encode] = {}
        self.topics: list[tuple[Topic, int]] = [(topic, self._channel(topic.name, topic.type))
                                                for topic in present(self.names, self.vehicle)]
        self.layouts: dict[str, FixedLayout] = {}
        self.rows = 0
        # written with the first row's stamp: /qauv/path and /tf_static
        self.first: tuple[Sequence[Sequence[float]], bool | None] = setup["path"], None

    def _channel(self, topic: str, type_name: str, latched: bool = False) -> int:
        """The channel id of `topic` (its schema registered once per type), with the QoS a recorder would have
        stored (offered_qos; `latched`: transient local, for a topic written once)."""
        if type_name not in self.schemas:
            self.schemas[type_name] = self.writer.register_schema(type_name, "ros2msg", MSGDEFS[type_name].encode())
            self.encoders.update(encoders(type_name, MSGDEFS[type_name]))  # its own and its fields' types
        return self.writer.register_channel(topic, "cdr", self.schemas[type_name],
                                            {"offered_qos_profiles": offered_qos(latched)})

    def _add_once(self, channel: int, ns: int, data: bytes) -> None:
        """One message at log time ns."""
        self.writer.add_rows([ns], [(channel, len(data), lambda out: np.copyto(out, np.frombuffer(data, np.uint8)))])

    def _once(self, ns: int, stamp: dict[str, int]) -> None:
        """/tf_static (base_link -> each thruster) and /qauv/path (the reference, once) at the first row."""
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

            def make(v: list[float], sec: int, nanosec: int) -> Message:
                return pose_stamped(v, {"sec": sec, "nanosec": nanosec})

            layout = FixedLayout(self.encoders["geometry_msgs/PoseStamped"], make, ["f8"] * 7)
            sec, nanosec = np.full(len(values), stamp["sec"]), np.full(len(values), stamp["nanosec"])
            self._add_once(channel, ns, with_sequence(self.encoders["nav_msgs/msg/Path"],
                                                      {"header": {"stamp": stamp, "frame_id": WORLD}}, "poses",
                                                      layout, make, values, sec, nanosec))

    def write(self, rows: NDArray[np.float64]) -> None:
        """Record the rows of a block that fall on the recording's rate."""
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
        columns: Columns = {name: rows[:, j] for name, j in self.index.items()}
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

    def finish(self) -> None:
        """Write the last chunk, the summary and the footer."""
        self.writer.finish()


def main(path: str) -> None:
    """The writer process: the setup, then row blocks on stdin, into the MCAP file `path`; finished at the end of
    its input, also after an error in a block. A file that cannot be written (full, or not this user's to write)
    ends it with one line on stderr and csv_sink.FULL_EXIT, which SinkProcess.close raises as an OutputError."""
    source = ReadAhead(sys.stdin.fileno())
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


def _record(source: ReadAhead, recording: Recording, width: int) -> None:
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

