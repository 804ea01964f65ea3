"""The discrete-time tracking controller: the law of `controller.law` sampled once per step.

Discretisation. The controller samples its inputs once per communication step
and holds its outputs over the step:

- `sample(t, y)` computes the thrust command F_c(t) and the diagnostics from
  the measurement y(t) and the reference at t, using the internal states at t.
  It changes no state, so it may be repeated (at initialization and again at
  the first step) and a refused sample leaves everything as it was.
- `advance(sample, h)` moves the internal states from t to t + h with the
  sampled signals held over the step:
  * filters (Types 1, 3), kappa y_dot + y = y_d with y_d held: the exact
    solution y += (y_d - y)(1 - exp(-h / kappa)), stable for every h;
  * Type 2 (no filters): y_f = y_d, and y_f_dot is the backward difference
    (y_d(t) - y_d(t - h)) / h over one controller step (zero at the first sample),
    or with type2_derivative = 2 the dirty derivative (y_d - s) / kappa_d, where
    kappa_d s_dot + s = y_d advances like a filter;
  * anti-windup, xi_dot = -K_xi xi - g xi + dF with dF = sat(F_c) - F_c and
    g = c / |xi|^2 outside the dead zone |xi| < sigma, 0 inside it (c of
    eq. (20)); dF and c held. Inside the dead zone the linear ODE is solved
    exactly: xi = dF / K_xi + (xi - dF / K_xi) exp(-K_xi h). If that solution
    leaves the zone while the outer field points back in (always so when every
    K_xi > 1/2), the exact solution slides on |xi| = sigma (the two fields
    differ by a radial term only): xi is put back on that sphere radially.
    Outside the zone, an exponential-Euler step with g frozen. An explicit
    Euler step would diverge there (g h > 2 once |dF| > 2 N at sigma = 0.1,
    h = 0.01 s) and, like any step that ignores the boundary, would let xi
    chatter across it with an amplitude of about |dF| h instead of staying on it.
  * Type 4: the observer's estimate by an explicit Euler step; the sway
    filter T_v4 v_f_dot + v_f = v (T_v4_sat over a step whose command saturates)
    and the lag model T_lag F_hat_dot + F_hat = sat(F_c)
    (`controller.lag`) by their exact solutions with v and sat(F_c) held,
    its pose filter (`controller.pose_filter`) by Heun's method from the
    previous sample's velocities to this one's, and its path offset
    (`controller.path_offset`) by an explicit Euler step (docs/model.md §11).
    The reference's turn rate is the backward difference of psi_ref over the
    previous step (zero at the first sample).
- The filters start at their virtual controls at the first sample: until the
  first `advance` every sample takes y_f = y_d (y_f_dot = 0); Type 4's sway
  filter starts at the first measured v, its lag model at zero thrust, its
  pose filter at the first measured pose.

A master that steps the controller before the plant (Gauss-Seidel) gets a
sampled loop with zero-order hold and no delay: F_c(t) drives the plant over
[t, t + h]. With Jacobi coupling the plant sees F_c one step late.
Standard library only: this module runs inside the controller FMU.
"""
from __future__ import annotations

import math
from typing import TYPE_CHECKING

from ..plant.dynamics import Vehicle, generalized_force, n, n_current
from ..plant.kinematics import euler_rate_map, rotation
from ..plant.parameters import DAMPING_TERMS, require
from ..plant.simulator import THETA_LIMIT
from ..plant.thrusters import dot4, saturate
from . import lag, law, observer, path_offset, pose_filter
from .gains import ControllerGains
from .references import ReferenceParameters

if TYPE_CHECKING:
    from typing import Any

