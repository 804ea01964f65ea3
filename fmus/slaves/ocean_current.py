"""OceanCurrent: a uniform ocean current whose speed and direction are Gauss-Markov processes, as an
FMI 2.0 co-simulation slave.

Outputs current_north, current_east, current_down (m/s, the water's NED velocity:
the plant's inputs by name); parameters those of `ocean.CurrentParameters` and the
seed of the random generator. doStep(t, h) advances the processes exactly over h,
so the statistics do not depend on the step; the FMU state includes the random
generator's. Standard library only.
"""
from __future__ import annotations

from ...ocean import (
    CURRENT_PARAMETER_DOC,
    CURRENT_PARAMETER_NAMES,
    CurrentParameters,
    GaussMarkovCurrent,
    current_velocity,
)
from ...plant import CURRENT_NAMES
from .compiled import c_entry
from .slave_support import QAUVSlave, Var, parameter_vars, real

TYPE_CHECKING = False  # typing.TYPE_CHECKING without importing typing; pyright and ruff take it as True
if TYPE_CHECKING:
    from collections.abc import Sequence
    from typing import Any

_DEFAULTS = CurrentParameters()
OUTPUTS = tuple(zip(CURRENT_NAMES, ("north", "east", "down")))


class OceanCurrent(QAUVSlave):
    """The current, sampled once per communication step."""

    description = "Uniform ocean current with first-order Gauss-Markov speed and direction, for the QAUV"
    author = "qauv-fmi contributors"
    license = "MIT"
    VARIABLES = (
        tuple(real(n, "output", "m/s", f"{axis} velocity of the water (NED)") for n, axis in OUTPUTS)
        + parameter_vars(_DEFAULTS, CURRENT_PARAMETER_DOC)
        + (Var("seed", int, "parameter", "", "seed of the random generator: the same seed, the same current", 0),)
    )

    def output_values(self) -> Sequence[float]:
        if self.started:
            return self.current.velocity
        return current_velocity(self.V_c_mean, self.beta_c_mean, self.alpha_c)

    def start(self) -> None:
        values = self.parameters()
        params = CurrentParameters(**{n: float(values[n]) for n in CURRENT_PARAMETER_NAMES})
        self.current = GaussMarkovCurrent(params, int(values["seed"]))

    def step_entry(self) -> tuple[object, object] | None:
        return c_entry(self.current, "write_step")  # step's work on the binding's Real slots

    def step(self, t: float, h: float) -> Sequence[float]:
        self.current.advance(h)
        return self.current.velocity

    def snapshot(self) -> dict[str, Any]:
        return self.current.snapshot()

    def restore(self, snapshot: dict[str, Any]) -> None:
        self.current.restore(snapshot)
