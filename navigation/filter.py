"""The QAUV's navigation filter: a cascade of small Kalman filters, attitude -> velocity -> position.

Attitude: per Euler angle, the angle and the gyro bias of its body rate, driven by the bias-corrected
gyro through J2; the heading also carries the AHRS's slow heading error; AHRS updates. Velocity: per
body axis, the velocity over ground and the accelerometer bias, driven by the specific force, gravity
and the Coriolis term; DVL updates, dead reckoning through dropouts. Position: NED, one 3x3 filter
driven by J1 times the velocity; depth updates and acoustic fixes taken at their ping time by
replaying the steps since (a delayed-measurement update). Every update is gated by its NIS
(chi-square). The derivation is docs/navigation.md. Standard library only.
"""
from __future__ import annotations

import math
from collections import deque
from typing import TYPE_CHECKING

from ..plant.kinematics import rotation
from .kalman import innovation, predict_integrator, update, update_value
from .parameters import NavigationParameters

if TYPE_CHECKING:
    from collections.abc import Mapping, Sequence
    from typing import Any

#: The estimated states, in the plant's order (plant.STATE_NAMES).
STATES = ("x", "y", "z", "phi", "theta", "psi", "u", "v", "w", "p", "q", "r")
#: The NIS of each sensor's last update, and the count of measurements each gate refused.
SENSORS = ("ahrs", "dvl", "depth", "usbl")
#: The sensors' Real outputs the filter reads, (name, unit): QAUVSensors' outputs of these names (the true
#: biases, for evaluation only, are not among them).
MEASUREMENT_INPUTS = (
    ("gyro_p", "rad/s"), ("gyro_q", "rad/s"), ("gyro_r", "rad/s"), ("accel_x", "m/s2"), ("accel_y", "m/s2"),
    ("accel_z", "m/s2"), ("ahrs_phi", "rad"), ("ahrs_theta", "rad"), ("ahrs_psi", "rad"), ("dvl_u", "m/s"),
    ("dvl_v", "m/s"), ("dvl_w", "m/s"), ("depth", "m"), ("usbl_x", "m"), ("usbl_y", "m"), ("usbl_z", "m"),
    ("usbl_time", "s"), ("usbl_std", "m"), ("dvl_std", "m/s"))
#: The sensors' Boolean outputs the filter reads.
FLAG_INPUTS = ("imu_new", "ahrs_new", "dvl_new", "dvl_valid", "depth_new", "usbl_new", "usbl_valid")
MEASUREMENT_INPUT_NAMES = tuple(name for name, _ in MEASUREMENT_INPUTS)
#: The slot in MEASUREMENT_INPUTS of each sensor's first measurement (x, y, z or p, q, r follow it) and of each
#: flag in FLAG_INPUTS: step_slots takes them by slot.
GYRO, ACCEL, AHRS, DVL, DEPTH, USBL, USBL_TIME, USBL_STD, DVL_STD = (MEASUREMENT_INPUT_NAMES.index(n) for n in (
    "gyro_p", "accel_x", "ahrs_phi", "dvl_u", "depth", "usbl_x", "usbl_time", "usbl_std", "dvl_std"))
IMU_NEW, AHRS_NEW, DVL_NEW, DVL_VALID, DEPTH_NEW, USBL_NEW, USBL_VALID = (FLAG_INPUTS.index(n) for n in (
    "imu_new", "ahrs_new", "dvl_new", "dvl_valid", "depth_new", "usbl_new", "usbl_valid"))


def wrap(angle: float) -> float:
    """The angle in (-pi, pi] rad."""
    return angle - 2.0 * math.pi * math.ceil((angle - math.pi) / (2.0 * math.pi))


def _moved(position: tuple[list[float], list[list[float]]], dp: list[float],
           Q: list[list[float]]) -> tuple[list[float], list[list[float]]]:
    """The position filter (x, P) after x += dp, P += Q (its model: F = I)."""
    x, P = position
    return [x[i] + dp[i] for i in range(3)], [[P[i][j] + Q[i][j] for j in range(3)] for i in range(3)]


