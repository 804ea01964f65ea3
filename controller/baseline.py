"""The baseline controller: look-ahead line-of-sight guidance with PID loops (docs/controllers.md §4).

What a marine-control engineer tries first on this vehicle, as a yardstick for
the paper's law. The four thrusters set the surge force X, the heave force Z,
the roll moment K and the pitch moment M, and the yaw moment comes with the
pitch moment, N = beta M (docs/model.md §4); pitch is left to the restoring
moment, sway is not actuated. Each sample:

- guidance: the horizontal reference point p_d(t) moved ahead along the path's
  tangent t_d by the look-ahead distance Delta; the desired heading is the line
  of sight from the vehicle to that point, psi_LOS = atan2(y_la - y, x_la - x);
  the desired surge speed is the path's horizontal speed plus k_along times the
  along-track error t_d . (p_d - p);
- heading: N = d6 r_ff + m6 (kp_psi e_psi + kd_psi (r_ff - r)) + ki_psi int e_psi,
  e_psi = psi_LOS - psi wrapped to (-pi, pi], r_ff the path's turn rate;
- surge: X = d1 u_d + m1 kp_u (u_d - u) + ki_u int (u_d - u);
- depth: Z = d3 w_ff + m3 (kp_z e_z + kd_z (z_d_dot - z_dot)) + ki_z int e_z, e_z = z_d - z;
- roll: K = -m4 (kp_phi phi + kd_phi p);
- F = T (X, Z, K, N / beta), the commanded thrust before saturation.

The integrals advance only over steps whose command no thruster saturates
(conditional integration, the usual anti-windup of a PID). Standard library
only: the baseline FMU carries this module.
"""
import math
from dataclasses import dataclass, fields

from ..plant.dynamics import Vehicle
from ..plant.parameters import require
from ..plant.simulator import THETA_LIMIT
from ..plant.thrusters import dot4
from .references import ReferenceParameters


@dataclass(frozen=True)
class BaselineGains:
    """Guidance distances and PID gains (SI units); field names are the FMU parameter names."""

    look_ahead: float = 3.0  # m, Delta
    k_along: float = 1.0  # 1/s, along-track error to surge speed
    kp_psi: float = 2.0  # 1/s^2
    kd_psi: float = 2.0  # 1/s
    ki_psi: float = 2.0  # N m/(rad s)
    kp_u: float = 2.0  # 1/s
    ki_u: float = 20.0  # N/m
    kp_z: float = 1.0  # 1/s^2
    kd_z: float = 2.0  # 1/s
    ki_z: float = 10.0  # N/(m s)
    kp_phi: float = 4.0  # 1/s^2
    kd_phi: float = 4.0  # 1/s

    def validate(self) -> "BaselineGains":
        """Raise ParameterError naming the first gain that is unusable; return self."""
        for f in fields(self):
            value = getattr(self, f.name)
            require(math.isfinite(value) and value >= 0, f.name, value, "a finite number >= 0")
        require(self.look_ahead > 0, "look_ahead", self.look_ahead, "look_ahead > 0 m")
        return self


#: {name: (unit, description)} of every BaselineGains field.
BASELINE_GAIN_DOC = {
    "look_ahead": ("m", "look-ahead distance Delta of the line-of-sight guidance"),
    "k_along": ("1/s", "gain from the along-track error to the desired surge speed"),
    "kp_psi": ("1/s2", "heading proportional gain (per unit yaw inertia m6)"),
    "kd_psi": ("1/s", "heading derivative gain on the yaw-rate error (per unit m6)"),
    "ki_psi": ("N.m/(rad.s)", "heading integral gain"),
    "kp_u": ("1/s", "surge-speed proportional gain (per unit mass m1)"),
    "ki_u": ("N/m", "surge-speed integral gain"),
    "kp_z": ("1/s2", "depth proportional gain (per unit heave mass m3)"),
    "kd_z": ("1/s", "depth-rate gain (per unit m3)"),
    "ki_z": ("N/(m.s)", "depth integral gain"),
    "kp_phi": ("1/s2", "roll proportional gain (per unit roll inertia m4)"),
    "kd_phi": ("1/s", "roll-rate gain (per unit m4)"),
}

#: (name, unit, description) of each value of BaselineSample.outputs, in order.
BASELINE_OUTPUTS = (
    tuple((f"F{i}", "N", f"commanded thrust of thruster {i} (before saturation)") for i in (1, 2, 3, 4))
    + (("psi_los", "rad", "line-of-sight heading to the look-ahead point"),
       ("u_d", "m/s", "desired surge speed"),
       ("e_psi", "rad", "heading error psi_los - psi, wrapped to (-pi, pi]"),
       ("e_along", "m", "along-track error t_d . (p_d - p), horizontal"),
       ("e_z", "m", "depth error z_d - z"))
)
_INTEGRALS = 3  # int e_psi, int (u_d - u), int e_z
_DT = 1e-3  # s, half-interval of the turn rate's central difference


