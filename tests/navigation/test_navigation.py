"""The navigation filter (qauv.navigation) against an independent Kalman filter (filterpy), the delayed acoustic
fix against the same fix taken on time, its gate, its self-initialisation and an acoustic outage."""
import importlib.util
import json
import math
from functools import lru_cache
from pathlib import Path

import numpy as np
import pytest
from filterpy.kalman import KalmanFilter

import qauv.navigation
from qauv.navigation import NavigationFilter, NavigationParameters
from qauv.sensors import FLAG_NAMES, MEASUREMENT_NAMES, SensorParameters, SensorSuite
from qauv.studies.in_process import closed_loop
from qauv.studies.scenario import INITIAL_STATE

H = 0.01


@lru_cache(maxsize=1)
def spiral(T=100.0):
    """The plant's states (n, 12) on the paper's spiral (Type 3 on the true states), every H s from 0 to T s."""
    return closed_loop(INITIAL_STATE, int(round(T / H)), H)[0]


def truth(t):
    return tuple(spiral()[int(round(t / H))])


def samples(params=SensorParameters(), seed=0, T=60.0, h=H):
    """[(t, {measurement: value}, {flag: bool})] of the sensors along the spiral (`spiral`)."""
    suite = SensorSuite(params, seed, h)
    out = []
    for k in range(int(round(T / h)) + 1):
        values, flags = suite.sample(k * h, truth(k * h))
        out.append((k * h, dict(zip(MEASUREMENT_NAMES, values)), dict(zip(FLAG_NAMES, flags))))
    return out


def kalman_source():
    """navigation/kalman.py as Python: its steps are C functions in the compiled build (which the filter's tests
    below run through the filter)."""
    source = Path(qauv.navigation.__file__).with_name("kalman.py")
    spec = importlib.util.spec_from_file_location("qauv.navigation.kalman_source", source)  # in the package
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def flat(matrix):
    """A matrix of up to 3 x 3 by rows of 3 (navigation.kalman's layout)."""
    out = [0.0] * 9
    for i, row in enumerate(np.atleast_2d(matrix).tolist()):
        out[3 * i:3 * i + len(row)] = row
    return out


