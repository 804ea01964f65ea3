"""The plant linearised at a trim (model or plant FMU): the readable analysis, linear.json, Bode and pole plots.

What `qauv linearize` prints and writes; `linear_report(...)` computes it,
`summary`, `write_json` and `write_plots` present it. Units SI: m, rad, m/s,
rad/s, N.
"""
from __future__ import annotations

import json
import math
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING

import control
import matplotlib.pyplot as plt  # python-control imports it already
import numpy as np

from qauv.cosim.engine.linearize_fmu import linearize_fmu
from qauv.errors import ConfigurationError
from qauv.plant import linear as lin
from qauv.plant.dynamics import STATE_NAMES, STATE_UNITS
from qauv.plant.thrusters import APPLIED_NAMES
from qauv.studies.figures.file import save_figure

if TYPE_CHECKING:
    from os import PathLike


#: QAUVPlant: each state is output under its own name and initialised by parameter `<name>_init`.
QAUV_STATES = {n: (n, f"{n}_init") for n in STATE_NAMES}
#: QAUVPlant with T_thruster > 0: the lag states too (outputs F1_applied.., parameters F1_applied_init..).
QAUV_LAGGED_STATES = {**QAUV_STATES, **{n: (n, f"{n}_init") for n in APPLIED_NAMES}}


@dataclass(frozen=True)
class LinearReport:
    """A linearisation at one operating point.

    Attributes
    ----------
    speed, depth, yaw_rate : float
        The trim request: surge speed U (m/s), depth Z (m), body yaw rate R (rad/s; 0: straight cruise).
    fmu : pathlib.Path or None
        The plant FMU linearised, None for the model.
    point : control.OperatingPoint
        The trim: states and thrusts F1..F4 (N).
    model : control.StateSpace
        The model's continuous-time linearisation at `point`.
    linear : control.StateSpace
        The linearisation reported: `model`, or the FMU's continuous-time equivalent.
    discrete : control.StateSpace or None
        The FMU's discrete-time model over one communication step (None for the model).
    T_thruster : float
        The thruster time constant in s (0: ideal thrusters, 12 states; else 16 with the lag states).
    """

    speed: float
    depth: float
    yaw_rate: float
    fmu: Path | None
    point: control.OperatingPoint
    model: control.StateSpace
    linear: control.StateSpace
    discrete: control.StateSpace | None
    T_thruster: float = 0.0


def linear_report(speed: float = 1.0, depth: float = 10.0, yaw_rate: float = 0.0,
                  fmu: str | PathLike[str] | None = None, T_thruster: float = 0.0,
                  current: bool = False) -> LinearReport:
    """Trim the plant and linearise it, the model or the plant FMU `fmu`.

    Parameters
    ----------
    speed : float
        Surge speed U of the trim in m/s.
    depth : float
        Depth Z of the trim in m.
    yaw_rate : float
        Body yaw rate R in rad/s: 0 for straight cruise, else a steady level turn.
    fmu : path-like or None
        A plant FMU (QAUVPlant interface) to linearise at the model's trim by finite
        differences over one communication step; None: the model only.
    T_thruster : float
        Thruster time constant in s; > 0 adds the lag states (the FMU runs with this T_thruster).
    current : bool
        Add the current (current_north, current_east, current_down in m/s) as inputs.

    Returns
    -------
    LinearReport

    Raises
    ------
    qauv.errors.ConfigurationError
        The operating point is not a usable trim, T_thruster is no time constant, or the FMU cannot
        be linearised.
    """
    if not (math.isfinite(T_thruster) and T_thruster >= 0):
        raise ConfigurationError(f"--thruster-lag {T_thruster!r}: expected a time constant >= 0 s (0: ideal thrusters)")
    try:
        model, point = lin.linearize(speed, depth, yaw_rate, T_thruster=T_thruster, current=current)
    except lin.TrimError as error:
        raise ConfigurationError(str(error)) from error
    fmu = Path(fmu) if fmu is not None else None
    inputs = np.zeros(model.ninputs)
    inputs[:len(point.inputs)] = point.inputs
    discrete, linear = (linearize_fmu(fmu, lin.operating_state(point, T_thruster), inputs,
                                      states=QAUV_LAGGED_STATES if T_thruster else QAUV_STATES,
                                      inputs=list(model.input_labels), parameters={"T_thruster": T_thruster})
                        if fmu else (None, model))
    # (linearize_fmu's models come from control.ss, which python-control types as NonlinearIOSystem | StateSpace:
    # of matrices it is a StateSpace)
    return LinearReport(speed, depth, yaw_rate, fmu, point, model, linear, discrete, T_thruster)  # pyright: ignore[reportArgumentType]


