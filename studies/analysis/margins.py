"""Loop-at-a-time stability margins of the linearised closed loop, per channel (docs/linearization.md).

Two places to break a channel's loop, each with every other loop closed:

- at the measurement the controller reads for it (surge u, heave w, roll p,
  pitch q, yaw r, a plant output): L_i is the transfer from the value the
  controller is given for that signal to the plant's own value of it. Where
  the controller uses a signal twice (Type 4's pose filter integrates the
  velocities and rates it also feeds back), this breaks both uses: the
  margins are then those of that sensor's scale and delay errors;
- at the plant's input (the allocation's four channels of docs/model.md §4:
  surge force, heave force, roll moment, and the yaw moment, whose pitch moment
  beta sets): L_j is the transfer from the generalised force the thrusters
  apply on that channel to the one the controller commands, F = T Fbar: the
  margins against the actuators' gain and delay.

The loop is s = L s, so the margins are those of the negative-feedback loop
gain -L (`control.stability_margins`). The delay margin is the phase margin
over the gain-crossover frequency (s). Everything is discrete-time at the
loop's step h.
"""
from __future__ import annotations

import json
import math
from pathlib import Path
from typing import TYPE_CHECKING, Any

import control
import matplotlib.pyplot as plt  # python-control imports it already
import numpy as np

from qauv.controller import ControllerGains
from qauv.errors import ConfigurationError
from qauv.plant import ParameterError
from qauv.studies.analysis.closed_loop_linear import (
    SteadyMotionError,
    closed_loop,
    linearize_loop,
    reference_for,
    steady_motion,
)
from qauv.studies.analysis.noise_gains import command_rms, noise_gains
from qauv.studies.scenario import WHITE_NOISE

if TYPE_CHECKING:
    from collections.abc import Mapping, Sequence
    from os import PathLike

    from numpy.typing import NDArray

#: Channel: the plant output at which its loop is broken.
CHANNELS = {"surge": "u", "heave": "w", "roll": "p", "pitch": "q", "yaw": "r"}
#: Channel at the plant input: its index in Fbar = (surge force, heave force, roll moment, yaw moment / beta).
INPUT_CHANNELS = {"surge": 0, "heave": 1, "roll": 2, "yaw": 3}
#: The result's keys of loop gains (StateSpace, not written to JSON).
_LOOPS = ("loops", "input_loops")
#: Points of the frequency grid of the margins (logarithmic, 1e-3 rad/s to pi / h).
FREQUENCY_POINTS = 4000


def loop_gain(plant: control.StateSpace, controller: control.StateSpace, signal: str) -> control.StateSpace:
    """-L_i for the loop broken at the plant output `signal`: a discrete SISO StateSpace.

    The controller's input `signal` is cut from the plant (its column of B and D zeroed) and
    the loop closed with `control.feedback`; the cut input e then drives the closed loop through
    that column, and the output is the plant's own value of the signal.
    """
    # (python-control is untyped: pyright infers a StateSpace's matrices as arrays or lists, ss() as any system,
    # feedback's sys2 as an int; here they are arrays and StateSpace)
    i = list(controller.input_labels).index(signal)
    Bc, Dc = controller.B.copy(), controller.D.copy()
    b_i, d_i = Bc[:, [i]].copy(), Dc[:, [i]].copy()  # pyright: ignore[reportCallIssue, reportArgumentType]
    Bc[:, i], Dc[:, i] = 0.0, 0.0  # pyright: ignore[reportCallIssue, reportArgumentType]
    cut = control.ss(controller.A, Bc, controller.C, Dc, dt=controller.dt)
    closed = control.feedback(plant, cut, sign=1)  # states: the plant's, then the controller's  # pyright: ignore[reportArgumentType]
    B_e = np.vstack([plant.B @ d_i, b_i])
    C_i = np.hstack([plant.C[[i]], np.zeros((1, controller.nstates))])  # pyright: ignore[reportCallIssue, reportArgumentType]
    L = control.ss(closed.A, B_e, C_i, np.zeros((1, 1)), dt=plant.dt)  # pyright: ignore[reportAttributeAccessIssue]
    return -L  # pyright: ignore[reportReturnType]