def test_the_matrix_steps_are_filterpys():
    kalman = kalman_source()
    rng = np.random.default_rng(0)
    A = rng.normal(size=(3, 3))
    P0, Q, R = A @ A.T + np.eye(3), np.diag([0.1, 0.2, 0.3]), np.diag([0.5, 0.4, 0.6])
    F, Hm, x0, z = np.eye(3) + 0.1 * rng.normal(size=(3, 3)), rng.normal(size=(3, 3)), rng.normal(size=3), [1.0, 2, 3]
    kf = KalmanFilter(dim_x=3, dim_z=3)
    kf.x, kf.P, kf.F, kf.Q, kf.H, kf.R = x0.copy(), P0.copy(), F, Q, Hm, R
    kf.predict()
    x, P = kf.x.tolist(), flat(kf.P)
    kf.update(np.array(z))
    nu, S_inv = [0.0] * 3, [0.0] * 9
    nis = kalman.innovation(x, P, flat(Hm), flat(R), z, 3, 3, False, nu, S_inv)
    kalman.update(x, P, flat(Hm), flat(R), nu, S_inv, 3, 3)
    assert np.allclose(x, kf.x, rtol=1e-12) and np.allclose(np.reshape(P, (3, 3)), kf.P, rtol=1e-12)
    assert math.isclose(nis, float(kf.y @ kf.SI @ kf.y), rel_tol=1e-12)
    # a scalar measurement of the 3 states: the same with m = 1
    kf1 = KalmanFilter(dim_x=3, dim_z=1)
    kf1.x, kf1.P, kf1.H, kf1.R = x0.copy(), P0.copy(), np.array([[1.0, 0.0, 1.0]]), np.array([[0.3]])
    x, P = x0.tolist(), flat(P0)
    kf1.update(np.array([0.7]))
    nis = kalman.innovation(x, P, flat(kf1.H), flat(kf1.R), [0.7, 0.0, 0.0], 3, 1, False, nu, S_inv)
    kalman.update(x, P, flat(kf1.H), flat(kf1.R), nu, S_inv, 3, 1)
    assert np.allclose(x, kf1.x, rtol=1e-12) and np.allclose(np.reshape(P, (3, 3)), kf1.P, rtol=1e-12)
    assert math.isclose(nis, float(kf1.y @ kf1.SI @ kf1.y), rel_tol=1e-12)
    # the closed forms of the (value, bias) pair, as pair 1 of two
    P2 = [9.0, 9.0, 9.0, 9.0, 0.3, 0.05, 0.05, 0.02]
    kf2 = KalmanFilter(dim_x=2, dim_z=1)
    kf2.x, kf2.P = np.array([1.0, 0.1]), np.reshape(P2[4:], (2, 2))
    kf2.F, kf2.Q = np.array([[1, -0.7], [0, 1]]), np.diag([1e-3, 2e-4])
    kf2.H, kf2.R = np.array([[1.0, 0.0]]), np.array([[0.05]])
    kf2.predict()
    kalman.predict_integrator(P2, 1, 0.7, 1e-3, 2e-4)
    assert np.allclose(np.reshape(P2[4:], (2, 2)), kf2.P, rtol=1e-13) and P2[:4] == [9.0] * 4
    kf2.update(np.array([1.4]))
    x2 = [5.0, 5.0, *kf2.x_prior]
    nis2 = kalman.update_value(x2, P2, 1, 1.4, 0.05, False, x2, P2)
    assert np.allclose(x2[2:], kf2.x, rtol=1e-12) and np.allclose(np.reshape(P2[4:], (2, 2)), kf2.P, rtol=1e-12)
    assert math.isclose(nis2, float(kf2.y @ kf2.SI @ kf2.y), rel_tol=1e-12) and x2[:2] == [5.0, 5.0]


def test_the_heading_channel_is_the_linear_kalman_filter_it_is_derived_as():
    """Level (roll and pitch rates and angles held at 0 make J2's heading row 1; the spiral's are nearly 0): the
    heading channel is a linear KF of
    (psi, gyro bias r, AHRS heading error) driven by the gyro, with filterpy's as the reference."""
    p = NavigationParameters()
    data = samples(T=20.0)
    nav = NavigationFilter(p)
    kf = KalmanFilter(dim_x=3, dim_z=1)
    a = math.exp(-H / p.ahrs_heading_bias_tau)
    kf.F = np.array([[1, -H, 0], [0, 1, 0], [0, 0, a]])
    kf.Q = np.diag([p.gyro_noise_density ** 2 * H, p.gyro_bias_walk ** 2 * H,
                    p.ahrs_heading_bias_std ** 2 * (1 - a * a)])
    kf.H, kf.R = np.array([[1.0, 0.0, 1.0]]), np.array([[p.ahrs_heading_std ** 2]])
    for k, (t, m, new) in enumerate(data):
        m = {**m, "ahrs_phi": 0.0, "ahrs_theta": 0.0, "gyro_p": 0.0, "gyro_q": 0.0}
        nav.step(t, m, new)
        if k == 0:
            kf.x, kf.P = np.array(nav.heading_x), np.reshape(nav.heading_P, (3, 3))
            continue
        kf.predict(u=np.array([m["gyro_r"] * H, 0, 0]), B=np.eye(3))
        if new["ahrs_new"]:
            kf.update(np.array([kf.x[0] + kf.x[2] + math.remainder(m["ahrs_psi"] - kf.x[0] - kf.x[2], 2 * math.pi)]))
        assert np.allclose(nav.heading_x, kf.x, rtol=0, atol=1e-12)
        assert np.allclose(np.reshape(nav.heading_P, (3, 3)), kf.P, rtol=1e-9, atol=1e-18)


