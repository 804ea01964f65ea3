"""The linearised closed loop and its loop-at-a-time margins (studies/analysis/margins.py, docs/linearization.md).

Checked by routes independent of python-control's margin search: the loop's
eigenvalues with a gain inserted in the broken loop (they reach the unit circle
at the gain margin), and the nonlinear loop's own response to a small
perturbation against the linear prediction.
"""
import json
import math

import control
import numpy as np
import pytest

from qauv.cli import main
from qauv.controller import ControllerGains, ReferenceParameters, Tracker
from qauv.plant import PlantSimulator
from qauv.studies.analysis.closed_loop_linear import at_same_point, closed_loop, linearize_loop, steady_motion
from qauv.studies.analysis.margins import (
    CHANNELS,
    INPUT_CHANNELS,
    channel_margins,
    closed_loop_poles,
    input_channel_margins,
)

T0 = 150.0  # s: the spiral's turn has settled (SETTLE_TOLERANCE)


@pytest.fixture(scope="module")
def turn():
    """Type 4 settled on the paper's spiral turn."""
    return steady_motion(ControllerGains(controller_type=4), ReferenceParameters(), t0=T0)


def loop(motion, controller_type=4, T_thruster=0.0, **gains):
    point = at_same_point(motion, T_thruster, ControllerGains(controller_type=controller_type, **gains))
    return point, *linearize_loop(point)


def largest_pole_with_gain(plant, controller, signal, k):
    """Largest closed-loop pole modulus with the controller's input `signal` scaled by k."""
    i = list(controller.input_labels).index(signal)
    B, D = controller.B.copy(), controller.D.copy()
    B[:, i] *= k
    D[:, i] *= k
    scaled = control.ss(controller.A, B, controller.C, D, dt=controller.dt)
    return np.abs(np.linalg.eigvals(closed_loop(plant, scaled).A)).max()


def largest_pole_with_input_gain(plant, controller, T, channel, k):
    """Largest closed-loop pole modulus with the plant input's channel of Fbar (F = T Fbar) scaled by k."""
    S = np.eye(4)
    S[channel, channel] = k
    M = np.array(T) @ S @ np.linalg.inv(np.array(T))
    scaled = control.ss(controller.A, controller.B, M @ controller.C, M @ controller.D, dt=controller.dt)
    return np.abs(np.linalg.eigvals(closed_loop(plant, scaled).A)).max()


def assert_unstable_just_beyond(gm, largest_pole):
    """largest_pole(k) < 1 3 % inside the gain margin gm (a factor, above or below 1), > 1 3 % beyond it."""
    inside, beyond = (gm / 1.03, gm * 1.03) if gm > 1 else (gm * 1.03, gm / 1.03)
    assert largest_pole(inside) < 1.0 < largest_pole(beyond), gm


@pytest.mark.slow
@pytest.mark.parametrize(("controller_type", "gains"), [(3, {}), (4, {"T_v4": 1e-6}), (4, {})])
def test_the_loop_turns_unstable_at_each_channels_gain_margin(turn, controller_type, gains):
    """Inside the gain margin the eigenvalues stay in the unit circle, 3 % beyond it one leaves: each loop
    broken at its measurement and at the plant input."""
    point, plant, controller = loop(turn, controller_type, **gains)
    assert closed_loop_poles(plant, controller)[1] < 1.0
    T = point.plant.vehicle.T
    for channel, m in channel_margins(plant, controller).items():
        if math.isfinite(m["gain_margin"]):
            assert_unstable_just_beyond(m["gain_margin"],
                                        lambda k, signal=CHANNELS[channel]: largest_pole_with_gain(plant, controller,
                                                                                                   signal, k))
    for channel, m in input_channel_margins(plant, controller, T).items():
        if math.isfinite(m["gain_margin"]):
            assert_unstable_just_beyond(m["gain_margin"], lambda k, j=INPUT_CHANNELS[channel]: (
                largest_pole_with_input_gain(plant, controller, T, j, k)))


