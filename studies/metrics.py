"""Per-case metrics of a closed-loop result: tracking error, saturation, thrust spent.

They are measured on the plant, not taken from the controller (docs/controllers.md §2):
under the instance names of the paper's system they read the plant's position
x, y, z (m), the thrusts commanded to the plant (its inputs F1..F4, fed by
controller.F1..F4, before saturation, N) and its applied thrusts
F1_applied..F4_applied (N); the tracking error is the position minus the
scenario's reference trajectory at the row's time, η1 − η1d(t).
"""
from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:
    from collections.abc import Callable, Sequence

    from numpy.typing import NDArray

    from qauv.cosim.engine.results import Result

#: The metrics, in the order cases.csv lists them, with their units.
METRICS = {"max_error": "m", "steady_error": "m", "max_steady_error": "m", "saturation_fraction": "1",
           "thrust_integral": "N.s", "max_abs_e_x": "m", "max_abs_e_y": "m", "max_abs_e_z": "m"}
POSITION = tuple(f"plant.{axis}" for axis in "xyz")
COMMANDS = tuple(f"controller.F{i}" for i in range(1, 5))
APPLIED = tuple(f"plant.F{i}_applied" for i in range(1, 5))
#: The result columns the metrics need.
COLUMNS = POSITION + COMMANDS + APPLIED


def position_errors(result: Result, reference: Callable[[float], Sequence[float]]) -> NDArray[np.float64]:
    """(rows, 3) array of η1 − η1d(t) (m): the plant's x, y, z minus `reference` at each row's time.

    reference: the scenario's trajectory, t -> (x_d, y_d, z_d, ...) (controller.trajectories).
    """
    eta1_d = np.array([reference(t)[:3] for t in result.time.tolist()]).reshape(-1, 3)
    return np.column_stack([result[name] for name in POSITION]) - eta1_d


def case_metrics(result: Result, t_steady: float, F_min: float, F_max: float,
                 reference: Callable[[float], Sequence[float]]) -> dict[str, float]:
    """The METRICS of one run.

    Parameters
    ----------
    result : qauv.cosim.engine.results.Result
        The run, one row per communication point, with the COLUMNS.
    t_steady : float
        Start of the steady state (s); the run must reach it.
    F_min, F_max : float
        The plant's thrust limits (N).
    reference : callable
        The scenario's reference trajectory, t (s) -> (x_d, y_d, z_d, ...) in m
        (qauv.studies.scenario.scenario_reference).

    Returns
    -------
    dict
        max_error: max over the run of ‖η1 − η1d‖ (m); steady_error and
        max_steady_error: mean and max of ‖η1 − η1d‖ over t ≥ t_steady (m);
        saturation_fraction: share of communication points where any commanded
        thrust is outside [F_min, F_max]; thrust_integral: ∫ Σ|F_i,applied| dt (N·s);
        max_abs_e_x, max_abs_e_y, max_abs_e_z: max over the run of |e_x|, |e_y|, |e_z| (m).

    Notes
    -----
    Row k holds the plant's position at t_k and the error is taken against the
    reference at t_k. The controller's own e_x, e_y, e_z of row k refer to t_(k−1):
    under Gauss-Seidel the controller outputs, over [t_(k−1), t_k], what it sampled
    at t_(k−1) (row 0 holds the sample at t_0), so the errors of earlier versions
    were those of the previous point (docs/controllers.md §2).

    The plant's F_i_applied in row k (k ≥ 1) is the thrust it held over the step
    [t_(k−1), t_k] (row 0, before any step, holds 0). With thrust held over each
    step, thrust_integral = Σ_(k=1..N) h_k Σ_i |F_i,applied(t_k)| is exact. A
    plant whose applied thrust varies inside a step (thruster lag) makes this the
    rectangle rule on its end-of-step values, first order in h.
    """
    t = result.time
    e = position_errors(result, reference)
    error = np.linalg.norm(e, axis=1)
    steady = error[t >= t_steady]
    if not steady.size:
        raise ValueError(f"t_steady = {t_steady!r} s: the run ends at {t[-1]!r} s")
    commands = np.column_stack([result[name] for name in COMMANDS])
    applied = np.abs(np.column_stack([result[name] for name in APPLIED])).sum(axis=1)
    return {"max_error": float(error.max()),
            "steady_error": float(steady.mean()),
            "max_steady_error": float(steady.max()),
            "saturation_fraction": float(((commands < F_min) | (commands > F_max)).any(axis=1).mean()),
            "thrust_integral": float(np.dot(np.diff(t), applied[1:])),
            **{f"max_abs_e_{axis}": float(value) for axis, value in zip("xyz", np.abs(e).max(axis=0))}}