def test_a_delayed_fix_gives_what_the_fix_taken_on_time_gives():
    """The buffer-and-replay update: the same fix, the same depth samples and moves, through filterpy with the fix
    inserted at its ping time, end at the same position and covariance (gates open: filterpy has none)."""
    data = samples(T=3.0)
    start = NavigationParameters(position_init_x=40.0, position_init_std=3.0, gate_1=1e9, gate_3=1e9)
    nav = NavigationFilter(start)
    arrivals = [k for k, (_, _, new) in enumerate(data) if new["usbl_new"]]
    last = arrivals[1]
    steps = []
    for t, m, new in data[:last]:
        nav.step(t, m, new)
        steps.append(nav.history()[-1])
    t, m, new = data[last]
    before = len(nav.history())
    nav.step(t, m, new)
    entry = nav.history()[-1]
    assert len(nav.history()) == before + 1
    kf = KalmanFilter(dim_x=3, dim_z=3)
    kf.x, kf.P, kf.F = np.array([40.0, 0.0, 0.0]), np.eye(3) * 9.0, np.eye(3)
    Rd = NavigationParameters().depth_std ** 2 + NavigationParameters().depth_resolution ** 2 / 12
    fixes = {round(data[k][1]["usbl_time"] / H): data[k][1] for k in arrivals[:2]}
    for k, (_, dp, Q, depth, _, _) in enumerate([*steps, entry]):
        kf.predict(u=np.array(dp), B=np.eye(3), Q=np.reshape(Q, (3, 3)))  # the first entry's move is zero
        if depth is not None:
            kf.update(np.array([depth]), R=np.array([[Rd]]), H=np.array([[0.0, 0.0, 1.0]]))
        if k in fixes:
            fix = fixes[k]
            kf.update(np.array([fix["usbl_x"], fix["usbl_y"], fix["usbl_z"]]), R=np.eye(3) * fix["usbl_std"] ** 2,
                      H=np.eye(3))
    assert np.allclose(nav.position_x, kf.x, atol=1e-9) and np.allclose(np.reshape(nav.position_P, (3, 3)), kf.P,
                                                                       rtol=1e-9)


def test_a_gross_outlier_is_gated_and_counted():
    """A fix 50 m off is refused: the filter goes on as if it had never arrived."""
    data = samples(T=12.0)
    nav, without = NavigationFilter(), NavigationFilter()
    for t, m, new in data:
        outlier = new["usbl_new"] and 10 < t < 11
        nav.step(t, {**m, "usbl_x": m["usbl_x"] + 50.0} if outlier else m, new)
        without.step(t, m, {**new, "usbl_new": new["usbl_new"] and not outlier})
    assert nav.rejected["usbl"] == 1 and without.rejected["usbl"] == 0
    assert nav.estimate() == without.estimate()


def test_a_confident_wrong_estimate_is_recovered_from_at_the_fifth_fix_refused_in_a_row():
    """A prior 20 m east of the truth with sigma 2 m: every fix is refused by the gate (a lock-out) until the fifth
    in a row, which becomes the position; from there the fixes are taken again. Without the reset
    (fix_reset_after = 0) the error stays; four outliers in a row stay refused."""
    prior = {"position_init_x": 40.0, "position_init_y": 20.0, "position_init_z": 0.0, "position_init_std": 2.0}
    data = samples(T=20.0)
    filters = {after: NavigationFilter(NavigationParameters(**prior, fix_reset_after=after)) for after in (5.0, 0.0)}
    fixes = []
    for t, m, new in data:
        for nav in filters.values():
            nav.step(t, m, new)
        if new["usbl_new"]:
            fixes.append((t, filters[5.0].rejected["usbl"], filters[5.0].position_resets))
    assert [rejected for _, rejected, _ in fixes[:5]] == [1, 2, 3, 4, 5] and fixes[4][2] == 1
    assert all(resets == 1 and rejected == 5 for _, rejected, resets in fixes[5:]), "later fixes are taken"
    error = {after: math.hypot(*(np.array(nav.estimate()[:2]) - truth(20.0)[:2])) for after, nav in filters.items()}
    assert error[5.0] < 3 * filters[5.0].standard_deviations()[0] < 1.0 and error[0.0] > 15.0
    outliers = NavigationFilter(NavigationParameters(**{**prior, "position_init_y": 0.0}))
    burst = 0
    for t, m, new in data:
        off = new["usbl_new"] and t > 10 and burst < 4  # the four fixes after t = 10 s, 50 m off
        burst += off
        outliers.step(t, {**m, "usbl_x": m["usbl_x"] + 50.0} if off else m, new)
    assert burst == 4 and outliers.rejected["usbl"] == 4 and outliers.position_resets == 0


