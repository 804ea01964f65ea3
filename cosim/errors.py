"""The co-simulation's errors, defined once in `qauv.errors` (this import path is kept for the engine)."""
from qauv.errors import ConfigurationError, SimulationError

__all__ = ["ConfigurationError", "SimulationError"]
