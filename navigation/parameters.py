"""Parameters of the QAUV's navigation filter: the sensor models it assumes, its gates and its prior.

Defaults match the sensor suite's (sensors.SensorParameters, docs/sensing.md); the DVL's and the
acoustic fix's standard deviations come with each sample. Units SI: m, s, rad. Standard library only.
"""
import math
from dataclasses import dataclass, fields

from ..plant.parameters import require


@dataclass(frozen=True)
class NavigationParameters:
    """What the filter assumes of the sensors and the vehicle, and how it starts."""

    gyro_noise_density: float = 1.2e-4  # rad/s/sqrt(Hz)
    gyro_bias_walk: float = 2.0e-5  # rad/s/sqrt(s)
    gyro_bias_init_std: float = 1.0e-3  # rad/s
    accel_noise_density: float = 1.2e-3  # m/s^2/sqrt(Hz)
    accel_bias_walk: float = 1.0e-4  # m/s^2/sqrt(s)
    accel_bias_init_std: float = 3.0e-4  # m/s^2
    gravity: float = 9.81  # m/s^2
    ahrs_roll_pitch_std: float = 3.5e-3  # rad
    ahrs_heading_std: float = 3.5e-3  # rad, white part
    ahrs_heading_bias_std: float = 0.014  # rad, slow heading error
    ahrs_heading_bias_tau: float = 100.0  # s
    depth_std: float = 3.0e-3  # m
    depth_resolution: float = 2.0e-3  # m
    velocity_error_time: float = 1.0  # s, correlation time of the velocity error that the position integrates
    attitude_error_time: float = 30.0  # s, the same of the attitude errors turning the velocity
    velocity_init_std: float = 1.0  # m/s, before the first DVL sample
    position_init_x: float = 0.0  # m, prior position (e.g. a surface GPS fix)
    position_init_y: float = 0.0  # m
    position_init_z: float = 0.0  # m
    position_init_std: float = 1000.0  # m, per axis: large, the first fixes set the position
    gate_1: float = 10.83  # chi-square gate of a scalar NIS (99.9 %)
    gate_3: float = 16.27  # chi-square gate of a 3-vector NIS (99.9 %)
    history: float = 5.0  # s, oldest acoustic fix the delayed update can take
    fix_reset_after: float = 5.0  # acoustic fixes refused in a row after which the next refused is the new position

    def validate(self) -> "NavigationParameters":
        """Raise ParameterError (a ValueError) naming the first parameter the filter cannot use; return self."""
        for f in fields(self):
            value = getattr(self, f.name)
            require(math.isfinite(value), f.name, value, "a finite number")
            if not f.name.startswith("position_init_") or f.name == "position_init_std":
                positive = f.name.endswith(("_tau", "_time", "init_std", "gate_1", "gate_3", "history", "gravity"))
                require(value > 0 if positive else value >= 0, f.name, value, "> 0" if positive else ">= 0")
        return self


NAVIGATION_PARAMETER_NAMES = tuple(f.name for f in fields(NavigationParameters))
_DOC = {
    "gyro_noise_density": ("", "assumed gyro white-noise density in rad/s/sqrt(Hz)"),
    "gyro_bias_walk": ("", "assumed gyro bias random-walk density in rad/s/sqrt(s)"),
    "gyro_bias_init_std": ("rad/s", "prior standard deviation of the gyro biases"),
    "accel_noise_density": ("", "assumed accelerometer white-noise density in m/s2/sqrt(Hz)"),
    "accel_bias_walk": ("", "assumed accelerometer bias random-walk density in m/s2/sqrt(s)"),
    "accel_bias_init_std": ("m/s2", "prior standard deviation of the accelerometer biases"),
    "gravity": ("m/s2", "gravitational acceleration"),
    "ahrs_roll_pitch_std": ("rad", "assumed AHRS roll and pitch white noise"),
    "ahrs_heading_std": ("rad", "assumed AHRS heading white noise"),
    "ahrs_heading_bias_std": ("rad", "assumed standard deviation of the slow AHRS heading error"),
    "ahrs_heading_bias_tau": ("s", "assumed correlation time of the slow AHRS heading error"),
    "depth_std": ("m", "assumed depth sensor white noise"),
    "depth_resolution": ("m", "depth quantisation step (its variance step^2/12 is added)"),
    "velocity_error_time": ("s", "correlation time of the velocity error integrated into the position"),
    "attitude_error_time": ("s", "correlation time of the attitude errors turning the velocity integrated into "
                            "the position"),
    "velocity_init_std": ("m/s", "prior standard deviation of the velocity before the first DVL sample"),
    "position_init_x": ("m", "prior north position"),
    "position_init_y": ("m", "prior east position"),
    "position_init_z": ("m", "prior depth"),
    "position_init_std": ("m", "prior standard deviation of the position per axis"),
    "gate_1": ("", "chi-square gate of the NIS of a scalar measurement (depth, AHRS angle)"),
    "gate_3": ("", "chi-square gate of the NIS of a 3-vector measurement (DVL, acoustic fix)"),
    "history": ("s", "oldest acoustic fix (age) the delayed update takes"),
    "fix_reset_after": ("", "acoustic fixes refused by the gate in a row after which the next one refused is taken "
                            "as the position (a lock-out: the estimate, not the fixes, is wrong); 0: never"),
}
#: {name: (unit, description)} of every NavigationParameters field.
NAVIGATION_PARAMETER_DOC = {name: _DOC[name] for name in NAVIGATION_PARAMETER_NAMES}
