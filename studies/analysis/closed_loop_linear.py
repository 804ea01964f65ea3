"""The sampled closed loop (controller and plant) linearised about a steady motion (docs/linearization.md).

The controller is `controller.tracker.Tracker` (the code the controller FMU
runs) and the plant `plant.simulator.PlantSimulator` (the plant FMU's step),
both called in-process. `steady_motion` runs the loop until it settles on a
straight line or a turn; `linearize_loop` takes central differences of one
communication step of each about that point: the discrete-time controller
(state x_c: filters, anti-windup, Type 4's estimate, thrust prediction, sway and pose filters;
input y, the plant's 12 outputs; output F_c) and plant (state: the 12 body
states, with a thruster lag its 4 applied thrusts; input F_c).

On a turn at yaw rate omega the Jacobians at time t are those at t0 with the
horizontal vectors (x, y) and (V_N, V_E) turned by omega (t - t0) (the loop is
invariant under that rotation, a shift in z and in time). In coordinates that
turn with the vehicle, zeta_k = S(-omega k h) dx_k, the step is time-invariant:
zeta_(k+1) = S(-omega h) A0 zeta_k. Units SI: m, rad, m/s, rad/s, N.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import control
import numpy as np

from qauv.controller import ControllerGains, ReferenceParameters, Tracker
from qauv.controller.references import REFERENCE_CIRCLE, REFERENCE_LINE, REFERENCE_SPIRAL
from qauv.cosim.engine.linearize_fmu import central_differences
from qauv.plant import STATE_NAMES, PlantSimulator, Vehicle, VehicleParameters
from qauv.plant.thrusters import APPLIED_NAMES
from qauv.studies.scenario import INITIAL_STATE

if TYPE_CHECKING:
    from collections.abc import Sequence

    from numpy.typing import NDArray


#: Central-difference step, relative to max(1, |value|).
RELATIVE_STEP = 1e-6
#: Largest change (in SI units) of the loop's invariant signals over SETTLE_WINDOW for a settled motion.
SETTLE_TOLERANCE = 1e-4
SETTLE_WINDOW = 10.0  # s
#: The tracker's numeric states, in snapshot() order, with the length of each.
_TRACKER_BLOCKS = (("filters", ("u_f", "r_f", "w_f", "p_f")), ("previous", ("u_d_prev", "r_d_prev", "w_d_prev",
                   "p_d_prev")), ("xi", ("xi_1", "xi_2", "xi_3", "xi_4")),
                   ("estimate", ("u_hat", "v_hat", "w_hat", "p_hat", "r_hat", "V_N_hat", "V_E_hat", "V_D_hat",
                                 "d_K_hat", "d_N_hat")),
                   ("thrust", ("F1_hat", "F2_hat", "F3_hat", "F4_hat")), ("sway", ("v_f",)),
                   ("pose", ("x_hat", "y_hat", "z_hat", "phi_hat", "theta_hat", "psi_hat", "u_prev", "v_prev",
                             "w_prev", "p_prev", "q_prev", "r_prev")))
#: States turned with the vehicle on a turn: (north, east) pairs.
_HORIZONTAL = (("x", "y"), ("V_N_hat", "V_E_hat"), ("x_hat", "y_hat"))


class SteadyMotionError(ValueError):
    """The closed loop does not settle on the requested motion; the message names the figures."""


@dataclass
class SteadyMotion:
    """A settled point of the closed loop: time t0 (s), plant state, tracker state and the turn rate (rad/s)."""

    t0: float
    step: float
    plant: PlantSimulator
    tracker: Tracker
    yaw_rate: float
    current: tuple[float, ...] | None = None
    reference: ReferenceParameters | None = None


def reference_for(motion: str, speed: float = 1.0) -> ReferenceParameters:
    """ReferenceParameters of a 'line' (speed m/s, level), 'turn' (the paper's spiral) or 'circle' motion."""
    if motion == "line":
        return ReferenceParameters(reference=REFERENCE_LINE, ref_speed=speed, ref_z_rate=0.0)
    if motion == "turn":
        return ReferenceParameters(reference=REFERENCE_SPIRAL)
    if motion == "circle":
        return ReferenceParameters(reference=REFERENCE_CIRCLE)
    raise SteadyMotionError(f"motion = {motion!r}: expected 'line', 'turn' (the paper's spiral) or 'circle'")


def steady_motion(gains: ControllerGains | None = None, reference: ReferenceParameters | None = None,
                  params: VehicleParameters | None = None, T_thruster: float = 0.0,
                  current: tuple[float, ...] | None = None, t0: float = 300.0, step: float = 0.01,
                  model: VehicleParameters | None = None) -> SteadyMotion:
    """Run the closed loop from the paper's initial state to t0 (s) and check that it has settled.

    Parameters
    ----------
    gains, reference : ControllerGains, ReferenceParameters or None
        The controller and its trajectory (None: the defaults, the paper's spiral).
    params : VehicleParameters or None
        The plant (None: the default vehicle).
    T_thruster : float
        The plant's thruster time constant in s (0: ideal thrusters).
    current : tuple of 3 float or None
        A constant NED water velocity in m/s.
    t0 : float
        The time of the linearisation in s (> SETTLE_WINDOW).
    step : float
        The communication step h in s.
    model : VehicleParameters or None
        The controller's model of the vehicle (None: the plant's parameters).

    Returns
    -------
    SteadyMotion

    Raises
    ------
    SteadyMotionError
        If the loop fails, or its invariant signals (attitude, velocities, errors z1, z2, the commands)
        still change by more than SETTLE_TOLERANCE over the last SETTLE_WINDOW seconds.
    """
    if not (math.isfinite(t0) and t0 > SETTLE_WINDOW):
        raise SteadyMotionError(f"t0 = {t0!r} s: expected a time > {SETTLE_WINDOW:g} s")
    vehicle = Vehicle(params or VehicleParameters())
    believed = vehicle if model is None else Vehicle(model)
    reference = reference or ReferenceParameters()
    gains = gains or ControllerGains()
    state = [float(INITIAL_STATE.get(f"{n}_init", 0.0)) for n in STATE_NAMES]
    plant = PlantSimulator(vehicle, state, T_thruster=T_thruster)
    tracker = Tracker(gains, believed, reference)
    n_steps = int(round(t0 / step))
    window = int(round(SETTLE_WINDOW / step))
    invariant = []
    try:
        for k in range(n_steps):
            t = k * step
            sample = tracker.sample(t, plant.state)
            if k >= n_steps - window - 1:
                invariant.append(_invariants(plant.state, sample.outputs))
            tracker.advance(sample, step)
            plant.step(sample.outputs[:4], step, t, current)
    except ValueError as error:
        raise SteadyMotionError(f"the closed loop failed before t0 = {t0:g} s: {error}") from None
    change = np.abs(invariant[-1] - invariant[0]).max()
    if not change <= SETTLE_TOLERANCE:
        raise SteadyMotionError(f"the closed loop has not settled by t0 = {t0:g} s: its attitude, velocities, errors "
                                f"and commands still change by {change:.3g} over {SETTLE_WINDOW:g} s (expected <= "
                                f"{SETTLE_TOLERANCE:g}); take a later t0, or a motion the controller can hold")
    trajectory = reference.trajectory()
    omega = reference.ref_omega if reference.reference in (REFERENCE_SPIRAL, REFERENCE_CIRCLE) else 0.0
    if trajectory is None:
        raise SteadyMotionError("reference = 4 (external): expected a spiral, line or circle to linearise about")
    return SteadyMotion(n_steps * step, step, plant, tracker, omega, current, reference)


def at_same_point(motion: SteadyMotion, T_thruster: float | None = None,
                  gains: ControllerGains | None = None) -> SteadyMotion:
    """The motion's point with another thruster lag T_thruster (s) or controller gains, for linearising.

    Types 1-3 take the settled point of any type (in still water with the vehicle's parameters they all
    settle on the same motion); Type 4 needs one settled by Type 4, whose estimate it keeps.

    On a steady motion the command is constant, so a thruster lag, or Type 4's lag model T_lag
    (its predicted thrust then equals the command), does not move the point: this linearises
    loops whose limit cycle keeps the nonlinear loop from settling (docs/model.md §11). A lagged
    plant's thrusts, and a lag model's prediction, start at the steady command.
    """
    plant, tracker = motion.plant, motion.tracker
    F = tuple(motion.tracker.sample(motion.t0, plant.state).outputs[:4])
    T = plant.T_thruster if T_thruster is None else T_thruster
    lagged = PlantSimulator(plant.vehicle, plant.state, plant.n_substeps, T, F if T else (0.0,) * 4)
    if gains is not None:
        snapshot = tracker.snapshot()
        tracker = Tracker(gains, tracker.vehicle, motion.reference)
        observer = tracker.gains.uses_observer
        snapshot["thrust"] = F if observer and tracker.gains.T_lag else None
        if not observer:  # Types 1-3 have no estimate, sway filter or pose filter
            snapshot["estimate"] = snapshot["sway"] = snapshot["pose"] = None
        elif snapshot.get("estimate") is None:
            raise SteadyMotionError("a Type 4 controller needs a point settled by Type 4 (its estimate)")
        tracker.restore(snapshot)
    return SteadyMotion(motion.t0, motion.step, lagged, tracker, motion.yaw_rate, motion.current, motion.reference)


def _invariants(state: tuple[float, ...], outputs: tuple[float, ...]) -> NDArray[np.float64]:
    """The signals that are constant on a steady motion: phi, theta, body velocities, z1, z2, p_e, F_c."""
    return np.array(state[3:5] + state[6:] + outputs[11:18] + outputs[:4])


def tracker_state(tracker: Tracker) -> tuple[NDArray[np.float64], list[str]]:
    """(values, names) of the tracker's numeric state: the blocks of _TRACKER_BLOCKS it uses."""
    snap: dict[str, Any] = tracker.snapshot()  # its blocks: tuples, numbers or None
    values, names = [], []
    for key, labels in _TRACKER_BLOCKS:
        block = snap.get(key)
        if key in ("previous", "pose") and block is not None:
            block = block[0]
        elif key == "sway" and block is not None:
            block = (block,)
        if block is not None:
            values.extend(block)
            names.extend(labels)
    return np.array(values, dtype=float), names


def set_tracker_state(tracker: Tracker, values: Sequence[float] | NDArray[np.float64]) -> None:
    """Put `values` (the order of tracker_state) into the tracker."""
    snap: dict[str, Any] = tracker.snapshot()  # as in tracker_state
    i = 0
    for key, labels in _TRACKER_BLOCKS:
        block = snap.get(key)
        if block is None:
            continue
        n = len(labels)
        new = [float(v) for v in values[i:i + n]]
        snap[key] = (new, block[1]) if key in ("previous", "pose") else new[0] if key == "sway" else new
        i += n
    tracker.restore(snap)


def controller_step(motion: SteadyMotion) -> control.StateSpace:
    """The controller's step at t0 as control.StateSpace (dt = h): x_c(k+1) = A x_c + B y, F_c = C x_c + D y."""
    tracker, t0, h = motion.tracker, motion.t0, motion.step
    x0, names = tracker_state(tracker)
    y0 = np.array(motion.plant.state)
    snap = tracker.snapshot()

    def run(x: NDArray[np.float64], y: NDArray[np.float64]) -> NDArray[np.float64]:
        set_tracker_state(tracker, x)
        sample = tracker.sample(t0, tuple(y))
        tracker.advance(sample, h)
        after = tracker_state(tracker)[0]
        tracker.restore(snap)
        return np.concatenate([after, sample.outputs[:4]])

    n = len(x0)
    wrt_x = central_differences(lambda x: run(x, y0), x0, RELATIVE_STEP) if n else np.zeros((n + 4, 0))
    wrt_y = central_differences(lambda y: run(x0, y), y0, RELATIVE_STEP)
    # (python-control's annotations give ss() as NonlinearIOSystem | StateSpace: of matrices it is a StateSpace)
    return control.ss(wrt_x[:n], wrt_y[:n], wrt_x[n:], wrt_y[n:], dt=h, name="controller",  # pyright: ignore[reportReturnType]
                      states=names, inputs=list(STATE_NAMES), outputs=[f"F{i}" for i in (1, 2, 3, 4)])


def plant_step(motion: SteadyMotion) -> control.StateSpace:
    """The plant's step at t0 as control.StateSpace (dt = h): its states (with the lag's), input F_c, output y."""
    plant, t0, h = motion.plant, motion.t0, motion.step
    lagged = plant.T_thruster > 0
    F0 = np.array(motion.tracker.sample(t0, plant.state).outputs[:4])
    x0 = np.array(plant.state + (plant.F_applied if lagged else ()))

    def run(x: NDArray[np.float64], F: NDArray[np.float64]) -> NDArray[np.float64]:
        sim = PlantSimulator(plant.vehicle, tuple(x[:12]), plant.n_substeps, plant.T_thruster,
                             tuple(x[12:]) if lagged else (0.0,) * 4)
        sim.step(tuple(F), h, t0, motion.current)
        return np.array(sim.state + (sim.F_applied if lagged else ()))

    names = list(STATE_NAMES) + (list(APPLIED_NAMES) if lagged else [])
    A = central_differences(lambda x: run(x, F0), x0, RELATIVE_STEP)
    B = central_differences(lambda F: run(x0, F), F0, RELATIVE_STEP)
    C = np.eye(len(x0))[:12]
    # (ss() of matrices is a StateSpace, as in controller_step)
    return control.ss(A, B, C, np.zeros((12, 4)), dt=h, name="plant", states=names,  # pyright: ignore[reportReturnType]
                      inputs=[f"F{i}" for i in (1, 2, 3, 4)], outputs=list(STATE_NAMES))


def turning_frame(system: control.StateSpace, yaw_rate: float) -> control.StateSpace:
    """The system with its horizontal state pairs turned by -yaw_rate h after each step (see the module docstring)."""
    if not yaw_rate:
        return system
    a = -yaw_rate * system.dt
    R = np.eye(system.nstates)
    labels = list(system.state_labels)
    for north, east in _HORIZONTAL:
        if north in labels:
            i, j = labels.index(north), labels.index(east)
            R[i, i], R[i, j], R[j, i], R[j, j] = math.cos(a), -math.sin(a), math.sin(a), math.cos(a)
    # (ss() of matrices is a StateSpace, as in controller_step)
    return control.ss(R @ system.A, R @ system.B, system.C, system.D, dt=system.dt, name=system.name,  # pyright: ignore[reportReturnType]
                      states=labels, inputs=list(system.input_labels), outputs=list(system.output_labels))


def linearize_loop(motion: SteadyMotion) -> tuple[control.StateSpace, control.StateSpace]:
    """(plant, controller) as discrete-time StateSpace in the turning frame of the motion."""
    return (turning_frame(plant_step(motion), motion.yaw_rate),
            turning_frame(controller_step(motion), motion.yaw_rate))


def closed_loop(plant: control.StateSpace, controller: control.StateSpace) -> control.StateSpace:
    """The loop closed (the controller's F_c is the plant's input, positive feedback): input a thrust added to F_c."""
    # (python-control's annotations: sys2 an int, after its default; the result any system: of two StateSpace it is one)
    return control.feedback(plant, controller, sign=1)  # pyright: ignore[reportArgumentType, reportReturnType]