class BaselineSample:
    """One evaluation of the baseline at a sample time: outputs, the integrands, and whether it saturates."""

    def __init__(self, outputs: tuple[float, ...], integrands: tuple[float, ...], saturated: bool) -> None:
        self.outputs, self.integrands, self.saturated = outputs, integrands, saturated


class BaselineTracker:
    """The baseline controller's state (three integrals) and its step; the interface of controller.Tracker."""

    def __init__(self, gains: BaselineGains | None = None, vehicle: Vehicle | None = None,
                 reference: ReferenceParameters | None = None) -> None:
        self.gains = (gains or BaselineGains()).validate()
        self.vehicle = vehicle or Vehicle()
        reference = (reference or ReferenceParameters()).validate()
        require(reference.trajectory() is not None, "reference", reference.reference,
                "a trajectory of the controller's own (the baseline has no reference inputs)")
        self.trajectory = reference.trajectory()
        self.integrals = (0.0,) * _INTEGRALS

    def sample(self, t: float, y: tuple[float, ...]) -> BaselineSample:
        """Evaluate the law at time t (s) for measurement y (the plant's 12 outputs).

        Changes no state. Raises ValueError if the result is unusable.
        """
        x, y_, z, phi, theta, psi, u, v, w, p, q, r = y
        if not abs(theta) < THETA_LIMIT:
            raise ValueError(f"input theta = {theta!r} rad at t = {t!r} s: expected |theta| < {THETA_LIMIT!r}")
        g, vehicle = self.gains, self.vehicle
        m1, _, m3, m4, _, m6 = vehicle.masses
        d1, _, d3, _, _, d6 = vehicle.dampings
        # __init__ requires a reference with a trajectory of its own
        x_d, y_d, z_d, vx_d, vy_d, vz_d = self.trajectory.at(t)  # pyright: ignore[reportOptionalMemberAccess]
        speed = math.hypot(vx_d, vy_d)
        tx, ty = (vx_d / speed, vy_d / speed) if speed > 0 else (math.cos(psi), math.sin(psi))
        psi_los = math.atan2(y_d + g.look_ahead * ty - y_, x_d + g.look_ahead * tx - x)
        e_psi = _wrap(psi_los - psi)
        e_along = tx * (x_d - x) + ty * (y_d - y_)
        r_ff = _turn_rate(self.trajectory, t)
        u_d = speed + g.k_along * e_along
        e_z = z_d - z
        z_dot = -u * math.sin(theta) + math.cos(theta) * (v * math.sin(phi) + w * math.cos(phi))
        i_psi, i_u, i_z = self.integrals
        X = d1 * u_d + m1 * g.kp_u * (u_d - u) + g.ki_u * i_u
        Z = d3 * vz_d + m3 * (g.kp_z * e_z + g.kd_z * (vz_d - z_dot)) + g.ki_z * i_z
        K = -m4 * (g.kp_phi * phi + g.kd_phi * p)
        N = d6 * r_ff + m6 * (g.kp_psi * e_psi + g.kd_psi * (r_ff - r)) + g.ki_psi * i_psi
        Fbar = (X, Z, K, N / vehicle.beta)
        F = tuple(dot4(row, Fbar) for row in vehicle.T)
        if not all(math.isfinite(f) for f in F):
            raise ValueError(f"baseline command {F!r} at t = {t!r} s is not finite")
        saturated = any(f < vehicle.F_min or f > vehicle.F_max for f in F)
        return BaselineSample(F + (psi_los, u_d, e_psi, e_along, e_z), (e_psi, u_d - u, e_z), saturated)

    def advance(self, sample: BaselineSample, h: float) -> None:
        """Move the integrals from t to t + h (s), the integrands held; frozen when the command saturates."""
        if not sample.saturated:
            self.integrals = tuple(i + h * e for i, e in zip(self.integrals, sample.integrands))

    def snapshot(self) -> dict[str, list[float]]:
        return {"integrals": list(self.integrals)}

    def restore(self, snapshot: dict[str, list[float]]) -> None:
        self.integrals = tuple(snapshot["integrals"])


def _turn_rate(trajectory, t: float) -> float:
    """The path's horizontal turn rate (rad/s) at t: central difference of the tangent's heading over ±_DT."""
    (vx0, vy0), (vx1, vy1) = (trajectory.at(t - _DT)[3:5], trajectory.at(t + _DT)[3:5])
    if not (vx0 or vy0) or not (vx1 or vy1):
        return 0.0
    return _wrap(math.atan2(vy1, vx1) - math.atan2(vy0, vx0)) / (2 * _DT)


def _wrap(angle: float) -> float:
    """angle (rad) wrapped to (-pi, pi]."""
    wrapped = math.fmod(angle + math.pi, 2 * math.pi)
    return (wrapped + 2 * math.pi if wrapped <= 0 else wrapped) - math.pi
