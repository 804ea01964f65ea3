"""The QAUV's sensors sampled from its true state: IMU, AHRS, DVL, depth and a delayed acoustic fix.

`SensorSuite.sample(t, state)` is called at every communication point t (s) with the plant's 12
states; each sensor takes a sample when its period has come round (sample k at k times its
period), holds it until the next, and raises its `new` flag on that step only. Every sensor draws
from a random generator of its own, seeded from `seed` and its name, a fixed number of numbers per
sample whatever the outcome: the same seed gives the same samples on any communication step that
divides the sample periods (docs/sensing.md §2). Standard library only.
"""
from __future__ import annotations

import math
import random
from collections import deque
from typing import TYPE_CHECKING

from ..ocean.current import gauss_markov_step, normal, normals
from ..plant.kinematics import rotation, wrap
from .parameters import SensorParameters

if TYPE_CHECKING:
    from typing import Any

#: The measured outputs (name, unit, description), in order.
MEASUREMENTS = (
    ("gyro_p", "rad/s", "gyro roll rate"), ("gyro_q", "rad/s", "gyro pitch rate"),
    ("gyro_r", "rad/s", "gyro yaw rate"),
    ("accel_x", "m/s2", "specific force along body x (gravity included)"),
    ("accel_y", "m/s2", "specific force along body y (gravity included)"),
    ("accel_z", "m/s2", "specific force along body z (gravity included: -g at rest, level)"),
    ("ahrs_phi", "rad", "AHRS roll"), ("ahrs_theta", "rad", "AHRS pitch"), ("ahrs_psi", "rad", "AHRS heading"),
    ("dvl_u", "m/s", "DVL surge velocity over ground"), ("dvl_v", "m/s", "DVL sway velocity over ground"),
    ("dvl_w", "m/s", "DVL heave velocity over ground"),
    ("depth", "m", "depth from pressure, quantised"),
    ("usbl_x", "m", "acoustic fix, north"), ("usbl_y", "m", "acoustic fix, east"),
    ("usbl_z", "m", "acoustic fix, depth"),
    ("usbl_time", "s", "time the held acoustic fix describes (its ping time)"),
    ("usbl_std", "m", "standard deviation per axis of the held acoustic fix"),
    ("dvl_std", "m/s", "standard deviation per component of the held DVL sample"),
    ("gyro_bias_p", "rad/s", "true gyro bias, roll rate (for evaluation)"),
    ("gyro_bias_q", "rad/s", "true gyro bias, pitch rate (for evaluation)"),
    ("gyro_bias_r", "rad/s", "true gyro bias, yaw rate (for evaluation)"),
)
MEASUREMENT_NAMES = tuple(name for name, _, _ in MEASUREMENTS)
#: The Boolean outputs: a sample arrived this step (*_new), the held sample is a measurement (*_valid).
FLAGS = (("imu_new", "an IMU sample arrived this step"), ("ahrs_new", "an AHRS sample arrived this step"),
         ("dvl_new", "a DVL sample arrived this step"),
         ("dvl_valid", "the held DVL sample has bottom lock (altitude window, no dropout)"),
         ("depth_new", "a depth sample arrived this step"), ("usbl_new", "an acoustic fix arrived this step"),
         ("usbl_valid", "an acoustic fix has arrived (the held one is a measurement)"))
FLAG_NAMES = tuple(name for name, _ in FLAGS)
#: The slot in MEASUREMENT_NAMES of each sensor's first measurement (x, y, z or p, q, r follow it) and of each
#: flag in FLAG_NAMES: the suite holds its samples by slot.
GYRO, ACCEL, AHRS, DVL, DEPTH, USBL, USBL_TIME, USBL_STD, DVL_STD, GYRO_BIAS = (MEASUREMENT_NAMES.index(n) for n in (
    "gyro_p", "accel_x", "ahrs_phi", "dvl_u", "depth", "usbl_x", "usbl_time", "usbl_std", "dvl_std", "gyro_bias_p"))
IMU_NEW, AHRS_NEW, DVL_NEW, DVL_VALID, DEPTH_NEW, USBL_NEW, USBL_VALID = (FLAG_NAMES.index(n) for n in (
    "imu_new", "ahrs_new", "dvl_new", "dvl_valid", "depth_new", "usbl_new", "usbl_valid"))


def quantise(value: float, step: float) -> float:
    """value rounded to a multiple of step (step 0: unchanged)."""
    return step * round(value / step) if step else value


