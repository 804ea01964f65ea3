"""X-shaped four-thruster layout, eq. (4)-(7) (docs/model.md §4).

Thruster i sits at (a_i x0, b_i y0, 0) in the body frame and pushes along
(cos alpha, 0, s_i sin alpha) with s_i = a_i b_i. Forces in N, moments in N m.
Standard library only.
"""
import math

#: (a_i, b_i) of thrusters 1..4: front-starboard, front-port, aft-port, aft-starboard.
LAYOUT = ((+1, +1), (+1, -1), (-1, -1), (-1, +1))


def allocation_matrix(alpha: float, x0: float, y0: float) -> tuple[tuple[float, ...], ...]:
    """B (6x4, tuple of rows): generalised force (tau1..tau6) = B F."""
    ca, sa = math.cos(alpha), math.sin(alpha)
    columns = [(ca, 0.0, a * b * sa, a * y0 * sa, -b * x0 * sa, -b * y0 * ca) for a, b in LAYOUT]
    return tuple(tuple(col[row] for col in columns) for row in range(6))


def decoupling_matrix(alpha: float, x0: float, y0: float) -> tuple[tuple[float, ...], ...]:
    """T (4x4, tuple of rows): F = T Fbar, the inverse of rows 1, 3, 4, 5 of B.

    Fbar = (surge force, heave force, roll moment, pitch moment).
    """
    ca, sa = math.cos(alpha), math.sin(alpha)
    return tuple((1 / (4 * ca), a * b / (4 * sa), a / (4 * y0 * sa), -b / (4 * x0 * sa))
                 for a, b in LAYOUT)


def coupling_beta(alpha: float, x0: float, y0: float) -> float:
    """beta = y0 / (x0 tan alpha): the yaw moment that comes with a unit pitch moment."""
    return y0 / (x0 * math.tan(alpha))


#: The applied thrusts: the plant's outputs, and its lag states when the thrusters lag.
APPLIED_NAMES = ("F1_applied", "F2_applied", "F3_applied", "F4_applied")


def lag_rate(F_target: float, F: float, T: float) -> float:
    """F_dot = (F_target - F) / T (N/s) of one thruster: a first-order lag, time constant T (s), toward F_target (N)."""
    return (F_target - F) / T


def saturate(F: tuple[float, ...], F_min: float, F_max: float) -> tuple[float, ...]:
    """Per-thruster saturation of eq. (7): the four thrusts F (N) each clipped to [F_min, F_max]."""
    f1, f2, f3, f4 = F
    return (_clipped(f1, F_min, F_max), _clipped(f2, F_min, F_max), _clipped(f3, F_min, F_max),
            _clipped(f4, F_min, F_max))


def _clipped(f: float, F_min: float, F_max: float) -> float:
    return F_min if f < F_min else F_max if f > F_max else f


def dot4(a: tuple[float, ...], b: tuple[float, ...]) -> float:
    """a . b of two 4-vectors (thrusts, rows of B and T), summed in index order."""
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2] + a[3] * b[3]