def test_the_filter_initialises_itself_from_the_first_samples():
    """No prior worth the name (1 km): the attitude from the first AHRS sample, the position from the first fixes."""
    data = samples(T=5.0)
    nav = NavigationFilter()
    nav.step(*data[0])
    assert nav.estimate()[5] == data[0][1]["ahrs_psi"]
    for t, m, new in data[1:]:
        nav.step(t, m, new)
    e = np.array(nav.estimate()[:3]) - truth(5.0)[:3]
    std = np.array(nav.standard_deviations()[:3])
    assert np.all(std < 1.0) and np.all(np.abs(e) < 4 * std)


@pytest.mark.slow
def test_sigma_stays_bounded_and_honest_through_a_60_s_acoustic_outage():
    data = samples(T=100.0)
    nav = NavigationFilter()
    worst = 0.0
    for t, m, new in data:
        nav.step(t, m, {**new, "usbl_new": new["usbl_new"] and not 20.0 <= t < 80.0})
        if 20.0 <= t < 81.0:
            e = np.array(nav.estimate()[:2]) - truth(t)[:2]
            worst = max(worst, float(np.max(np.abs(e) / np.array(nav.standard_deviations()[:2]))))
        if math.isclose(t, 80.0):
            sigma_end = nav.standard_deviations()[:2]
    assert max(sigma_end) < 3.0 and worst < 4.0  # dead reckoning on DVL and IMU: metres, not diverging
    assert max(nav.standard_deviations()[:2]) < 0.5 * min(sigma_end)  # the fixes bring it back


def test_a_snapshot_is_not_changed_by_the_steps_after_it():
    """snapshot() holds copies of the state (an FMU state keeps the snapshot object itself): the steps after it,
    which change the filter's arrays and rewrite the history's entries since a delayed fix's ping, leave it as it
    was taken."""
    data = samples(params=SensorParameters(usbl_latency=1.0), T=20.0)
    nav = NavigationFilter()
    for t, m, new in data[:700]:
        nav.step(t, m, new)
    snapshot = nav.snapshot()
    taken = json.dumps(snapshot)
    for t, m, new in data[700:]:
        nav.step(t, m, new)
    assert list(nav.rejected_counts) != snapshot["rejected_counts"] or list(nav.nis_values) != snapshot["nis_values"]
    assert json.dumps(snapshot) == taken


def test_a_restored_filter_continues_bit_for_bit():
    """A filter restored from a JSON snapshot mid-run (its history of 5 s, 501 entries, past the ring's first
    capacity; acoustic fixes 1 s late, so each one rewrites 100 of them) gives the original's outputs and counts
    at every later step, and the same history."""
    data = samples(params=SensorParameters(usbl_latency=1.0), T=20.0)
    nav = NavigationFilter()
    for t, m, new in data[:900]:
        nav.step(t, m, new)
    assert len(nav.history()) == 501
    restored = NavigationFilter()
    restored.restore(json.loads(json.dumps(nav.snapshot())))
    assert restored.history() == nav.history()
    for t, m, new in data[900:]:
        nav.step(t, m, new, H)
        restored.step(t, m, new, H)
        assert restored.outputs() == nav.outputs() and restored.counts() == nav.counts()
    assert restored.history() == nav.history() and nav.counts()[3] == 0  # every fix taken