#: (name, unit, description) of each value of Sample.outputs, in order.
OUTPUTS = (
    tuple((f"F{i}", "N", f"commanded thrust F_c of thruster {i} (before saturation)") for i in (1, 2, 3, 4))
    + (("x_ref", "m", "reference north position x_d"), ("y_ref", "m", "reference east position y_d"),
       ("z_ref", "m", "reference depth z_d"),
       ("psi_ref", "rad", "reference heading atan2(y_d_dot, x_d_dot), unwrapped"),
       ("e_x", "m", "position error x - x_d"), ("e_y", "m", "position error y - y_d"),
       ("e_z", "m", "position error z - z_d"))
    + tuple((f"z1_{i}", "m", f"hand-position error z1, body axis {i}") for i in (1, 2, 3))
    + (("z2_1", "m/s", "surge velocity error u - u_f"), ("z2_2", "rad/s", "yaw-rate error r - r_f"),
       ("z2_3", "m/s", "heave velocity error w - w_f"), ("p_e", "rad/s", "roll-rate error p - p_f"))
    + tuple((f"xi_{i}", "N.s", f"anti-windup state xi_{i}") for i in (1, 2, 3, 4))
    + (("u_d", "m/s", "virtual surge velocity"), ("r_d", "rad/s", "virtual yaw rate"),
       ("w_d", "m/s", "virtual heave velocity"), ("p_d", "rad/s", "virtual roll rate"))
    + tuple((f"equivalent_current_{axis}_est", "m/s",
             f"{axis} (NED) equivalent current of the lumped disturbance: the water velocity that would explain "
             "the translational model error, current or not (Type 4, else 0)") for axis in ("north", "east", "down"))
    + (("disturbance_roll_est", "N.m", "estimated roll disturbance moment d_K (Type 4, else 0)"),
       ("disturbance_yaw_est", "N.m", "estimated yaw disturbance moment d_N (Type 4, else 0)"))
    + tuple((f"current_{axis}_est", "m/s", f"deprecated alias of equivalent_current_{axis}_est (removed in the "
             "next release)") for axis in ("north", "east", "down"))
    + (("path_offset", "m", "Type 4: offset of the path its law follows, to the right of the reference's horizontal "
        "direction (towards the centre of a turn from north towards east), under lasting saturation (else 0)"),)
)
OUTPUT_NAMES = tuple(name for name, _, _ in OUTPUTS)
_PSI_REF = OUTPUT_NAMES.index("psi_ref")

_ZERO4 = (0.0, 0.0, 0.0, 0.0)
_NO_ESTIMATE = (0.0,) * 9  # the estimate outputs of Types 1-3 (with the three aliases) and the path offset
_ON_SPHERE = 1.0 + 1e-9  # |xi|^2 / sigma^2 up to which xi counts as on the dead-zone boundary


class Sample:
    """One evaluation of the law at a sample time.

    outputs: the values of OUTPUT_NAMES, in order; and what `Tracker.advance`
    needs: virtual = (u_d, r_d, w_d, p_d), filters = the filter states,
    dF = sat(F_c) - F_c, c = the coupling of eq. (20); Type 4: the observer's
    estimate at the sample and its rate (`controller.observer`), else None, and
    with T_lag > 0 the thrust the lag model predicts at the sample and the
    command sent (`controller.lag`), the measured sway velocity, and the pose
    the law used with the measured velocities (eta_hat, nu: 12 values,
    `controller.pose_filter`), and the path offset's rate (m/s, `controller.path_offset`).
    """

    def __init__(self, outputs: tuple[float, ...], virtual: tuple[float, ...], filters: tuple[float, ...],
                 dF: tuple[float, ...], c: float, estimate: tuple[float, ...] | None = None,
                 estimate_rate: tuple[float, ...] | None = None, thrust: tuple[float, ...] = _ZERO4,
                 command: tuple[float, ...] = _ZERO4, sway: float = 0.0, pose: tuple[float, ...] = (),
                 offset_rate: float = 0.0) -> None:
        self.outputs, self.virtual, self.filters, self.dF, self.c = outputs, virtual, filters, dF, c
        self.estimate, self.estimate_rate, self.thrust, self.command = estimate, estimate_rate, thrust, command
        self.sway, self.pose, self.offset_rate = sway, pose, offset_rate

    def _fields(self) -> tuple[object, ...]:
        return (self.outputs, self.virtual, self.filters, self.dF, self.c, self.estimate, self.estimate_rate,
                self.thrust, self.command, self.sway, self.pose, self.offset_rate)

    def __eq__(self, other: object) -> bool:
        return isinstance(other, Sample) and self._fields() == other._fields()

    def __repr__(self) -> str:
        return ("Sample(outputs={!r}, virtual={!r}, filters={!r}, dF={!r}, c={!r}, estimate={!r}, "
                "estimate_rate={!r}, thrust={!r}, command={!r}, sway={!r}, pose={!r}, offset_rate={!r})"
                ).format(*self._fields())


