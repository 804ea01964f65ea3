"""The QAUV's navigation filter: the sensors' samples fused into the 12 states the controller takes.

Standard library only: the QAUVNavigation FMU carries this package (docs/navigation.md).
"""
from .filter import FLAG_INPUTS, MEASUREMENT_INPUTS, SENSORS, STATES, NavigationFilter
from .parameters import NAVIGATION_PARAMETER_DOC, NAVIGATION_PARAMETER_NAMES, NavigationParameters

__all__ = ["FLAG_INPUTS", "MEASUREMENT_INPUTS",
           "SENSORS", "STATES", "NavigationFilter", "NAVIGATION_PARAMETER_DOC", "NAVIGATION_PARAMETER_NAMES",
           "NavigationParameters"]
