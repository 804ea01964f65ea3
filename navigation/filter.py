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
from array import array
from typing import TYPE_CHECKING

from ..plant.kinematics import rotation
from . import kalman
from .parameters import NavigationParameters

if TYPE_CHECKING:
    from collections.abc import Mapping, MutableSequence, Sequence
    from typing import Any

#: The estimated states, in the plant's order (plant.STATE_NAMES).
STATES = ("x", "y", "z", "phi", "theta", "psi", "u", "v", "w", "p", "q", "r")
#: The NIS of each sensor's last update, and the count of measurements each gate refused.
SENSORS = ("ahrs", "dvl", "depth", "usbl")
AHRS_GATE, DVL_GATE, DEPTH_GATE, USBL_GATE = range(len(SENSORS))  # each sensor's slot in SENSORS order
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


#: The navigation FMU's Real outputs (`outputs()`), where each group starts: the 12 estimated states (STATES),
#: their standard deviations, the position covariance (6), the heading's variance, the NIS of each sensor's last
#: update (SENSORS), the estimated biases (gyro p, q, r; accelerometer x, y, z).
ESTIMATE, DEVIATIONS, COVARIANCE, HEADING_VARIANCE, NIS, BIASES, N_OUTPUTS = 0, 12, 24, 30, 31, 35, 41
#: An entry of the position filter's history, ENTRY_SIZE doubles, where each field starts: the step's time t (s),
#: its move dp (m, 3) and noise Q (m^2, 3 x 3), whether a depth sample came in it (1.0 or 0.0) and its value (m),
#: the position x (3) and covariance P (3 x 3) after it. The first entry's move is zero.
ENTRY_T, ENTRY_DP, ENTRY_Q, ENTRY_HAS_DEPTH, ENTRY_DEPTH, ENTRY_X, ENTRY_P, ENTRY_SIZE = 0, 1, 4, 13, 14, 15, 18, 27
#: The filter's state arrays by name (their layout: navigation.kalman), which snapshot() copies.
STATE_ARRAYS = ("tilt_x", "tilt_P", "heading_x", "heading_P", "velocity_x", "velocity_P", "position_x",
                "position_P", "rates", "nis_values", "rejected_counts")
_FIRST_CAPACITY = 64  # history entries before the ring first grows


