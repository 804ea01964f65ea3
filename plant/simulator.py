"""The plant as a discrete-time simulator: hold thrust over a step, integrate with RK4.

This is the per-step code of the plant FMU and of the in-process closed loop.
Standard library only.
"""
from __future__ import annotations

import math
from typing import TYPE_CHECKING

from . import dynamics, integrator
from .dynamics import STATE_NAMES, Vehicle
from .thrusters import saturate

if TYPE_CHECKING:
    from collections.abc import Sequence

#: |theta| at which the Euler-angle kinematics are refused (J2 is singular at 90 deg).
THETA_LIMIT = math.radians(89.0)
#: RK4 is stable on x_dot = -x / T for steps dt <= 2.785 T (the real root of 1 + z/2 + z^2/6 + z^3/24).
RK4_STABILITY = 2.785


class StepError(ValueError):
    """A step that cannot be taken; the state is left as it was."""


class PlantSimulator:
    """State, applied thrust and the step of the QAUV plant.

    state: the 12 values of STATE_NAMES (m, rad, m/s, rad/s).
    F_applied: the thrusts (N) acting at the end of the last step: the saturated
    commands with ideal thrusters (T_thruster = 0), else the thruster lag's
    states, integrated with the body (docs/model.md §10).
    """

    def __init__(self, vehicle: Vehicle | None = None, state: Sequence[float] = (0.0,) * 12, n_substeps: int = 1,
                 T_thruster: float = 0.0, F_applied: Sequence[float] = (0.0,) * 4) -> None:
        if n_substeps < 1:
            raise StepError(f"parameter n_substeps = {n_substeps!r}: expected an integer >= 1")
        if not (math.isfinite(T_thruster) and T_thruster >= 0):
            raise StepError(f"parameter T_thruster = {T_thruster!r}: expected a time constant >= 0 s "
                            "(0: ideal thrusters)")
        self.vehicle = vehicle or Vehicle()
        self.n_substeps = int(n_substeps)
        self.T_thruster = float(T_thruster)
        self.state = tuple(float(s) for s in state)
        _check_state(self.state)
        self.F_applied = tuple(float(f) for f in F_applied)

    def step(self, F_command: tuple[float, ...], h: float, time: float = 0.0,
             current: tuple[float, ...] | None = None) -> None:
        """Saturate F_command (N), integrate h seconds; raise StepError and keep the state on failure.

        current: the water's velocity (north, east, down) in m/s, held over the
        step; None or zeros: still water.
        """
        v = self.vehicle
        F = saturate(F_command, v.F_min, v.F_max)
        current = None if current is None else _moving(current[0], current[1], current[2])
        T = self._lag_time_constant(h, time) if self.T_thruster else 0.0
        x = [0.0] * 16  # the 12 states, then the lag's applied thrusts: a C array in the compiled build
        for i in range(12):
            x[i] = self.state[i]
        if T:
            for i in range(4):
                x[12 + i] = self.F_applied[i]
        integrator.rk4(v, x, F, T, current, h, self.n_substeps)
        new_state = tuple([x[i] for i in range(12)])
        _check_state(new_state, time + h)
        self.state = new_state
        self.F_applied = tuple([x[i] for i in range(12, 16)]) if T else F

    def rate(self, time: float, state: tuple[float, ...], F_command: tuple[float, ...],
             current: tuple[float, ...] | None = None) -> tuple[float, ...]:
        """dx/dt at `state` under F_command (N, saturated here): what `step` integrates.

        The right-hand side of the plant's Model Exchange interface (docs/model-exchange.md), its
        arguments in the order the FMU binding passes them (f(t, x, u)). state: the 12 states, then
        with the thruster lag (T_thruster > 0) the 4 applied thrusts (N); as many derivatives are
        returned. Raise StepError for a state `step` would refuse (time in s for the message);
        current as in `step`.
        """
        n = 16 if self.T_thruster else 12
        x = [0.0] * 16  # state, inputs and dx: C arrays in the compiled build
        u = [0.0] * 7
        dx = [0.0] * 16
        for i in range(n):
            x[i] = state[i]
        for i in range(4):
            u[i] = F_command[i]
        if current is not None:
            for i in range(3):
                u[4 + i] = current[i]
        if write_rate(self, time, x, u, dx):
            _check_state(state, time)  # raises with the reason
        return tuple([dx[i] for i in range(n)])

    def _lag_time_constant(self, h: float, time: float) -> float:
        """T_thruster, after checking that RK4 with steps of h / n_substeps is stable on the lag."""
        dt, T = h / self.n_substeps, self.T_thruster
        if dt > RK4_STABILITY * T:
            raise StepError(f"step at t = {time!r} s: T_thruster = {T!r} s is too short for RK4 steps of "
                            f"{dt!r} s (h / n_substeps); expected T_thruster >= {dt / RK4_STABILITY:.4g} s, "
                            "or more n_substeps, or 0 for ideal thrusters")
        return T


