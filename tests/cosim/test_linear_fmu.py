"""The FMU-level linearisation agrees with the model-level one.

Over one communication step h the FMU applies n RK4 substeps of dt = h/n, so
log(R(A dt)^n)/h = A - dt^4 A^5/120 + dt^5 A^6/144 + O(dt^6 |A|^7) (R the RK4
polynomial; the same series in the augmented matrix [[A, B], [0, 0]] gives the
B block with A^4 B and A^5 B). The test compares the FMU's continuous-time
equivalent with the model's A and B carried through that series, so that the
tolerance is what the finite differences leave:
- A: 1e-6. control.linearize's forward differences (eps = 1e-6) err by
  eps/2 |d2f| = 5e-7 at A[x, theta] (d2 xdot / d theta2 = -U, U = 1 m/s); the
  FMU's central differences (delta = 1e-5 max(1, |x|)) leave ~1e-8 after the
  division by h; the O(dt^6 |A|^7) rest is < 1e-8 at h = 0.01 s.
- B: 1e-8. Both B are exact up to rounding: ~1e-16 |x(h)| / delta / h ~ 1e-9.
"""
import numpy as np
import pytest

from qauv.cosim.engine.linearize_fmu import FmuLinearizationError, linearize_fmu
from qauv.plant import linear as lin
from qauv.studies.analysis.linear_report import QAUV_STATES

H = 0.01  # s, the FMU's default communication step


@pytest.fixture(scope="module")
def model():
    return lin.linearize(speed=1.0, depth=10.0, yaw_rate=0.0)


def rk4_series(M, dt):
    """M - dt^4 M^5 / 120 + dt^5 M^6 / 144: what the RK4 step's logarithm gives for M."""
    power = np.linalg.matrix_power
    return M - dt**4 * power(M, 5) / 120 + dt**5 * power(M, 6) / 144


@pytest.mark.parametrize("n_substeps", [1, 4])
def test_fmu_and_model_linearizations_agree(plant_fmu, model, n_substeps):
    linear, point = model
    discrete, continuous = linearize_fmu(plant_fmu, point.states, point.inputs, h=H, states=QAUV_STATES,
                                         inputs=lin.INPUT_NAMES, parameters={"n_substeps": n_substeps})
    assert discrete.dt == H and list(continuous.state_labels) == list(linear.state_labels)
    n = linear.nstates
    augmented = np.block([[linear.A, linear.B], [np.zeros((4, n + 4))]])
    expected = rk4_series(augmented, H / n_substeps)
    dA = np.abs(continuous.A - expected[:n, :n])
    dB = np.abs(continuous.B - expected[:n, n:])
    worst = np.unravel_index(dA.argmax(), dA.shape)
    assert dA.max() <= 1e-6, (f"A differs by {dA.max():.2e} at ({linear.state_labels[worst[0]]}, "
                              f"{linear.state_labels[worst[1]]}), expected <= 1e-6")
    assert dB.max() <= 1e-8, f"B differs by {dB.max():.2e}, expected <= 1e-8"
    np.testing.assert_array_equal(continuous.C, np.eye(n))


def test_without_get_set_state_the_inputs_are_perturbed_by_reinitialisation(plant_fmu, model, monkeypatch):
    """Both routes give the same matrices; the calls show which route ran.

    Central differences take two steps per column: 2 x 12 from re-initialised states for Ad
    and 2 x 4 from the trim for Bd, which restore the trim by fmi2SetFMUstate when the FMU
    offers it and by re-initialisation (fmi2Reset) when it does not.
    """
    import fmpy
    from fmpy.fmi2 import FMU2Slave

    calls = {}
    for name in ("reset", "getFMUstate", "setFMUstate"):
        def counted(self, *args, _name=name, _original=getattr(FMU2Slave, name)):
            calls[_name] = calls.get(_name, 0) + 1
            return _original(self, *args)
        monkeypatch.setattr(FMU2Slave, name, counted)
    _, point = model
    n, m = len(point.states), len(point.inputs)
    with_state, _ = linearize_fmu(plant_fmu, point.states, point.inputs, h=H, states=QAUV_STATES,
                                  inputs=lin.INPUT_NAMES)
    assert calls == {"getFMUstate": 1, "setFMUstate": 2 * m, "reset": 2 * n}, calls
    read = fmpy.read_model_description

    def without_get_set(*args, **kwargs):
        description = read(*args, **kwargs)
        description.coSimulation.canGetAndSetFMUstate = False
        return description

    monkeypatch.setattr(fmpy, "read_model_description", without_get_set)
    calls.clear()
    reinitialised, _ = linearize_fmu(plant_fmu, point.states, point.inputs, h=H, states=QAUV_STATES,
                                  inputs=lin.INPUT_NAMES)
    assert calls == {"reset": 2 * m + 2 * n}, calls
    np.testing.assert_array_equal(reinitialised.B, with_state.B)
    np.testing.assert_array_equal(reinitialised.A, with_state.A)


def test_a_mapping_to_a_missing_variable_is_named(plant_fmu, model):
    _, point = model
    states = dict(QAUV_STATES, z=("z", "depth_init"))
    with pytest.raises(FmuLinearizationError, match="variable 'depth_init' is missing, expected a parameter"):
        linearize_fmu(plant_fmu, point.states, point.inputs, h=H, states=states, inputs=lin.INPUT_NAMES)


def test_a_mapping_to_the_wrong_output_is_caught_at_initialisation(plant_fmu, model):
    _, point = model
    states = dict(QAUV_STATES, z=("x", "z_init"))  # z = 10 m is read from output x = 0 m
    with pytest.raises(FmuLinearizationError, match=r"state z: output x = 0.0 with z_init = 10.0"):
        linearize_fmu(plant_fmu, point.states, point.inputs, h=H, states=states, inputs=lin.INPUT_NAMES)
