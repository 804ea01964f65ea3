"""Parameters of the ocean current: mean, spread, correlation time and limits of speed and direction.

Speeds in m/s, angles in rad, times in s. Standard library only.
"""
import math
from dataclasses import dataclass, fields

from ..plant.parameters import require


@dataclass(frozen=True)
class CurrentParameters:
    """Gauss-Markov speed V_c and direction beta_c, constant angle alpha_c below the horizontal.

    A standard deviation of 0 makes that quantity constant at its mean.
    """

    V_c_mean: float = 0.0  # m/s
    V_c_std: float = 0.0  # m/s, stationary standard deviation
    V_c_tau: float = 100.0  # s, correlation time
    V_c_min: float = 0.0  # m/s
    V_c_max: float = 2.0  # m/s
    beta_c_mean: float = 0.0  # rad, the direction the water flows toward, from north, clockwise
    beta_c_std: float = 0.0  # rad
    beta_c_tau: float = 100.0  # s
    alpha_c: float = 0.0  # rad, below the horizontal

    def validate(self) -> "CurrentParameters":
        """Raise ParameterError (a ValueError) naming the first parameter the model cannot use; return self."""
        for f in fields(self):
            value = getattr(self, f.name)
            require(math.isfinite(value), f.name, value, "a finite number")
        require(self.V_c_min >= 0, "V_c_min", self.V_c_min, "V_c_min >= 0 m/s (a speed)")
        require(self.V_c_max >= self.V_c_min, "V_c_max", self.V_c_max, f">= V_c_min = {self.V_c_min!r} m/s")
        require(self.V_c_min <= self.V_c_mean <= self.V_c_max, "V_c_mean", self.V_c_mean,
                f"within [V_c_min, V_c_max] = [{self.V_c_min!r}, {self.V_c_max!r}] m/s")
        for quantity, unit in (("V_c", "m/s"), ("beta_c", "rad")):
            std, tau = getattr(self, f"{quantity}_std"), getattr(self, f"{quantity}_tau")
            require(std >= 0, f"{quantity}_std", std, f">= 0 {unit} (a standard deviation)")
            require(std == 0 or tau > 0, f"{quantity}_tau", tau,
                    f"a correlation time > 0 s when {quantity}_std = {std!r} {unit} > 0")
        return self


CURRENT_PARAMETER_NAMES = tuple(f.name for f in fields(CurrentParameters))
#: {name: (unit, description)} of every CurrentParameters field, for interfaces and docs.
CURRENT_PARAMETER_DOC = {
    "V_c_mean": ("m/s", "mean current speed; the speed at the start"),
    "V_c_std": ("m/s", "stationary standard deviation of the speed (0: constant)"),
    "V_c_tau": ("s", "correlation time of the speed (> 0 when V_c_std > 0)"),
    "V_c_min": ("m/s", "lower limit of the speed (>= 0)"),
    "V_c_max": ("m/s", "upper limit of the speed (>= V_c_min)"),
    "beta_c_mean": ("rad", "mean direction the water flows toward, from north, clockwise; the direction at the start"),
    "beta_c_std": ("rad", "stationary standard deviation of the direction (0: constant)"),
    "beta_c_tau": ("s", "correlation time of the direction (> 0 when beta_c_std > 0)"),
    "alpha_c": ("rad", "angle of the current below the horizontal (constant)"),
}