class Tracker:
    """The controller's state (filters, xi, previous virtual control, heading unwrap, Type 4's estimate), its step."""

    def __init__(self, gains: ControllerGains | None = None, vehicle: Vehicle | None = None,
                 reference: ReferenceParameters | None = None) -> None:
        g = self.gains = (gains or ControllerGains()).validate()
        self.vehicle = vehicle or Vehicle()
        if g.uses_observer:  # the current's correction is scaled by m_i / d_i (controller/observer.py)
            for i, (d_i, derivative) in enumerate(zip(self.vehicle.dampings[:3], DAMPING_TERMS), start=1):
                require(d_i > 0, derivative, getattr(self.vehicle.params, derivative),
                        f"< 0 for Type 4's observer, which divides by d{i} = -{derivative}")
        self.trajectory = (reference or ReferenceParameters()).validate().trajectory()
        # the gains as plain attributes: the per-step code reads them every sample
        self._sg, self._delta, self._k_phi, self._k_p, self._sigma = g.sg, g.delta, g.k_phi, g.k_p, g.sigma
        self._K1, self._K2, self._Ks, self._K_xi = g.K1, g.K2, g.Ks, g.K_xi
        self._kappa = g.kappa if g.uses_filters else (g.kappa_d,) * 4  # Type 2: its dirty derivative's
        self._arctan, self._filters_on, self._antiwindup = g.uses_arctan, g.uses_filters, g.use_antiwindup
        self._backward = g.uses_backward_difference
        self._observer, self._L = g.uses_observer, g.observer_gains
        self._T_lag = g.T_lag if g.uses_observer else 0.0
        self._g_lag, self._T_v, self._T_v_sat = g.g_lag, g.T_v4, g.T_v4_sat
        self._T_offset = g.T_o4 if g.uses_observer else 0.0
        self._L_eta = (g.L_eta1, g.L_eta1, g.L_eta1, g.L_eta2, g.L_eta2, g.L_eta2)
        B = self.vehicle.B
        self._B_xi = (B[0], B[2], B[3], B[5])
        self._h = 0.0  # the step size of _filter_gain and _xi_decay (0: none yet)
        self.filters = None  # (u_f, r_f, w_f, p_f) (Type 2: the dirty derivative's s) once it has advanced
        self.previous = None  # (virtual control, h) of the previous sample, Type 2
        self.xi = _ZERO4
        self.psi_ref = None  # psi_ref of the previous sample, to unwrap the next from
        self.estimate = None  # Type 4: the observer's state (controller.observer) once it has advanced
        self.thrust = None  # Type 4 with T_lag > 0: the applied thrust its lag model predicts (N), once advanced
        self.sway = None  # Type 4: the low-passed sway velocity (m/s) of the hand-position drift, once advanced
        self.pose = None  # Type 4: ((eta_hat, nu) of the previous sample, 12 values; h), once advanced
        self.offset = 0.0  # Type 4: the path offset d (m, controller.path_offset)

    def sample(self, t: float, y: tuple[float, ...], reference: tuple[float, ...] | None = None) -> Sample:
        """Evaluate the law at time t (s) for measurement y (the plant's 12 outputs).

        reference: (x_d, y_d, z_d, x_d_dot, y_d_dot, z_d_dot) for the external
        reference, ignored otherwise. Raises ValueError if the result is unusable.
        """
        x, y_, z, phi, theta, psi, u, v, w, p, q, r = y
        if not abs(theta) < THETA_LIMIT:
            raise ValueError(f"input theta = {theta!r} rad at t = {t!r} s: expected |theta| < "
                             f"{math.degrees(THETA_LIMIT):g} deg (J2 is singular at 90 deg)")
        pose: tuple[float, ...] = ()
        if self._observer:  # Type 4 reads the pose through its filter (docs/model.md §11)
            pose = self._pose(y)
            x, y_, z, phi, theta, psi = pose[0], pose[1], pose[2], pose[3], pose[4], pose[5]
        sg, delta, vehicle = self._sg, self._delta, self.vehicle
        if self.trajectory is None:
            # the external reference (no trajectory of its own) comes with the reference inputs
            xd, yd, zd, xd_dot, yd_dot, zd_dot = reference  # pyright: ignore[reportGeneralTypeIssues]
        else:
            xd, yd, zd, xd_dot, yd_dot, zd_dot = self.trajectory.at(t)
        psi_ref = _unwrapped_heading(xd_dot, yd_dot, self.psi_ref)
        # the horizontal reference the law follows: Type 4's offset path under lasting saturation
        xl, yl, xl_dot, yl_dot, turn = xd, yd, xd_dot, yd_dot, 0.0
        if self._T_offset:
            if self.psi_ref is not None and self._h:
                turn = (psi_ref - self.psi_ref) / self._h
            if self.offset:
                xl, yl, xl_dot, yl_dot = path_offset.offset_reference(xd, yd, xd_dot, yd_dot, self.offset, turn)
        cf, sf, ct, st = math.cos(phi), math.sin(phi), math.cos(theta), math.sin(theta)
        J = rotation(cf, sf, ct, st, math.cos(psi), math.sin(psi))
        # Type 4's hand-position drift takes the sway velocity through its low-pass filter (docs/model.md §11)
        v_drift = v if self.sway is None else self.sway
        z1, drift = law.hand_position_error(J, (xl - x, yl - y_, zd - z), (xl_dot, yl_dot, zd_dot), v_drift, q, sg,
                                            delta)
        u_d, r_d, w_d = law.virtual_control(z1, drift, self._K1, self._arctan, sg, delta)
        p_d = law.roll_rate_demand(phi, euler_rate_map(cf, sf, ct, st / ct), q, r, self._k_phi)
        virtual = (u_d, r_d, w_d, p_d)
        filters, rates = self._filter(virtual)
        used = filters if self._filters_on else virtual
        z2 = (u - used[0], r - used[1], w - used[2])
        p_e = p - used[3]
        nu = (u, v, w, p, q, r)
        if self._observer:
            estimate = observer.initial_estimate(nu) if self.estimate is None else self.estimate
            forces = n_current(vehicle, phi, theta, J, nu, (estimate[5], estimate[6], estimate[7]))
            model = observer.compensated_forces(forces, estimate)
        else:
            model = n(vehicle, phi, theta, nu)
        Fbar = law.decoupled_forces(vehicle, model, phi, z1, z2, p_e, rates, self._K2, self._k_p, sg, delta)
        xi = self.xi
        F_c = law.thrust_command(vehicle.T, Fbar, self._Ks, xi)
        if not math.isfinite(F_c[0] + F_c[1] + F_c[2] + F_c[3]):
            raise ValueError(f"commanded thrust F_c = {F_c!r} at t = {t!r} s: expected finite values")
        F = saturate(F_c, vehicle.F_min, vehicle.F_max)
        dF = (F[0] - F_c[0], F[1] - F_c[1], F[2] - F_c[2], F[3] - F_c[3])
        c = (law.antiwindup_coupling(dF, (z2[0], z2[2], p_e, z2[1]), self._B_xi)
             if self._antiwindup and not _is_zero(dF) else 0.0)
        outputs = (F_c[0], F_c[1], F_c[2], F_c[3], xd, yd, zd, psi_ref, x - xd, y_ - yd, z - zd,
                   z1[0], z1[1], z1[2], z2[0], z2[1], z2[2], p_e, xi[0], xi[1], xi[2], xi[3], u_d, r_d, w_d, p_d)
        if not self._observer:
            return Sample(outputs + _NO_ESTIMATE, virtual, filters, dF, c)
        offset_rate = (path_offset.offset_rate(self.offset, xl - x, yl - y_, xd_dot, yd_dot, turn, sg * delta,
                                               not _is_zero(dF), self._T_offset) if self._T_offset else 0.0)
        estimates = estimate[5:] + estimate[5:8] + (self.offset,)
        if not self._T_lag:
            rate = observer.estimate_rate(vehicle, J, forces, generalized_force(vehicle, F), nu, estimate, self._L)
            return Sample(outputs + estimates, virtual, filters, dF, c, estimate, rate, sway=v, pose=pose + nu,
                          offset_rate=offset_rate)
        # the observer is given the thrust the lag model predicts; the command leads it (controller.lag)
        thrust = _ZERO4 if self.thrust is None else self.thrust
        rate = observer.estimate_rate(vehicle, J, forces, generalized_force(vehicle, thrust), nu, estimate, self._L)
        command = lag.command(thrust, F_c, self._g_lag)
        return Sample(command + outputs[4:] + estimates, virtual, filters, dF, c, estimate, rate, thrust,
                      saturate(command, vehicle.F_min, vehicle.F_max), v, pose + nu, offset_rate)

    def _pose(self, y: tuple[float, ...]) -> tuple[float, ...]:
        """Type 4's filtered pose eta_hat at this sample from measurement y: the measured pose at the first."""
        eta = (y[0], y[1], y[2], y[3], y[4], y[5])
        previous = self.pose
        if previous is None:
            return eta
        p, h = previous
        if h != self._h:  # a tracker restored from a snapshot has its step gains still to make
            self._set_step(h)
        return pose_filter.corrected(pose_filter.predicted((p[0], p[1], p[2], p[3], p[4], p[5]),
                                                           (p[6], p[7], p[8], p[9], p[10], p[11]),
                                                           (y[6], y[7], y[8], y[9], y[10], y[11]), h),
                                     eta, self._pose_gain)

    def _filter(self, virtual: tuple[float, ...]) -> tuple[tuple[float, ...], tuple[float, ...]]:
        """(filter states, rates) at the sample: (u_f, r_f, w_f, p_f) and their time derivatives.

        Type 2 uses the virtual control itself, and as its rate the backward
        difference or the dirty derivative (the state then is the derivative's s).
        """
        if self._backward:
            if self.previous is None:
                return virtual, _ZERO4
            (a1, a2, a3, a4), h = self.previous
            return virtual, ((virtual[0] - a1) / h, (virtual[1] - a2) / h, (virtual[2] - a3) / h,
                             (virtual[3] - a4) / h)
        f = virtual if self.filters is None else self.filters
        ku, kr, kw, kp = self._kappa
        return f, ((virtual[0] - f[0]) / ku, (virtual[1] - f[1]) / kr, (virtual[2] - f[2]) / kw,
                   (virtual[3] - f[3]) / kp)

    def advance(self, sample: Sample, h: float) -> None:
        """Move the internal states from the sample's time t to t + h (s), the sampled signals held."""
        if not h > 0:
            raise ValueError(f"step size h = {h!r} s: expected h > 0")
        if h != self._h:
            self._set_step(h)
        v = sample.virtual
        if not self._backward:
            f, a = sample.filters, self._filter_gain
            self.filters = (f[0] + (v[0] - f[0]) * a[0], f[1] + (v[1] - f[1]) * a[1],
                            f[2] + (v[2] - f[2]) * a[2], f[3] + (v[3] - f[3]) * a[3])
        else:
            self.previous = (v, h)
        if self._antiwindup:
            self.xi = self._xi_step(sample.dF, sample.c, h)
        if self._observer:
            # Type 4's samples carry the observer's estimate and its rate
            self.estimate = _euler_step(sample.estimate, sample.estimate_rate, h)  # pyright: ignore[reportArgumentType]
            v_f = sample.sway if self.sway is None else self.sway
            self.sway = v_f + (sample.sway - v_f) * (self._sway_gain if _is_zero(sample.dF) else self._sway_gain_sat)
            self.pose = (sample.pose, h)
            self.offset += h * sample.offset_rate
            if self._T_lag:
                self.thrust = lag.predicted_thrust(sample.thrust, sample.command, self._lag_decay)
        self.psi_ref = sample.outputs[_PSI_REF]

    def _set_step(self, h: float) -> None:
        self._h = h
        self._filter_gain = tuple([1.0 - math.exp(-h / k) for k in self._kappa])
        self._xi_decay = _decays(self._K_xi, h)
        self._lag_decay = math.exp(-h / self._T_lag) if self._T_lag else 0.0
        self._sway_gain = 1.0 - math.exp(-h / self._T_v)
        self._sway_gain_sat = 1.0 - math.exp(-h / self._T_v_sat)
        self._pose_gain = tuple([1.0 - math.exp(-L * h) for L in self._L_eta])

    def _xi_step(self, dF: tuple[float, ...], c: float, h: float) -> tuple[float, ...]:
        """xi at t + h (see the module docstring), dF and c held over h."""
        xi, K, sigma = self.xi, self._K_xi, self._sigma
        if c == 0.0 and _is_zero(xi):
            return _ZERO4  # nothing saturates and xi is at rest
        xi_sq = dot4(xi, xi)
        if xi_sq > sigma * sigma * _ON_SPHERE:
            g = c / xi_sq
            rates = (K[0] + g, K[1] + g, K[2] + g, K[3] + g)
            return _relaxed(xi, dF, rates, _decays(rates, h))
        inside = _relaxed(xi, dF, K, self._xi_decay)
        inside_sq = dot4(inside, inside)
        if inside_sq <= sigma * sigma:
            return inside
        scale = sigma / math.sqrt(inside_sq)
        on = (inside[0] * scale, inside[1] * scale, inside[2] * scale, inside[3] * scale)
        outward = (on[0] * (dF[0] - K[0] * on[0]) + on[1] * (dF[1] - K[1] * on[1])
                   + on[2] * (dF[2] - K[2] * on[2]) + on[3] * (dF[3] - K[3] * on[3]) - c)
        return on if outward < 0.0 else inside

    def snapshot(self) -> dict[str, object]:
        """The internal state as JSON-compatible data."""
        return {"filters": self.filters, "previous": self.previous, "xi": self.xi, "psi_ref": self.psi_ref,
                "estimate": self.estimate, "thrust": self.thrust, "sway": self.sway, "pose": self.pose,
                "offset": self.offset}

    def restore(self, snapshot: dict[str, Any]) -> None:
        """Set the internal state from `snapshot()` output (also after a JSON round trip)."""
        self.filters = None if snapshot["filters"] is None else tuple(snapshot["filters"])
        previous = snapshot["previous"]
        self.previous = None if previous is None else (tuple(previous[0]), previous[1])
        self.xi = tuple(snapshot["xi"])
        self.psi_ref = snapshot["psi_ref"]
        estimate = snapshot.get("estimate")
        self.estimate = None if estimate is None else tuple(estimate)
        thrust = snapshot.get("thrust")
        self.thrust = None if thrust is None else tuple(thrust)
        self.sway = snapshot.get("sway")
        pose = snapshot.get("pose")
        self.pose = None if pose is None else (tuple(pose[0]), pose[1])
        self.offset = snapshot.get("offset", 0.0)