def _angle_residual(z: float, predicted: float) -> float:
    return wrap(z - predicted)


class NavigationFilter:
    """The filter's state and its step; `step(t, m, new)` (or `step_slots`) at every communication point t (s).

    m: {measurement name: value} as the sensors output them (sensors.MEASUREMENT_NAMES), new:
    {flag name: bool, or 0 and 1} (sensors.FLAG_NAMES). The first call initialises the filter from the samples
    then present and the prior.
    """

    # the types of the attributes that restore() also sets from JSON data (declarations only: no value, no code)
    t: float | None
    roll: tuple[list[float], list[list[float]]]
    pitch: tuple[list[float], list[list[float]]]
    heading: tuple[list[float], list[list[float]]]
    nis: dict[str, float]
    rejected: dict[str, int]

    def __init__(self, params: NavigationParameters | None = None) -> None:
        self.params = (params or NavigationParameters()).validate()
        self.t = None
        self.nis = dict.fromkeys(SENSORS, 0.0)
        self.rejected = dict.fromkeys(SENSORS, 0)
        self.refused_in_a_row = 0  # acoustic fixes the gate refused since the last it took
        self.position_resets = 0  # acoustic fixes taken as the position after a lock-out
        self.history = deque()  # per step: [t, dp, Q, depth, x, P] of the position filter after that step
        self._last_dt = 0.01  # s, the last step's length: the gyro's white noise per sample in the rates' deviation

    # ----- initialisation
    def _initialise(self, t: float, m: tuple[float, ...], new: Sequence[int]) -> None:
        p = self.params
        angles = (m[AHRS], m[AHRS + 1], m[AHRS + 2]) if new[AHRS_NEW] else (0.0, 0.0, 0.0)
        rp = p.ahrs_roll_pitch_std ** 2 if new[AHRS_NEW] else math.pi ** 2
        b0 = p.gyro_bias_init_std ** 2
        self.roll = ([angles[0], 0.0], [[rp, 0.0], [0.0, b0]])
        self.pitch = ([angles[1], 0.0], [[rp, 0.0], [0.0, b0]])
        heading = p.ahrs_heading_std ** 2 if new[AHRS_NEW] else math.pi ** 2
        e0 = p.ahrs_heading_bias_std ** 2
        # the first AHRS heading is psi + e: psi's variance holds both, psi and e anti-correlated
        self.heading = ([angles[2], 0.0, 0.0], [[heading + e0, 0.0, -e0], [0.0, b0, 0.0], [-e0, 0.0, e0]])
        dvl = new[DVL_NEW] and new[DVL_VALID]
        v0 = [m[DVL], m[DVL + 1], m[DVL + 2]] if dvl else [0.0] * 3
        var_v = m[DVL_STD] ** 2 if dvl else p.velocity_init_std ** 2
        a0 = p.accel_bias_init_std ** 2
        self.velocity = [([v0[i], 0.0], [[var_v, 0.0], [0.0, a0]]) for i in range(3)]
        s2 = p.position_init_std ** 2
        self.position = ([p.position_init_x, p.position_init_y, p.position_init_z],
                         [[s2, 0.0, 0.0], [0.0, s2, 0.0], [0.0, 0.0, s2]])
        self.t = t
        self.rates = self._rates(m)
        if new[DEPTH_NEW]:
            self._depth(m[DEPTH])
        self._remember(t, None, None, m[DEPTH] if new[DEPTH_NEW] else None)
        if new[USBL_NEW]:
            self._fix(m)

    # ----- the step
    def step(self, t: float, m: Mapping[str, float], new: Mapping[str, int], dt: float | None = None) -> None:
        """Predict from the last call's time to t (s) on the newest IMU samples, then take the new samples.

        m: {measurement name: value} (at least MEASUREMENT_INPUTS'), new: {flag name: bool, or 0 and 1} (at least
        FLAG_INPUTS'). dt: the time since the last call (s), when the caller knows it as a number of its own (its
        communication step), else t less the last call's t: the two differ by a rounding of t.
        """
        self.step_slots(t, tuple([m[name] for name in MEASUREMENT_INPUT_NAMES]),
                        tuple([new[name] for name in FLAG_INPUTS]), dt)

    def step_slots(self, t: float, m: tuple[float, ...], new: Sequence[int], dt: float | None = None) -> None:
        """`step` with the measurements in MEASUREMENT_INPUTS order (m, a tuple of floats) and the flags in
        FLAG_INPUTS order (new: bools, or 0 and 1), as the navigation FMU hands them over."""
        if self.t is None:
            self._initialise(t, m, new)
            return
        dt = t - self.t if dt is None else dt
        self.t = t
        if dt > 0:
            self._last_dt = dt
        self.rates = self._rates(m)
        self._predict_attitude(dt)
        self._predict_velocity(dt, m)
        dp, Q = self._predict_position(dt)
        if new[AHRS_NEW]:
            self._ahrs(m)
        if new[DVL_NEW] and new[DVL_VALID]:
            self._dvl(m)
        depth = m[DEPTH] if new[DEPTH_NEW] else None
        if depth is not None:
            self._depth(depth)
        self._remember(t, dp, Q, depth)
        if new[USBL_NEW]:
            self._fix(m)

    def _rates(self, m: tuple[float, ...]) -> tuple[float, float, float]:
        """The body rates (p, q, r) in rad/s: the gyro less the estimated biases."""
        return (m[GYRO] - self.roll[0][1], m[GYRO + 1] - self.pitch[0][1], m[GYRO + 2] - self.heading[0][1])

    def _predict_attitude(self, dt: float) -> None:
        p = self.params
        phi, theta = self.roll[0][0], self.pitch[0][0]
        cf, sf, ct, tt = math.cos(phi), math.sin(phi), math.cos(theta), math.tan(theta)
        wp, wq, wr = self.rates
        rate_roll, rate_pitch = wp + sf * tt * wq + cf * tt * wr, cf * wq - sf * wr
        rate_heading = (sf * wq + cf * wr) / ct
        gyro, walk = p.gyro_noise_density ** 2 * dt, p.gyro_bias_walk ** 2 * dt
        x, P = self.roll  # the roll rate's gain on the bias is 1, the pitch rate's cos(phi)
        self.roll = ([x[0] + rate_roll * dt, x[1]], predict_integrator(P, dt, gyro, walk))
        x, P = self.pitch
        self.pitch = ([x[0] + rate_pitch * dt, x[1]], predict_integrator(P, cf * dt, cf * cf * gyro, walk))
        a = math.exp(-dt / p.ahrs_heading_bias_tau)
        k = cf / ct
        c = k * dt
        x, P = self.heading
        (p00, p01, p02), (_, p11, p12), (_, _, p22) = P
        q_e = p.ahrs_heading_bias_std ** 2 * (1.0 - a * a)
        # F P F^T + Q with F = [[1, -c, 0], [0, 1, 0], [0, 0, a]], written out
        b01, b02 = p01 - c * p11, a * (p02 - c * p12)
        P = [[p00 - 2.0 * c * p01 + c * c * p11 + k * k * gyro, b01, b02],
             [b01, p11 + walk, a * p12], [b02, a * p12, a * a * p22 + q_e]]
        self.heading = ([x[0] + rate_heading * dt, x[1], a * x[2]], P)

    def _predict_velocity(self, dt: float, m: tuple[float, ...]) -> None:
        p = self.params
        phi, theta = self.roll[0][0], self.pitch[0][0]
        g = p.gravity
        gravity = (-g * math.sin(theta), g * math.cos(theta) * math.sin(phi), g * math.cos(theta) * math.cos(phi))
        u, v, w = self.velocity[0][0][0], self.velocity[1][0][0], self.velocity[2][0][0]
        wp, wq, wr = self.rates
        coriolis = (wq * w - wr * v, wr * u - wp * w, wp * v - wq * u)
        tilt = (self.pitch[1][0][0], self.roll[1][0][0], 0.0)  # attitude variances that tilt gravity into x, y
        noise, walk = p.accel_noise_density ** 2, p.accel_bias_walk ** 2 * dt
        for i, f in enumerate((m[ACCEL], m[ACCEL + 1], m[ACCEL + 2])):
            x, P = self.velocity[i]
            accel = f - x[1] + gravity[i] - coriolis[i]
            q = (noise + g * g * tilt[i] * 2.0 * p.velocity_error_time) * dt
            self.velocity[i] = ([x[0] + accel * dt, x[1]], predict_integrator(P, dt, q, walk))

    def _predict_position(self, dt: float) -> tuple[list[float], list[list[float]]]:
        """Move the position on by J1 v dt; return (dp, Q), what a replay repeats."""
        J = rotation(math.cos(self.roll[0][0]), math.sin(self.roll[0][0]), math.cos(self.pitch[0][0]),
                     math.sin(self.pitch[0][0]), math.cos(self.heading[0][0]), math.sin(self.heading[0][0]))
        # J1 by rows, the velocity and its variances: C arrays in the compiled build
        J1 = [J[0][0], J[0][1], J[0][2], J[1][0], J[1][1], J[1][2], J[2][0], J[2][1], J[2][2]]
        vel = [self.velocity[0][0][0], self.velocity[1][0][0], self.velocity[2][0][0]]
        var = [self.velocity[0][1][0][0], self.velocity[1][1][0][0], self.velocity[2][1][0][0]]
        dp = [0.0, 0.0, 0.0]
        for i in range(3):
            s = 0.0
            for k in range(3):
                s += J1[3 * i + k] * vel[k]
            dp[i] = dt * s
        # the velocity error in NED: J1 diag(var) J1^T, plus the heading error turning the horizontal velocity
        north, east = dp[0] / dt if dt else 0.0, dp[1] / dt if dt else 0.0
        s_psi = self.heading[1][0][0]
        # the heading error turns the horizontal velocity; pitch and roll errors tilt surge and sway into depth
        down = vel[0] * vel[0] * self.pitch[1][0][0] + vel[1] * vel[1] * self.roll[1][0][0]
        cross = -east * north * s_psi
        turn = [east * east * s_psi, cross, 0.0, cross, north * north * s_psi, 0.0, 0.0, 0.0, down]
        scale, turning = 2.0 * self.params.velocity_error_time * dt, 2.0 * self.params.attitude_error_time * dt
        Q = []
        for i in range(3):
            row = []
            for j in range(3):
                s = 0.0
                for k in range(3):
                    s += J1[3 * i + k] * var[k] * J1[3 * j + k]
                row.append(scale * s + turning * turn[3 * i + j])
            Q.append(row)
        self.position = _moved(self.position, dp, Q)
        return dp, Q

    # ----- updates
    def _gated(self, sensor: str, nis: float, n: int) -> bool:
        """Record the NIS; whether the gate of an n-vector (1 or 3) lets the measurement through."""
        self.nis[sensor] = nis
        gate = self.params.gate_1 if n == 1 else self.params.gate_3
        if nis > gate:
            self.rejected[sensor] += 1
            return False
        return True

    def _ahrs(self, m: tuple[float, ...]) -> None:
        p = self.params
        R = p.ahrs_roll_pitch_std ** 2
        roll = update_value(*self.roll, m[AHRS], R, _angle_residual)
        pitch = update_value(*self.pitch, m[AHRS + 1], R, _angle_residual)
        x, P = self.heading
        H, Rh = [[1.0, 0.0, 1.0]], [[p.ahrs_heading_std ** 2]]
        nu, S, S_inv, nis = innovation(x, P, H, Rh, [m[AHRS + 2]], _angle_residual)
        if self._gated("ahrs", roll[2] + pitch[2] + nis, 3):
            self.roll, self.pitch = roll[:2], pitch[:2]
            self.heading = update(x, P, H, Rh, nu, S_inv)

    def _dvl(self, m: tuple[float, ...]) -> None:
        R = m[DVL_STD] ** 2
        updated = [update_value(x, P, z, R) for (x, P), z in zip(self.velocity, (m[DVL], m[DVL + 1], m[DVL + 2]))]
        if self._gated("dvl", sum(u[2] for u in updated), 3):
            self.velocity = [u[:2] for u in updated]

    def _locked_out(self) -> bool:
        """Count a refused acoustic fix; whether it ends a lock-out: fix_reset_after of them in a row (0: never)."""
        self.refused_in_a_row += 1
        after = self.params.fix_reset_after
        return after > 0 and self.refused_in_a_row >= after

    def _depth_variance(self) -> float:
        p = self.params
        return p.depth_std ** 2 + p.depth_resolution ** 2 / 12.0

    def _depth(self, z: float) -> None:
        x, P = self.position
        H, R = [[0.0, 0.0, 1.0]], [[self._depth_variance()]]
        nu, S, S_inv, nis = innovation(x, P, H, R, [z])
        if self._gated("depth", nis, 1):
            self.position = update(x, P, H, R, nu, S_inv)

    def _remember(self, t: float, dp: list[float] | None, Q: list[list[float]] | None, depth: float | None) -> None:
        x, P = self.position  # never changed in place (every step and update makes new lists): kept, not copied
        self.history.append([t, dp, Q, depth, x, P])
        while self.history and self.history[0][0] < t - self.params.history:
            self.history.popleft()

    def _fix(self, m: tuple[float, ...]) -> None:
        """The acoustic fix of ping time usbl_time: update the stored step of that time, replay the steps since."""
        t_ping = m[USBL_TIME]
        index = next((i for i, entry in enumerate(self.history) if abs(entry[0] - t_ping) <= 1e-6), None)
        if index is None:  # older than the history (or not a communication point): refused
            self.rejected["usbl"] += 1
            return
        _, _, _, _, x, P = self.history[index]
        R = [[m[USBL_STD] ** 2, 0.0, 0.0], [0.0, m[USBL_STD] ** 2, 0.0], [0.0, 0.0, m[USBL_STD] ** 2]]
        H = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]]
        z = [m[USBL], m[USBL + 1], m[USBL + 2]]
        nu, S, S_inv, nis = innovation(x, P, H, R, z)
        if self._gated("usbl", nis, 3):
            self.refused_in_a_row = 0
            x, P = update(x, P, H, R, nu, S_inv)
        elif self._locked_out():
            x, P = z, R  # the fixes have disagreed with the estimate too often in a row: the estimate is wrong
            self.refused_in_a_row, self.position_resets = 0, self.position_resets + 1
        else:
            return
        self.history[index][4:] = [x, P]
        Hd, Rd = [[0.0, 0.0, 1.0]], [[self._depth_variance()]]
        for entry in list(self.history)[index + 1:]:
            _, dp, Q, depth, _, _ = entry
            x, P = _moved((x, P), dp, Q)
            if depth is not None:
                nu, S, S_inv, nis = innovation(x, P, Hd, Rd, [depth])
                if nis <= self.params.gate_1:
                    x, P = update(x, P, Hd, Rd, nu, S_inv)
            entry[4:] = [x, P]
        self.position = (x, P)

    # ----- outputs
    def estimate(self) -> tuple[float, ...]:
        """The 12 states in STATES order (m, rad, m/s, rad/s); psi continuous (not wrapped)."""
        pos, (u, v, w) = self.position[0], self.velocity
        return (pos[0], pos[1], pos[2], self.roll[0][0], self.pitch[0][0], self.heading[0][0], u[0][0], v[0][0],
                w[0][0], *self.rates)

    def standard_deviations(self) -> tuple[float, ...]:
        """The standard deviation of each of the 12 states (the rates': the gyro noise per sample and the bias)."""
        P, (u, v, w) = self.position[1], self.velocity
        roll, pitch, heading = self.roll[1], self.pitch[1], self.heading[1]
        white = self.params.gyro_noise_density ** 2 / max(self._last_dt, 1e-12)
        return (math.sqrt(P[0][0]), math.sqrt(P[1][1]), math.sqrt(P[2][2]), math.sqrt(roll[0][0]),
                math.sqrt(pitch[0][0]), math.sqrt(heading[0][0]), math.sqrt(u[1][0][0]), math.sqrt(v[1][0][0]),
                math.sqrt(w[1][0][0]), math.sqrt(roll[1][1] + white), math.sqrt(pitch[1][1] + white),
                math.sqrt(heading[1][1] + white))

    def position_covariance(self) -> tuple[float, ...]:
        """(P_xx, P_xy, P_xz, P_yy, P_yz, P_zz) in m^2."""
        P = self.position[1]
        return P[0][0], P[0][1], P[0][2], P[1][1], P[1][2], P[2][2]

    def biases(self) -> tuple[float, ...]:
        """The estimated gyro biases (rad/s) and accelerometer biases (m/s^2)."""
        u, v, w = self.velocity
        return self.roll[0][1], self.pitch[0][1], self.heading[0][1], u[0][1], v[0][1], w[0][1]

    def outputs(self) -> tuple[float, ...]:
        """The navigation FMU's Real outputs, in their order: the estimate, the standard deviations, the position
        covariance, the heading's variance, each sensor's last NIS (SENSORS order), the biases."""
        return (*self.estimate(), *self.standard_deviations(), *self.position_covariance(), self.heading[1][0][0],
                *[self.nis[s] for s in SENSORS], *self.biases())

    def counts(self) -> tuple[int, ...]:
        """The navigation FMU's Integer outputs: the measurements each gate refused (SENSORS order), then the
        position resets."""
        return (*[self.rejected[s] for s in SENSORS], self.position_resets)

    def snapshot(self) -> dict[str, object]:
        """The state as JSON-serialisable data, copies of what later steps change in place (the velocity's list,
        the NIS and the counts, the history's entries; the filters' own lists are replaced, never changed)."""
        velocity = None if self.t is None else list(self.velocity)
        return {"t": self.t, "roll": self.roll, "pitch": self.pitch, "heading": self.heading,
                "velocity": velocity, "position": self.position, "rates": self.rates, "nis": dict(self.nis),
                "rejected": dict(self.rejected), "refused_in_a_row": self.refused_in_a_row,
                "position_resets": self.position_resets, "history": [list(e) for e in self.history],
                "last_dt": self._last_dt}

    def restore(self, snapshot: dict[str, Any]) -> None:
        """Continue from a `snapshot()` (also after a JSON round trip)."""
        s = snapshot
        self.t = s["t"]
        if self.t is not None:
            self.roll, self.pitch, self.heading = (tuple(s[k]) for k in ("roll", "pitch", "heading"))
            self.velocity = [tuple(a) for a in s["velocity"]]
            self.position, self.rates = tuple(s["position"]), tuple(s["rates"])
        self.nis, self.rejected = dict(s["nis"]), dict(s["rejected"])
        self.refused_in_a_row, self.position_resets = s["refused_in_a_row"], s["position_resets"]
        self.history = deque(list(e) for e in s["history"])
        self._last_dt = s["last_dt"]


def write_step(nav: NavigationFilter, t: float, h: float, inputs: list[float], outputs: list[float],
               integer_inputs: list[int], integer_outputs: list[int]) -> int:
    """`step_slots` to t + h (s) over h, as the navigation FMU's co-simulation step in C: the FMU binding calls it
    on its slots (docs/binding.md). inputs: the measurements (MEASUREMENT_INPUTS); integer_inputs: the flags
    (FLAG_INPUTS, 0 or 1); outputs: `outputs()`; integer_outputs: `counts()`. Returns 0."""
    nav.step_slots(t + h, tuple([inputs[i] for i in range(len(MEASUREMENT_INPUTS))]),
                   tuple([integer_inputs[i] for i in range(len(FLAG_INPUTS))]), h)
    values, counts = nav.outputs(), nav.counts()
    for i in range(len(values)):
        outputs[i] = values[i]
    for i in range(len(counts)):
        integer_outputs[i] = counts[i]
    return 0
