"""Named sensor suites: the default suite and the suites with one sensor degraded (docs/sensing.md §4).

Each is a set of SensorParameters fields that differ from the defaults. The navigation filter is
not told of a degradation: it keeps its default assumptions (except what a sample states itself,
the DVL's and the acoustic fix's standard deviations). Standard library only.
"""
from .parameters import SensorParameters

_D = SensorParameters()
#: {name: {SensorParameters field: value}}.
SUITES = {
    "default": {},
    "no-fixes": {"usbl_dropout": 1.0},  # no acoustic fix ever arrives: dead reckoning on DVL and IMU
    "dvl-dropout": {"dvl_dropout": 0.3},
    "gyro-bias": {"gyro_bias_walk": 10 * _D.gyro_bias_walk, "gyro_bias_init_std": 10 * _D.gyro_bias_init_std},
    "fix-latency": {"usbl_latency": 2.0},
    "dvl-noise": {"dvl_std_factor": 5 * _D.dvl_std_factor, "dvl_std_floor": 5 * _D.dvl_std_floor},
}


def named_suite(name: str) -> SensorParameters:
    """The SensorParameters of suite `name`; ValueError naming the suites when there is none of that name."""
    if name not in SUITES:
        raise ValueError(f"sensing suite {name!r}: expected one of {', '.join(SUITES)}")
    return SensorParameters(**{**{k: getattr(_D, k) for k in _D.__dataclass_fields__}, **SUITES[name]})
