"""QAUVNavigation: the QAUV's navigation filter as an FMI 2.0 co-simulation slave.

Inputs: the QAUVSensors outputs under their names (measurements and the Boolean *_new/*_valid
flags). Outputs: the 12 estimated states under the plant's names (the controller's inputs by
name), the standard deviation of each, the 3x3 position covariance, the heading variance, each
sensor's last NIS and how many measurements each chi-square gate refused, and the estimated biases.
Parameters: those of `navigation.NavigationParameters`. The filter initialises itself at
exitInitializationMode from the samples then present (before that its estimate is the prior
position, everything else 0); doStep(t, h) takes the samples at t + h.
Standard library only (docs/navigation.md).
"""
from __future__ import annotations

from ...navigation import (
    FLAG_INPUTS,
    MEASUREMENT_INPUTS,
    NAVIGATION_PARAMETER_DOC,
    NAVIGATION_PARAMETER_NAMES,
    SENSORS,
    NavigationFilter,
    NavigationParameters,
)
from ...plant import STATE_DOC, STATE_NAMES, STATE_UNITS
from .compiled import c_entry
from .slave_support import QAUVSlave, Var, parameter_vars, real

TYPE_CHECKING = False  # typing.TYPE_CHECKING without importing typing; pyright and ruff take it as True
if TYPE_CHECKING:
    from collections.abc import Sequence
    from typing import Any

_DEFAULTS = NavigationParameters()
#: The Integer outputs of the gates' refusals, one per sensor of SENSORS.
REJECTED_OUTPUTS = tuple(f"rejected_{s}" for s in SENSORS)
#: The Integer outputs in declaration order: the gates' refusals, then the position resets.
COUNT_OUTPUTS = (*REJECTED_OUTPUTS, "position_resets")
COVARIANCE = ("P_xx", "P_xy", "P_xz", "P_yy", "P_yz", "P_zz")
BIASES = (("gyro_bias_p_est", "rad/s"), ("gyro_bias_q_est", "rad/s"), ("gyro_bias_r_est", "rad/s"),
          ("accel_bias_x_est", "m/s2"), ("accel_bias_y_est", "m/s2"), ("accel_bias_z_est", "m/s2"))


class QAUVNavigation(QAUVSlave):
    """The cascade of Kalman filters of `navigation.NavigationFilter`, stepped once per communication step."""

    description = "Navigation filter of the QAUV: attitude, velocity and position Kalman filters with a delayed acoustic fix update"
    author = "qauv-fmi contributors"
    license = "MIT"
    VARIABLES = (
        tuple(real(n, "input", u, f"sensor output {n}") for n, u in MEASUREMENT_INPUTS)
        + tuple(Var(n, bool, "input", "", f"sensor flag {n}", False) for n in FLAG_INPUTS)
        + tuple(real(n, "output", u, f"estimated {d}") for n, u, d in zip(STATE_NAMES, STATE_UNITS, STATE_DOC))
        + tuple(real(f"std_{n}", "output", u, f"standard deviation of the estimated {d}")
                for n, u, d in zip(STATE_NAMES, STATE_UNITS, STATE_DOC))
        + tuple(real(n, "output", "m2", f"position covariance {n[2:]} (NED)") for n in COVARIANCE)
        + (real("var_psi", "output", "rad2", "variance of the estimated heading"),)
        + tuple(real(f"nis_{s}", "output", "", f"normalised innovation squared of the last {s} measurement")
                for s in SENSORS)
        + tuple(real(n, "output", u, f"estimated {n[:-4].replace('_', ' ')}") for n, u in BIASES)
        + tuple(Var(name, int, "output", "", f"{s} measurements refused by the chi-square gate", 0)
                for name, s in zip(REJECTED_OUTPUTS, SENSORS))
        + (Var("position_resets", int, "output", "", "acoustic fixes taken as the position after a lock-out "
               "(fix_reset_after refused in a row)", 0),)
        + parameter_vars(_DEFAULTS, NAVIGATION_PARAMETER_DOC)
    )
    _N = len(STATE_NAMES) * 2 + len(COVARIANCE) + 1 + len(SENSORS) + len(BIASES)
    _start_time = 0.0

    def setup_experiment(self, start_time: float, stop_time: float | None, tolerance: float | None) -> None:
        self._start_time = start_time

    def output_values(self) -> Sequence[float]:
        if not self.started or not self.filter.started:  # before initialization: the prior position, zeros else
            values = self.parameters()
            prior = [float(values[f"position_init_{axis}"]) for axis in "xyz"]
            return (*prior, *(0.0,) * (self._N - 3))
        return self.filter.outputs()

    def start(self) -> None:
        values = self.parameters()
        self.filter = NavigationFilter(NavigationParameters(**{n: float(values[n]) for n in NAVIGATION_PARAMETER_NAMES}))
        self._flags, self._counts = self.integer_block(FLAG_INPUTS), self.integer_block(COUNT_OUTPUTS)

    def initialize(self) -> None:
        self._take(self._start_time, self.inputs(self._start_time)[0])

    def step_entry(self) -> tuple[object, object] | None:
        return c_entry(self.filter, "write_step")  # step's work on the binding's slots

    def step(self, t: float, h: float, measurements: tuple[float, ...]) -> Sequence[float]:
        self._take(t + h, measurements, h)
        return self.filter.outputs()

    def _take(self, t: float, measurements: tuple[float, ...], dt: float | None = None) -> None:
        self.filter.step_slots(t, measurements, self._flags.read(), dt)
        self._publish_counts()

    def _publish_counts(self) -> None:
        self._counts.write(self.filter.counts())

    def snapshot(self) -> dict[str, Any]:
        return self.filter.snapshot()

    def restore(self, snapshot: dict[str, Any]) -> None:
        self.filter.restore(snapshot)
        self._publish_counts()
