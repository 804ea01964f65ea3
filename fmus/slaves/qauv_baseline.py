"""QAUVBaseline: look-ahead line-of-sight guidance with PID loops as an FMI 2.0 co-simulation slave.

The yardstick controller of docs/controllers.md §4 (`controller.baseline`).
Inputs: the plant's 12 outputs under their names. Outputs: the thrust commands
F1..F4 (the plant's inputs by name) and the guidance diagnostics of
`controller.baseline.BASELINE_OUTPUTS`. Parameters: the gains of
`controller.baseline.BaselineGains`, the reference of `controller.references`,
and the vehicle parameters under the plant's names. Sampled like
QAUVController: doStep(t, h) computes F(t) from the inputs at t, outputs it for
[t, t + h] and advances the integrals to t + h. Standard library only.
"""
from __future__ import annotations

from ...controller import ReferenceParameters
from ...controller.baseline import BASELINE_GAIN_DOC, BASELINE_OUTPUTS, BaselineGains, BaselineTracker
from ...controller.references import REFERENCE_PARAMETER_DOC
from ...plant import PARAMETER_DOC, PARAMETER_NAMES, STATE_DOC, STATE_NAMES, STATE_UNITS, Vehicle, VehicleParameters
from .slave_support import SampledControllerSlave, parameter_vars, real


class QAUVBaseline(SampledControllerSlave):
    """Line-of-sight guidance with PID on heading, surge, depth and roll, sampled once per step."""

    description = "Baseline controller for the QAUV: look-ahead line-of-sight guidance with PID loops"
    author = "qauv-fmi contributors"
    license = "MIT"
    VARIABLES = (
        tuple(real(n, "input", u, f"measured {d} (plant output {n})") for n, u, d in zip(STATE_NAMES, STATE_UNITS, STATE_DOC))
        + tuple(real(n, "output", u, d) for n, u, d in BASELINE_OUTPUTS)
        + parameter_vars(BaselineGains(), BASELINE_GAIN_DOC)
        + parameter_vars(ReferenceParameters(), REFERENCE_PARAMETER_DOC)
        + parameter_vars(VehicleParameters(), PARAMETER_DOC)
    )

    def start(self) -> None:
        values = self.parameters()
        self.tracker = BaselineTracker(
            BaselineGains(**{n: values[n] for n in BASELINE_GAIN_DOC}),
            Vehicle(VehicleParameters(**{n: float(values[n]) for n in PARAMETER_NAMES})),
            ReferenceParameters(**{n: values[n] for n in REFERENCE_PARAMETER_DOC}))
