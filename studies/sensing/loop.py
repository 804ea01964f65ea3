"""The sensing loop computed in-process, without FMI: plant -> sensors -> navigation filter -> controller.

The same sampled loop as the FMUs under the Gauss-Seidel master with order [controller, plant,
sensors, navigation]: the controller's command at t comes from the filter's estimate at t, the
plant moves to t + h, the sensors sample the plant's state at t + h and the filter takes the
samples. With `feedback="truth"` the controller takes the plant's states instead (the filter
runs beside the loop): the filter's consistency on one deterministic trajectory (docs/navigation.md),
and, with white noise added to those states, a controller under noise that no filter smooths.
"""
from __future__ import annotations

import random
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np

from qauv.controller import ControllerGains, ReferenceParameters, Tracker
from qauv.navigation import SENSORS, NavigationFilter, NavigationParameters
from qauv.plant import STATE_NAMES, PlantSimulator, Vehicle
from qauv.sensors import FLAG_NAMES, MEASUREMENT_NAMES, SensorParameters, SensorSuite
from qauv.studies.scenario import navigation_prior

if TYPE_CHECKING:
    from collections.abc import Mapping

    from numpy.typing import NDArray

    from qauv.studies.in_process import LoopController



@dataclass
class SensingRun:
    """A run's arrays, one row per communication point: times (n,), true and estimated states (n, 12), the
    filter's standard deviations (n, 12) and position covariance (n, 3, 3), thrust commands (n, 4); per sensor of
    qauv.navigation.SENSORS, the last NIS (n, 4) and whether a measurement of it was taken at that point (n, 4)."""

    times: NDArray[np.float64]
    truth: NDArray[np.float64]
    estimate: NDArray[np.float64]
    std: NDArray[np.float64]
    position_covariance: NDArray[np.float64]
    commands: NDArray[np.float64]
    nis: NDArray[np.float64]
    taken: NDArray[np.bool_]


def _empty_run(n: int) -> SensingRun:
    return SensingRun(np.empty(n), np.empty((n, 12)), np.empty((n, 12)), np.empty((n, 12)), np.empty((n, 3, 3)),
                      np.zeros((n, 4)), np.empty((n, len(SENSORS))), np.zeros((n, len(SENSORS)), dtype=bool))


def sensing_loop(initial_state: Mapping[str, float], n_steps: int, step: float = 0.01,
                 gains: ControllerGains | None = None, reference: ReferenceParameters | None = None,
                 sensors: SensorParameters | None = None, navigation: NavigationParameters | None = None,
                 seed: int = 0, current: tuple[float, ...] | None = None, feedback: str = "estimate",
                 tracker: LoopController[Any] | None = None,
                 feedback_noise: Mapping[str, float] | None = None) -> SensingRun:
    """Run the sensing loop n_steps steps of `step` s from t = 0; return a SensingRun.

    initial_state: {name: value} of the plant's *_init parameters; sensors, navigation:
    SensorParameters and NavigationParameters (default: the defaults, the filter's prior at the
    initial position, 2 m); current: a constant NED water velocity (m/s) or None. tracker: any
    controller with the Tracker's sample(t, y) and advance(sample, h), e.g. a
    qauv.controller.baseline.BaselineTracker (default: a Tracker of `gains` and `reference`).
    feedback_noise: {state name: standard deviation} (SI units) of white noise added, one draw per
    step and state from random.Random(seed), to the states the controller takes with
    feedback="truth".
    """
    vehicle = Vehicle()
    plant = PlantSimulator(vehicle, [float(initial_state.get(f"{n}_init", 0.0)) for n in STATE_NAMES])
    tracker = tracker or Tracker(gains or ControllerGains(), vehicle, reference or ReferenceParameters())
    suite = SensorSuite(sensors or SensorParameters(), seed, step)
    nav = NavigationFilter(navigation or NavigationParameters(**navigation_prior(initial_state)))
    n = n_steps + 1
    run = _empty_run(n)
    noise = [(STATE_NAMES.index(name), sigma) for name, sigma in (feedback_noise or {}).items()]
    draws = random.Random(seed)
    for k in range(n):
        t = k * step
        estimate = _observe(run, k, t, plant.state, suite, nav, step)
        sample = tracker.sample(t, estimate if feedback == "estimate" else _noisy(plant.state, noise, draws))
        run.commands[k] = sample.outputs[:4]
        if k < n_steps:
            tracker.advance(sample, step)
            plant.step(sample.outputs[:4], step, t, current)
    return run


def _noisy(state: tuple[float, ...], noise: list[tuple[int, float]], draws: random.Random) -> tuple[float, ...]:
    """state with a normal draw of standard deviation sigma added at each (index, sigma) of noise."""
    if not noise:
        return state
    noisy = list(state)
    for i, sigma in noise:
        noisy[i] += draws.gauss(0.0, sigma)
    return tuple(noisy)


def _observe(run: SensingRun, k: int, t: float, state: tuple[float, ...], suite: SensorSuite, nav: NavigationFilter,
             step: float) -> tuple[float, ...]:
    """Sample the sensors at t from `state`, step the filter (by `step` s), write row k of `run`; return the
    estimate."""
    values, flags = suite.sample(t, state)
    new = dict(zip(FLAG_NAMES, flags))
    nav.step(t, dict(zip(MEASUREMENT_NAMES, values)), new, step)
    run.nis[k] = list(nav.nis_values)  # in SENSORS order
    run.taken[k] = (new["ahrs_new"], new["dvl_new"] and new["dvl_valid"], new["depth_new"], new["usbl_new"])
    estimate = nav.estimate()
    run.times[k], run.truth[k], run.estimate[k] = t, state, estimate
    run.std[k] = nav.standard_deviations()
    c = nav.position_covariance()
    run.position_covariance[k] = ((c[0], c[1], c[2]), (c[1], c[3], c[4]), (c[2], c[4], c[5]))
    return estimate


def filter_along(times: NDArray[np.floating], truth: NDArray[np.floating], seed: int = 0,
                 sensors: SensorParameters | None = None, navigation: NavigationParameters | None = None,
                 initial_state: Mapping[str, float] | None = None) -> SensingRun:
    """The sensors and the filter along a given true trajectory (times (n,) s, evenly spaced; truth (n, 12)).

    A Monte-Carlo run of the filter: the trajectory does not depend on the seed. Returns a SensingRun
    with zero commands. navigation default: the defaults, the prior at the first true position, 2 m.
    """
    step = float(times[1] - times[0])
    first = {f"{name}_init": truth[0][i] for i, name in enumerate(STATE_NAMES[:3])}
    suite = SensorSuite(sensors or SensorParameters(), seed, step, float(times[0]))
    nav = NavigationFilter(navigation or NavigationParameters(**navigation_prior(initial_state or first)))
    n = len(times)
    run = _empty_run(n)
    for k in range(n):
        _observe(run, k, float(times[k]), tuple(truth[k]), suite, nav, step)
    return run


def errors(run: SensingRun) -> NDArray[np.float64]:
    """Estimate less truth (n, 12), angles wrapped to (-pi, pi] rad."""
    e = run.estimate - run.truth
    e[:, 3:6] = (e[:, 3:6] + np.pi) % (2 * np.pi) - np.pi
    return e


def nees(run: SensingRun) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """(position NEES (n,), n_x = 3, with the full 3x3 covariance; heading NEES (n,), n_x = 1)."""
    e = errors(run)
    position = np.einsum("ni,nij,nj->n", e[:, :3], np.linalg.inv(run.position_covariance), e[:, :3])
    return position, e[:, 5] ** 2 / run.std[:, 5] ** 2
