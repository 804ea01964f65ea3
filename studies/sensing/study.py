"""The sensing study: each controller on the spiral under the sensor suites, measured on the plant's true states.

Each case is one in-process run of the sensing loop (qauv.studies.sensing.loop): plant ->
sensors -> navigation filter -> controller, a suite of qauv.sensors.SUITES, still water or a
constant current. Tracking metrics come from the plant's true position against the reference
(as qauv.studies.metrics measures a co-simulation); navigation metrics from the filter's
estimate against the truth. `python -m qauv.studies.sensing.study OUT [--stop-time S]` writes
OUT/sensing.csv and prints its table (docs/sensing.md §6).
"""
from __future__ import annotations

import argparse
import csv
import math
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from qauv.controller import ControllerGains, ReferenceParameters
from qauv.controller.baseline import BaselineTracker
from qauv.plant import Vehicle
from qauv.sensors import SUITES, named_suite
from qauv.studies.scenario import INITIAL_STATE, WHITE_NOISE
from qauv.studies.sensing.loop import errors, nees, sensing_loop
from qauv.studies.tracking import transient_length

if TYPE_CHECKING:
    from collections.abc import Iterable, Sequence
    from os import PathLike

    from numpy.typing import ArrayLike


#: The controllers of the study: name -> a function making the controller (None: Tracker of these gains).
CONTROLLERS = {"type3": ControllerGains(controller_type=3), "type4": ControllerGains(controller_type=4),
               "baseline": None}
#: (name, NED current in m/s) of the waters.
WATERS = (("still", None), ("current 0.1 m/s", (0.0, 0.1, 0.0)))
#: The columns of sensing.csv after the case's controller, suite and water.
METRICS = ("steady_error", "max_steady_error", "saturation_fraction", "rms_horizontal", "max_horizontal",
           "rms_depth", "rms_heading", "rms_velocity", "mean_nees_position")


#: The suite name of the cases whose controller takes the plant's exact states (the filter runs beside the loop).
EXACT = "exact"
#: The suite name of the cases whose controller takes the plant's states plus the white noise WHITE_NOISE, with no
#: filter in between (the default suite and the filter run beside the loop).
WHITE = "white"


def case(controller: str, suite: str, current: tuple[float, ...] | None = None, stop_time: float = 600.0,
         step: float = 0.01, seed: int = 0) -> dict[str, float]:
    """The metrics of one case (a dict of METRICS).

    Parameters
    ----------
    controller : str
        A key of CONTROLLERS.
    suite : str
        A sensing suite of qauv.sensors.SUITES, or EXACT: the controller takes the plant's exact states
        (the default suite and the filter run beside the loop), or WHITE: the plant's states plus white
        noise of qauv.studies.scenario.WHITE_NOISE (seeded by `seed`).
    current : tuple of float, optional
        A constant NED water velocity in m/s; None: still water.
    stop_time, step : float
        Run length and communication step in s.
    seed : int
        The sensors' seed.

    Returns
    -------
    dict
        steady_error, max_steady_error: mean and max of the true |eta1 - eta1_d| after the
        transient (m); saturation_fraction: share of steps where a command exceeds the thrust
        limits; rms_horizontal, max_horizontal, rms_depth (m), rms_heading (rad), rms_velocity
        (m/s, the norm of the body-velocity error): the navigation error after the first 10 s (half
        the run if shorter);
        mean_nees_position: its position NEES (3 for a consistent filter).
    """
    gains = CONTROLLERS[controller]
    tracker = BaselineTracker(vehicle=Vehicle()) if gains is None else None
    n = int(round(stop_time / step))
    beside = suite in (EXACT, WHITE)  # the filter runs beside the loop
    run = sensing_loop(INITIAL_STATE, n, step, gains, sensors=named_suite("default" if beside else suite),
                       seed=seed, current=current, tracker=tracker, feedback="truth" if beside else "estimate",
                       feedback_noise=WHITE_NOISE if suite == WHITE else None)
    reference = ReferenceParameters().trajectory()
    assert reference is not None  # the default reference, the spiral
    desired = np.array([reference(t)[:3] for t in run.times.tolist()])
    error = np.linalg.norm(run.truth[:, :3] - desired, axis=1)
    steady = error[run.times >= transient_length(stop_time)]
    limits = Vehicle().params
    saturated = ((run.commands < limits.F_min) | (run.commands > limits.F_max)).any(axis=1)
    settled = run.times >= min(10.0, stop_time / 2)  # the filter's own start-up: its first 10 s
    e = errors(run)[settled]
    horizontal = np.hypot(e[:, 0], e[:, 1])
    position_nees, _ = nees(run)
    return {"steady_error": float(steady.mean()), "max_steady_error": float(steady.max()),
            "saturation_fraction": float(saturated.mean()),
            "rms_horizontal": _rms(horizontal), "max_horizontal": float(horizontal.max()),
            "rms_depth": _rms(e[:, 2]), "rms_heading": _rms(e[:, 5]),
            "rms_velocity": _rms(np.linalg.norm(e[:, 6:9], axis=1)),
            "mean_nees_position": float(position_nees[settled].mean())}


