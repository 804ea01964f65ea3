"""The topics of a run's ROS 2 recording (docs/ros2.md): which columns each needs and its messages.

Each Topic names the result columns it is made of; the recording writes
those topics whose columns the run has (so the sensing topics appear in a
run that has the sensing loop, and /qauv/current with the ocean current).
`values` turns a block of rows into the numbers of its messages (ENU and
FLU, qauv.studies.ros2.frames), `make` builds one message from such numbers;
qauv.studies.ros2.encoding repeats the message's CDR bytes for a whole block.
World-fixed data are in frame `world` (ENU), the vehicle's in `base_link`
(FLU), thruster i's in `thruster_i`.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from qauv.plant.thrusters import LAYOUT
from qauv.studies.ros2.frames import enu_quaternion, enu_vector, flu_vector, thruster_quaternion

if TYPE_CHECKING:
    from collections.abc import Callable, Iterable, Mapping, MutableMapping, Sequence

    from numpy.typing import NDArray

    #: A block's columns by name (a row per message), with what the topics compute once a block (_pose_values).
    Columns = MutableMapping[str | tuple[str, tuple[str, ...]], NDArray[np.float64]]
    #: vehicle_geometry(plan) of qauv.studies.ros2.recording: x0, y0 (m), alpha (rad), F_max (N), delta (m).
    Vehicle = Mapping[str, float]
    #: A header's stamp: {"sec": int, "nanosec": int}.
    Stamp = Mapping[str, int]
    #: A message: field name -> value (numbers, strings, lists and nested messages).
    Message = dict[str, object]

WORLD, BODY = "world", "base_link"
STATE = tuple(f"plant.{n}" for n in ("x", "y", "z", "phi", "theta", "psi", "u", "v", "w", "p", "q", "r"))
APPLIED = tuple(f"plant.F{i}_applied" for i in (1, 2, 3, 4))
COMMAND = tuple(f"controller.F{i}" for i in (1, 2, 3, 4))
#: The sensing loop's columns (qauv run --sensing; docs/sensing.md): the IMU's body-frame (FRD) rates and specific
#: force, the DVL's velocity and the depth sensor of instance `sensors`, and the navigation filter's estimate of the
#: 12 states with their standard deviations (instance `navigation`).
IMU = tuple(f"sensors.{n}" for n in ("gyro_p", "gyro_q", "gyro_r", "accel_x", "accel_y", "accel_z"))
DVL = tuple(f"sensors.{n}" for n in ("dvl_u", "dvl_v", "dvl_w"))
PRESSURE = ("sensors.depth",)
ESTIMATE = tuple(f"navigation.{n.split('.')[1]}" for n in STATE)
ESTIMATE_STD = tuple(f"navigation.std_{n.split('.')[1]}" for n in STATE)
#: The absolute pressure of a depth (Pa) for /qauv/pressure: the sea surface's standard atmosphere plus the
#: hydrostatic pressure of sea water, rho g depth (the depth sensor's reading turned back into a pressure).
ATMOSPHERE, SEA_WATER_DENSITY, GRAVITY = 101325.0, 1025.0, 9.81
#: Length (m) of a thrust marker at |F| = F_max.
ARROW = 0.8


@dataclass(frozen=True)
class Topic:
    """One topic: its name, ROS 2 type, the columns it needs, values(columns, vehicle) -> (n, m) floats, and
    make(values, stamp, vehicle) -> one message (a dict)."""

    name: str
    type: str
    columns: tuple[str, ...]
    values: Callable[[Columns, Vehicle | None], NDArray[np.float64]]
    make: Callable[[list[float], Stamp, Vehicle | None], Message]
    markers: bool = False  # written at the markers' rate
    float32: int = 0  # how many of the last values go into float32 fields (colours)

    def kinds(self, n: int) -> list[str]:
        """The ros_encoding kind of each of the topic's n values."""
        return ["f8"] * (n - self.float32) + ["f4"] * self.float32


