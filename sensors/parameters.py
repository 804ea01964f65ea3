"""Parameters of the QAUV's sensor suite: noise, biases, sample periods, latency and dropouts (docs/sensing.md).

Defaults are datasheet classes of a small-vehicle suite (docs/sensing.md §1): a MEMS IMU/AHRS,
a 600-kHz DVL, a 30-bar pressure sensor and a compact USBL. Units SI: m, s, rad; a noise
density is per square root of Hz, a bias random walk per square root of s. Standard library only.
"""
import math
from dataclasses import dataclass, fields

from ..plant.parameters import require


@dataclass(frozen=True)
class SensorParameters:
    """The sensor suite. A period of 0 for the IMU: one sample every communication step."""

    imu_period: float = 0.0  # s; 0: every communication step
    gyro_noise_density: float = 1.2e-4  # rad/s/sqrt(Hz), 0.007 deg/s/sqrt(Hz)
    gyro_bias_walk: float = 2.0e-5  # rad/s/sqrt(s)
    gyro_bias_tau: float = 0.0  # s; 0: a random walk, else a Gauss-Markov bias of this correlation time
    gyro_bias_init_std: float = 1.0e-3  # rad/s, turn-on bias
    accel_noise_density: float = 1.2e-3  # m/s^2/sqrt(Hz), 120 micro-g/sqrt(Hz)
    accel_bias_walk: float = 1.0e-4  # m/s^2/sqrt(s)
    accel_bias_tau: float = 0.0  # s; as gyro_bias_tau
    accel_bias_init_std: float = 3.0e-4  # m/s^2, turn-on bias (0.03 mg)
    gravity: float = 9.81  # m/s^2
    ahrs_period: float = 0.02  # s
    ahrs_roll_pitch_std: float = 3.5e-3  # rad, 0.2 deg
    ahrs_heading_std: float = 3.5e-3  # rad, white part, 0.2 deg
    ahrs_heading_bias_std: float = 0.014  # rad, slow (magnetic) heading error, 0.8 deg
    ahrs_heading_bias_tau: float = 100.0  # s
    dvl_period: float = 0.1  # s
    dvl_std_factor: float = 0.01  # per component, times the speed
    dvl_std_floor: float = 1.0e-3  # m/s
    dvl_altitude_min: float = 0.5  # m above the seabed
    dvl_altitude_max: float = 80.0  # m
    dvl_dropout: float = 0.02  # probability that a sample has no bottom lock
    seabed_depth: float = 70.0  # m below the surface (z = 0)
    depth_period: float = 0.1  # s, 10 Hz
    depth_std: float = 3.0e-3  # m
    depth_resolution: float = 2.0e-3  # m, quantisation step (0: none)
    usbl_period: float = 1.0  # s
    usbl_std_floor: float = 0.05  # m, per axis
    usbl_std_factor: float = 0.01  # per axis, times the slant range
    usbl_latency: float = 0.5  # s: a fix describes the position this long before it arrives
    usbl_dropout: float = 0.05  # probability that a fix is lost
    transceiver_x: float = 0.0  # m, north
    transceiver_y: float = 0.0  # m, east
    transceiver_z: float = 0.0  # m, down

    def validate(self, step: float | None = None) -> "SensorParameters":
        """Raise ParameterError (a ValueError) naming the first parameter the sensors cannot use; return self.

        step: the communication step (s), when known: every sample period must be a multiple of it.
        """
        for f in fields(self):
            value = getattr(self, f.name)
            require(math.isfinite(value), f.name, value, "a finite number")
            if f.name.endswith(("_period", "_std", "_density", "_walk", "_tau", "_factor", "_floor", "_latency",
                                "_resolution")):
                require(value >= 0, f.name, value, ">= 0")
        for name in ("dvl_dropout", "usbl_dropout"):
            value = getattr(self, name)
            require(0 <= value <= 1, name, value, "a probability in [0, 1]")
        for name in ("ahrs_period", "dvl_period", "depth_period", "usbl_period"):
            require(getattr(self, name) > 0, name, getattr(self, name), "a sample period > 0 s")
        require(self.ahrs_heading_bias_std == 0 or self.ahrs_heading_bias_tau > 0, "ahrs_heading_bias_tau",
                self.ahrs_heading_bias_tau, "> 0 s when ahrs_heading_bias_std > 0")
        require(self.dvl_altitude_max >= self.dvl_altitude_min, "dvl_altitude_max", self.dvl_altitude_max,
                f">= dvl_altitude_min = {self.dvl_altitude_min!r} m")
        require(self.gravity > 0, "gravity", self.gravity, "> 0 m/s^2")
        if step is not None:
            require(math.isfinite(step) and step > 0, "communication_step", step, "a step > 0 s")
            for name in PERIOD_NAMES:
                period = getattr(self, name)
                if period:
                    require(is_multiple(period, step), name, period,
                            f"a multiple of the communication step {step!r} s")
        return self


