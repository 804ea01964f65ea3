"""The paper's claims on the closed loop of the two FMUs under the master (docs/model.md §7).

Missions of 200 s (the transient: the first 100 s) instead of the paper's 600 s,
to stay within the CI budget.
"""
import math

import numpy as np
import pytest

from qauv.cosim.engine.master import run_system
from qauv.cosim.engine.plan import make_plan
from qauv.cosim.engine.results import read_result
from qauv.cosim.engine.system import Component, System
from qauv.errors import ConfigurationError
from qauv.plant import VehicleParameters
from qauv.studies.scenario import paper_system, thrust_limits
from qauv.studies.tracking import after_transient, errors, yaw_error

MISSION = 200.0  # s
NEAR = 0.1  # "near |delta|": within this fraction of |delta|
YAW_NEAR = 0.05  # rad, "yaw error near 0 (or pi)"


@pytest.fixture(scope="module")
def mission(plant_fmu, controller_fmu, tmp_path_factory):
    """run(**controller parameters, stop_time, step, coupling) -> Result, each distinct run made once."""
    cache = {}

    def run(stop_time=MISSION, step=0.01, coupling="gauss-seidel", **controller):
        key = (stop_time, step, coupling, tuple(sorted(controller.items())))
        if key not in cache:
            system = paper_system(controller, plant_fmu.parent, stop_time=stop_time, step=step)
            system.coupling = coupling
            path = tmp_path_factory.mktemp("run") / "result.csv"
            run_system(system, path)
            cache[key] = read_result(path)
        return cache[key]
    return run


def wrapped(angle):
    """angle in (-pi, pi] (rad)."""
    return np.angle(np.exp(1j * angle))


@pytest.mark.slow
@pytest.mark.parametrize("delta", [0.1, 0.25])
def test_position_error_settles_near_delta_and_yaw_error_near_zero(mission, delta):
    r = mission(delta=delta)
    after = after_transient(r)
    norm = np.linalg.norm(errors(r), axis=1)[after]
    worst = norm[np.argmax(np.abs(norm - delta))]
    assert abs(worst - delta) < NEAR * delta, \
        f"|e| after the transient reaches {worst:.4f} m, expected within {NEAR:.0%} of |delta| = {delta} m"
    yaw = np.abs(wrapped(yaw_error(r)[after])).max()
    assert yaw < YAW_NEAR, f"max |yaw error| after the transient {yaw:.4f} rad, expected < {YAW_NEAR} rad"


@pytest.mark.slow
def test_the_plant_applies_the_saturated_command_and_the_controller_leaves_saturation(mission, plant_fmu):
    """At the start the command exceeds the limits and the plant applies sat(F_c); after the transient
    the anti-windup has brought the command itself back within the limits."""
    r = mission()
    F_min, F_max = thrust_limits(make_plan(paper_system(fmu_dir=plant_fmu.parent)))
    applied = np.column_stack([r[f"plant.F{i}_applied"] for i in range(1, 5)])
    commanded = np.column_stack([r[f"controller.F{i}"] for i in range(1, 5)])
    start = r.time < 5.0
    assert (commanded[start] > F_max).any() or (commanded[start] < F_min).any(), \
        f"commanded thrust in [{commanded[start].min():.2f}, {commanded[start].max():.2f}] N over the first 5 s: " \
        f"expected the start-up to exceed the limits [{F_min}, {F_max}] N"
    # row k >= 1 holds the command the plant held over the step that ends there (row 0: before any step)
    np.testing.assert_array_equal(applied[1:], np.clip(commanded[1:], F_min, F_max))
    after = commanded[after_transient(r)]
    assert F_min <= after.min() and after.max() <= F_max, \
        f"commanded thrust after the transient in [{after.min():.2f}, {after.max():.2f}] N, " \
        f"limits [{F_min}, {F_max}] N"


@pytest.mark.slow
def test_steady_pitch_grows_with_the_spiral_rate(mission):
    rates = [k * math.pi for k in (0.004, 0.006, 0.008, 0.01)]
    pitch = []
    for rate in rates:
        r = mission(ref_omega=rate)
        pitch.append(r["plant.theta"][after_transient(r)].mean())
    assert pitch[0] > 0 and all(a < b for a, b in zip(pitch, pitch[1:])), \
        f"mean pitch after the transient {[round(p, 4) for p in pitch]} rad for rates {rates} rad/s: " \
        "expected positive and increasing"