def _stamp(stamp: Stamp, frame: str) -> Message:
    return {"stamp": stamp, "frame_id": frame}


def _xyz(v: Iterable[float], keys: str = "xyz") -> dict[str, float]:
    return dict(zip(keys, v))


def _pose(v: Sequence[float]) -> Message:
    """A geometry_msgs/Pose of 7 numbers: position, quaternion (x, y, z, w)."""
    return {"position": _xyz(v[:3]), "orientation": _xyz(v[3:7], "xyzw")}


def _pose_values(c: Columns, names: tuple[str, ...]) -> NDArray[np.float64]:
    """(n, 7): ENU position and FLU-in-ENU quaternion of the NED pose columns `names` (x, y, z, phi, theta, psi);
    computed once a block, kept in the block's mapping `c` under ("pose", names) (/tf and the odometry share it)."""
    key = ("pose", names)
    if key not in c:
        x, y, z, phi, theta, psi = (c[n] for n in names)
        c[key] = np.column_stack([enu_vector(np.column_stack([x, y, z])), enu_quaternion(phi, theta, psi)])
    return c[key]


def _odometry_values(state: tuple[str, ...]) -> Callable[[Columns, Vehicle | None], NDArray[np.float64]]:
    def values(c: Columns, vehicle: Vehicle | None) -> NDArray[np.float64]:
        u, v, w, p, q, r = (c[n] for n in state[6:])
        blocks = [_pose_values(c, state[:6]), flu_vector(np.column_stack([u, v, w])),
                  flu_vector(np.column_stack([p, q, r]))]
        if state is ESTIMATE:  # variances: north and east swap places in ENU; sign flips leave the rest unchanged
            order = (1, 0) + tuple(range(2, 12))
            blocks.append(np.column_stack([c[ESTIMATE_STD[i]] ** 2 for i in order]))
        return np.column_stack(blocks)
    return values


def _covariance(variances: Iterable[float]) -> list[float]:
    """A 6x6 row-major covariance (36 floats) with `variances` on its diagonal."""
    matrix = [0.0] * 36
    for i, value in enumerate(variances):
        matrix[7 * i] = value
    return matrix


def _odometry(v: list[float], stamp: Stamp, vehicle: Vehicle | None) -> Message:
    # the estimate's variances, where given: position and attitude (pose), body velocities (twist), same axes
    pose_var, twist_var = (v[13:16] + v[16:19], v[19:22] + v[22:25]) if len(v) > 13 else ([0.0] * 6, [0.0] * 6)
    return {"header": _stamp(stamp, WORLD), "child_frame_id": BODY,
            "pose": {"pose": _pose(v[:7]), "covariance": _covariance(pose_var)},
            "twist": {"twist": {"linear": _xyz(v[7:10]), "angular": _xyz(v[10:13])},
                      "covariance": _covariance(twist_var)}}


def _reference_values(c: Columns, vehicle: Vehicle | None) -> NDArray[np.float64]:
    x, y, z, psi = (c[f"controller.{n}"] for n in ("x_ref", "y_ref", "z_ref", "psi_ref"))
    return np.column_stack([enu_vector(np.column_stack([x, y, z])), enu_quaternion(0 * psi, 0 * psi, psi)])


def pose_stamped(v: Sequence[float], stamp: Stamp, vehicle: Vehicle | None = None) -> Message:
    """A geometry_msgs/PoseStamped in `world` of 7 numbers (Pose) at `stamp`."""
    return {"header": _stamp(stamp, WORLD), "pose": _pose(v)}


def _tf(v: list[float], stamp: Stamp, vehicle: Vehicle | None) -> Message:
    return {"transforms": [{"header": _stamp(stamp, WORLD), "child_frame_id": BODY,
                            "transform": {"translation": _xyz(v[:3]), "rotation": _xyz(v[3:7], "xyzw")}}]}


def _columns_of(names: Iterable[str]) -> Callable[[Columns, Vehicle | None], NDArray[np.float64]]:
    return lambda c, vehicle: np.column_stack([c[n] for n in names])