def bias_step(bias: float, walk: float, tau: float, T: float, eps: float) -> float:
    """A bias after T s: a random walk of density `walk` (tau = 0) or a Gauss-Markov process of time tau."""
    if tau == 0:
        return bias + walk * math.sqrt(T) * eps
    return gauss_markov_step(bias, 0.0, walk * math.sqrt(tau / 2.0), tau, T, eps)


class _Clock:
    """Sample k of a sensor falls at k * period; `due(t)` says whether the next one falls at t."""

    def __init__(self, period: float, start: float) -> None:
        self.period, self.start, self.k = period, start, 0

    def due(self, t: float, step: float) -> bool:
        if self.start + self.k * self.period > t + 1e-6 * step:
            return False
        self.k += 1
        return True


def _generator(seed: int, name: str) -> random.Random:
    return random.Random(f"qauv-sensors/{seed}/{name}")


class SensorSuite:
    """The sensors of `SensorParameters`, sampled at communication points.

    Parameters
    ----------
    params : SensorParameters
    seed : int
    step : float
        The communication step in s (the IMU's period when imu_period is 0).
    start : float
        The start time in s: sample 0 of every sensor.
    """

    def __init__(self, params: SensorParameters | None = None, seed: int = 0, step: float = 0.01,
                 start: float = 0.0) -> None:
        self.params = p = (params or SensorParameters()).validate(step)
        self.step = step
        self.imu_period = T = p.imu_period or step
        self.imu_clock, self.ahrs_clock = _Clock(T, start), _Clock(p.ahrs_period, start)
        self.dvl_clock, self.depth_clock = _Clock(p.dvl_period, start), _Clock(p.depth_period, start)
        self.usbl_clock = _Clock(p.usbl_period, start)
        self.clocks = {"imu": self.imu_clock, "ahrs": self.ahrs_clock, "dvl": self.dvl_clock,
                       "depth": self.depth_clock, "usbl": self.usbl_clock}
        self.random = {name: _generator(seed, name) for name in self.clocks}
        g = self.random["imu"]
        self.gyro_bias, self.accel_bias = [0.0, 0.0, 0.0], [0.0, 0.0, 0.0]  # rad/s, m/s^2: their turn-on values
        for i in range(3):
            self.gyro_bias[i] = p.gyro_bias_init_std * normal(g)
        for i in range(3):
            self.accel_bias[i] = p.accel_bias_init_std * normal(g)
        self.heading_error = p.ahrs_heading_bias_std * normal(self.random["ahrs"])
        # the IMU's constants per sample: white noise of density N sampled every T s is N / sqrt(T)
        white = 1.0 / math.sqrt(T)
        self.gyro_walk, self.gyro_tau, self.gyro_noise = p.gyro_bias_walk, p.gyro_bias_tau, p.gyro_noise_density * white
        self.accel_walk, self.accel_tau = p.accel_bias_walk, p.accel_bias_tau
        self.accel_noise, self.gravity = p.accel_noise_density * white, p.gravity
        self.values = [0.0] * 22  # the held measurements, in MEASUREMENT_NAMES order (22: suite.pxd's C array)
        self.flags = [False] * 7  # in FLAG_NAMES order
        self.pending = deque()  # acoustic fixes on their way: (arrival time, ping time, x, y, z, std)
        self.velocity_ned, self.moved = [0.0, 0.0, 0.0], False  # at the last IMU sample (m/s), if there was one

    def check_step(self, h: float) -> None:
        """Refuse (ValueError) a communication step h (s) other than the one the suite was made for."""
        if abs(h - self.step) > 1e-9 * h:
            raise ValueError(f"step size {h!r} s: expected the parameter communication_step = {self.step!r} s")

    def sample(self, t: float, state: tuple[float, ...]) -> tuple[tuple[float, ...], tuple[bool, ...]]:
        """Take the samples due at time t (s) from the true `state` (12 values); return `outputs()`."""
        self.take(t, state)
        return self.outputs()

    def take(self, t: float, state: tuple[float, ...]) -> None:
        """Take the samples due at time t (s) from the true `state` (12 values), each sensor's flag raised on
        its sample (the acoustic fix's on arrival)."""
        step = self.step
        self.flags[IMU_NEW] = self.flags[AHRS_NEW] = self.flags[DVL_NEW] = False
        self.flags[DEPTH_NEW] = self.flags[USBL_NEW] = False
        if self.imu_clock.due(t, step):
            cf, sf, ct, st, cp, sp = _trig(state[3], state[4], state[5])
            self._imu(state, rotation(cf, sf, ct, st, cp, sp))
            self.flags[IMU_NEW] = True
        if self.ahrs_clock.due(t, step):
            self._ahrs(state)
            self.flags[AHRS_NEW] = True
        if self.dvl_clock.due(t, step):
            self._dvl(state)
            self.flags[DVL_NEW] = True
        if self.depth_clock.due(t, step):
            self._depth(state)
            self.flags[DEPTH_NEW] = True
        if self.usbl_clock.due(t, step):
            self._ping(state)
        self._deliver(t)

    def outputs(self) -> tuple[tuple[float, ...], tuple[bool, ...]]:
        """(measurements in MEASUREMENT_NAMES order, flags in FLAG_NAMES order)."""
        return tuple(self.values), tuple(self.flags)

    def _imu(self, state: tuple[float, ...], J: tuple[tuple[float, ...], ...]) -> None:
        T = self.imu_period
        eps = normals(self.random["imu"], 12)  # per gyro axis its bias step and its noise, then the same per
        for i in range(3):  # accelerometer axis
            self.gyro_bias[i] = bias_step(self.gyro_bias[i], self.gyro_walk, self.gyro_tau, T, eps[2 * i])
            self.values[GYRO + i] = state[9 + i] + self.gyro_bias[i] + self.gyro_noise * eps[2 * i + 1]
            self.values[GYRO_BIAS + i] = self.gyro_bias[i]
        # the mean specific force over the last period (a delta-velocity IMU), in the body axes now
        u, vv, w = state[6], state[7], state[8]
        ned = [J[0][0] * u + J[0][1] * vv + J[0][2] * w, J[1][0] * u + J[1][1] * vv + J[1][2] * w,
               J[2][0] * u + J[2][1] * vv + J[2][2] * w]
        previous = ned  # the first sample's specific force is gravity's alone
        if self.moved:
            previous = self.velocity_ned
        a = [(ned[0] - previous[0]) / T, (ned[1] - previous[1]) / T, (ned[2] - previous[2]) / T]
        a[2] -= self.gravity
        for i in range(3):
            self.velocity_ned[i] = ned[i]
        self.moved = True
        for i in range(3):
            self.accel_bias[i] = bias_step(self.accel_bias[i], self.accel_walk, self.accel_tau, T, eps[6 + 2 * i])
            body = J[0][i] * a[0] + J[1][i] * a[1] + J[2][i] * a[2]
            self.values[ACCEL + i] = body + self.accel_bias[i] + self.accel_noise * eps[7 + 2 * i]

    def _ahrs(self, state: tuple[float, ...]) -> None:
        p, g = self.params, self.random["ahrs"]
        self.heading_error = gauss_markov_step(self.heading_error, 0.0, p.ahrs_heading_bias_std,
                                               p.ahrs_heading_bias_tau, p.ahrs_period, normal(g))
        self.values[AHRS] = wrap(state[3] + p.ahrs_roll_pitch_std * normal(g))
        self.values[AHRS + 1] = state[4] + p.ahrs_roll_pitch_std * normal(g)
        self.values[AHRS + 2] = wrap(state[5] + self.heading_error + p.ahrs_heading_std * normal(g))

    def _dvl(self, state: tuple[float, ...]) -> None:
        p, g = self.params, self.random["dvl"]
        eps = (normal(g), normal(g), normal(g))
        lost = g.random() < p.dvl_dropout
        altitude = p.seabed_depth - state[2]
        valid = not lost and p.dvl_altitude_min <= altitude <= p.dvl_altitude_max
        self.flags[DVL_VALID] = valid
        if valid:
            std = dvl_std(p, state[6], state[7], state[8])
            for i in range(3):
                self.values[DVL + i] = state[6 + i] + std * eps[i]
            self.values[DVL_STD] = std

    def _depth(self, state: tuple[float, ...]) -> None:
        p = self.params
        self.values[DEPTH] = quantise(state[2] + p.depth_std * normal(self.random["depth"]), p.depth_resolution)

    def _ping(self, state: tuple[float, ...]) -> None:
        p, g = self.params, self.random["usbl"]
        eps = (normal(g), normal(g), normal(g))
        lost = g.random() < p.usbl_dropout
        if not lost:
            t_ping = self.usbl_clock.start + (self.usbl_clock.k - 1) * p.usbl_period
            std = usbl_std(p, state[0], state[1], state[2])
            self.pending.append((t_ping + p.usbl_latency, t_ping, *[state[i] + std * eps[i] for i in range(3)], std))

    def _deliver(self, t: float) -> None:
        """Hand over the newest acoustic fix whose arrival time has come (older ones due now are superseded)."""
        fix = None
        while self.pending and self.pending[0][0] <= t + 1e-6 * self.step:
            fix = self.pending.popleft()
        if fix is not None:
            self.values[USBL_TIME] = fix[1]
            for i in range(3):
                self.values[USBL + i] = fix[2 + i]
            self.values[USBL_STD] = fix[5]
            self.flags[USBL_NEW] = self.flags[USBL_VALID] = True

    def snapshot(self) -> dict[str, object]:
        """The state as JSON-serialisable data (the held values and flags by name), copies of what later samples
        change in place."""
        return {"clocks": {n: c.k for n, c in self.clocks.items()},
                "random": {n: _generator_state(g) for n, g in self.random.items()},
                "gyro_bias": list(self.gyro_bias), "accel_bias": list(self.accel_bias),
                "heading_error": self.heading_error, "values": dict(zip(MEASUREMENT_NAMES, self.values)),
                "flags": dict(zip(FLAG_NAMES, self.flags)), "pending": [list(f) for f in self.pending],
                "velocity_ned": list(self.velocity_ned) if self.moved else None}

    def restore(self, snapshot: dict[str, Any]) -> None:
        """Continue from a `snapshot()` (also after a JSON round trip)."""
        for name, k in snapshot["clocks"].items():
            self.clocks[name].k = k
        for name, (version, internal, gauss_next) in snapshot["random"].items():
            self.random[name].setstate((version, tuple(internal), gauss_next))
        for i in range(3):
            self.gyro_bias[i], self.accel_bias[i] = snapshot["gyro_bias"][i], snapshot["accel_bias"][i]
        self.heading_error = snapshot["heading_error"]
        for i, name in enumerate(MEASUREMENT_NAMES):
            self.values[i] = snapshot["values"][name]
        for i, name in enumerate(FLAG_NAMES):
            self.flags[i] = snapshot["flags"][name]
        self.pending = deque([tuple(f) for f in snapshot["pending"]])
        self.moved = snapshot["velocity_ned"] is not None
        for i in range(3):
            self.velocity_ned[i] = snapshot["velocity_ned"][i] if self.moved else 0.0


