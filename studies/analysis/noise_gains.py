"""How measurement noise reaches the thrust commands in the linearised closed loop (docs/linearization.md).

White noise n on the 12 values the controller reads (the plant's outputs,
y_controller = y + n, one independent draw per communication step) drives the
loop of `closed_loop_linear.linearize_loop`:

    x_p(k+1) = A_p x_p + B_p F,   F = C_c x_c + D_c (C_p x_p + n),   x_c(k+1) = A_c x_c + B_c (C_p x_p + n)

For each input the RMS of each thruster command per unit standard deviation
of that input's noise (N per m, per rad, per m/s or per rad/s) is the
discrete H2 norm of that column, sqrt(diag(C P C^T) + d d^T) with P the
solution of P = A P A^T + b b^T (`control.dlyap`). Its `direct` part is the
controller's feed-through D_c alone (the command's response within the same
step, before the loop reacts): where it is most of the gain, the noise is
amplified by the law's own derivatives, not by the loop.
"""
from __future__ import annotations

from typing import TYPE_CHECKING, Any

import control
import numpy as np

from qauv.plant import STATE_NAMES

if TYPE_CHECKING:
    from numpy.typing import NDArray


def noise_loop(plant: control.StateSpace, controller: control.StateSpace) -> control.StateSpace:
    """The closed loop from measurement noise n (12 inputs) to the commands F_c (4) and the plant's outputs (12)."""
    Ap, Bp, Cp = (np.asarray(m, dtype=float) for m in (plant.A, plant.B, plant.C))
    Ac, Bc, Cc, Dc = (np.asarray(m, dtype=float) for m in (controller.A, controller.B, controller.C, controller.D))
    A = np.block([[Ap + Bp @ Dc @ Cp, Bp @ Cc], [Bc @ Cp, Ac]])
    B = np.vstack([Bp @ Dc, Bc])
    C = np.vstack([np.hstack([Dc @ Cp, Cc]), np.hstack([Cp, np.zeros((Cp.shape[0], Ac.shape[0]))])])
    D = np.vstack([Dc, np.zeros((Cp.shape[0], Dc.shape[1]))])
    outputs = list(controller.output_labels) + [f"{name}_true" for name in plant.output_labels]
    # (ss() of matrices is a StateSpace)
    return control.ss(A, B, C, D, dt=plant.dt, inputs=[f"n_{name}" for name in STATE_NAMES],  # pyright: ignore[reportReturnType]
                      outputs=outputs)


def rms_per_sigma(system: control.StateSpace) -> NDArray[np.float64]:
    """(outputs x inputs): each output's RMS per unit standard deviation of white noise on each input alone."""
    A, B, C, D = (np.asarray(m) for m in (system.A, system.B, system.C, system.D))
    gains = np.empty((C.shape[0], B.shape[1]))
    for j in range(B.shape[1]):
        b, d = B[:, [j]], D[:, j]
        P = control.dlyap(A, b @ b.T)
        gains[:, j] = np.sqrt(np.maximum(np.diag(C @ P @ C.T), 0.0) + d * d)
    return gains


def noise_gains(plant: control.StateSpace, controller: control.StateSpace) -> dict[str, dict[str, Any]]:
    """{input name: {'command_rms': the largest thruster's RMS (N per unit sigma), 'direct': the controller's
    largest feed-through |D_c| (N per unit), 'per_thruster': the four RMS gains}}, JSON-ready."""
    gains = rms_per_sigma(noise_loop(plant, controller))[:4]
    direct = np.abs(np.asarray(controller.D))
    return {name: {"command_rms": float(gains[:, j].max()), "direct": float(direct[:, j].max()),
                   "per_thruster": [float(g) for g in gains[:, j]]} for j, name in enumerate(STATE_NAMES)}


def command_rms(gains: dict[str, dict[str, Any]], sigma: dict[str, float]) -> list[float]:
    """Each thruster's RMS command (N) for independent white noise of standard deviation sigma[name] on each input."""
    total = np.zeros(4)
    for name, s in sigma.items():
        total += (np.array(gains[name]["per_thruster"]) * s) ** 2
    return [float(v) for v in np.sqrt(total)]
