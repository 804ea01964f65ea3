"""The cases of a sweep: the grid's product times the random samples, each with its own seed.

Case k (0-based, grid-major: k = g · samples + s for grid point g and sample s)
draws its random parameters from numpy's SeedSequence(seed, spawn_key=(k, 0))
and gets the derived seed SeedSequence(seed, spawn_key=(k, 1)) (a 31-bit
integer, for `random.case_seed`). A case's values therefore depend only on the
spec and k: not on the order the cases run in, the number of workers or which
worker runs them.
"""
from __future__ import annotations

import itertools
from collections.abc import Mapping
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np

if TYPE_CHECKING:
    from qauv.studies.campaigns.sweep_spec import SweepSpec


@dataclass(frozen=True)
class Case:
    """One run of a sweep: its index, derived seed and swept values {"instance.parameter": value}."""

    index: int
    seed: int
    values: dict[str, Any]


def case_seed(seed: int, index: int) -> int:
    """The derived seed (0 <= s < 2**31) of case `index` of a sweep with seed `seed`."""
    return int(np.random.SeedSequence(seed, spawn_key=(index, 1)).generate_state(1)[0] >> 1)


def sweep_cases(spec: SweepSpec, nominal: Mapping[str, Any]) -> list[Case]:
    """Every Case of `spec` (a checked SweepSpec); `nominal`: value by name without the draw (check_spec)."""
    axes = list(spec.grid.items())
    samples = spec.samples or 1
    cases = []
    for g, point in enumerate(itertools.product(*(values for _, values in axes))):
        for s in range(samples):
            index = g * samples + s
            values = dict(zip((name for name, _ in axes), point))
            rng = np.random.default_rng(np.random.SeedSequence(spec.seed, spawn_key=(index, 0)))
            for name, distribution in spec.distributions.items():
                values[name] = distribution.draw(rng, nominal[name])
            seed = case_seed(spec.seed, index)
            if spec.case_seed:
                values[spec.case_seed] = seed
            for name, leader in spec.linked.items():
                values[name] = values[leader]
            cases.append(Case(index, seed, values))
    return cases
