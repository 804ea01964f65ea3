"""QAUVPlant: the 6-DOF QAUV with X-shaped thrusters as an FMI 2.0 co-simulation and Model Exchange slave.

Inputs F1..F4 (thrust commands, saturated here) and the ocean current
current_north..current_down (held over each step), outputs the 12 states and the
applied thrusts, parameters under the paper's symbols and the thruster time
constant T_thruster. The equations are those of the `plant` package, carried
inside the FMU. As a Model Exchange FMU (docs/model-exchange.md) its continuous states
are the 12 state outputs and their derivatives `PlantSimulator.rate`, the right-hand side
that the co-simulation RK4 integrates. Standard library only.
"""
from __future__ import annotations

from array import array

from ...plant import (
    APPLIED_NAMES,
    PARAMETER_DOC,
    PARAMETER_NAMES,
    STATE_DOC,
    STATE_NAMES,
    STATE_UNITS,
    PlantSimulator,
    Vehicle,
    VehicleParameters,
)
from ...plant.thrusters import saturate
from .slave_support import QAUVSlave, Var, parameter_vars, real

TYPE_CHECKING = False  # typing.TYPE_CHECKING without importing typing; pyright and ruff take it as True
if TYPE_CHECKING:
    from collections.abc import Sequence
    from typing import Any

_DEFAULTS = VehicleParameters()
#: The water's velocity in the NED frame (the outputs of OceanCurrent under the same names).
CURRENT_INPUTS = ("current_north", "current_east", "current_down")


class QAUVPlant(QAUVSlave):
    """The QAUV plant: RK4 over each communication step, thrust held constant."""

    description = "6-DOF quadrotor-like AUV with X-shaped thrusters (Cheng et al., JMSE 2025)"
    author = "qauv-fmi contributors"
    license = "MIT"
    VARIABLES = (
        tuple(real(f"F{i}", "input", "N", f"thrust command of thruster {i}; saturated to [F_min, F_max]")
              for i in range(1, 5))
        + tuple(real(n, "input", "m/s", f"{axis} velocity of the water (NED), held over the step; 0: still water")
                for n, axis in zip(CURRENT_INPUTS, ("north", "east", "down")))
        + tuple(real(n, "output", u, d) for n, u, d in zip(STATE_NAMES, STATE_UNITS, STATE_DOC))
        + tuple(real(n, "output", "N", f"thrust of thruster {i} after saturation and the thruster lag")
                for i, n in enumerate(APPLIED_NAMES, start=1))
        + parameter_vars(_DEFAULTS, PARAMETER_DOC)
        + tuple(real(f"{n}_init", "parameter", u, f"initial {d}") for n, u, d in zip(STATE_NAMES, STATE_UNITS, STATE_DOC))
        + (Var("n_substeps", int, "parameter", "", "RK4 steps per communication step (>= 1)", 1),
           real("T_thruster", "parameter", "s", "thruster time constant of the first-order lag (>= 0; 0: ideal "
                "thrusters)"))
        + tuple(real(f"{n}_init", "parameter", "N", f"initial thrust of thruster {i} (the lag state; 0: from rest)")
                for i, n in enumerate(APPLIED_NAMES, start=1))
    )
    INPUT_GROUPS = (4, len(CURRENT_INPUTS))  # F1..F4, the current
    #: Model Exchange: the 12 states x..r, the first Real outputs, under ideal thrusters.
    CONTINUOUS_STATES = len(STATE_NAMES)

    def output_values(self) -> Sequence[float]:
        if self.started and self.model_exchange:  # the importer's state; the thrusts applied are the inputs'
            F, _ = self.inputs(0.0)
            vehicle = self.sim.vehicle
            return tuple(self.reals[:12]) + saturate(F, vehicle.F_min, vehicle.F_max)
        if self.started:
            return self.sim.state + self.sim.F_applied
        return tuple([getattr(self, f"{n}_init") for n in STATE_NAMES + APPLIED_NAMES])

    def start(self) -> None:
        values = self.parameters()
        vehicle = Vehicle(VehicleParameters(**{n: float(values[n]) for n in PARAMETER_NAMES}))
        initial = [float(values[f"{n}_init"]) for n in STATE_NAMES]
        self.sim = PlantSimulator(vehicle, initial, int(values["n_substeps"]), float(values["T_thruster"]),
                                  [float(values[f"{n}_init"]) for n in APPLIED_NAMES])
        if self.model_exchange:
            if self.sim.T_thruster:
                raise ValueError(f"parameter T_thruster = {self.sim.T_thruster!r} s: the Model Exchange interface "
                                 "has the 12 body states only (ideal thrusters); expected 0, or use co-simulation")
            self.reals[:12] = array("d", initial)

    def derivatives(self, t: float, state: tuple[float, ...], F: tuple[float, ...],
                    current: tuple[float, ...]) -> Sequence[float]:
        return self.sim.rate(state, F, t, current)

    def step(self, t: float, h: float, F: tuple[float, ...], current: tuple[float, ...]) -> Sequence[float]:
        sim = self.sim
        sim.step(F, h, t, current)
        return sim.state + sim.F_applied

    def snapshot(self) -> dict[str, Any]:
        state = self.reals[:12] if self.model_exchange else self.sim.state
        return {"state": list(state), "F_applied": list(self.sim.F_applied)}

    def restore(self, snapshot: dict[str, Any]) -> None:
        self.sim.state = tuple(snapshot["state"])
        self.sim.F_applied = tuple(snapshot["F_applied"])
        if self.model_exchange:
            self.reals[:12] = array("d", self.sim.state)
