"""Type 4's complementary filter of the pose eta = (x, y, z, phi, theta, psi) (docs/model.md §11).

The law reads its pose through

    eta_hat_dot = J(eta_hat) nu + L (eta - eta_hat),    L = (L_eta1, L_eta1, L_eta1, L_eta2, L_eta2, L_eta2)

with eta and nu as measured (m, rad; m/s, rad/s; L in 1/s). The kinematics are
exact for the velocities over ground that the controller is given (docs/model.md
§9), so for exact measurements eta_hat is eta up to the step's integration
error whatever L, and the loop's margins are those without the filter; noise
on the measured pose reaches eta_hat low-passed at L, with none of the lag a
low-pass of the pose alone would put into the loop: at frequencies above L the
pose comes from the integrated velocities. Sampled once per step: from the
previous sample's estimate and velocities nu0 to this sample's nu1 over h by
the trapezoidal rule (Heun's method), then the correction
a (eta - eta_predicted), a = 1 - exp(-L h), the angle residuals taken in
[-pi, pi] so that a measured heading may wrap while eta_hat stays continuous.
Standard library only: this module runs inside the controller FMU.
"""
from __future__ import annotations

import math

from ..plant.kinematics import euler_rate_map, matvec, rotation


def pose_rate(eta: tuple[float, ...], nu: tuple[float, ...]) -> tuple[float, ...]:
    """eta_dot = (J1(eta2) nu1, J2(eta2) nu2) of eq. (1)-(2): m/s and rad/s."""
    cf, sf, ct, st = math.cos(eta[3]), math.sin(eta[3]), math.cos(eta[4]), math.sin(eta[4])
    position = matvec(rotation(cf, sf, ct, st, math.cos(eta[5]), math.sin(eta[5])), (nu[0], nu[1], nu[2]))
    angles = matvec(euler_rate_map(cf, sf, ct, st / ct), (nu[3], nu[4], nu[5]))
    return position[0], position[1], position[2], angles[0], angles[1], angles[2]


def predicted(eta_hat: tuple[float, ...], nu0: tuple[float, ...], nu1: tuple[float, ...],
              h: float) -> tuple[float, ...]:
    """eta_hat carried over h (s) by the kinematics, the velocities going from nu0 to nu1 (Heun's method)."""
    r0 = pose_rate(eta_hat, nu0)
    r1 = pose_rate(_advanced(eta_hat, r0, h), nu1)
    return _advanced(eta_hat, (0.5 * (r0[0] + r1[0]), 0.5 * (r0[1] + r1[1]), 0.5 * (r0[2] + r1[2]),
                               0.5 * (r0[3] + r1[3]), 0.5 * (r0[4] + r1[4]), 0.5 * (r0[5] + r1[5])), h)


def _advanced(eta: tuple[float, ...], rate: tuple[float, ...], h: float) -> tuple[float, ...]:
    """eta + h rate, per component."""
    return (eta[0] + h * rate[0], eta[1] + h * rate[1], eta[2] + h * rate[2], eta[3] + h * rate[3],
            eta[4] + h * rate[4], eta[5] + h * rate[5])


def corrected(eta_predicted: tuple[float, ...], eta: tuple[float, ...], a: tuple[float, ...]) -> tuple[float, ...]:
    """eta_predicted + a (eta - eta_predicted) per component, the three angle residuals wrapped to [-pi, pi]."""
    return (eta_predicted[0] + a[0] * (eta[0] - eta_predicted[0]),
            eta_predicted[1] + a[1] * (eta[1] - eta_predicted[1]),
            eta_predicted[2] + a[2] * (eta[2] - eta_predicted[2]),
            eta_predicted[3] + a[3] * math.remainder(eta[3] - eta_predicted[3], 2 * math.pi),
            eta_predicted[4] + a[4] * math.remainder(eta[4] - eta_predicted[4], 2 * math.pi),
            eta_predicted[5] + a[5] * math.remainder(eta[5] - eta_predicted[5], 2 * math.pi))
