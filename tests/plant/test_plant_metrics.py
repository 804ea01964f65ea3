"""The sweep metrics measured on the plant against the scenario's reference (docs/controllers.md §2) equal
those computed from our controller's own errors e_x, e_y, e_z, once the controller's one-row delay under
the master's coupling is accounted for."""
import numpy as np
import pytest

from qauv.controller.references import ReferenceParameters
from qauv.cosim.engine.master import Master
from qauv.cosim.engine.plan import make_plan
from qauv.cosim.engine.results import Result
from qauv.errors import ConfigurationError
from qauv.studies.metrics import case_metrics, position_errors
from qauv.studies.scenario import paper_system, scenario_reference

STOP, T_STEADY = 20.0, 10.0  # s


@pytest.fixture(scope="module", params=["gauss-seidel", "jacobi"])
def run(request, plant_fmu, controller_fmu):
    system = paper_system(fmu_dir=plant_fmu.parent, stop_time=STOP)
    system.coupling = request.param
    plan = make_plan(system)
    return plan, Master(plan).run(None).result


def controller_errors(result):
    return np.column_stack([result[f"controller.e_{axis}"] for axis in "xyz"])


def test_the_controllers_errors_of_row_k_plus_1_are_the_plants_of_row_k(run):
    """The controller outputs over [t_k, t_(k+1)] what it sampled at t_k: its e of row k + 1 is x(t_k) - x_d(t_k);
    row 0 holds its sample at initialization, at t_0."""
    plan, result = run
    plant = position_errors(result, scenario_reference(plan))
    controller = controller_errors(result)
    np.testing.assert_allclose(controller[1:], plant[:-1], rtol=0, atol=1e-12)
    np.testing.assert_allclose(controller[0], plant[0], rtol=0, atol=1e-12)
    assert np.abs(controller[1:] - plant[1:]).max() > 1e-3  # the rows do differ: the delay is real


def test_plant_metrics_equal_those_of_the_controllers_errors_at_the_same_times(run):
    """Today's formulas on the controller's e (each row moved to the time it was sampled at) against the plant's
    metrics over the same times t_0 .. t_(N-1)."""
    plan, result = run
    last = Result(result.names, result.units, result.data[:-1])  # t_0 .. t_(N-1): the times e was sampled at
    plant = case_metrics(last, T_STEADY, -40.0, 40.0, scenario_reference(plan))
    e = controller_errors(result)[1:]
    norm = np.linalg.norm(e, axis=1)
    steady = norm[last.time >= T_STEADY]
    today = {"max_error": norm.max(), "steady_error": steady.mean(), "max_steady_error": steady.max(),
             **{f"max_abs_e_{axis}": value for axis, value in zip("xyz", np.abs(e).max(axis=0))}}
    for metric, value in today.items():
        assert plant[metric] == pytest.approx(value, rel=0, abs=1e-12), metric


def test_the_reference_is_the_controllers_own_trajectory(plant_fmu, controller_fmu):
    system = paper_system(fmu_dir=plant_fmu.parent, controller={"reference": 2, "ref_speed": 0.7, "ref_heading": 1.0})
    reference = scenario_reference(make_plan(system))
    assert reference(10.0) == ReferenceParameters(reference=2, ref_speed=0.7, ref_heading=1.0).trajectory()(10.0)
    assert scenario_reference(make_plan(paper_system(fmu_dir=plant_fmu.parent)))(3.0) == \
        ReferenceParameters().trajectory()(3.0)
    external = paper_system(fmu_dir=plant_fmu.parent, controller={"reference": 4})
    with pytest.raises(ConfigurationError, match="controller.reference = 4"):
        scenario_reference(make_plan(external))
