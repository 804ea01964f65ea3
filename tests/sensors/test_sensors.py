"""The sensor models (qauv.sensors) against their configured statistics, on an analytic true motion: each
measurement's error has the configured standard deviation, the gyro bias walks as its density says, the
acoustic fix is as old as its latency, the DVL has no lock outside its altitude window, and the samples
do not depend on the communication step."""
import math

import numpy as np
import pytest

from qauv.plant.kinematics import J1
from qauv.sensors import FLAG_NAMES, MEASUREMENT_NAMES, SensorParameters, SensorSuite, dvl_std, usbl_std, wrap

G = 9.81


def truth(t):
    """An analytic motion (12 states): a 30-m circle at 1 m/s diving at 0.05 m/s, rolling and pitching gently."""
    omega = 1.0 / 30.0
    psi = omega * t
    phi, theta = 0.05 * math.sin(0.3 * t), 0.04 * math.cos(0.2 * t)
    return (30 * math.sin(psi), 30 * (1 - math.cos(psi)), 5 + 0.05 * t, phi, theta, psi,
            1.0, 0.0, 0.05, 0.015 * math.cos(0.3 * t), -0.008 * math.sin(0.2 * t), omega)


def record(params, seed=1, h=0.01, T=600.0):
    """{name: (n,) array} of every measurement and flag after each communication point, with "t"."""
    suite = SensorSuite(params, seed, h)
    rows, states = [], []
    n = int(round(T / h))
    for k in range(n + 1):
        t = k * h
        state = truth(t)
        values, flags = suite.sample(t, state)
        rows.append((t, *values, *flags))
        states.append(state)
    data = np.array(rows)
    out = {name: data[:, i + 1] for i, name in enumerate(MEASUREMENT_NAMES + FLAG_NAMES)}
    out["t"], out["truth"] = data[:, 0], np.array(states)
    return out


def within(sample_std, sigma, tolerance=0.10):
    return abs(sample_std / sigma - 1.0) <= tolerance


@pytest.fixture(scope="module")
def run():
    """600 s of the default suite, seed 1, without the slowly varying errors (biases, heading error), which the
    bias tests treat on their own."""
    return record(SensorParameters(gyro_bias_walk=0.0, gyro_bias_init_std=0.0, accel_bias_walk=0.0,
                                   accel_bias_init_std=0.0, ahrs_heading_bias_std=0.0))


@pytest.mark.slow
def test_gyro_white_noise_has_its_density_over_the_sample_period(run):
    p = SensorParameters()
    new = run["imu_new"] == 1
    error = np.column_stack([run[f"gyro_{a}"] for a in "pqr"])[new] - run["truth"][new][:, 9:12]
    assert all(within(s, p.gyro_noise_density / math.sqrt(0.01)) for s in error.std(axis=0))


@pytest.mark.slow
def test_accelerometer_measures_specific_force_with_its_density(run):
    """Against the mean specific force over each IMU period, from the analytic NED velocity, gravity included."""
    p = SensorParameters()
    state = run["truth"]
    ned = np.array([np.array(J1(*s[3:6])) @ s[6:9] for s in state])
    accel = np.diff(ned, axis=0) / 0.01 - [0.0, 0.0, G]
    body = np.array([np.array(J1(*s[3:6])).T @ a for s, a in zip(state[1:], accel)])
    error = np.column_stack([run[f"accel_{a}"][1:] for a in "xyz"]) - body
    assert abs(np.mean(run["accel_z"]) + G) < 0.05  # about level: -g on the z axis
    assert all(within(s, p.accel_noise_density / math.sqrt(0.01)) for s in error.std(axis=0))
    assert np.all(np.abs(error.mean(axis=0)) < 4 * error.std(axis=0) / math.sqrt(len(error)))


