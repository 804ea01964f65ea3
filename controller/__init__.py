"""The hand-position DSC trajectory-tracking controller (docs/model.md §5).

`gains` (validated parameters), `references` (desired trajectories), `law`
(the control law as pure functions), `tracker` (the discrete-time controller
with its states). Standard library only: the controller FMU carries it.
"""
from .gains import ControllerGains
from .references import ReferenceParameters
from .tracker import OUTPUT_NAMES, Sample, Tracker

__all__ = ["ControllerGains", "ReferenceParameters", "OUTPUT_NAMES", "Sample", "Tracker"]