def input_loop_gain(plant: control.StateSpace, controller: control.StateSpace, T: Sequence[Sequence[float]],
                    channel: int) -> control.StateSpace:
    """-L_j for the loop broken at the plant input's channel j of Fbar (F = T Fbar): a discrete SISO StateSpace.

    The controller's command is expressed as Fbar = T^-1 F_c and its row j cut; the cut channel
    e drives the plant through column j of B_p T, and the output is the Fbar_j the controller
    commands in reply.
    """
    # (python-control is untyped, as in loop_gain)
    allocation = np.asarray(T, dtype=float)
    T_inv = np.linalg.inv(allocation)
    Cc, Dc = T_inv @ controller.C, T_inv @ controller.D  # pyright: ignore[reportOperatorIssue]
    c_j, d_j = Cc[[channel]].copy(), Dc[[channel]].copy()
    Cc[channel], Dc[channel] = 0.0, 0.0
    cut = control.ss(controller.A, controller.B, Cc, Dc, dt=controller.dt)
    forces = control.ss(plant.A, plant.B @ allocation, plant.C, plant.D @ allocation, dt=plant.dt)  # pyright: ignore[reportOperatorIssue]
    closed = control.feedback(forces, cut, sign=1)  # states: the plant's, then the controller's  # pyright: ignore[reportArgumentType]
    C_j = np.hstack([d_j @ plant.C, c_j])  # pyright: ignore[reportOperatorIssue]
    B_j = np.asarray(closed.B)[:, [channel]]  # pyright: ignore[reportAttributeAccessIssue]
    L = control.ss(closed.A, B_j, C_j, np.zeros((1, 1)), dt=plant.dt)  # pyright: ignore[reportAttributeAccessIssue]
    return -L  # pyright: ignore[reportReturnType]


def _margins(loop: control.StateSpace) -> dict[str, float]:
    """The margins of one loop gain -L (see channel_margins).

    A loop whose gain at zero frequency is real, negative and smaller than 1 in magnitude crosses
    -180 deg there, which the frequency grid (from 1e-3 rad/s) cannot show: a gain of 1 / |-L(1)| > 1
    puts a closed-loop pole at z = 1. Its gain margin is then the smaller of python-control's and
    that gain, at a phase-crossover frequency of 0.
    """
    gm, pm, sm, wpc, wgc, _ = control.stability_margins(frequency_response(loop))
    dc = complex(control.dcgain(loop))
    if dc.imag == 0 and -1 < dc.real < 0 and 1 / -dc.real < gm:
        gm, wpc = 1 / -dc.real, 0.0
    delay = math.radians(pm) / wgc if np.isfinite(pm) and wgc > 0 else math.inf
    return {"gain_margin": float(gm),
            "gain_margin_db": float(20 * math.log10(gm)) if np.isfinite(gm) and gm > 0 else math.inf,
            "phase_margin_deg": float(pm), "crossover_rad_s": float(wgc), "phase_crossover_rad_s": float(wpc),
            "delay_margin_s": float(delay), "stability_margin": float(sm)}


def channel_margins(plant: control.StateSpace, controller: control.StateSpace) -> dict[str, dict[str, Any]]:
    """{channel: {signal, gain_margin, gain_margin_db, phase_margin_deg, delay_margin_s, crossover_rad_s, ...}},
    each loop broken at its measurement.

    gain_margin is a factor (inf when the phase never crosses -180 deg), phase_margin_deg in deg,
    crossover_rad_s the gain-crossover frequency (rad/s), phase_crossover_rad_s (rad/s), delay_margin_s
    the phase margin over the crossover frequency (s), stability_margin the smallest distance of
    the Nyquist curve from -1.
    """
    return {channel: {"signal": signal, **_margins(loop_gain(plant, controller, signal))}
            for channel, signal in CHANNELS.items()}


def input_channel_margins(plant: control.StateSpace, controller: control.StateSpace,
                          T: Sequence[Sequence[float]]) -> dict[str, dict[str, Any]]:
    """{channel: the margins of channel_margins}, each loop broken at the plant input (input_loop_gain)."""
    return {channel: _margins(input_loop_gain(plant, controller, T, j)) for channel, j in INPUT_CHANNELS.items()}