@pytest.mark.slow
def test_ahrs_errors_have_their_standard_deviations(run):
    p = SensorParameters()
    new = run["ahrs_new"] == 1
    assert math.isclose(new.sum(), 600 / p.ahrs_period + 1)
    state = run["truth"][new]
    for name, column, sigma in (("ahrs_phi", 3, p.ahrs_roll_pitch_std), ("ahrs_theta", 4, p.ahrs_roll_pitch_std),
                                ("ahrs_psi", 5, p.ahrs_heading_std)):
        error = [wrap(a - b) for a, b in zip(run[name][new], state[:, column])]
        assert within(np.std(error), sigma), name


@pytest.mark.slow
def test_dvl_error_scales_with_speed_and_drops_out_at_its_rate(run):
    p = SensorParameters()
    new, valid = run["dvl_new"] == 1, run["dvl_valid"] == 1
    state = run["truth"][new & valid]
    sigma = np.array([dvl_std(p, *s[6:9]) for s in state])
    error = np.column_stack([run[f"dvl_{a}"][new & valid] for a in "uvw"]) - state[:, 6:9]
    assert np.allclose(run["dvl_std"][new & valid], sigma)
    assert all(within(s, 1.0) for s in (error / sigma[:, None]).std(axis=0))
    n = new.sum()
    lost = (new & ~valid).sum() / n  # in the window all along: every invalid sample is a dropout
    assert abs(lost - p.dvl_dropout) < 3 * math.sqrt(p.dvl_dropout * (1 - p.dvl_dropout) / n)


@pytest.mark.slow
def test_depth_is_quantised_with_its_noise(run):
    p = SensorParameters()
    new = run["depth_new"] == 1
    depth = run["depth"][new]
    assert np.allclose(depth / p.depth_resolution, np.round(depth / p.depth_resolution), atol=1e-9)
    error = depth - run["truth"][new][:, 2]
    assert within(error.std(), math.sqrt(p.depth_std ** 2 + p.depth_resolution ** 2 / 12))


@pytest.mark.slow
def test_acoustic_fix_is_as_old_as_its_latency_and_has_its_range_dependent_noise(run):
    p = SensorParameters()
    arrived = run["usbl_new"] == 1
    lag = run["t"][arrived] - run["usbl_time"][arrived]
    assert np.all(np.abs(lag - p.usbl_latency) <= 0.01 + 1e-9)
    pings = np.round(run["usbl_time"][arrived] / 0.01).astype(int)
    then = run["truth"][pings]  # where the vehicle was at the ping
    sigma = np.array([usbl_std(p, *s[:3]) for s in then])
    error = np.column_stack([run[f"usbl_{a}"][arrived] for a in "xyz"]) - then[:, :3]
    assert np.allclose(run["usbl_std"][arrived], sigma)
    assert within((error / sigma[:, None]).std(), 1.0)
    # against the position on arrival the error is larger: the latency is not lost
    late = np.column_stack([run[f"usbl_{a}"][arrived] for a in "xy"]) - run["truth"][arrived][:, :2]
    assert (late / sigma[:, None]).std() > 1.05
    assert abs(1 - arrived.sum() / 600 - p.usbl_dropout) < 3 * math.sqrt(p.usbl_dropout / 600)


@pytest.mark.slow
def test_gyro_bias_walks_with_its_density():
    """Increments over one run have variance walk^2 T; across 100 seeds the bias at t has variance init^2 +
    walk^2 t (300 channels: the sample variance is within 25 %, about 3 of its standard errors)."""
    p = SensorParameters(imu_period=0.1, ahrs_period=0.1, depth_period=0.1, gyro_bias_walk=1e-4)
    bias = record(p, seed=3, h=0.1, T=600.0)
    new = bias["imu_new"] == 1
    steps = np.diff(np.column_stack([bias[f"gyro_bias_{a}"][new] for a in "pqr"]), axis=0)
    assert all(within(s, p.gyro_bias_walk * math.sqrt(0.1)) for s in steps.std(axis=0))
    ends = []
    for seed in range(100):
        suite = SensorSuite(p, seed, 0.1)
        for k in range(1001):
            suite.sample(k * 0.1, truth(k * 0.1))
        ends.extend(suite.outputs()[0][-3:])  # gyro_bias_p, _q, _r: the true biases
    expected = p.gyro_bias_init_std ** 2 + p.gyro_bias_walk ** 2 * 100.0
    assert abs(np.var(ends) / expected - 1) < 0.25


