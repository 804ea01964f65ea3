"""Our NED world and FRD body frames as ROS's ENU world and FLU body frames (REP 103, REP 105).

The plant's pose is eta = (x, y, z, phi, theta, psi): north, east, down (m)
and the roll, pitch, yaw (rad) of the body frame (x forward, y starboard, z
down, FRD) in NED, R_ned = Rz(psi) Ry(theta) Rx(phi) (docs/model.md). ROS
takes x east, y north, z up (ENU) and a body frame x forward, y left, z up
(FLU):

    p_enu = C p_ned,   R_enu = C R_ned D,   v_flu = D v_frd,

with C = [[0, 1, 0], [1, 0, 0], [0, 0, -1]] (swap north and east, flip down)
and D = diag(1, -1, -1). Both are half turns (C about (1, 1, 0)/sqrt 2, D about
x) and their own inverses, so the conversion is exact up to the rounding of
the quaternion. Heading north (psi = 0) points FLU x along ENU +y; the ROS
yaw is pi/2 - psi. Quaternions are (x, y, z, w), as geometry_msgs/Quaternion.
"""
from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:
    from numpy.typing import ArrayLike, NDArray

#: NED -> ENU of a vector (and ENU -> NED: C is its own inverse).
C = np.array([[0.0, 1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, -1.0]])
#: FRD -> FLU of a vector (its own inverse too).
D = np.diag([1.0, -1.0, -1.0])
_HALF = np.sqrt(0.5)


def _multiply(a: NDArray[np.float64], b: NDArray[np.float64]) -> NDArray[np.float64]:
    """Hamilton products a b of (..., 4) quaternions (x, y, z, w)."""
    ax, ay, az, aw = np.moveaxis(a, -1, 0)
    bx, by, bz, bw = np.moveaxis(b, -1, 0)
    return np.stack([aw * bx + ax * bw + ay * bz - az * by,
                     aw * by - ax * bz + ay * bw + az * bx,
                     aw * bz + ax * by - ay * bx + az * bw,
                     aw * bw - ax * bx - ay * by - az * bz], axis=-1)


#: The quaternions of C (half turn about (1, 1, 0)/sqrt 2) and D (half turn about x).
Q_C = np.array([_HALF, _HALF, 0.0, 0.0])
Q_D = np.array([1.0, 0.0, 0.0, 0.0])


def _ned_quaternion(phi: ArrayLike, theta: ArrayLike,
                    psi: ArrayLike) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64],
                                             NDArray[np.float64]]:
    """The components (x, y, z, w), arrays, of the quaternion of R_ned = Rz(psi) Ry(theta) Rx(phi), angles in rad."""
    cf, sf = np.cos(np.multiply(phi, 0.5)), np.sin(np.multiply(phi, 0.5))
    ct, st = np.cos(np.multiply(theta, 0.5)), np.sin(np.multiply(theta, 0.5))
    cp, sp = np.cos(np.multiply(psi, 0.5)), np.sin(np.multiply(psi, 0.5))
    return (sf * ct * cp - cf * st * sp, cf * st * cp + sf * ct * sp,
            cf * ct * sp - sf * st * cp, cf * ct * cp + sf * st * sp)


def enu_quaternion(phi: ArrayLike, theta: ArrayLike, psi: ArrayLike) -> NDArray[np.float64]:
    """The (..., 4) quaternions (x, y, z, w) of the FLU body frame in ENU, R_enu = C R_ned D (rad in).

    The products Q_C q Q_D written out: with q = _ned_quaternion = (x, y, z, w),
    Q_C q = h (w + z, w - z, y - x, -x - y), h = sqrt(1/2), and multiplying by Q_D
    = (1, 0, 0, 0) on the right maps (a, b, c, d) to (d, c, -b, -a).
    """
    x, y, z, w = _ned_quaternion(phi, theta, psi)
    return np.stack([-_HALF * (x + y), _HALF * (y - x), _HALF * (z - w), -_HALF * (w + z)], axis=-1)


def euler_from_enu(q: NDArray[np.float64]) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
    """(phi, theta, psi) in rad, psi in (-pi, pi], of the ENU quaternions q (..., 4) (x, y, z, w): the inverse of
    enu_quaternion."""
    q_ned = _multiply(_multiply(Q_C, q), Q_D)  # C and D are their own inverses; the sign of q is immaterial
    x, y, z, w = np.moveaxis(q_ned, -1, 0)
    phi = np.arctan2(2 * (w * x + y * z), 1 - 2 * (x * x + y * y))
    theta = np.arcsin(np.clip(2 * (w * y - z * x), -1.0, 1.0))
    psi = np.arctan2(2 * (w * z + x * y), 1 - 2 * (y * y + z * z))
    return phi, theta, psi


def enu_vector(ned: ArrayLike) -> NDArray[np.float64]:
    """(..., 3) NED (north, east, down) vectors as ENU (east, north, up)."""
    ned = np.asarray(ned, dtype=float)
    return np.stack([ned[..., 1], ned[..., 0], -ned[..., 2]], axis=-1)


def flu_vector(frd: ArrayLike) -> NDArray[np.float64]:
    """(..., 3) FRD body vectors (forward, starboard, down) as FLU (forward, left, up)."""
    frd = np.asarray(frd, dtype=float)
    return np.stack([frd[..., 0], -frd[..., 1], -frd[..., 2]], axis=-1)


def thruster_quaternion(alpha: float, s: float) -> NDArray[np.float64]:
    """The FLU orientation (x, y, z, w) of a thruster frame whose x axis is the thrust direction.

    Thruster i pushes along (cos alpha, 0, s_i sin alpha) in FRD (plant.thrusters), (cos alpha, 0, -s_i sin alpha)
    in FLU: the body x axis turned by s_i alpha about FLU y. alpha in rad, s = +-1.
    """
    return np.array([0.0, np.sin(s * alpha / 2), 0.0, np.cos(s * alpha / 2)])
