"""Per-case metrics of a closed-loop result: tracking error, saturation, thrust spent.

They read, under the instance names of the paper's system, the controller's
position errors e_x, e_y, e_z (= η1 − η1d, m), its commanded thrusts F1..F4
(before saturation, N) and the plant's applied thrusts F1_applied..F4_applied (N).
"""
import numpy as np

#: The metrics, in the order cases.csv lists them, with their units.
METRICS = {"max_error": "m", "steady_error": "m", "max_steady_error": "m", "saturation_fraction": "1",
           "thrust_integral": "N.s", "max_abs_e_x": "m", "max_abs_e_y": "m", "max_abs_e_z": "m"}
ERRORS = tuple(f"controller.e_{axis}" for axis in "xyz")
COMMANDS = tuple(f"controller.F{i}" for i in range(1, 5))
APPLIED = tuple(f"plant.F{i}_applied" for i in range(1, 5))
#: The result columns the metrics need.
COLUMNS = ERRORS + COMMANDS + APPLIED


def case_metrics(result, t_steady, F_min, F_max):
    """The METRICS of one run.

    Parameters
    ----------
    result : qauv.cosim.engine.results.Result
        The run, one row per communication point, with the COLUMNS.
    t_steady : float
        Start of the steady state (s); the run must reach it.
    F_min, F_max : float
        The plant's thrust limits (N).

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
    The plant's F_i_applied in row k (k ≥ 1) is the thrust it held over the step
    [t_(k−1), t_k] (row 0, before any step, holds 0). With thrust held over each
    step, thrust_integral = Σ_(k=1..N) h_k Σ_i |F_i,applied(t_k)| is exact. A
    plant whose applied thrust varies inside a step (thruster lag) makes this the
    rectangle rule on its end-of-step values, first order in h.
    """
    t = result.time
    e = np.column_stack([result[name] for name in ERRORS])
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
