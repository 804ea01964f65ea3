"""The QAUV's sensors: IMU, AHRS, DVL, depth and a delayed acoustic position fix, sampled from its true state.

Standard library only: the QAUVSensors FMU carries this package (docs/sensing.md).
"""
from ..plant.kinematics import wrap
from .parameters import PERIOD_NAMES, SENSOR_PARAMETER_DOC, SENSOR_PARAMETER_NAMES, SensorParameters
from .suite import FLAG_NAMES, FLAGS, MEASUREMENT_NAMES, MEASUREMENTS, SensorSuite, dvl_std, usbl_std
from .suites import SUITES, named_suite

__all__ = ["PERIOD_NAMES", "SENSOR_PARAMETER_DOC", "SENSOR_PARAMETER_NAMES", "SensorParameters", "FLAG_NAMES",
           "FLAGS", "MEASUREMENT_NAMES", "MEASUREMENTS", "SensorSuite", "dvl_std", "usbl_std", "wrap", "SUITES",
           "named_suite"]
