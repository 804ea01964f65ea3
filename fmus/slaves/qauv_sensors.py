"""QAUVSensors: the QAUV's sensor suite as an FMI 2.0 co-simulation slave.

Inputs: the plant's 12 true states under their names. Outputs: the held measurements of
`sensors.MEASUREMENTS` and the Boolean flags of `sensors.FLAGS` (*_new on the step a sample
arrives, *_valid while the held sample is a measurement). Parameters: those of
`sensors.SensorParameters`, the seed and the communication step, against which the sample
periods are checked at exitInitializationMode. doStep(t, h) samples at t + h from the inputs
then present (the plant's state at t + h when the plant steps first). Standard library only.
"""
from __future__ import annotations

from ...plant import STATE_DOC, STATE_NAMES, STATE_UNITS
from ...sensors import (
    FLAG_NAMES,
    FLAGS,
    MEASUREMENTS,
    SENSOR_PARAMETER_DOC,
    SENSOR_PARAMETER_NAMES,
    SensorParameters,
    SensorSuite,
)
from .compiled import c_entry
from .slave_support import QAUVSlave, Var, parameter_vars, real

TYPE_CHECKING = False  # typing.TYPE_CHECKING without importing typing; pyright and ruff take it as True
if TYPE_CHECKING:
    from collections.abc import Iterable, Sequence
    from typing import Any

_DEFAULTS = SensorParameters()


class QAUVSensors(QAUVSlave):
    """IMU, AHRS, DVL, depth and acoustic fix, each sampled at its own period and held."""

    description = "Sensor suite of the QAUV: IMU, AHRS, DVL, depth and a delayed acoustic position fix"
    author = "qauv-fmi contributors"
    license = "MIT"
    VARIABLES = (
        tuple(real(n, "input", u, f"true {d} (plant output {n})") for n, u, d in zip(STATE_NAMES, STATE_UNITS, STATE_DOC))
        + tuple(real(n, "output", u, d) for n, u, d in MEASUREMENTS)
        + tuple(Var(n, bool, "output", "", d, False) for n, d in FLAGS)
        + parameter_vars(_DEFAULTS, SENSOR_PARAMETER_DOC)
        + (Var("seed", int, "parameter", "", "seed of the random generators: the same seed, the same noise", 0),
           real("communication_step", "parameter", "s", "the communication step the FMU is stepped with; every "
                "sample period must be a multiple of it", 0.01))
    )

    _start_time = 0.0

    def setup_experiment(self, start_time: float, stop_time: float | None, tolerance: float | None) -> None:
        self._start_time = start_time

    def output_values(self) -> Sequence[float]:
        if self.started:
            return self.suite.outputs()[0]
        return (0.0,) * len(MEASUREMENTS)

    def start(self) -> None:
        values = self.parameters()
        params = SensorParameters(**{n: float(values[n]) for n in SENSOR_PARAMETER_NAMES})
        self.suite = SensorSuite(params, int(values["seed"]), float(values["communication_step"]), self._start_time)
        self._flags = self.integer_block(FLAG_NAMES)

    def initialize(self) -> None:
        self._publish_flags(self.suite.sample(self._start_time, self.inputs(self._start_time)[0])[1])

    def step_entry(self) -> tuple[object, object] | None:
        return c_entry(self.suite, "write_step")  # step's work on the binding's slots

    def step(self, t: float, h: float, state: tuple[float, ...]) -> Sequence[float]:
        self.suite.check_step(h)
        measurements, flags = self.suite.sample(t + h, state)
        self._publish_flags(flags)
        return measurements

    def _publish_flags(self, flags: Iterable[bool]) -> None:
        self._flags.write(flags)

    def snapshot(self) -> dict[str, Any]:
        return self.suite.snapshot()

    def restore(self, snapshot: dict[str, Any]) -> None:
        self.suite.restore(snapshot)
        self._publish_flags(self.suite.outputs()[1])