def test_dvl_has_no_lock_outside_its_altitude_window():
    """The truth dives from 5 m at 0.05 m/s: with the seabed at 20 m and the window 2-10 m, lock from t = 100 s
    (altitude 10 m) to t = 260 s (2 m), none before or after."""
    run = record(SensorParameters(seabed_depth=20.0, dvl_altitude_min=2.0, dvl_altitude_max=10.0, dvl_dropout=0.0),
                 T=300.0)
    new = run["dvl_new"] == 1
    altitude = 20.0 - run["truth"][:, 2]
    inside = (altitude >= 2.0) & (altitude <= 10.0)
    assert np.array_equal(run["dvl_valid"][new] == 1, inside[new])
    assert inside[new].any() and (~inside[new]).any()


def test_the_same_seed_gives_the_same_samples_on_two_steps_dividing_the_periods():
    p = SensorParameters(imu_period=0.02, depth_period=0.1)
    coarse, fine = record(p, seed=5, h=0.02, T=20.0), record(p, seed=5, h=0.005, T=20.0)
    other = record(p, seed=6, h=0.02, T=20.0)
    for name in MEASUREMENT_NAMES:
        assert np.array_equal(coarse[name], fine[name][::4]), name
    assert not np.array_equal(coarse["gyro_p"], other["gyro_p"])


@pytest.mark.parametrize(("changes", "message"), [
    ({"dvl_period": 0.015}, "parameter dvl_period = 0.015: expected a multiple of the communication step 0.01 s"),
    ({"gyro_noise_density": -1.0}, "parameter gyro_noise_density = -1.0: expected >= 0"),
    ({"usbl_latency": -0.5}, "parameter usbl_latency = -0.5: expected >= 0"),
    ({"dvl_dropout": 1.5}, "parameter dvl_dropout = 1.5: expected a probability in [0, 1]"),
    ({"depth_std": math.nan}, "parameter depth_std = nan: expected a finite number"),
    ({"usbl_period": 0.0}, "parameter usbl_period = 0.0: expected a sample period > 0 s"),
])
def test_bad_parameters_are_refused_naming_them(changes, message):
    with pytest.raises(ValueError) as refused:
        SensorSuite(SensorParameters(**changes), 0, 0.01)
    assert str(refused.value) == message


def test_a_snapshot_continues_the_same_samples():
    suite = SensorSuite(SensorParameters(), 2, 0.01)
    for k in range(150):
        suite.sample(k * 0.01, truth(k * 0.01))
    import json
    copy = SensorSuite(SensorParameters(), 99, 0.01)
    copy.restore(json.loads(json.dumps(suite.snapshot())))
    for k in range(150, 400):
        assert suite.sample(k * 0.01, truth(k * 0.01)) == copy.sample(k * 0.01, truth(k * 0.01))


def test_a_snapshot_is_not_changed_by_the_samples_after_it():
    """snapshot() holds copies: what the suite changes in place at every sample (its held values and flags, the
    biases) leaves a snapshot taken before as it was (an FMU state keeps the snapshot object itself)."""
    import json
    suite = SensorSuite(SensorParameters(dvl_dropout=0.3), 5, 0.01)
    for k in range(120):
        suite.sample(k * 0.01, truth(k * 0.01))
    snapshot = suite.snapshot()
    taken = json.dumps(snapshot)
    for k in range(120, 300):
        suite.sample(k * 0.01, truth(k * 0.01))
    assert json.dumps(snapshot) == taken
