"""QAUVPlant: the 6-DOF QAUV with X-shaped thrusters as an FMI 2.0 co-simulation and Model Exchange slave.

Inputs F1..F4 (thrust commands, saturated here) and the ocean current
current_north..current_down (held over each step), outputs the 12 states and the
applied thrusts, parameters under the paper's symbols and the thruster time
constant T_thruster. The equations are those of the `plant` package, carried
inside the FMU. As a Model Exchange FMU (docs/model-exchange.md) its continuous states
are the 12 state outputs (QAUVPlantLag: and the lag's 4 applied thrusts) and their
derivatives `PlantSimulator.rate`, the right-hand side that the co-simulation RK4
integrates. Standard library only.
"""
from __future__ import annotations

from array import array

from ...plant import (
    APPLIED_NAMES,
    CURRENT_NAMES,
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
from .compiled import c_entry
from .slave_support import QAUVSlave, Var, parameter_vars, real

TYPE_CHECKING = False  # typing.TYPE_CHECKING without importing typing; pyright and ruff take it as True
if TYPE_CHECKING:
    from collections.abc import Callable, Sequence
    from typing import Any

_DEFAULTS = VehicleParameters()
#: QAUVPlantLag's default thruster time constant (s): the lag Type 4 assumes by default (controller.gains).
LAG_DEFAULT = 0.1


def _variables(T_thruster: float) -> tuple[Var, ...]:
    """The plant's variables, T_thruster starting at `T_thruster` (s)."""
    return (
        tuple(real(f"F{i}", "input", "N", f"thrust command of thruster {i}; saturated to [F_min, F_max]")
              for i in range(1, 5))
        + tuple(real(n, "input", "m/s", f"{axis} velocity of the water (NED), held over the step; 0: still water")
                for n, axis in zip(CURRENT_NAMES, ("north", "east", "down")))
        + tuple(real(n, "output", u, d) for n, u, d in zip(STATE_NAMES, STATE_UNITS, STATE_DOC))
        + tuple(real(n, "output", "N", f"thrust of thruster {i} after saturation and the thruster lag")
                for i, n in enumerate(APPLIED_NAMES, start=1))
        + parameter_vars(_DEFAULTS, PARAMETER_DOC)
        + tuple(real(f"{n}_init", "parameter", u, f"initial {d}") for n, u, d in zip(STATE_NAMES, STATE_UNITS, STATE_DOC))
        + (Var("n_substeps", int, "parameter", "", "RK4 steps per communication step (>= 1)", 1),
           real("T_thruster", "parameter", "s", "thruster time constant of the first-order lag (>= 0; 0: ideal "
                "thrusters)", T_thruster))
        + tuple(real(f"{n}_init", "parameter", "N", f"initial thrust of thruster {i} (the lag state; 0: from rest)")
                for i, n in enumerate(APPLIED_NAMES, start=1))
    )


class QAUVPlant(QAUVSlave):
    """The QAUV plant: RK4 over each communication step, thrust held constant."""

    description = "6-DOF quadrotor-like AUV with X-shaped thrusters (Cheng et al., JMSE 2025)"
    author = "qauv-fmi contributors"
    license = "MIT"
    VARIABLES = _variables(0.0)
    INPUT_GROUPS = (4, len(CURRENT_NAMES))  # F1..F4, the current
    #: Model Exchange: the 12 states x..r, the first Real outputs, under ideal thrusters.
    CONTINUOUS_STATES = len(STATE_NAMES)

    def output_values(self) -> Sequence[float]:
        if self.started and self.model_exchange:  # the importer's states; ideal thrusters apply the inputs'
            states = tuple(self.reals[:self.CONTINUOUS_STATES])
            if self.CONTINUOUS_STATES > len(STATE_NAMES):
                return states
            F, _ = self.inputs(0.0)
            vehicle = self.sim.vehicle
            return states + saturate(F, vehicle.F_min, vehicle.F_max)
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
            self._check_model_exchange_lag(self.sim.T_thruster)
            self._write_states()

    def _check_model_exchange_lag(self, T: float) -> None:
        """Model Exchange has the lag's states in QAUVPlantLag only: T_thruster = 0 here, > 0 there."""
        if T:
            raise ValueError(f"parameter T_thruster = {T!r} s: the Model Exchange interface of QAUVPlant has the 12 "
                             "body states only (ideal thrusters); expected 0, or QAUVPlantLag.fmu for the lag, or "
                             "co-simulation")

    def _write_states(self) -> None:
        """Model Exchange: the simulator's states (and the lag's) into the continuous-state slots of `reals`."""
        self.reals[:self.CONTINUOUS_STATES] = array("d", (self.sim.state + self.sim.F_applied)[:self.CONTINUOUS_STATES])

    def derivative_function(self) -> Callable[..., Sequence[float]]:
        return self.sim.rate  # (time, states, F, current): binding_derivatives' order

    def derivative_entry(self) -> tuple[object, object] | None:
        return c_entry(self.sim, "write_rate")  # rate's work on the binding's Real slots

    def step_entry(self) -> tuple[object, object] | None:
        return c_entry(self.sim, "write_step")  # step's work on the binding's Real slots

    def step(self, t: float, h: float, F: tuple[float, ...], current: tuple[float, ...]) -> Sequence[float]:
        sim = self.sim
        sim.step(F, h, t, current)
        return sim.state + sim.F_applied

    def snapshot(self) -> dict[str, Any]:
        if self.model_exchange:  # the importer's states
            values = list(self.reals[:self.CONTINUOUS_STATES])
            return {"state": values[:12], "F_applied": values[12:] or list(self.sim.F_applied)}
        return {"state": list(self.sim.state), "F_applied": list(self.sim.F_applied)}

    def restore(self, snapshot: dict[str, Any]) -> None:
        self.sim.state = tuple(snapshot["state"])
        self.sim.F_applied = tuple(snapshot["F_applied"])
        if self.model_exchange:
            self._write_states()


class QAUVPlantLag(QAUVPlant):
    """The QAUV plant whose Model Exchange interface carries the thruster lag: 16 continuous states, the 12 body
    states and the applied thrusts F1_applied..F4_applied (docs/model-exchange.md §1). Its co-simulation is
    QAUVPlant's; T_thruster starts at LAG_DEFAULT and must be > 0 for Model Exchange."""

    description = ("6-DOF quadrotor-like AUV with X-shaped thrusters (Cheng et al., JMSE 2025), its thruster lag "
                   "among the Model Exchange states")
    VARIABLES = _variables(LAG_DEFAULT)
    #: Model Exchange: the 12 states x..r, then the lag's applied thrusts, the first 16 Real outputs.
    CONTINUOUS_STATES = len(STATE_NAMES) + len(APPLIED_NAMES)

    def _check_model_exchange_lag(self, T: float) -> None:
        if not T:
            raise ValueError(f"parameter T_thruster = {T!r} s: the Model Exchange interface of QAUVPlantLag has the "
                             "thruster lag's 4 states beside the 12 body states; expected > 0 s, or QAUVPlant.fmu "
                             "for ideal thrusters")