def write_step(tracker: Tracker, t: float, h: float, inputs: list[float], outputs: list[float],
               integer_inputs: list[int], integer_outputs: list[int]) -> int:
    """One sample at t and the advance to t + h (s) on arrays, as the controller FMU's co-simulation step in C:
    the FMU binding calls it on its Real slots (docs/binding.md); it has no Integer or Boolean ones
    (integer_inputs, integer_outputs).

    inputs: the plant's 12 outputs, then the external reference (x_d, y_d, z_d, x_d_dot, y_d_dot, z_d_dot),
    finite (the caller checks); outputs: the sample's outputs (OUTPUT_NAMES), written once the tracker has
    advanced. Returns 0; raises what `sample` raises, the tracker and the outputs as they were.
    """
    sample = tracker.sample(t, (inputs[0], inputs[1], inputs[2], inputs[3], inputs[4], inputs[5], inputs[6],
                                inputs[7], inputs[8], inputs[9], inputs[10], inputs[11]),
                            (inputs[12], inputs[13], inputs[14], inputs[15], inputs[16], inputs[17]))
    tracker.advance(sample, h)
    values = sample.outputs
    for i in range(len(values)):
        outputs[i] = values[i]
    return 0


def _euler_step(x: tuple[float, ...], rate: tuple[float, ...], h: float) -> tuple[float, ...]:
    """x + h rate, elementwise: the observer's explicit Euler step (docs/model.md §11)."""
    return tuple([xi + h * ri for xi, ri in zip(x, rate)])


