"""The paper's closed loop computed in-process, without FMI: PlantSimulator and Tracker called directly.

It is the same sampled loop as the FMUs under the Gauss-Seidel master with
order [controller, plant] (zero-order hold, no delay), so it serves as the
speed floor of the benchmark and as a check of the master, value for value.
"""
from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from qauv.controller import ControllerGains, ReferenceParameters, Tracker
from qauv.plant import STATE_NAMES, PlantSimulator, Vehicle

if TYPE_CHECKING:
    from collections.abc import Mapping
    from typing import Any, Protocol, TypeVar

    from numpy.typing import NDArray

    SampleT = TypeVar("SampleT")

    class LoopController(Protocol[SampleT]):
        """A controller of the sampled loop: sample(t, y) -> a sample (with `outputs`), advance(sample, h), as
        Tracker and qauv.controller.baseline.BaselineTracker."""

        def sample(self, t: float, y: tuple[float, ...], /) -> SampleT: ...

        def advance(self, sample: SampleT, h: float, /) -> None: ...


def closed_loop(initial_state: Mapping[str, float], n_steps: int, step: float, gains: ControllerGains | None = None,
                reference: ReferenceParameters | None = None, start_time: float = 0.0,
                current: tuple[float, ...] | None = None,
                tracker: LoopController[Any] | None = None,
                vehicle: Vehicle | None = None) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Plant states (n_steps + 1, 12) and thrust commands F_c (n_steps + 1, 4) at each communication point.

    initial_state: {name: value} of the plant's *_init parameters (others zero);
    row k holds the state at start_time + k step and the command computed there
    (the last row: computed but not applied). current: a constant NED water
    velocity (m/s) for the plant (docs/model.md §9), or None for still water.
    tracker: the controller (sample(t, y) and advance(sample, h), as Tracker and
    qauv.controller.baseline.BaselineTracker), by default the paper's Tracker of
    `gains` and `reference`. vehicle: the plant's (and the default tracker's) vehicle, by default the paper's.
    """
    vehicle = vehicle or Vehicle()
    state = [float(initial_state.get(f"{n}_init", 0.0)) for n in STATE_NAMES]
    plant = PlantSimulator(vehicle, state)
    tracker = tracker or Tracker(gains or ControllerGains(), vehicle, reference or ReferenceParameters())
    states = np.empty((n_steps + 1, 12))
    commands = np.empty((n_steps + 1, 4))
    for k in range(n_steps + 1):
        t = start_time + k * step
        sample = tracker.sample(t, plant.state)
        states[k], commands[k] = plant.state, sample.outputs[:4]
        if k < n_steps:
            tracker.advance(sample, step)
            plant.step(sample.outputs[:4], step, t, current)
    return states, commands