class NavigationFilter:
    """The filter's state and its step; `step(t, m, new)` (or `step_slots`) at every communication point t (s).

    m: {measurement name: value} as the sensors output them (sensors.MEASUREMENT_NAMES), new:
    {flag name: bool, or 0 and 1} (sensors.FLAG_NAMES). The first call initialises the filter from the samples
    then present and the prior.

    State (flat arrays, navigation.kalman's layout; C arrays in the compiled build): tilt_x, tilt_P the pairs
    (phi, gyro bias p) and (theta, gyro bias q); heading_x, heading_P (psi, gyro bias r, AHRS heading error);
    velocity_x, velocity_P a pair (velocity over ground, accelerometer bias) per body axis; position_x,
    position_P (NED); rates the bias-corrected gyro; nis_values and rejected_counts per sensor (SENSORS); the
    position filter's history of the last `history` seconds in a ring of entries (ENTRY_*).
    """

    def __init__(self, params: NavigationParameters | None = None) -> None:
        self.params = p = (params or NavigationParameters()).validate()
        # the parameters as the steps use them (typed attributes in the compiled build)
        self.gyro_var, self.gyro_walk_var = p.gyro_noise_density ** 2, p.gyro_bias_walk ** 2  # per Hz, per s
        self.accel_var, self.accel_walk_var = p.accel_noise_density ** 2, p.accel_bias_walk ** 2
        self.heading_error_var, self.heading_error_tau = p.ahrs_heading_bias_std ** 2, p.ahrs_heading_bias_tau
        self.tilt_var, self.heading_var = p.ahrs_roll_pitch_std ** 2, p.ahrs_heading_std ** 2
        self.depth_var = p.depth_std ** 2 + p.depth_resolution ** 2 / 12.0
        self.gravity, self.velocity_error_time, self.attitude_error_time = (p.gravity, p.velocity_error_time,
                                                                            p.attitude_error_time)
        self.gate_1, self.gate_3, self.history_time = p.gate_1, p.gate_3, p.history
        self.fix_reset_after = p.fix_reset_after
        self.started = False
        self.t = 0.0  # s, the last step's time once started
        self.tilt_x, self.tilt_P = [0.0] * 4, [0.0] * 8
        self.heading_x, self.heading_P = [0.0] * 3, [0.0] * 9
        self.velocity_x, self.velocity_P = [0.0] * 6, [0.0] * 12
        self.position_x, self.position_P = [0.0] * 3, [0.0] * 9
        self.rates = [0.0] * 3
        self.nis_values = [0.0] * 4  # per sensor of SENSORS
        self.rejected_counts = [0] * 4
        self.refused_in_a_row = 0  # acoustic fixes the gate refused since the last it took
        self.position_resets = 0  # acoustic fixes taken as the position after a lock-out
        self._last_dt = 0.01  # s, the last step's length: the gyro's white noise per sample in the rates' deviation
        self._clear_history(_FIRST_CAPACITY)

    # ----- initialisation
    def _initialise(self, t: float, m: Sequence[float], new: Sequence[int]) -> None:
        p = self.params
        ahrs = new[AHRS_NEW]
        rp = self.tilt_var if ahrs else math.pi ** 2
        b0 = p.gyro_bias_init_std ** 2
        self.tilt_x = [m[AHRS] if ahrs else 0.0, 0.0, m[AHRS + 1] if ahrs else 0.0, 0.0]
        self.tilt_P = [rp, 0.0, 0.0, b0, rp, 0.0, 0.0, b0]
        heading = self.heading_var if ahrs else math.pi ** 2
        e0 = self.heading_error_var
        # the first AHRS heading is psi + e: psi's variance holds both, psi and e anti-correlated
        self.heading_x = [m[AHRS + 2] if ahrs else 0.0, 0.0, 0.0]
        self.heading_P = [heading + e0, 0.0, -e0, 0.0, b0, 0.0, -e0, 0.0, e0]
        dvl = new[DVL_NEW] and new[DVL_VALID]
        var_v = m[DVL_STD] ** 2 if dvl else p.velocity_init_std ** 2
        a0 = p.accel_bias_init_std ** 2
        self.velocity_x = [m[DVL] if dvl else 0.0, 0.0, m[DVL + 1] if dvl else 0.0, 0.0, m[DVL + 2] if dvl else 0.0,
                           0.0]
        self.velocity_P = [var_v, 0.0, 0.0, a0, var_v, 0.0, 0.0, a0, var_v, 0.0, 0.0, a0]
        s2 = p.position_init_std ** 2
        self.position_x = [p.position_init_x, p.position_init_y, p.position_init_z]
        self.position_P = [s2, 0.0, 0.0, 0.0, s2, 0.0, 0.0, 0.0, s2]
        self.t, self.started = t, True
        self._rates(m)
        if new[DEPTH_NEW]:
            self._depth(self.position_x, self.position_P, m[DEPTH], True)
        zero = [0.0] * 9  # a C array in the compiled build
        self._remember(t, zero, zero, new[DEPTH_NEW], m[DEPTH])
        if new[USBL_NEW]:
            self._fix(m)

    # ----- the step
    def step(self, t: float, m: Mapping[str, float], new: Mapping[str, int], dt: float | None = None) -> None:
        """Predict from the last call's time to t (s) on the newest IMU samples, then take the new samples.

        m: {measurement name: value} (at least MEASUREMENT_INPUTS'), new: {flag name: bool, or 0 and 1} (at least
        FLAG_INPUTS'). dt: the time since the last call (s), when the caller knows it as a number of its own (its
        communication step), else t less the last call's t: the two differ by a rounding of t.
        """
        self.step_slots(t, [m[name] for name in MEASUREMENT_INPUT_NAMES], [new[name] for name in FLAG_INPUTS], dt)

    def step_slots(self, t: float, m: Sequence[float], new: Sequence[int], dt: float | None = None) -> None:
        """`step` with the measurements in MEASUREMENT_INPUTS order (m, floats) and the flags in FLAG_INPUTS order
        (new: bools, or 0 and 1), as the navigation FMU hands them over."""
        values = [m[i] for i in range(len(MEASUREMENT_INPUTS))]  # C arrays in the compiled build
        flags = [1 if new[i] else 0 for i in range(len(FLAG_INPUTS))]
        self._step(t, values, flags, (t - self.t if dt is None else dt) if self.started else 0.0)

    def _step(self, t: float, m: Sequence[float], new: Sequence[int], dt: float) -> None:
        """`step_slots` over dt (s) on arrays (C arrays in the compiled build, the FMU's slots in its C step)."""
        if not self.started:
            self._initialise(t, m, new)
            return
        self.t = t
        if dt > 0:
            self._last_dt = dt
        self._rates(m)
        self._predict_attitude(dt)
        self._predict_velocity(dt, m)
        dp, Q = [0.0] * 3, [0.0] * 9  # C arrays in the compiled build
        self._predict_position(dt, dp, Q)
        if new[AHRS_NEW]:
            self._ahrs(m)
        if new[DVL_NEW] and new[DVL_VALID]:
            self._dvl(m)
        if new[DEPTH_NEW]:
            self._depth(self.position_x, self.position_P, m[DEPTH], True)
        self._remember(t, dp, Q, new[DEPTH_NEW], m[DEPTH])
        if new[USBL_NEW]:
            self._fix(m)

    def _rates(self, m: Sequence[float]) -> None:
        """The body rates (p, q, r) in rad/s: the gyro less the estimated biases."""
        self.rates[0] = m[GYRO] - self.tilt_x[1]
        self.rates[1] = m[GYRO + 1] - self.tilt_x[3]
        self.rates[2] = m[GYRO + 2] - self.heading_x[1]

    def _predict_attitude(self, dt: float) -> None:
        phi, theta = self.tilt_x[0], self.tilt_x[2]
        cf, sf, ct, tt = math.cos(phi), math.sin(phi), math.cos(theta), math.tan(theta)
        wp, wq, wr = self.rates[0], self.rates[1], self.rates[2]
        rate_roll, rate_pitch = wp + sf * tt * wq + cf * tt * wr, cf * wq - sf * wr
        rate_heading = (sf * wq + cf * wr) / ct
        gyro, walk = self.gyro_var * dt, self.gyro_walk_var * dt
        # the roll rate's gain on the bias is 1, the pitch rate's cos(phi)
        self.tilt_x[0] = phi + rate_roll * dt
        kalman.predict_integrator(self.tilt_P, 0, dt, gyro, walk)
        self.tilt_x[2] = theta + rate_pitch * dt
        kalman.predict_integrator(self.tilt_P, 1, cf * dt, cf * cf * gyro, walk)
        a = math.exp(-dt / self.heading_error_tau)
        k = cf / ct
        c = k * dt
        P = self.heading_P
        p00, p01, p02, p11, p12, p22 = P[0], P[1], P[2], P[4], P[5], P[8]
        q_e = self.heading_error_var * (1.0 - a * a)
        # F P F^T + Q with F = [[1, -c, 0], [0, 1, 0], [0, 0, a]], written out
        b01, b02 = p01 - c * p11, a * (p02 - c * p12)
        P[0], P[1], P[2] = p00 - 2.0 * c * p01 + c * c * p11 + k * k * gyro, b01, b02
        P[3], P[4], P[5] = b01, p11 + walk, a * p12
        P[6], P[7], P[8] = b02, a * p12, a * a * p22 + q_e
        self.heading_x[0] = self.heading_x[0] + rate_heading * dt
        self.heading_x[2] = a * self.heading_x[2]

    def _predict_velocity(self, dt: float, m: Sequence[float]) -> None:
        phi, theta = self.tilt_x[0], self.tilt_x[2]
        g = self.gravity
        gravity = [-g * math.sin(theta), g * math.cos(theta) * math.sin(phi), g * math.cos(theta) * math.cos(phi)]
        u, v, w = self.velocity_x[0], self.velocity_x[2], self.velocity_x[4]
        wp, wq, wr = self.rates[0], self.rates[1], self.rates[2]
        coriolis = [wq * w - wr * v, wr * u - wp * w, wp * v - wq * u]
        tilt = [self.tilt_P[4], self.tilt_P[0], 0.0]  # attitude variances that tilt gravity into x, y
        walk = self.accel_walk_var * dt
        for i in range(3):
            accel = m[ACCEL + i] - self.velocity_x[2 * i + 1] + gravity[i] - coriolis[i]
            q = (self.accel_var + g * g * tilt[i] * 2.0 * self.velocity_error_time) * dt
            self.velocity_x[2 * i] = self.velocity_x[2 * i] + accel * dt
            kalman.predict_integrator(self.velocity_P, i, dt, q, walk)

    def _predict_position(self, dt: float, dp: MutableSequence[float], Q: MutableSequence[float]) -> None:
        """Move the position on by J1 v dt; write the move and its noise into dp and Q (what a replay repeats)."""
        phi, theta, psi = self.tilt_x[0], self.tilt_x[2], self.heading_x[0]
        J = rotation(math.cos(phi), math.sin(phi), math.cos(theta), math.sin(theta), math.cos(psi), math.sin(psi))
        # J1 by rows, the velocity and its variances: C arrays in the compiled build
        J1 = [J[0][0], J[0][1], J[0][2], J[1][0], J[1][1], J[1][2], J[2][0], J[2][1], J[2][2]]
        vel = [self.velocity_x[0], self.velocity_x[2], self.velocity_x[4]]
        var = [self.velocity_P[0], self.velocity_P[4], self.velocity_P[8]]
        for i in range(3):
            s = 0.0
            for k in range(3):
                s += J1[3 * i + k] * vel[k]
            dp[i] = dt * s
        # the velocity error in NED: J1 diag(var) J1^T, plus the heading error turning the horizontal velocity
        north, east = dp[0] / dt if dt else 0.0, dp[1] / dt if dt else 0.0
        s_psi = self.heading_P[0]
        # the heading error turns the horizontal velocity; pitch and roll errors tilt surge and sway into depth
        down = vel[0] * vel[0] * self.tilt_P[4] + vel[1] * vel[1] * self.tilt_P[0]
        cross = -east * north * s_psi
        turn = [east * east * s_psi, cross, 0.0, cross, north * north * s_psi, 0.0, 0.0, 0.0, down]
        scale, turning = 2.0 * self.velocity_error_time * dt, 2.0 * self.attitude_error_time * dt
        for i in range(3):
            for j in range(3):
                s = 0.0
                for k in range(3):
                    s += J1[3 * i + k] * var[k] * J1[3 * j + k]
                Q[3 * i + j] = scale * s + turning * turn[3 * i + j]
        _move(self.position_x, self.position_P, dp, Q)

    # ----- updates
    def _gated(self, sensor: int, nis: float, n: int) -> bool:
        """Record the NIS of the sensor (its slot in SENSORS); whether the gate of an n-vector (1 or 3) lets the
        measurement through."""
        self.nis_values[sensor] = nis
        if nis > (self.gate_1 if n == 1 else self.gate_3):
            self.rejected_counts[sensor] += 1
            return False
        return True

    def _ahrs(self, m: Sequence[float]) -> None:
        tilt_x, tilt_P = [0.0] * 4, [0.0] * 8  # the updated roll and pitch pairs; C arrays in the compiled build
        nis = kalman.update_value(self.tilt_x, self.tilt_P, 0, m[AHRS], self.tilt_var, True, tilt_x, tilt_P)
        nis += kalman.update_value(self.tilt_x, self.tilt_P, 1, m[AHRS + 1], self.tilt_var, True, tilt_x, tilt_P)
        H, R = [1.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0], [self.heading_var, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0]
        z = [m[AHRS + 2], 0.0, 0.0]
        nu, S_inv = [0.0] * 3, [0.0] * 9
        nis += kalman.innovation(self.heading_x, self.heading_P, H, R, z, 3, 1, True, nu, S_inv)
        if self._gated(AHRS_GATE, nis, 3):
            kalman.copy(tilt_x, self.tilt_x, 4)
            kalman.copy(tilt_P, self.tilt_P, 8)
            kalman.update(self.heading_x, self.heading_P, H, R, nu, S_inv, 3, 1)

    def _dvl(self, m: Sequence[float]) -> None:
        R = m[DVL_STD] ** 2
        velocity_x, velocity_P = [0.0] * 6, [0.0] * 12  # the updated pairs; C arrays in the compiled build
        nis = 0.0
        for i in range(3):
            nis += kalman.update_value(self.velocity_x, self.velocity_P, i, m[DVL + i], R, False, velocity_x,
                                       velocity_P)
        if self._gated(DVL_GATE, nis, 3):
            kalman.copy(velocity_x, self.velocity_x, 6)
            kalman.copy(velocity_P, self.velocity_P, 12)

    def _locked_out(self) -> bool:
        """Count a refused acoustic fix; whether it ends a lock-out: fix_reset_after of them in a row (0: never)."""
        self.refused_in_a_row += 1
        return self.fix_reset_after > 0 and self.refused_in_a_row >= self.fix_reset_after

    def _depth(self, x: MutableSequence[float], P: MutableSequence[float], z: float, live: bool) -> None:
        """The depth update of the position filter (x, P), in place, by the sample z (m) if the gate lets it
        through; live: record its NIS and count a refusal (a replay of the history does neither)."""
        H, R = [0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0], [self.depth_var, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0]
        zs = [z, 0.0, 0.0]
        nu, S_inv = [0.0] * 3, [0.0] * 9  # C arrays in the compiled build
        nis = kalman.innovation(x, P, H, R, zs, 3, 1, False, nu, S_inv)
        if self._gated(DEPTH_GATE, nis, 1) if live else nis <= self.gate_1:
            kalman.update(x, P, H, R, nu, S_inv, 3, 1)

    # ----- the position filter's history: a ring of entries, oldest first from ring_start
    def _clear_history(self, capacity: int) -> None:
        """An empty history with room for `capacity` entries."""
        self.ring = array("d", bytes(8 * ENTRY_SIZE * capacity))
        self.ring_capacity, self.ring_start, self.ring_count = capacity, 0, 0

    def _entry(self, k: int) -> int:
        """Where the k-th oldest entry of the history starts in the ring."""
        return ENTRY_SIZE * ((self.ring_start + k) % self.ring_capacity)

    def _load(self, e: int, field: int, target: MutableSequence[float], n: int) -> None:
        for i in range(n):
            target[i] = self.ring[e + field + i]

    def _store(self, e: int, field: int, source: Sequence[float], n: int) -> None:
        for i in range(n):
            self.ring[e + field + i] = source[i]

    def _remember(self, t: float, dp: Sequence[float], Q: Sequence[float], has_depth: int, depth: float) -> None:
        """Append the step to the history (the position filter after it) and drop what is older than `history`."""
        if self.ring_count == self.ring_capacity:
            self._grow()
        e = self._entry(self.ring_count)
        self.ring[e + ENTRY_T] = t
        self._store(e, ENTRY_DP, dp, 3)
        self._store(e, ENTRY_Q, Q, 9)
        self.ring[e + ENTRY_HAS_DEPTH] = 1.0 if has_depth else 0.0
        self.ring[e + ENTRY_DEPTH] = depth
        self._store(e, ENTRY_X, self.position_x, 3)
        self._store(e, ENTRY_P, self.position_P, 9)
        self.ring_count += 1
        while self.ring_count and self.ring[self._entry(0) + ENTRY_T] < t - self.history_time:
            self.ring_start = (self.ring_start + 1) % self.ring_capacity
            self.ring_count -= 1

    def _grow(self) -> None:
        """Twice the ring's capacity, the entries kept in order."""
        old, start, count, capacity = self.ring, self.ring_start, self.ring_count, self.ring_capacity
        self._clear_history(2 * capacity)
        for k in range(count):
            e = ENTRY_SIZE * ((start + k) % capacity)
            for i in range(ENTRY_SIZE):
                self.ring[ENTRY_SIZE * k + i] = old[e + i]
        self.ring_count = count

    def _fix(self, m: Sequence[float]) -> None:
        """The acoustic fix of ping time usbl_time: update the stored step of that time, replay the steps since."""
        t_ping = m[USBL_TIME]
        index = -1
        for k in range(self.ring_count):
            if abs(self.ring[self._entry(k) + ENTRY_T] - t_ping) <= 1e-6:
                index = k
                break
        if index < 0:  # older than the history (or not a communication point): refused
            self.rejected_counts[USBL_GATE] += 1
            return
        x, P = [0.0] * 3, [0.0] * 9  # the position filter along the replay; C arrays in the compiled build
        e = self._entry(index)
        self._load(e, ENTRY_X, x, 3)
        self._load(e, ENTRY_P, P, 9)
        r = m[USBL_STD] ** 2
        R, H = [r, 0.0, 0.0, 0.0, r, 0.0, 0.0, 0.0, r], [1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0]
        z = [m[USBL], m[USBL + 1], m[USBL + 2]]
        nu, S_inv = [0.0] * 3, [0.0] * 9
        nis = kalman.innovation(x, P, H, R, z, 3, 3, False, nu, S_inv)
        if self._gated(USBL_GATE, nis, 3):
            self.refused_in_a_row = 0
            kalman.update(x, P, H, R, nu, S_inv, 3, 3)
        elif self._locked_out():
            kalman.copy(z, x, 3)  # the fixes have disagreed with the estimate too often in a row: the estimate is wrong
            kalman.copy(R, P, 9)
            self.refused_in_a_row, self.position_resets = 0, self.position_resets + 1
        else:
            return
        self._store(e, ENTRY_X, x, 3)
        self._store(e, ENTRY_P, P, 9)
        dp, Q = [0.0] * 3, [0.0] * 9
        for k in range(index + 1, self.ring_count):
            e = self._entry(k)
            self._load(e, ENTRY_DP, dp, 3)
            self._load(e, ENTRY_Q, Q, 9)
            _move(x, P, dp, Q)
            if self.ring[e + ENTRY_HAS_DEPTH]:
                self._depth(x, P, self.ring[e + ENTRY_DEPTH], False)
            self._store(e, ENTRY_X, x, 3)
            self._store(e, ENTRY_P, P, 9)
        kalman.copy(x, self.position_x, 3)
        kalman.copy(P, self.position_P, 9)

    def history(self) -> list[list[Any]]:
        """The history, oldest first: per step [t, dp, Q, depth, x, P] (s, m, m^2 by rows of 3, m or None when no
        depth sample came, m, m^2 by rows of 3) of the position filter after that step."""
        entries = []
        for k in range(self.ring_count):
            e = self._entry(k)
            entry = [self.ring[e + i] for i in range(ENTRY_SIZE)]
            depth = entry[ENTRY_DEPTH] if entry[ENTRY_HAS_DEPTH] else None
            entries.append([entry[ENTRY_T], entry[ENTRY_DP:ENTRY_Q], entry[ENTRY_Q:ENTRY_HAS_DEPTH], depth,
                            entry[ENTRY_X:ENTRY_P], entry[ENTRY_P:]])
        return entries

    # ----- outputs
    def _write_outputs(self, out: MutableSequence[float]) -> None:
        """The navigation FMU's Real outputs into out, N_OUTPUTS of them (where each group starts: ESTIMATE ...)."""
        x, P = self.position_x, self.position_P
        out[0], out[1], out[2] = x[0], x[1], x[2]
        out[3], out[4], out[5] = self.tilt_x[0], self.tilt_x[2], self.heading_x[0]
        out[6], out[7], out[8] = self.velocity_x[0], self.velocity_x[2], self.velocity_x[4]
        out[9], out[10], out[11] = self.rates[0], self.rates[1], self.rates[2]
        # the rates' deviation: the gyro's white noise per sample and the bias's
        white = self.gyro_var / max(self._last_dt, 1e-12)
        d = DEVIATIONS
        out[d], out[d + 1], out[d + 2] = math.sqrt(P[0]), math.sqrt(P[4]), math.sqrt(P[8])
        out[d + 3], out[d + 4] = math.sqrt(self.tilt_P[0]), math.sqrt(self.tilt_P[4])
        out[d + 5] = math.sqrt(self.heading_P[0])
        for i in range(3):
            out[d + 6 + i] = math.sqrt(self.velocity_P[4 * i])
        out[d + 9], out[d + 10] = math.sqrt(self.tilt_P[3] + white), math.sqrt(self.tilt_P[7] + white)
        out[d + 11] = math.sqrt(self.heading_P[4] + white)
        c = COVARIANCE
        out[c], out[c + 1], out[c + 2], out[c + 3], out[c + 4], out[c + 5] = P[0], P[1], P[2], P[4], P[5], P[8]
        out[HEADING_VARIANCE] = self.heading_P[0]
        for i in range(len(SENSORS)):
            out[NIS + i] = self.nis_values[i]
        b = BIASES
        out[b], out[b + 1], out[b + 2] = self.tilt_x[1], self.tilt_x[3], self.heading_x[1]
        out[b + 3], out[b + 4], out[b + 5] = self.velocity_x[1], self.velocity_x[3], self.velocity_x[5]

    def outputs(self) -> tuple[float, ...]:
        """The navigation FMU's Real outputs, in their order: the estimate, the standard deviations, the position
        covariance, the heading's variance, each sensor's last NIS (SENSORS order), the biases."""
        out = [0.0] * 41  # N_OUTPUTS; a C array in the compiled build
        self._write_outputs(out)
        return tuple(out)

    def estimate(self) -> tuple[float, ...]:
        """The 12 states in STATES order (m, rad, m/s, rad/s); psi continuous (not wrapped)."""
        return self.outputs()[ESTIMATE:DEVIATIONS]

    def standard_deviations(self) -> tuple[float, ...]:
        """The standard deviation of each of the 12 states (the rates': the gyro noise per sample and the bias)."""
        return self.outputs()[DEVIATIONS:COVARIANCE]

    def position_covariance(self) -> tuple[float, ...]:
        """(P_xx, P_xy, P_xz, P_yy, P_yz, P_zz) in m^2."""
        return self.outputs()[COVARIANCE:HEADING_VARIANCE]

    def biases(self) -> tuple[float, ...]:
        """The estimated gyro biases (rad/s) and accelerometer biases (m/s^2)."""
        return self.outputs()[BIASES:N_OUTPUTS]

    def counts(self) -> tuple[int, ...]:
        """The navigation FMU's Integer outputs: the measurements each gate refused (SENSORS order), then the
        position resets."""
        return (*[self.rejected_counts[i] for i in range(len(SENSORS))], self.position_resets)

    @property
    def nis(self) -> dict[str, float]:
        """{sensor: the NIS of its last update} (SENSORS)."""
        return dict(zip(SENSORS, self.nis_values))

    @property
    def rejected(self) -> dict[str, int]:
        """{sensor: the measurements its gate refused} (SENSORS)."""
        return dict(zip(SENSORS, self.rejected_counts))

    def snapshot(self) -> dict[str, object]:
        """The state as JSON-serialisable data (copies: later steps do not change it)."""
        state: dict[str, object] = {name: list(getattr(self, name)) for name in STATE_ARRAYS}
        state.update(t=self.t if self.started else None, refused_in_a_row=self.refused_in_a_row,
                     position_resets=self.position_resets, last_dt=self._last_dt, history=self.history())
        return state

    def restore(self, snapshot: dict[str, Any]) -> None:
        """Continue from a `snapshot()` (also after a JSON round trip)."""
        s = snapshot
        for name in STATE_ARRAYS:
            setattr(self, name, s[name])
        self.started, self.t = s["t"] is not None, s["t"] or 0.0
        self.refused_in_a_row, self.position_resets, self._last_dt = (s["refused_in_a_row"], s["position_resets"],
                                                                      s["last_dt"])
        self._clear_history(max(_FIRST_CAPACITY, len(s["history"])))
        for k, (t, dp, Q, depth, x, P) in enumerate(s["history"]):
            entry = [t, *dp, *Q, 0.0 if depth is None else 1.0, depth or 0.0, *x, *P]
            for i in range(ENTRY_SIZE):
                self.ring[ENTRY_SIZE * k + i] = entry[i]
        self.ring_count = len(s["history"])


def _move(x: MutableSequence[float], P: MutableSequence[float], dp: Sequence[float], Q: Sequence[float]) -> None:
    """The position filter (x, P) after x += dp, P += Q, in place (its model: F = I)."""
    for i in range(3):
        x[i] = x[i] + dp[i]
    for i in range(9):
        P[i] = P[i] + Q[i]


def write_step(nav: NavigationFilter, t: float, h: float, inputs: Sequence[float], outputs: MutableSequence[float],
               integer_inputs: Sequence[int], integer_outputs: MutableSequence[int]) -> int:
    """The step to t + h (s) over h, as the navigation FMU's co-simulation step in C: the FMU binding calls it on
    its slots (docs/binding.md). inputs: the measurements (MEASUREMENT_INPUTS); integer_inputs: the flags
    (FLAG_INPUTS, 0 or 1); outputs: `outputs()`; integer_outputs: `counts()`. Returns 0."""
    nav._step(t + h, inputs, integer_inputs, h)
    nav._write_outputs(outputs)
    for i in range(len(SENSORS)):
        integer_outputs[i] = nav.rejected_counts[i]
    integer_outputs[len(SENSORS)] = nav.position_resets
    return 0
