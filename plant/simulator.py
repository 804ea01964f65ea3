"""The plant as a discrete-time simulator: hold thrust over a step, integrate with RK4.

This is the per-step code of the plant FMU and of the in-process closed loop.
Standard library only.
"""
import math

from .dynamics import STATE_NAMES, Vehicle, generalized_force, state_derivative
from .integrator import rk4
from .thrusters import saturate

#: |theta| at which the Euler-angle kinematics are refused (J2 is singular at 90 deg).
THETA_LIMIT = math.radians(89.0)


class StepError(ValueError):
    """A step that cannot be taken; the state is left as it was."""


class PlantSimulator:
    """State, applied thrust and the step of the QAUV plant.

    state: the 12 values of STATE_NAMES (m, rad, m/s, rad/s).
    F_applied: thrusts after saturation (N) used over the last step.
    """

    def __init__(self, vehicle=None, state=(0.0,) * 12, n_substeps=1):
        if n_substeps < 1:
            raise StepError(f"parameter n_substeps = {n_substeps!r}: expected an integer >= 1")
        self.vehicle = vehicle or Vehicle()
        self.n_substeps = int(n_substeps)
        self.state = tuple(float(s) for s in state)
        _check_state(self.state)
        self.F_applied = (0.0,) * 4

    def step(self, F_command, h, time=0.0):
        """Saturate F_command (N), integrate h seconds; raise StepError and keep the state on failure."""
        v = self.vehicle
        F = saturate(F_command, v.F_min, v.F_max)
        tau = generalized_force(v, F)
        new_state = rk4(lambda x: state_derivative(v, x, tau), self.state, h, self.n_substeps)
        _check_state(new_state, time + h)
        self.state = new_state
        self.F_applied = F


def _check_state(state, time=None):
    """Raise StepError if a value is not finite or |theta| >= THETA_LIMIT; time (s) is for the message."""
    if all(map(math.isfinite, state)) and abs(state[4]) < THETA_LIMIT:
        return
    what = "initial state" if time is None else f"state at t = {time!r} s"
    bad = [f"{n} = {s!r}" for n, s in zip(STATE_NAMES, state) if not math.isfinite(s)]
    if bad:
        raise StepError(f"{what}: non-finite {', '.join(bad)}")
    raise StepError(f"{what}: pitch theta = {math.degrees(state[4]):.3f} deg reached the "
                    "Euler-angle singularity (|theta| >= 89 deg); the kinematics J2 are undefined there")