def _is_zero(a: tuple[float, ...]) -> bool:
    """True if the four values of a are zero."""
    return a[0] == 0.0 and a[1] == 0.0 and a[2] == 0.0 and a[3] == 0.0


def _decays(rates: tuple[float, ...], h: float) -> tuple[float, ...]:
    """exp(-rate h) of each of the four rates (1/s) over h (s)."""
    return math.exp(-rates[0] * h), math.exp(-rates[1] * h), math.exp(-rates[2] * h), math.exp(-rates[3] * h)


def _relaxed(x: tuple[float, ...], target_rate: tuple[float, ...], rates: tuple[float, ...],
             decay: tuple[float, ...]) -> tuple[float, ...]:
    """x_i after x_i_dot = target_rate_i - rates_i x_i over a step with decay_i = exp(-rates_i h), i = 1..4."""
    return (_relax(x[0], target_rate[0], rates[0], decay[0]), _relax(x[1], target_rate[1], rates[1], decay[1]),
            _relax(x[2], target_rate[2], rates[2], decay[2]), _relax(x[3], target_rate[3], rates[3], decay[3]))


def _relax(x: float, d: float, a: float, e: float) -> float:
    """x after x_dot = d - a x over a step with e = exp(-a h): the exact solution."""
    return d / a + (x - d / a) * e


def _unwrapped_heading(x_dot: float, y_dot: float, previous: float | None) -> float:
    """atan2(y_dot, x_dot) (rad) continued from `previous`; `previous` (or 0) while the speed is zero."""
    if x_dot == 0.0 and y_dot == 0.0:
        return 0.0 if previous is None else previous
    heading = math.atan2(y_dot, x_dot)
    return heading if previous is None else previous + math.remainder(heading - previous, 2 * math.pi)