def write_step(suite: SensorSuite, t: float, h: float, inputs: list[float], outputs: list[float],
               integer_inputs: list[int], integer_outputs: list[int]) -> int:
    """`take` at t + h (s) from the true state, as the sensors FMU's co-simulation step in C: the FMU binding
    calls it on its slots (docs/binding.md). inputs: the 12 states; outputs: the measurements (MEASUREMENT_NAMES);
    integer_outputs: the flags (FLAG_NAMES, 0 or 1); no Integer or Boolean inputs. Returns 0; a step other than
    the suite's raises check_step's ValueError, nothing changed."""
    suite.check_step(h)
    suite.take(t + h, (inputs[0], inputs[1], inputs[2], inputs[3], inputs[4], inputs[5], inputs[6], inputs[7],
                       inputs[8], inputs[9], inputs[10], inputs[11]))
    for i in range(len(MEASUREMENT_NAMES)):
        outputs[i] = suite.values[i]
    for i in range(len(FLAG_NAMES)):
        integer_outputs[i] = 1 if suite.flags[i] else 0
    return 0


def dvl_std(params: SensorParameters, u: float, v: float, w: float) -> float:
    """The DVL's standard deviation per component (m/s) at body velocity (u, v, w) m/s: k |v| + c."""
    return params.dvl_std_factor * math.sqrt(u * u + v * v + w * w) + params.dvl_std_floor


def usbl_std(params: SensorParameters, x: float, y: float, z: float) -> float:
    """The acoustic fix's standard deviation per axis (m) at NED position (x, y, z) m: c + k * slant range."""
    slant = math.sqrt((x - params.transceiver_x) ** 2 + (y - params.transceiver_y) ** 2
                      + (z - params.transceiver_z) ** 2)
    return params.usbl_std_floor + params.usbl_std_factor * slant


def _trig(phi: float, theta: float, psi: float) -> tuple[float, float, float, float, float, float]:
    return math.cos(phi), math.sin(phi), math.cos(theta), math.sin(theta), math.cos(psi), math.sin(psi)


def _generator_state(generator: random.Random) -> list[object]:
    version, internal, gauss_next = generator.getstate()
    return [version, list(internal), gauss_next]
