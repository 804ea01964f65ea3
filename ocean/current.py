"""The current as two first-order Gauss-Markov (Ornstein-Uhlenbeck) processes, sampled exactly.

x_{k+1} = mu + e^(-h/T) (x_k - mu) + s sqrt(1 - e^(-2h/T)) eps_k, eps_k ~ N(0, 1), x_0 = mu: the
stationary mean mu, standard deviation s and autocorrelation e^(-tau/T) do not depend on the step
h (docs/model.md §9). The standard normal draws are random.gauss's, compiled (`normals`: its values and
the generator's state, bit for bit); the sensors draw theirs here too. Standard library only.
"""
from __future__ import annotations

import math
import random
from typing import TYPE_CHECKING

from .parameters import CurrentParameters

if TYPE_CHECKING:
    from typing import Any

#: 2 pi, as random.gauss has it.
TWO_PI = 2.0 * math.pi


def normal(g: random.Random) -> float:
    """A standard normal draw of g: random.gauss(0, 1)'s value and g's state after it."""
    return normals(g, 1)[0]


def normals(g: random.Random, n: int) -> list[float]:
    """n standard normal draws of g, those of n calls of random.gauss(0, 1), g left as they leave it (Box-Muller
    on two uniforms, the pair's second draw kept in g.gauss_next for the next draw), with g.gauss_next read and
    written once and no random.gauss Python frame in the compiled build."""
    draws, uniform = [], g.random
    held = g.gauss_next  # pyright: ignore[reportAttributeAccessIssue] (random.Random's, in getstate(); no stub)
    while len(draws) < n:
        if held is not None:
            draws.append(held)
            held = None
        else:
            x2pi = uniform() * TWO_PI
            g2rad = math.sqrt(-2.0 * math.log(1.0 - uniform()))
            draws.append(math.cos(x2pi) * g2rad)
            held = math.sin(x2pi) * g2rad
    g.gauss_next = held  # pyright: ignore[reportAttributeAccessIssue]
    return draws


def gauss_markov_step(x: float, mean: float, std: float, tau: float, h: float, eps: float) -> float:
    """One exact step of a first-order Gauss-Markov process.

    Parameters
    ----------
    x : float
        The value now.
    mean, std : float
        Mean and stationary standard deviation (std >= 0; 0: the process is its mean).
    tau : float
        Correlation time in s (> 0 when std > 0).
    h : float
        Step in s.
    eps : float
        A standard normal draw.

    Returns
    -------
    float
        The value h seconds later.
    """
    if std == 0:
        return mean
    decay = math.exp(-h / tau)
    return mean + decay * (x - mean) + std * math.sqrt(1.0 - decay * decay) * eps


def current_velocity(speed: float, direction: float, alpha: float) -> tuple[float, ...]:
    """The water's NED velocity for a speed, direction and dip.

    Parameters
    ----------
    speed : float
        V_c in m/s.
    direction : float
        beta_c in rad: the direction the water flows toward, from north, clockwise.
    alpha : float
        alpha_c in rad below the horizontal.

    Returns
    -------
    tuple of float
        (north, east, down) in m/s.
    """
    horizontal = speed * math.cos(alpha)
    return horizontal * math.cos(direction), horizontal * math.sin(direction), speed * math.sin(alpha)


class GaussMarkovCurrent:
    """Speed and direction of the current, advanced step by step with one random generator.

    Each step draws two standard normal numbers, for the speed then the direction,
    whatever the standard deviations: the same seed gives the same draws.
    The speed is clipped to [V_c_min, V_c_max] after each step (a saturated process).
    """

    def __init__(self, params: CurrentParameters | None = None, seed: int = 0) -> None:
        self.params = (params or CurrentParameters()).validate()
        self.random = random.Random(seed)
        self.speed, self.direction = self.params.V_c_mean, self.params.beta_c_mean

    @property
    def velocity(self) -> tuple[float, ...]:
        """(north, east, down) in m/s."""
        return current_velocity(self.speed, self.direction, self.params.alpha_c)

    def advance(self, h: float) -> None:
        """Move speed and direction on by h > 0 seconds (two draws), the speed clipped to its limits."""
        p, eps = self.params, normals(self.random, 2)
        speed = gauss_markov_step(self.speed, p.V_c_mean, p.V_c_std, p.V_c_tau, h, eps[0])
        self.direction = gauss_markov_step(self.direction, p.beta_c_mean, p.beta_c_std, p.beta_c_tau, h, eps[1])
        self.speed = min(p.V_c_max, max(p.V_c_min, speed))

    def snapshot(self) -> dict[str, object]:
        """The state as JSON-serialisable data: speed, direction and the random generator's state."""
        version, internal, gauss_next = self.random.getstate()
        return {"speed": self.speed, "direction": self.direction, "random": [version, list(internal), gauss_next]}

    def restore(self, snapshot: dict[str, Any]) -> None:
        """Continue from a `snapshot()` (also after a JSON round trip)."""
        version, internal, gauss_next = snapshot["random"]
        self.random.setstate((version, tuple(internal), gauss_next))
        self.speed, self.direction = snapshot["speed"], snapshot["direction"]


def write_step(current: GaussMarkovCurrent, t: float, h: float, inputs: list[float], outputs: list[float],
               integer_inputs: list[int], integer_outputs: list[int]) -> int:
    """`advance` over h s on arrays, as the OceanCurrent FMU's co-simulation step in C: the FMU binding calls it on
    its Real slots (docs/binding.md). t (s) is the step's start, unused; inputs: none; outputs: the velocity
    (north, east, down, m/s) after the step; no Integer or Boolean slots (integer_inputs, integer_outputs).
    Returns 0."""
    current.advance(h)
    north, east, down = current.velocity
    outputs[0], outputs[1], outputs[2] = north, east, down
    return 0