def write_rate(sim: PlantSimulator, time: float, states: list[float], inputs: list[float], dx: list[float]) -> int:
    """Write dx/dt of `states` under `inputs` into dx: `rate`'s work on arrays, and the plant's Model Exchange
    right-hand side as the FMU binding calls it in C (docs/model-exchange.md §1).

    states: the 12 states, then with the thruster lag the 4 applied thrusts (N); inputs: F1..F4 (N,
    saturated here) and the current (north, east, down, m/s), finite (the caller checks); time (s) is
    the interface's (the plant does not depend on it). Returns 0, or 1 with dx unwritten for a state
    that `rate` refuses (not finite, or |theta| >= THETA_LIMIT).
    """
    v = sim.vehicle
    T = sim.T_thruster
    n = 16 if T else 12
    for i in range(n):
        if not math.isfinite(states[i]):
            return 1
    if abs(states[4]) >= THETA_LIMIT:
        return 1
    F = saturate((inputs[0], inputs[1], inputs[2], inputs[3]), v.F_min, v.F_max)
    dynamics.write_derivative(v, states, F, T, _moving(inputs[4], inputs[5], inputs[6]), dx)
    return 0


def write_step(sim: PlantSimulator, time: float, h: float, inputs: list[float], outputs: list[float],
               integer_inputs: list[int], integer_outputs: list[int]) -> int:
    """`step` from `time` over h s (time and h in s) on arrays, as the plant FMU's co-simulation step in C: the FMU
    binding calls it on its Real slots (docs/binding.md); it has no Integer or Boolean ones (integer_inputs,
    integer_outputs).

    inputs: F1..F4 (N, saturated in `step`) and the current (north, east, down, m/s), finite (the caller
    checks); outputs: the 12 states, then the 4 applied thrusts, written after the step. Returns 0; a step
    that `step` refuses raises its StepError, the state and outputs as they were.
    """
    sim.step((inputs[0], inputs[1], inputs[2], inputs[3]), h, time, (inputs[4], inputs[5], inputs[6]))
    state, F = sim.state, sim.F_applied
    for i in range(12):
        outputs[i] = state[i]
    for i in range(4):
        outputs[12 + i] = F[i]
    return 0


def _moving(north: float, east: float, down: float) -> tuple[float, float, float] | None:
    """The water's velocity (m/s, NED), or None for still water (zeros): the model's shorter path."""
    if north == 0.0 and east == 0.0 and down == 0.0:
        return None
    return (north, east, down)


def _check_state(state: tuple[float, ...], time: float | None = None) -> None:
    """Raise StepError if a value is not finite or |theta| >= THETA_LIMIT; time (s) is for the message."""
    for s in state:
        if not math.isfinite(s):
            break
    else:
        if abs(state[4]) < THETA_LIMIT:
            return
    what = "initial state" if time is None else f"state at t = {time!r} s"
    bad = [f"{n} = {s!r}" for n, s in zip(STATE_NAMES, state) if not math.isfinite(s)]
    if bad:
        raise StepError(f"{what}: non-finite {', '.join(bad)}")
    raise StepError(f"{what}: pitch theta = {math.degrees(state[4]):.3f} deg reached the "
                    "Euler-angle singularity (|theta| >= 89 deg); the kinematics J2 are undefined there")
