"""Kinematics of eq. (1)-(2): body velocities to NED rates (docs/model.md §2).

Angles in rad, ZYX Euler (roll phi, pitch theta, yaw psi). Standard library only.
"""
import math
from math import cos, sin, tan


def J1(phi: float, theta: float, psi: float) -> tuple[tuple[float, ...], ...]:
    """Rotation body -> NED as a 3x3 tuple of rows; J1^-1 = J1^T."""
    return rotation(cos(phi), sin(phi), cos(theta), sin(theta), cos(psi), sin(psi))


def J2(phi: float, theta: float) -> tuple[tuple[float, ...], ...]:
    """Body rates (p, q, r) -> Euler-angle rates; singular at theta = +-pi/2."""
    return euler_rate_map(cos(phi), sin(phi), cos(theta), tan(theta))


def rotation(cf: float, sf: float, ct: float, st: float, cp: float, sp: float) -> tuple[tuple[float, ...], ...]:
    """J1 from the cosines and sines of phi, theta, psi (for callers that have them already)."""
    return ((cp * ct, cp * st * sf - sp * cf, cp * st * cf + sp * sf),
            (sp * ct, sp * st * sf + cp * cf, sp * st * cf - cp * sf),
            (-st, ct * sf, ct * cf))


def euler_rate_map(cf: float, sf: float, ct: float, tt: float) -> tuple[tuple[float, ...], ...]:
    """J2 from cos and sin of phi, cos and tan of theta."""
    return ((1.0, sf * tt, cf * tt),
            (0.0, cf, -sf),
            (0.0, sf / ct, cf / ct))


def matvec(a: tuple[tuple[float, ...], ...], x: tuple[float, ...]) -> tuple[float, ...]:
    """3x3 (tuple of rows) times 3-vector."""
    return (a[0][0] * x[0] + a[0][1] * x[1] + a[0][2] * x[2],
            a[1][0] * x[0] + a[1][1] * x[1] + a[1][2] * x[2],
            a[2][0] * x[0] + a[2][1] * x[1] + a[2][2] * x[2])


def matTvec(a: tuple[tuple[float, ...], ...], x: tuple[float, ...]) -> tuple[float, ...]:
    """Transpose of a 3x3 (tuple of rows) times 3-vector."""
    return (a[0][0] * x[0] + a[1][0] * x[1] + a[2][0] * x[2],
            a[0][1] * x[0] + a[1][1] * x[1] + a[2][1] * x[2],
            a[0][2] * x[0] + a[1][2] * x[1] + a[2][2] * x[2])


def wrap(angle: float) -> float:
    """The angle in (-pi, pi] rad."""
    return angle - 2.0 * math.pi * math.ceil((angle - math.pi) / (2.0 * math.pi))
