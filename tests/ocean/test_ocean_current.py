"""The ocean current's Gauss-Markov processes against their stationary statistics.

The processes are AR(1) sequences x_k - mu = phi (x_{k-1} - mu) + noise with phi = e^(-h/T) and
stationary variance s^2. The bounds below are five standard deviations of each estimator over N
samples of such a sequence (Bartlett's formulas for AR(1)), so they follow from the model alone:
- sample mean:           Var = s^2 / N (1 + phi) / (1 - phi)
- sample variance:       Var = 2 s^4 / N (1 + phi^2) / (1 - phi^2)
- autocorrelation at lag L:  Var = ((1 + phi^2)(1 - phi^(2L)) / (1 - phi^2) - 2 L phi^(2L)) / N
"""
import json
import math
import random
import re

import numpy as np
import pytest

from qauv.ocean import CurrentParameters, GaussMarkovCurrent, current_velocity, gauss_markov_step
from qauv.ocean.current import normal, normals

SIGMAS = 5  # a correct model leaves each check with probability 6e-7
DURATION = 20000.0  # s of samples after the burn-in
BURN_IN = 20.0  # correlation times: the start x_0 = mu is forgotten to e^-20
PARAMS = CurrentParameters(V_c_mean=1.0, V_c_std=0.1, V_c_tau=2.0, V_c_min=0.0, V_c_max=5.0,
                           beta_c_mean=0.8, beta_c_std=0.3, beta_c_tau=5.0, alpha_c=0.2)


def samples(h, params=PARAMS, seed=3):
    """(speeds, directions) at every step h over DURATION, after BURN_IN correlation times."""
    current = GaussMarkovCurrent(params, seed)
    for _ in range(round(BURN_IN * max(params.V_c_tau, params.beta_c_tau) / h)):
        current.advance(h)
    speeds, directions = [], []
    for _ in range(round(DURATION / h)):
        current.advance(h)
        speeds.append(current.speed)
        directions.append(current.direction)
    return np.array(speeds), np.array(directions)


def autocorrelation(x, lag):
    d = x - x.mean()
    return float(np.dot(d[:-lag], d[lag:]) / np.dot(d, d))


def check_statistics(x, mean, std, tau, h):
    """The sample mean, standard deviation and autocorrelation at lag tau of x against the process."""
    n, phi = len(x), math.exp(-h / tau)
    lag = round(tau / h)
    rho = phi**lag
    mean_sd = std * math.sqrt((1 + phi) / (1 - phi) / n)
    variance_sd = std**2 * math.sqrt(2 * (1 + phi**2) / (1 - phi**2) / n)
    rho_sd = math.sqrt(((1 + phi**2) * (1 - rho**2) / (1 - phi**2) - 2 * lag * rho**2) / n)
    assert abs(x.mean() - mean) < SIGMAS * mean_sd, (x.mean(), mean, mean_sd)
    assert abs(x.var() - std**2) < SIGMAS * variance_sd, (x.var(), std**2, variance_sd)
    assert abs(autocorrelation(x, lag) - math.exp(-1.0)) < SIGMAS * rho_sd, (autocorrelation(x, lag), rho_sd)


@pytest.mark.parametrize("h", [0.1, 1.0])
def test_speed_and_direction_have_the_stationary_statistics_whatever_the_step(h):
    """Exact sampling: at h = 0.1 s and at h = 1 s (half the speed's correlation time) the same statistics."""
    speeds, directions = samples(h)
    check_statistics(speeds, PARAMS.V_c_mean, PARAMS.V_c_std, PARAMS.V_c_tau, h)
    check_statistics(directions, PARAMS.beta_c_mean, PARAMS.beta_c_std, PARAMS.beta_c_tau, h)


def test_the_speed_and_direction_noises_are_uncorrelated():
    """Independent draws: the sample correlation of the two processes is within 5 / sqrt(N_eff) of 0."""
    speeds, directions = samples(0.5)
    phi_v, phi_b = math.exp(-0.5 / PARAMS.V_c_tau), math.exp(-0.5 / PARAMS.beta_c_tau)
    n_eff = len(speeds) * (1 - phi_v * phi_b) / (1 + phi_v * phi_b)  # Bartlett, two AR(1) sequences
    assert abs(np.corrcoef(speeds, directions)[0, 1]) < SIGMAS / math.sqrt(n_eff)


def test_zero_std_gives_a_constant_current():
    params = CurrentParameters(V_c_mean=0.4, V_c_tau=0.0, beta_c_mean=1.2, beta_c_tau=0.0, alpha_c=0.1)
    current = GaussMarkovCurrent(params, seed=5)
    expected = current_velocity(0.4, 1.2, 0.1)
    for _ in range(100):
        current.advance(0.01)
        assert current.velocity == expected