def summary(report: LinearReport) -> str:
    """The readable analysis: operating point, thrusts, modes, ranks, uncontrollable directions.

    Parameters
    ----------
    report : LinearReport

    Returns
    -------
    str
        Lines of text; with an FMU also how far its matrices are from the model's.
    """
    linear, point = report.linear, report.point
    kind = "steady turn" if report.yaw_rate else "straight cruise"
    source = f"FMU {report.fmu.name}" if report.fmu else "model"
    lag = f", thruster lag T = {report.T_thruster:g} s" if report.T_thruster else ""
    names, thrust = list(linear.state_labels), lin.thrust_part(linear)
    n = len(names)
    lines = [f"QAUV linearised ({source}) at {kind}: U = {report.speed:g} m/s, Z = {report.depth:g} m, "
             f"R = {report.yaw_rate:g} rad/s{lag}",
             "operating point: " + ", ".join(f"{s} = {_fixed(v, 4)} {u}"
                                             for s, v, u in zip(STATE_NAMES, point.states, STATE_UNITS)),
             "trim thrusts F1..F4: " + ", ".join(_fixed(f, 3) for f in point.inputs) + " N",
             f"  {'eigenvalue (1/s)':<22}{'wn (rad/s)':>10}  {'zeta':>6}"]
    for value, wn, zeta in lin.modes(linear):
        if value.imag >= 0:
            text = f"{_fixed(value.real, 4):>8}" + (f" ± {_fixed(value.imag, 4)}j" if value.imag else "")
            lines.append(f"  {text:<22}{_fixed(wn, 4):>10}  {'-' if wn == 0 else _fixed(zeta, 3):>6}")
    uncontrollable = lin.uncontrollable_directions(thrust)
    lines += [f"controllability rank {lin.controllability_rank(thrust)} of {n} (by thrust), "
              f"observability rank {lin.observability_rank(linear)} of {n}",
              "uncontrollable directions: " + ("; ".join(lin.describe_direction(d, names)
                                                        for d in uncontrollable.T) or "none"),
              "not reached by thrust (left null space of d nu_dot / dF over u..r): "
              + "; ".join(lin.describe_direction(d, lin.NU_NAMES) for d in lin.unactuated_directions(linear).T),
              "  (the rank counts the states that thrust reaches over time, through the coupling of the dynamics; "
              "the line above lists the accelerations that the four thrusts cannot set at any instant: "
              "the vehicle is underactuated, not uncontrollable)"]
    if report.discrete is not None:
        # (python-control types a StateSpace's A and B as arrays or lists: they are arrays)
        lines.append(f"FMU vs model: max |A_fmu - A_model| = {abs(linear.A - report.model.A).max():.2e}, "  # pyright: ignore[reportOperatorIssue]
                     f"max |B_fmu - B_model| = {abs(linear.B - report.model.B).max():.2e}")  # pyright: ignore[reportOperatorIssue]
    return "\n".join(lines)


def _fixed(value: float, digits: int) -> str:
    """`value` with `digits` decimals, without the sign of a value that rounds to zero ("0.0000", not "-0.0000")."""
    text = f"{value:.{digits}f}"
    return text[1:] if text.startswith("-") and float(text) == 0 else text


def write_json(path: str | PathLike[str], report: LinearReport) -> Path:
    """Write the matrices, signal names, operating point and trim thrusts (SI units) as JSON.

    Parameters
    ----------
    path : path-like
        The file to write (linear.json).
    report : LinearReport

    Returns
    -------
    pathlib.Path
        `path`. With an FMU the file also holds the discrete-time model under "discrete".
    """
    path, linear, point = Path(path), report.linear, report.point
    data = {"source": str(report.fmu) if report.fmu else "model", "T_thruster": report.T_thruster,
            "operating_point": {"speed": report.speed, "depth": report.depth, "yaw_rate": report.yaw_rate,
                                "states": dict(zip(STATE_NAMES, point.states.tolist())),
                                "thrusts": dict(zip(lin.INPUT_NAMES, point.inputs.tolist()))},
            "states": list(linear.state_labels), "inputs": list(linear.input_labels),
            "outputs": list(linear.output_labels),
            **{name: getattr(linear, name).tolist() for name in ("A", "B", "C", "D")}}
    if report.discrete is not None:
        discrete = report.discrete
        # (A and B are arrays, as in summary)
        data["discrete"] = {"dt": discrete.dt, "A": discrete.A.tolist(), "B": discrete.B.tolist()}  # pyright: ignore[reportAttributeAccessIssue]
    path.write_text(json.dumps(data, indent=1))
    return path


def write_plots(linear: control.StateSpace, out: str | PathLike[str]) -> list[Path]:
    """Write out/bode.png (Fbar1 -> u, Fbar2 -> w, Fbar4 -> r) and out/poles.png.

    Parameters
    ----------
    linear : control.StateSpace
        The plant's linearisation (inputs F1..F4).
    out : path-like
        An existing folder.

    Returns
    -------
    list of pathlib.Path
        The two files written; poles.png shows the eigenvalues of A and the
        poles and zeros of the three transfer functions.
    """
    out = Path(out)
    tfs = lin.transfer_functions(linear)
    units = {**dict(zip(lin.DECOUPLED_NAMES, lin.DECOUPLED_UNITS)), **dict(zip(STATE_NAMES, STATE_UNITS))}
    labels = [f"{i} ({units[i]}) -> {o} ({units[o]})" for i, o in tfs]
    paths = [out / "bode.png", out / "poles.png"]
    plot = control.bode_plot(list(tfs.values()), label=labels, title="Decoupled inputs to velocities")
    magnitude, phase = plot.axes[:, 0]
    magnitude.set_ylabel("|G(jω)| (output unit / input unit)")
    phase.set(ylabel="phase (deg)", xlabel="ω (rad/s)")
    save_figure(plot.figure, paths[0], 120)
    plt.close(plot.figure)
    eigenvalues = control.PoleZeroData(linear.poles(), np.array([]), sysname="A")
    plot = control.pole_zero_plot([eigenvalues] + [control.pole_zero_map(g) for g in tfs.values()],
                                  label=["eigenvalues of A"] + labels, grid=False,
                                  title="Eigenvalues of A; transfer-function poles (x) and zeros (o)")
    plot.axes[0, 0].set(xlabel="Re s (1/s)", ylabel="Im s (rad/s)")
    save_figure(plot.figure, paths[1], 120)
    plt.close(plot.figure)
    return paths