def _thrusts(v: list[float], stamp: Stamp, vehicle: Vehicle | None) -> Message:
    return {"layout": {"dim": [{"label": "thruster", "size": 4, "stride": 4}], "data_offset": 0}, "data": list(v)}


def _enu_of(names: Iterable[str]) -> Callable[[Columns, Vehicle | None], NDArray[np.float64]]:
    return lambda c, vehicle: enu_vector(np.column_stack([c[n] for n in names]))


def _vector(frame: str) -> Callable[[list[float], Stamp, Vehicle | None], Message]:
    return lambda v, stamp, vehicle: {"header": _stamp(stamp, frame), "vector": _xyz(v)}


def _imu_values(c: Columns, vehicle: Vehicle | None) -> NDArray[np.float64]:
    return np.column_stack([flu_vector(np.column_stack([c[n] for n in IMU[:3]])),
                            flu_vector(np.column_stack([c[n] for n in IMU[3:]]))])


def _imu(v: list[float], stamp: Stamp, vehicle: Vehicle | None) -> Message:
    unknown = [-1.0] + [0.0] * 8  # no orientation estimate (sensor_msgs/Imu: covariance[0] = -1)
    return {"header": _stamp(stamp, BODY), "orientation": {"x": 0.0, "y": 0.0, "z": 0.0, "w": 1.0},
            "orientation_covariance": unknown, "angular_velocity": _xyz(v[:3]),
            "angular_velocity_covariance": [0.0] * 9, "linear_acceleration": _xyz(v[3:6]),
            "linear_acceleration_covariance": [0.0] * 9}


def _dvl(v: list[float], stamp: Stamp, vehicle: Vehicle | None) -> Message:
    return {"header": _stamp(stamp, BODY),
            "twist": {"twist": {"linear": _xyz(v), "angular": _xyz((0.0, 0.0, 0.0))}, "covariance": [0.0] * 36}}


def _pressure(v: list[float], stamp: Stamp, vehicle: Vehicle | None) -> Message:
    return {"header": _stamp(stamp, BODY), "fluid_pressure": v[0], "variance": 0.0}


def thruster_frames(vehicle: Vehicle) -> list[tuple[str, NDArray[np.float64], NDArray[np.float64]]]:
    """[(frame id, FLU position (3,), FLU quaternion (4,))] of the four thrusters (plant.thrusters' layout)."""
    return [(f"thruster_{i}", flu_vector((a * vehicle["x0"], b * vehicle["y0"], 0.0)),
             thruster_quaternion(vehicle["alpha"], a * b)) for i, (a, b) in enumerate(LAYOUT, start=1)]


def saturation(F: NDArray[np.float64], F_max: float) -> NDArray[np.float64]:
    """|F| / F_max clipped to [0, 1]: 1 where a thruster saturates."""
    return np.clip(np.abs(F) / F_max, 0.0, 1.0)


def _marker_values(c: Columns, vehicle: Vehicle | None) -> NDArray[np.float64]:
    """(n, 12): per thruster the arrow's length (m, signed), then the red and the green of its colour (green at no
    thrust, red at saturation)."""
    assert vehicle is not None  # the markers are recorded only with the vehicle's geometry (present)
    F = np.column_stack([c[n] for n in APPLIED])
    ratio = saturation(F, vehicle["F_max"])
    return np.column_stack([ARROW * F / vehicle["F_max"], ratio, 1.0 - ratio])


def _marker(stamp: Stamp, frame: str, id_: int, type_: int, scale: Iterable[float], colour: Mapping[str, float],
            points: Iterable[Iterable[float]] = (), pose: Message | None = None) -> Message:
    return {"header": _stamp(stamp, frame), "ns": "qauv", "id": id_, "type": type_, "action": 0,
            "pose": pose or _pose((0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0)), "scale": _xyz(scale), "color": colour,
            "lifetime": {"sec": 0, "nanosec": 0}, "frame_locked": True, "points": [_xyz(p) for p in points]}


