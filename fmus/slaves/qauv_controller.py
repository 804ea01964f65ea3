"""QAUVController: the hand-position DSC tracking law with anti-windup as an FMI 2.0 co-simulation slave.

Inputs: the plant's 12 outputs under their names, and the external reference
x_d .. z_d_dot. Outputs: the thrust commands F1..F4 (the plant's inputs by
name) and the diagnostics of `controller.tracker.OUTPUTS`. Parameters: the
gains and switches of `controller.gains`, the reference of
`controller.references`, and the vehicle parameters under the plant's names.

Discretisation (see `controller.tracker`): at exitInitializationMode the
outputs are computed from the inputs then present; doStep(t, h) computes
F_c(t) from the inputs at t, outputs it for [t, t + h], and advances the
internal states to t + h. Standard library only.
"""
from __future__ import annotations

from dataclasses import fields

from ...controller import ControllerGains, ReferenceParameters, Tracker
from ...controller.gains import GAIN_DOC
from ...controller.references import REFERENCE_PARAMETER_DOC
from ...controller.tracker import OUTPUTS
from ...plant import PARAMETER_DOC, PARAMETER_NAMES, STATE_DOC, STATE_NAMES, STATE_UNITS, Vehicle, VehicleParameters
from .compiled import c_entry
from .slave_support import SampledControllerSlave, parameter_vars, real

_REFERENCE_INPUTS = (("x_d", "m", "north"), ("y_d", "m", "east"), ("z_d", "m", "depth"),
                     ("x_d_dot", "m/s", "north velocity"), ("y_d_dot", "m/s", "east velocity"),
                     ("z_d_dot", "m/s", "depth rate"))


class QAUVController(SampledControllerSlave):
    """The trajectory-tracking controller of Cheng et al. (JMSE 2025), sampled once per step."""

    description = "Hand-position DSC trajectory-tracking controller with anti-windup for the QAUV (Cheng et al., JMSE 2025)"
    author = "qauv-fmi contributors"
    license = "MIT"
    VARIABLES = (
        tuple(real(n, "input", u, f"measured {d} (plant output {n})") for n, u, d in zip(STATE_NAMES, STATE_UNITS, STATE_DOC))
        + tuple(real(n, "input", u, f"external reference {d} (used when reference = 4)") for n, u, d in _REFERENCE_INPUTS)
        + tuple(real(n, "output", u, d) for n, u, d in OUTPUTS)
        + parameter_vars(ControllerGains(), GAIN_DOC)
        + parameter_vars(ReferenceParameters(), REFERENCE_PARAMETER_DOC)
        + parameter_vars(VehicleParameters(), PARAMETER_DOC)
    )
    INPUT_GROUPS = (len(STATE_NAMES), len(_REFERENCE_INPUTS))  # the plant's 12 outputs, the external reference

    def start(self) -> None:
        values = self.parameters()
        self.tracker = Tracker(
            ControllerGains(**{f.name: values[f.name] for f in fields(ControllerGains)}),
            Vehicle(VehicleParameters(**{n: float(values[n]) for n in PARAMETER_NAMES})),
            ReferenceParameters(**{f.name: values[f.name] for f in fields(ReferenceParameters)}))

    def step_entry(self) -> tuple[object, object] | None:
        return c_entry(self.tracker, "write_step")  # step's work on the binding's Real slots