@pytest.mark.slow
def test_the_linear_loop_predicts_the_nonlinear_loops_response_to_a_small_perturbation(turn):
    """A yaw-rate kick of 1e-4 rad/s, 2 s of the nonlinear loop against A^k (the attitude and body velocities)."""
    point, plant, controller = loop(turn)
    A = closed_loop(plant, controller).A
    kick = np.zeros(A.shape[0])
    kick[11] = 1e-4
    steps = 200

    def nonlinear(delta):
        sim = PlantSimulator(point.plant.vehicle, tuple(np.array(point.plant.state) + delta), point.plant.n_substeps)
        tracker = Tracker(point.tracker.gains, point.tracker.vehicle, point.reference)
        tracker.restore(json.loads(json.dumps(point.tracker.snapshot())))
        for k in range(steps):
            t = point.t0 + k * point.step
            sample = tracker.sample(t, sim.state)
            tracker.advance(sample, point.step)
            sim.step(sample.outputs[:4], point.step, t)
        return np.array(sim.state)

    actual = nonlinear(kick[:12]) - nonlinear(np.zeros(12))
    predicted = np.linalg.matrix_power(A, steps) @ kick
    body = slice(3, 12)  # phi, theta, psi and the body velocities: unchanged by the turning frame
    assert np.abs(actual[body]).max() > 1e-6  # the kick has not died out
    np.testing.assert_allclose(actual[body], predicted[body], atol=2e-3 * np.abs(predicted[body]).max())


@pytest.mark.slow
@pytest.mark.parametrize(("T_thruster", "T_lag"), [(0.35, 0.0), (0.35, 0.35), (0.35, 0.7), (0.15, None),
                                                   (0.45, None), (0.0, 0.35)])
def test_the_loop_is_stable_for_any_assumed_lag_up_to_twice_the_true_one(turn, T_thruster, T_lag):
    """docs/model.md §11: T_lag in [0, 2 T] and T in [0, 0.5 s] with the default T_lag (points of no study)."""
    _, plant, controller = loop(turn, T_thruster=T_thruster, **({} if T_lag is None else {"T_lag": T_lag}))
    assert closed_loop_poles(plant, controller)[1] < 1.0


@pytest.mark.slow
def test_margins_command_writes_every_channel_and_the_yaw_loop_has_its_margin(tmp_path, capsys):
    """Type 4's yaw loop broken at the plant input (its measurement r also feeds the pose filter), and the
    thrust noise of the white-noise table within the 1-N budget its pose filter was designed to."""
    assert main(["margins", "--type", "4", "--t0", str(T0), "--out", str(tmp_path)]) == 0
    data = json.loads((tmp_path / "margins.json").read_text())
    assert set(data["channels"]) == set(CHANNELS) and data["largest_pole_modulus"] < 1.0
    assert set(data["input_channels"]) == set(INPUT_CHANNELS) and len(data["noise_gains"]) == 12
    assert max(data["white_noise_command_rms_N"]) < 1.0
    yaw = data["input_channels"]["yaw"]
    assert yaw["phase_margin_deg"] == "inf" or yaw["phase_margin_deg"] >= 45.0, yaw
    assert yaw["gain_margin_db"] >= 6.0, yaw
    for plot in ("nyquist.png", "bode.png", "nyquist_input.png", "bode_input.png"):
        assert (tmp_path / plot).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n", plot
    assert "yaw" in capsys.readouterr().out


@pytest.mark.parametrize(("arguments", "start"), [(["--type", "5"], "qauv margins: --type 5"),
                                                  (["--t0", "20"], "qauv margins: the closed loop has not settled"),
                                                  (["--motion", "hover"], "qauv margins: motion = 'hover'")])
def test_bad_input_is_one_line_and_exit_code_2(tmp_path, capsys, arguments, start):
    assert main(["margins", *arguments, "--out", str(tmp_path / "m")]) == 2
    error = capsys.readouterr().err
    assert error.startswith(start) and error.count("\n") == 1, error
    assert not (tmp_path / "m").exists()


@pytest.mark.slow
@pytest.mark.parametrize(("controller_type", "k_phi", "k_p"), [(3, 4.0, 4.0), (3, 2.0, 4.0), (1, 3.0, 3.0)])
def test_the_roll_channels_gain_margin_at_the_input_is_where_the_cancelled_restoring_moment_wins(turn, controller_type,
                                                                                               k_phi, k_p):
    """The law cancels BG_z W sin(phi) and holds the roll with the stiffness 1 + k_p k_phi (N m/rad) of its own
    gains; a roll moment k times stronger leaves the static stiffness k (1 + k_p k_phi) - (k - 1) BG_z W, zero at
    k = BG_z W / (BG_z W - 1 - k_p k_phi): the gain margin at zero frequency, within 2 %."""
    point, plant, controller = loop(turn, controller_type, k_phi=k_phi, k_p=k_p)
    margins = input_channel_margins(plant, controller, point.plant.vehicle.T)["roll"]
    restoring = point.plant.vehicle.BGzW
    assert margins["phase_crossover_rad_s"] == 0.0
    assert margins["gain_margin"] == pytest.approx(restoring / (restoring - 1.0 - k_p * k_phi), rel=0.02)
