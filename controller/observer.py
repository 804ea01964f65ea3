"""Type 4's estimates: the water's velocity and the roll and yaw disturbances (docs/model.md §11).

The plant's hydrodynamics act on the relative velocity nu_r = nu - (J1^T v_c, 0)
(docs/model.md §9), while the controller measures the velocity over ground nu.
The observer predicts nu_dot from the model with the estimated current v_c_hat
and corrects the prediction, the current and two lumped moments d_hat (roll,
yaw) from the prediction error of the measured nu. Its state, 10 values:

    estimate = (u_hat, v_hat, w_hat, p_hat, r_hat,      m/s, rad/s: predicted velocities
                V_N_hat, V_E_hat, V_D_hat,             m/s: the current, NED
                d_K_hat, d_N_hat)                      N m: roll and yaw disturbance

Standard library only: this module runs inside the controller FMU.
"""
from __future__ import annotations

from typing import TYPE_CHECKING

from ..plant.kinematics import matvec

if TYPE_CHECKING:
    from ..plant.dynamics import Vehicle


def initial_estimate(nu: tuple[float, ...]) -> tuple[float, ...]:
    """The estimate at the first sample: the measured velocities, still water, no disturbance."""
    return (nu[0], nu[1], nu[2], nu[3], nu[5], 0.0, 0.0, 0.0, 0.0, 0.0)


def estimate_rate(vehicle: Vehicle, J: tuple[tuple[float, ...], ...], forces: tuple[float, ...], tau: tuple[float, ...],
                  nu: tuple[float, ...], estimate: tuple[float, ...], gains: tuple[float, ...]) -> tuple[float, ...]:
    """d(estimate)/dt (10 values) at the sample, from the measured nu and the applied tau = B sat(F_c).

    forces = plant.dynamics.n_current(..., v_c_hat); gains = (L_nu, L_c, L_d) in 1/s, 1/s^2, 1/s^2.
    With e = nu - nu_hat:
        nu_hat_dot = M^-1 (n_c + tau + (0, 0, 0, d_K_hat, 0, d_N_hat)) + L_nu e   (rows u, v, w, p, r)
        v_c_hat_dot = L_c J1 diag(m_i / d_i) e_1:3,   d_hat_dot = L_d (m4 e_p, m6 e_r)
    so that each axis's linearised error obeys s^2 + L_nu s + L (docs/model.md §11).
    """
    L_nu, L_c, L_d = gains
    m1, m2, m3, m4, _, m6 = vehicle.masses
    d1, d2, d3, _, _, _ = vehicle.dampings
    u, v, w, p, _, r = nu
    e1, e2, e3, e4, e6 = u - estimate[0], v - estimate[1], w - estimate[2], p - estimate[3], r - estimate[4]
    cN, cE, cD = matvec(J, (L_c * m1 / d1 * e1, L_c * m2 / d2 * e2, L_c * m3 / d3 * e3))
    return ((forces[0] + tau[0]) / m1 + L_nu * e1, (forces[1] + tau[1]) / m2 + L_nu * e2,
            (forces[2] + tau[2]) / m3 + L_nu * e3, (forces[3] + tau[3] + estimate[8]) / m4 + L_nu * e4,
            (forces[5] + tau[5] + estimate[9]) / m6 + L_nu * e6, cN, cE, cD, L_d * m4 * e4, L_d * m6 * e6)


def compensated_forces(forces: tuple[float, ...], estimate: tuple[float, ...]) -> tuple[float, ...]:
    """The model terms the law cancels under Type 4: n_c with the estimated roll and yaw disturbances added."""
    return (forces[0], forces[1], forces[2], forces[3] + estimate[8], forces[4], forces[5] + estimate[9])