def _markers(v: list[float], stamp: Stamp, vehicle: Vehicle | None) -> Message:
    """The body (a hull ellipsoid and the X of the arms, in base_link) and the four thrust arrows (each along its
    thruster's x axis, in thruster_i)."""
    assert vehicle is not None  # as in _marker_values
    ends = [position for _, position, _ in thruster_frames(vehicle)]
    grey = {"r": 0.6, "g": 0.6, "b": 0.65, "a": 1.0}
    body = [_marker(stamp, BODY, 0, 2, (2.2 * vehicle["x0"], 1.2 * vehicle["y0"], 0.8 * vehicle["y0"]), grey),
            _marker(stamp, BODY, 1, 5, (0.03, 0.0, 0.0), {"r": 0.1, "g": 0.1, "b": 0.1, "a": 1.0},
                    [ends[0], ends[2], ends[1], ends[3]])]
    arrows = [_marker(stamp, f"thruster_{i + 1}", 2 + i, 0, (0.03, 0.06, 0.08),
                      {"r": v[4 + i], "g": v[8 + i], "b": 0.0, "a": 1.0},
                      [(0.0, 0.0, 0.0), (v[i], 0.0, 0.0)]) for i in range(4)]
    return {"markers": body + arrows}


TOPICS = (
    Topic("/qauv/odometry", "nav_msgs/msg/Odometry", STATE, _odometry_values(STATE), _odometry),
    Topic("/tf", "tf2_msgs/msg/TFMessage", STATE[:6], lambda c, vehicle: _pose_values(c, STATE[:6]), _tf),
    Topic("/qauv/reference", "geometry_msgs/msg/PoseStamped",
          tuple(f"controller.{n}" for n in ("x_ref", "y_ref", "z_ref", "psi_ref")), _reference_values,
          pose_stamped),
    Topic("/qauv/thrusters/command", "std_msgs/msg/Float64MultiArray", COMMAND, _columns_of(COMMAND), _thrusts),
    Topic("/qauv/thrusters/force", "std_msgs/msg/Float64MultiArray", APPLIED, _columns_of(APPLIED), _thrusts),
    Topic("/qauv/tracking_error", "geometry_msgs/msg/Vector3Stamped",
          tuple(f"controller.e_{a}" for a in "xyz"), _enu_of(tuple(f"controller.e_{a}" for a in "xyz")),
          _vector(WORLD)),
    Topic("/qauv/current", "geometry_msgs/msg/Vector3Stamped",
          tuple(f"ocean.current_{a}" for a in ("north", "east", "down")),
          _enu_of(tuple(f"ocean.current_{a}" for a in ("north", "east", "down"))), _vector(WORLD)),
    Topic("/qauv/imu", "sensor_msgs/msg/Imu", IMU, _imu_values, _imu),
    Topic("/qauv/dvl", "geometry_msgs/msg/TwistWithCovarianceStamped", DVL,
          lambda c, vehicle: flu_vector(np.column_stack([c[n] for n in DVL])), _dvl),
    Topic("/qauv/pressure", "sensor_msgs/msg/FluidPressure", PRESSURE,
          lambda c, vehicle: (ATMOSPHERE + SEA_WATER_DENSITY * GRAVITY * c[PRESSURE[0]])[:, None], _pressure),
    Topic("/qauv/estimate/odometry", "nav_msgs/msg/Odometry", ESTIMATE + ESTIMATE_STD,
          _odometry_values(ESTIMATE), _odometry),
    Topic("/qauv/markers", "visualization_msgs/msg/MarkerArray", APPLIED, _marker_values, _markers, markers=True,
          float32=8),
)


def present(names: Iterable[str], vehicle: Vehicle | None) -> list[Topic]:
    """The Topics whose columns are all in `names` (markers only with the vehicle's geometry, `vehicle`)."""
    names = set(names)
    return [t for t in TOPICS if set(t.columns) <= names and (vehicle is not None or not t.markers)]
