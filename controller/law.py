"""The tracking law of docs/model.md §5 as pure functions of the sampled signals.

Symbols as in docs/model.md §5: sg = sgn(delta) (or 1 without the signum),
P = diag(-sg, -delta, -sg), rho = (delta, 0, 0). J is J1(eta2) from
`plant.kinematics` as a tuple of rows. Units: m, rad, s, N, N m.
Standard library only: this module runs inside the controller FMU.
"""
from __future__ import annotations

import math
from typing import TYPE_CHECKING

from ..plant.kinematics import matTvec
from ..plant.thrusters import dot4

if TYPE_CHECKING:
    from ..plant.dynamics import Vehicle


def hand_position_error(J: tuple[tuple[float, ...], ...], position_error: tuple[float, ...],
                        eta1_d_dot: tuple[float, ...], v: float, q: float, sg: float,
                        delta: float) -> tuple[tuple[float, ...], tuple[float, ...]]:
    """(z1, drift) of eq. (13)-(14); position_error = eta1_d - eta1 (m), eta1_d_dot in m/s.

    z1 = sg J1^T (eta1_d - eta1) - rho (m), and drift = (0, -sg v, delta q) + sg J1^T eta1_d_dot
    (m/s), so that z1_dot = -S(nu2) z1 + P (u, r, w) + drift.
    """
    e1, e2, e3 = matTvec(J, position_error)
    a1, a2, a3 = matTvec(J, eta1_d_dot)
    return (sg * e1 - delta, sg * e2, sg * e3), (sg * a1, sg * (a2 - v), sg * a3 + delta * q)


def virtual_control(z1: tuple[float, ...], drift: tuple[float, ...], K1: tuple[float, ...], use_arctan: bool, sg: float,
                    delta: float) -> tuple[float, ...]:
    """(u_d, r_d, w_d) = P^-1 (-k(z1) - drift) (eq. 16), m/s, rad/s, m/s.

    k(z1) = K1 z1 (Types 1, 2) or K1 arctan(z1) elementwise (Type 3, Remark 3).
    """
    if use_arctan:
        k1, k2, k3 = K1[0] * math.atan(z1[0]), K1[1] * math.atan(z1[1]), K1[2] * math.atan(z1[2])
    else:
        k1, k2, k3 = K1[0] * z1[0], K1[1] * z1[1], K1[2] * z1[2]
    return (sg * (k1 + drift[0]), (k2 + drift[1]) / delta, sg * (k3 + drift[2]))


def roll_rate_demand(phi: float, J2: tuple[tuple[float, ...], ...], q: float, r: float, k_phi: float) -> float:
    """p_d = -k_phi phi - s(phi) t(theta) q - c(phi) t(theta) r (eq. 9), rad/s; J2 from plant.kinematics."""
    row = J2[0]
    return -k_phi * phi - row[1] * q - row[2] * r


def decoupled_forces(vehicle: Vehicle, n: tuple[float, ...], phi: float, z1: tuple[float, ...], z2: tuple[float, ...],
                     p_e: float, rates_f: tuple[float, ...], K2: tuple[float, ...], k_p: float, sg: float,
                     delta: float) -> tuple[float, ...]:
    """Fbar = (surge force, heave force, roll moment, pitch moment) of eq. (12) and (19).

    n = n(eta, nu) (6 values); rates_f = (u_f_dot, r_f_dot, w_f_dot, p_f_dot);
    z2 = (u_e, r_e, w_e). The yaw moment beta Fbar4 sets the pitch moment Fbar4.
    """
    m1, _, m3, m4, _, m6 = vehicle.masses
    surge = -n[0] + m1 * rates_f[0] - K2[0] * z2[0] + sg * z1[0]
    yaw = -n[5] + m6 * rates_f[1] - K2[1] * z2[1] + delta * z1[1]
    heave = -n[2] + m3 * rates_f[2] - K2[2] * z2[2] + sg * z1[2]
    roll = -n[3] + m4 * rates_f[3] - k_p * p_e - phi
    return (surge, heave, roll, yaw / vehicle.beta)


def thrust_command(T: tuple[tuple[float, ...], ...], Fbar: tuple[float, ...], Ks: tuple[float, ...],
                   xi: tuple[float, ...]) -> tuple[float, ...]:
    """F_c = T Fbar + Ks xi (eq. 21), N."""
    t1, t2, t3, t4 = T
    return (dot4(t1, Fbar) + Ks[0] * xi[0], dot4(t2, Fbar) + Ks[1] * xi[1], dot4(t3, Fbar) + Ks[2] * xi[2],
            dot4(t4, Fbar) + Ks[3] * xi[3])


def antiwindup_coupling(dF: tuple[float, ...], z_xi: tuple[float, ...], B_xi: tuple[tuple[float, ...], ...]) -> float:
    """c = |z_xi^T B_xi dF| + dF^T dF / 2 of eq. (20): xi_dot = -K_xi xi - (c / |xi|^2) xi + dF.

    z_xi = (u_e, w_e, p_e, r_e), B_xi = rows 1, 3, 4, 6 of B. That form holds
    for |xi| >= sigma; inside, xi_dot = -K_xi xi + dF (a choice: docs/model.md §8).
    """
    row1, row2, row3, row4 = B_xi
    zB_dF = z_xi[0] * dot4(row1, dF) + z_xi[1] * dot4(row2, dF) + z_xi[2] * dot4(row3, dF) + z_xi[3] * dot4(row4, dF)
    return abs(zB_dF) + 0.5 * dot4(dF, dF)