def _rms(values: ArrayLike) -> float:
    return float(math.sqrt(np.mean(np.square(values))))


def study(out: str | PathLike[str], cases: Iterable[tuple[str, str, str]],
          stop_time: float = 600.0) -> list[dict[str, str | float]]:
    """Run `cases`, (controller, suite, water name) triples, appending each row to out/sensing.csv as it ends.

    Parameters
    ----------
    out : path-like
        The output folder (made if missing).
    cases : iterable of tuple
        (controller, suite, water) with water a name of WATERS.
    stop_time : float
        Run length in s.

    Returns
    -------
    list of dict
        The rows written.
    """
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    waters = dict(WATERS)
    rows = []
    with open(out / "sensing.csv", "w", newline="") as f:
        writer = csv.DictWriter(f, ["controller", "suite", "water", *METRICS])
        writer.writeheader()
        for controller, suite, water in cases:
            row = {"controller": controller, "suite": suite, "water": water,
                   **case(controller, suite, waters[water], stop_time)}
            writer.writerow(row)
            f.flush()
            rows.append(row)
            print(" | ".join(str(v) if isinstance(v, str) else f"{v:.4g}" for v in row.values()), flush=True)
    return rows


def default_cases() -> list[tuple[str, str, str]]:
    """Every controller with the default suite in both waters, then each degraded suite in still water."""
    cases = [(c, "default", w) for w, _ in WATERS for c in CONTROLLERS]
    return cases + [(c, s, "still") for s in SUITES if s != "default" for c in CONTROLLERS]


def main(argv: Sequence[str] | None = None) -> int:
    """The command line: OUT [--stop-time S] [--controllers NAME ...] [--suites NAME ...], the lists repeatable; 0.

    The controllers: CONTROLLERS (default: all). The suites: those of qauv.sensors.SUITES (default: all) and
    EXACT (the exact states, in still water) and WHITE (the states with white noise, in both waters).

    Parameters
    ----------
    argv : list of str, optional
        The arguments (default: sys.argv[1:]).
    """
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])  # pyright: ignore[reportOptionalMemberAccess]  # the module has its docstring
    parser.add_argument("out", type=Path)
    parser.add_argument("--stop-time", type=float, default=600.0)
    # extend: every repeat kept (--suites a --suites b); default None, since extend appends to a default list
    parser.add_argument("--controllers", nargs="+", action="extend", choices=list(CONTROLLERS))
    parser.add_argument("--suites", nargs="+", action="extend", choices=[*SUITES, EXACT, WHITE])
    args = parser.parse_args(argv)
    controllers, suites = args.controllers or list(CONTROLLERS), args.suites or list(SUITES)
    cases = [c for c in default_cases() if c[0] in controllers and c[1] in suites]
    cases += [(c, EXACT, "still") for c in controllers] if EXACT in suites else []
    cases += [(c, WHITE, w) for w, _ in WATERS for c in controllers] if WHITE in suites else []
    study(args.out, cases, args.stop_time)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