@pytest.mark.slow
@pytest.mark.parametrize("use_signum, heading", [(True, 0.0), (False, math.pi)])
def test_signum_keeps_the_vehicle_heading_along_the_path(mission, use_signum, heading):
    """delta = -0.1: with sgn(delta) the vehicle heads along the path; without, it goes backwards."""
    r = mission(delta=-0.1, use_signum=use_signum)
    after = after_transient(r)
    off = np.abs(wrapped(yaw_error(r)[after] - heading)).max()
    assert off < YAW_NEAR, \
        f"use_signum={use_signum}: yaw error after the transient is up to {off:.3f} rad from {heading:.3f} rad"
    surge = r["plant.u"][after]
    assert (surge > 0).all() if use_signum else (surge < 0).all(), f"surge speed in [{surge.min()}, {surge.max()}]"


@pytest.mark.slow
def test_jacobi_and_gauss_seidel_differ_by_what_the_step_explains(mission):
    """Jacobi delays each command by one step: the difference to Gauss-Seidel is first order in h."""
    stop, difference = 30.0, {}
    for h in (0.01, 0.005):
        runs = [mission(stop_time=stop, step=h, coupling=c) for c in ("jacobi", "gauss-seidel")]
        positions = [np.column_stack([r[f"plant.{a}"] for a in "xyz"])[::round(0.01 / h)] for r in runs]
        difference[h] = np.linalg.norm(positions[0] - positions[1], axis=1).max()
    ratio = difference[0.01] / difference[0.005]
    assert 1.6 < ratio < 2.5, f"max position difference {difference} m: halving h divides it by {ratio:.2f}, " \
        "expected about 2"
    assert difference[0.01] < 0.05, f"Jacobi and Gauss-Seidel differ by {difference[0.01]:.3f} m at h = 0.01 s"


def test_the_same_run_twice_gives_identical_files(plant_fmu, controller_fmu, tmp_path):
    paths = [tmp_path / f"run{i}" / "result.csv" for i in (1, 2)]
    for path in paths:
        run_system(paper_system(fmu_dir=plant_fmu.parent, stop_time=20.0), path)
    assert paths[0].read_bytes() == paths[1].read_bytes()


@pytest.mark.slow
@pytest.mark.parametrize("kappa_r, stable", [(0.05, False), (0.02, True)])
def test_the_yaw_rate_filter_must_be_fast_enough_for_the_spiral(kappa_r, stable):
    """Why the default kappa is 0.02 s, not 0.05 s: with kappa_r = 0.05 s a mode grows (docs/model.md §8).

    In-process (the same loop as the FMUs, value for value): over [150, 250] s
    the error norm stays at |delta| to 1e-6 m when stable, and swings by more
    than 1 mm (a limit cycle) when not.
    """
    from qauv.controller import ControllerGains
    from qauv.studies.in_process import closed_loop
    from qauv.studies.scenario import INITIAL_STATE

    h, n = 0.01, 25000
    states, _ = closed_loop(INITIAL_STATE, n, h, ControllerGains(kappa_r=kappa_r))
    t = np.arange(n + 1) * h
    reference = np.column_stack([40 * np.cos(0.01 * np.pi * t), 40 * np.sin(0.01 * np.pi * t), 0.1 * t])
    norm = np.linalg.norm(states[:, :3] - reference, axis=1)[t >= 150]
    swing = norm.max() - norm.min()
    if stable:
        assert swing < 1e-6, f"kappa_r = {kappa_r} s: |e| swings by {swing:.2e} m after 150 s, expected steady"
    else:
        assert swing > 1e-3, f"kappa_r = {kappa_r} s: |e| swings by only {swing:.2e} m, expected a limit cycle"


def test_thrust_limits_refuse_a_plan_without_the_plants_in_one_line(plant_fmu, controller_fmu, ocean_fmu):
    """ConfigurationError, the campaigns' one-line row status, not a KeyError: without an instance `plant`, and
    with a `plant` (here the ocean-current FMU) that has no F_min."""
    vehicle = VehicleParameters()
    assert thrust_limits(make_plan(paper_system(fmu_dir=plant_fmu.parent))) == (vehicle.F_min, vehicle.F_max)
    for name, message in (("ocean", "no instance 'plant': the thrust limits F_min, F_max are the plant's"),
                          ("plant", "instance 'plant' has no variable F_min: the thrust limits F_min, F_max are "
                                    "the plant's")):
        plan = make_plan(System([Component(name, ocean_fmu)], stop_time=1.0, step=0.01))
        with pytest.raises(ConfigurationError) as refused:
            thrust_limits(plan)
        assert str(refused.value) == message