def frequency_grid(dt: float, n: int = FREQUENCY_POINTS) -> NDArray[np.float64]:
    """rad/s: n points, logarithmic from 1e-3 rad/s to the Nyquist frequency pi / dt."""
    return np.logspace(-3, math.log10(math.pi / dt), n)


def frequency_response(system: control.StateSpace, name: str | None = None) -> control.FrequencyResponseData:
    """The discrete system's control.FrequencyResponseData on frequency_grid, named `name` (python-control's own
    'frd' fallback for discrete systems of this order misplaces the crossovers, so the grid is given)."""
    return control.frd(system, frequency_grid(system.dt), name=name)


def closed_loop_poles(plant: control.StateSpace,
                      controller: control.StateSpace) -> tuple[NDArray[np.inexact], float]:
    """The closed loop's eigenvalues (discrete, per step) and their largest modulus."""
    poles = np.linalg.eigvals(closed_loop(plant, controller).A)
    return poles, float(np.abs(poles).max())


def loop_margins(controller_type: int = 3, motion: str = "turn", speed: float = 1.0, t0: float = 300.0,
                 T_thruster: float = 0.0, gains: Mapping[str, Any] | None = None) -> dict[str, Any]:
    """Linearise the closed loop of a controller type about a settled motion; its margins and poles.

    Parameters
    ----------
    controller_type : int
        1, 2, 3 or 4 (docs/controllers.md).
    motion : str
        'turn' (the paper's spiral), 'circle' (level) or 'line' (level, at `speed` m/s).
    speed : float
        The line's speed in m/s.
    t0 : float
        The time (s) at which the loop, started from the paper's initial state, is linearised.
    T_thruster : float
        The plant's thruster time constant in s (0: ideal thrusters).
    gains : dict or None
        Other ControllerGains fields {name: value}.

    Returns
    -------
    dict
        JSON-ready: the point (type, motion, t0, yaw rate, state), 'channels' (channel_margins),
        'input_channels' (input_channel_margins), 'largest_pole_modulus' (per step; < 1: stable),
        'slowest_rate_1_s' (the largest real part of log(pole) / h), 'noise_gains' (noise_gains.noise_gains)
        and 'white_noise_command_rms_N' (each thruster's RMS command under WHITE_NOISE), with the
        loop gains under the keys 'loops' and 'input_loops' (not JSON: StateSpace).

    Raises
    ------
    qauv.errors.ConfigurationError
        If a gain or the type is refused, or the loop does not settle (SteadyMotionError).
    """
    try:
        control_gains = ControllerGains(**{**(gains or {}), "controller_type": controller_type}).validate()
        point = steady_motion(control_gains, reference_for(motion, speed), T_thruster=T_thruster, t0=t0)
    except (ParameterError, SteadyMotionError) as error:
        raise ConfigurationError(str(error)) from None
    plant, controller = linearize_loop(point)
    poles, largest = closed_loop_poles(plant, controller)
    noise = noise_gains(plant, controller)
    rates = np.log(poles.astype(complex)) / point.step
    return {"controller_type": controller_type, "motion": motion, "t0_s": point.t0, "step_s": point.step,
            "yaw_rate_rad_s": point.yaw_rate, "T_thruster_s": T_thruster,
            "state": dict(zip(plant.state_labels, map(float, point.plant.state))),
            "channels": channel_margins(plant, controller),
            "input_channels": input_channel_margins(plant, controller, point.plant.vehicle.T),
            "largest_pole_modulus": largest, "slowest_rate_1_s": float(rates.real.max()),
            "noise_gains": noise, "white_noise_command_rms_N": command_rms(noise, WHITE_NOISE),
            "loops": {channel: loop_gain(plant, controller, signal) for channel, signal in CHANNELS.items()},
            "input_loops": {channel: input_loop_gain(plant, controller, point.plant.vehicle.T, j)
                            for channel, j in INPUT_CHANNELS.items()}}


def write_json(path: str | PathLike[str], result: Mapping[str, Any]) -> Path:
    """Write result (loop_margins) without its loop gains to path as JSON (inf as the string 'inf'); return path."""
    def plain(value: Any) -> Any:
        if isinstance(value, dict):
            return {k: plain(v) for k, v in value.items()}
        return "inf" if isinstance(value, float) and math.isinf(value) else value

    path = Path(path)
    path.write_text(json.dumps(plain({k: v for k, v in result.items() if k not in _LOOPS}), indent=2) + "\n")
    return path