def is_multiple(period: float, step: float) -> bool:
    """Whether `period` is a whole number >= 1 of `step` (to 1e-9 relative), both in s."""
    n = period / step
    return round(n) >= 1 and abs(n - round(n)) <= 1e-9 * n


SENSOR_PARAMETER_NAMES = tuple(f.name for f in fields(SensorParameters))
#: The sample periods, each a multiple of the communication step.
PERIOD_NAMES = ("imu_period", "ahrs_period", "dvl_period", "depth_period", "usbl_period")
#: Units; a density or a random walk has half-integer exponents, which FMI units cannot state: its unit is in
#: its description.
_UNITS = {"_period": "s", "_tau": "s", "_latency": "s", "gyro_noise_density": "",
          "gyro_bias_walk": "", "gyro_bias_init_std": "rad/s", "accel_noise_density": "",
          "accel_bias_walk": "", "accel_bias_init_std": "m/s2", "gravity": "m/s2",
          "ahrs_roll_pitch_std": "rad", "ahrs_heading_std": "rad", "ahrs_heading_bias_std": "rad",
          "dvl_std_factor": "", "dvl_std_floor": "m/s", "dvl_dropout": "", "usbl_dropout": "", "usbl_std_factor": ""}
#: {name: (unit, description)} of every SensorParameters field, for interfaces and docs.
SENSOR_PARAMETER_DOC = {
    "imu_period": "IMU sample period (0: every communication step)",
    "gyro_noise_density": "gyro white-noise density in rad/s/sqrt(Hz)",
    "gyro_bias_walk": "gyro bias random-walk density in rad/s/sqrt(s)",
    "gyro_bias_tau": "gyro bias correlation time (0: random walk)",
    "gyro_bias_init_std": "standard deviation of the gyro turn-on bias",
    "accel_noise_density": "accelerometer white-noise density in m/s2/sqrt(Hz)",
    "accel_bias_walk": "accelerometer bias random-walk density in m/s2/sqrt(s)",
    "accel_bias_tau": "accelerometer bias correlation time (0: random walk)",
    "accel_bias_init_std": "standard deviation of the accelerometer turn-on bias",
    "gravity": "gravitational acceleration in the specific force",
    "ahrs_period": "AHRS sample period",
    "ahrs_roll_pitch_std": "AHRS roll and pitch white noise",
    "ahrs_heading_std": "AHRS heading white noise",
    "ahrs_heading_bias_std": "stationary standard deviation of the slow AHRS heading error",
    "ahrs_heading_bias_tau": "correlation time of the slow AHRS heading error",
    "dvl_period": "DVL sample period",
    "dvl_std_factor": "DVL noise per component, proportional part (times the speed)",
    "dvl_std_floor": "DVL noise per component, constant part",
    "dvl_altitude_min": "lowest altitude of DVL bottom lock",
    "dvl_altitude_max": "highest altitude of DVL bottom lock",
    "dvl_dropout": "probability that a DVL sample has no bottom lock",
    "seabed_depth": "depth of the (flat) seabed",
    "depth_period": "depth sensor sample period",
    "depth_std": "depth sensor white noise",
    "depth_resolution": "depth quantisation step (0: none)",
    "usbl_period": "acoustic fix (USBL) ping period",
    "usbl_std_floor": "acoustic fix noise per axis, constant part",
    "usbl_std_factor": "acoustic fix noise per axis, proportional part (times the slant range)",
    "usbl_latency": "age of an acoustic fix when it arrives",
    "usbl_dropout": "probability that an acoustic fix is lost",
    "transceiver_x": "north position of the acoustic transceiver",
    "transceiver_y": "east position of the acoustic transceiver",
    "transceiver_z": "depth of the acoustic transceiver",
}
SENSOR_PARAMETER_DOC = {
    name: (next((u for k, u in _UNITS.items() if name == k or (k.startswith("_") and name.endswith(k))), "m"), text)
    for name, text in SENSOR_PARAMETER_DOC.items()}