def test_velocity_components_have_the_speed_direction_and_dip():
    north, east, down = current_velocity(0.7, 2.5, 0.3)
    assert math.isclose(math.sqrt(north**2 + east**2 + down**2), 0.7, rel_tol=1e-15)
    assert math.isclose(math.atan2(east, north), 2.5, rel_tol=1e-15)
    assert math.isclose(math.asin(down / 0.7), 0.3, rel_tol=1e-14)
    assert current_velocity(0.5, math.pi / 2, 0.0) == pytest.approx((0.0, 0.5, 0.0), abs=1e-16)


def test_speed_is_clipped_to_its_limits():
    params = CurrentParameters(V_c_mean=0.5, V_c_std=0.3, V_c_tau=1.0, V_c_min=0.3, V_c_max=0.6)
    speeds, _ = samples(0.1, params)
    assert speeds.min() == 0.3 and speeds.max() == 0.6
    assert 0.3 < np.median(speeds) < 0.6


def test_one_step_of_the_exact_discretisation():
    """x_1 = mu + e^(-h/T) (x_0 - mu) + s sqrt(1 - e^(-2h/T)) eps, written out."""
    assert gauss_markov_step(2.0, 1.0, 0.5, 4.0, 1.0, 0.3) == pytest.approx(
        1.0 + math.exp(-0.25) + 0.5 * math.sqrt(1 - math.exp(-0.5)) * 0.3, rel=1e-15)


def test_the_same_seed_gives_the_same_current_and_another_seed_another():
    def sequence(seed):
        current = GaussMarkovCurrent(PARAMS, seed)
        out = []
        for _ in range(50):
            current.advance(0.1)
            out.append(current.velocity)
        return out
    assert sequence(11) == sequence(11)
    assert sequence(11) != sequence(12)


def test_a_snapshot_through_json_continues_the_same_sequence_in_a_fresh_current():
    current = GaussMarkovCurrent(PARAMS, seed=9)
    for _ in range(25):
        current.advance(0.1)
    current.random.gauss(0.0, 1.0)  # leave a cached second normal in the generator
    snapshot = json.loads(json.dumps(current.snapshot()))
    expected = []
    for _ in range(40):
        current.advance(0.1)
        expected.append(current.velocity)
    fresh = GaussMarkovCurrent(PARAMS, seed=0)
    fresh.restore(snapshot)
    continued = []
    for _ in range(40):
        fresh.advance(0.1)
        continued.append(fresh.velocity)
    assert continued == expected


@pytest.mark.parametrize("changes, name, expected", [
    ({"V_c_std": -0.1}, "V_c_std", ">= 0 m/s"),
    ({"beta_c_std": -0.2}, "beta_c_std", ">= 0 rad"),
    ({"V_c_min": -0.5}, "V_c_min", "V_c_min >= 0 m/s"),
    ({"V_c_max": -1.0, "V_c_min": 0.0}, "V_c_max", ">= V_c_min = 0.0 m/s"),
    ({"V_c_min": 0.8, "V_c_max": 0.5, "V_c_mean": 0.6}, "V_c_max", ">= V_c_min = 0.8 m/s"),
    ({"V_c_mean": 3.0}, "V_c_mean", "within [V_c_min, V_c_max] = [0.0, 2.0] m/s"),
    ({"V_c_std": 0.1, "V_c_tau": 0.0}, "V_c_tau", "a correlation time > 0 s when V_c_std = 0.1 m/s > 0"),
    ({"beta_c_std": 0.1, "beta_c_tau": -5.0}, "beta_c_tau", "a correlation time > 0 s when beta_c_std = 0.1 rad"),
    ({"alpha_c": math.nan}, "alpha_c", "a finite number"),
])
def test_unusable_parameters_are_refused_naming_them(changes, name, expected):
    params = CurrentParameters(**changes)
    message = f"parameter {name} = {getattr(params, name)!r}: expected {expected}"
    with pytest.raises(ValueError, match=re.escape(message)):
        GaussMarkovCurrent(params)


def test_the_normal_draws_are_random_gauss_and_leave_the_generator_as_it_does():
    """The standard normal draws of the current and the sensors (ocean.current.normal, compiled or not) are
    random.gauss(0, 1)'s bit for bit, dropout draws (random()) between them included, and the generator's state
    after each is the same."""

    ours, theirs = random.Random("qauv-sensors/7/imu"), random.Random("qauv-sensors/7/imu")
    for k in range(5001):
        if k % 7 == 3:
            assert ours.random() == theirs.random()
        assert normal(ours) == theirs.gauss(0.0, 1.0)
        if k % 1000 == 0:
            assert ours.getstate() == theirs.getstate()


def test_a_batch_of_normal_draws_is_that_many_random_gauss_calls():
    """ocean.current.normals(g, n): the values of n random.gauss(0, 1) calls and the generator's state after them,
    for odd and even n and whether or not a pair's second draw is held when the batch starts."""

    ours, theirs = random.Random("qauv-sensors/7/imu"), random.Random("qauv-sensors/7/imu")
    for n in (1, 12, 3, 2, 5, 12, 1, 1, 12, 7):
        assert normals(ours, n) == [theirs.gauss(0.0, 1.0) for _ in range(n)]
        assert ours.getstate() == theirs.getstate()
