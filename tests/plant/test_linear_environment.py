"""The linear model with the thruster lag (16 states) and with the current as an input: its blocks
against the equations, the FMU route against the model route, and `qauv linearize --thruster-lag`.

- Lag: F' = (F_c - F) / T puts -I/T and I/T in the lag rows of A and B, the thrust's former B in
  the body rows of A, and leaves the body block of A as it was.
- Current: nu' = f(nu - J1^T v_c) - omega x J1^T v_c, so d nu'/d v_c = -(d nu'/d nu1) J1^T - [S(omega) J1^T; 0]
  and the kinematic rows do not see v_c (they use the absolute velocity).
"""
import json

import numpy as np
import pytest

from qauv.cli import main
from qauv.cosim.engine.linearize_fmu import linearize_fmu
from qauv.plant import linear as lin
from qauv.plant.kinematics import J1
from qauv.studies.analysis.linear_report import QAUV_LAGGED_STATES

T = 0.2  # s, thruster time constant
H = 0.01  # s, the FMU's communication step
#: control.linearize's forward differences err by eps/2 |d2f|; the Coriolis products are bilinear with
#: coefficients m_i / m_j < 2.1, so on entries of unit-norm J1 columns the error stays below
FORWARD_DIFFERENCE = 2.1 * lin.LINEARIZE_EPS
NU = slice(6, 12)


@pytest.fixture(scope="module", params=[0.0, 0.1], ids=["cruise", "turn"])
def point(request):
    return request.param


def test_lag_blocks_are_the_lag_equation_around_the_ideal_model(point):
    ideal, _ = lin.linearize(yaw_rate=point)
    lagged, trim = lin.linearize(yaw_rate=point, T_thruster=T)
    assert lagged.A.shape == (16, 16) and list(lagged.state_labels[12:]) == ["F1_applied", "F2_applied",
                                                                             "F3_applied", "F4_applied"]
    np.testing.assert_allclose(lagged.A[:12, :12], ideal.A, rtol=0, atol=1e-12)
    np.testing.assert_allclose(lagged.A[:12, 12:], ideal.B, rtol=0, atol=1e-9)
    np.testing.assert_allclose(lagged.A[12:, :12], 0.0, atol=0)
    # a forward difference of (F_c - F) / T rounds F + eps to |F| 2^-52: an error of |F| 2^-52 / eps / T
    rounding = 2 * np.abs(trim.inputs).max() * np.finfo(float).eps / lin.LINEARIZE_EPS / T
    np.testing.assert_allclose(lagged.A[12:, 12:], -np.eye(4) / T, rtol=0, atol=rounding)
    np.testing.assert_allclose(lagged.B[:12], 0.0, atol=0)
    np.testing.assert_allclose(lagged.B[12:], np.eye(4) / T, rtol=0, atol=rounding)


def test_lag_adds_four_modes_at_minus_one_over_T_and_keeps_full_controllability(point):
    lagged, _ = lin.linearize(yaw_rate=point, T_thruster=T)
    ideal, _ = lin.linearize(yaw_rate=point)
    np.testing.assert_allclose(np.sort_complex(lagged.poles()),
                               np.sort_complex(np.concatenate([ideal.poles(), [-1 / T] * 4])), atol=1e-8)
    assert lin.controllability_rank(lagged) == lin.controllability_rank(ideal) + 4
    assert [lin.describe_direction(d, lin.NU_NAMES) for d in lin.unactuated_directions(lagged).T] == \
        [lin.describe_direction(d, lin.NU_NAMES) for d in lin.unactuated_directions(ideal).T]


def test_current_inputs_enter_as_minus_the_relative_velocity_derivative(point):
    linear, trim = lin.linearize(yaw_rate=point, current=True)
    assert list(linear.input_labels) == ["F1", "F2", "F3", "F4", "current_north", "current_east", "current_down"]
    x = trim.states
    R = np.array(J1(*x[3:6]))
    p, q, r = x[9:12]
    S = np.array([[0, -r, q], [r, 0, -p], [-q, p, 0]])
    expected = -linear.A[NU, 6:9] @ R.T
    expected[:3] -= S @ R.T
    np.testing.assert_allclose(linear.B[NU, 4:], expected, rtol=0, atol=FORWARD_DIFFERENCE)
    np.testing.assert_allclose(linear.B[:6, 4:], 0.0, atol=0)
    ideal, _ = lin.linearize(yaw_rate=point)
    np.testing.assert_array_equal(linear.A, ideal.A)
    np.testing.assert_array_equal(linear.B[:, :4], ideal.B)


def rk4_series(M, dt):
    """M - dt^4 M^5 / 120 + dt^5 M^6 / 144: what the RK4 step's logarithm gives (see tests/cosim/test_linear_fmu.py)."""
    power = np.linalg.matrix_power
    return M - dt**4 * power(M, 5) / 120 + dt**5 * power(M, 6) / 144


def test_fmu_route_with_lag_and_current_agrees_with_the_model(plant_fmu):
    """Tolerances as in tests/cosim/test_linear_fmu.py: A within the model's forward differences, B to rounding."""
    model, trim = lin.linearize(T_thruster=T, current=True)
    u0 = np.concatenate([trim.inputs, np.zeros(3)])
    _, continuous = linearize_fmu(plant_fmu, lin.operating_state(trim, T), u0, h=H, states=QAUV_LAGGED_STATES,
                                  inputs=list(model.input_labels), parameters={"T_thruster": T})
    n, m = model.nstates, model.ninputs
    expected = rk4_series(np.block([[model.A, model.B], [np.zeros((m, n + m))]]), H)
    assert np.abs(continuous.A - expected[:n, :n]).max() <= 1e-6
    assert np.abs(continuous.B[:, :4] - expected[:n, n:n + 4]).max() <= 1e-8
    # the current's columns: the model's come from forward differences too
    assert np.abs(continuous.B[:, 4:] - expected[:n, n + 4:]).max() <= FORWARD_DIFFERENCE


def test_linearize_command_with_thruster_lag(tmp_path, capsys):
    assert main(["linearize", "--thruster-lag", "0.2", "--current", "--out", str(tmp_path)]) == 0
    text = capsys.readouterr().out
    assert "thruster lag T = 0.2 s" in text and "controllability rank 16 of 16 (by thrust)" in text, text
    assert text.count("-5.0000 ") == 4, text
    data = json.loads((tmp_path / "linear.json").read_text())
    linear, _ = lin.linearize(T_thruster=0.2, current=True)
    assert data["T_thruster"] == 0.2 and data["states"] == list(linear.state_labels)
    assert data["inputs"][4:] == ["current_north", "current_east", "current_down"]
    np.testing.assert_array_equal(np.array(data["A"]), linear.A)


@pytest.mark.parametrize("value", ["-0.1", "nan", "inf"])
def test_a_thruster_lag_that_is_no_time_constant_is_refused_with_one_line(tmp_path, capsys, value):
    assert main(["linearize", "--thruster-lag", value, "--out", str(tmp_path)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and f"--thruster-lag {float(value)!r}: expected a time constant >= 0 s" in err, err