def write_plots(result: Mapping[str, Any], out: str | PathLike[str]) -> list[Path]:
    """Write the Nyquist and Bode figures of every channel's loop gain -L, broken at the measurement
    (out/nyquist.png, out/bode.png) and at the plant input (out/nyquist_input.png, out/bode_input.png); their paths."""
    out = Path(out)
    measured = [(f"{name} (broken at {CHANNELS[name]})", loop) for name, loop in result["loops"].items()]
    forces = [(f"{name} (broken at the input)", loop) for name, loop in result["input_loops"].items()]
    return (_loop_plots(measured, out / "nyquist.png", out / "bode.png", "at the measurement")
            + _loop_plots(forces, out / "nyquist_input.png", out / "bode_input.png", "at the plant input"))


def _loop_plots(loops: list[tuple[str, control.StateSpace]], nyquist: Path, bode: Path, where: str) -> list[Path]:
    """The Nyquist curves and the Bode plot of the (label, -L) loops, one loop broken at a time `where`."""
    responses = [(label, frequency_response(loop, label)) for label, loop in loops]
    figure, axis = plt.subplots(figsize=(7, 6))
    for label, response in responses:
        values = response.complex.ravel()
        # (numpy's stubs give .real and .imag for known dtypes only: FRD.complex is an untyped complex array)
        axis.plot(values.real, values.imag, label=label)  # pyright: ignore[reportAttributeAccessIssue]
        axis.plot(values.real, -values.imag, color=axis.lines[-1].get_color(), linestyle=":")  # pyright: ignore[reportAttributeAccessIssue]
    axis.plot([-1], [0], "r+", markersize=12)
    axis.set(xlabel="Re -L(e^(jωh))", ylabel="Im -L(e^(jωh))", title=f"Nyquist curves, one loop broken {where}",
             xlim=(-2, 2), ylim=(-2, 2), aspect="equal")
    axis.legend(fontsize=8)
    figure.savefig(nyquist, dpi=120)
    plt.close(figure)
    plot = control.bode_plot([response for _, response in responses], label=[label for label, _ in responses],
                             title=f"Loop gains -L, one loop broken {where}")
    plot.axes[0, 0].set_ylabel("|-L| (1)")
    plot.axes[1, 0].set(ylabel="phase (deg)", xlabel="ω (rad/s)")
    plot.figure.savefig(bode, dpi=120)
    plt.close(plot.figure)
    return [nyquist, bode]


def summary(result: Mapping[str, Any]) -> str:
    """The margins as text tables, one line per channel, then the noise gains."""
    header = "  gain margin (dB)  phase margin (deg)  delay margin (s)  stability margin"
    lines = [f"Type {result['controller_type']}, {result['motion']} (t0 = {result['t0_s']:g} s, yaw rate "
             f"{result['yaw_rate_rad_s']:.4f} rad/s, thruster lag {result['T_thruster_s']:g} s): largest closed-loop "
             f"pole modulus {result['largest_pole_modulus']:.6f} per step",
             "broken at the measurement", "channel  signal" + header]
    for name, m in result["channels"].items():
        lines.append(f"{name:8s} {m['signal']:6s}{_margin_columns(m)}")
    lines += ["broken at the plant input (generalised force)", "channel       " + header]
    for name, m in result["input_channels"].items():
        lines.append(f"{name:14s}{_margin_columns(m)}")
    gains = result["noise_gains"]
    lines += ["white noise on an input: the largest thruster's RMS command per unit sigma (N per m, rad, m/s, rad/s)",
              "  ".join(f"{name} {g['command_rms']:.3g}" for name, g in gains.items()),
              "under " + ", ".join(f"{name} {sigma:.3g}" for name, sigma in WHITE_NOISE.items()) + ": RMS command "
              + ", ".join(f"{value:.3g}" for value in result["white_noise_command_rms_N"]) + " N"]
    return "\n".join(lines)


def _margin_columns(m: Mapping[str, float]) -> str:
    return (f"  {m['gain_margin_db']:16.2f}  {m['phase_margin_deg']:18.1f}  {m['delay_margin_s']:16.3f}  "
            f"{m['stability_margin']:16.3f}")
