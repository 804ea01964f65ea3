"""The options of `qauv run --animate`: their defaults and their check, without numpy, so that `qauv run --help`
and the command line's parsing load none of the animation (qauv.studies.figures.animation)."""
import math

from qauv.errors import ConfigurationError

#: Simulated seconds per second of film, and frames per second, by default (docs/ros2.md#the-animation).
SPEED = 20.0
FPS = 10.0


def check_rate(value: float, option: str) -> float:
    """`value` when it is a finite number > 0; ConfigurationError naming `option` otherwise."""
    if not (math.isfinite(value) and value > 0):
        raise ConfigurationError(f"{option} {value!r}: expected a finite number > 0")
    return value
