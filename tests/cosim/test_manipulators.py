"""Manipulators (qauv.cosim.engine.manipulators): a user's own feeds an unconnected input and sets start values as
the plan's own input tables and settings do, and inputs it may not feed are refused before anything runs."""
import numpy as np
import pytest

from qauv.cosim.engine.manipulators import Manipulator
from qauv.cosim.engine.master import Master
from qauv.cosim.engine.plan import make_plan
from qauv.cosim.engine.system import Component, System
from qauv.errors import ConfigurationError
from qauv.studies.scenario import paper_system

H = 0.01
STOP = 2.0


class Thrust(Manipulator):
    """F1 and F3 of instance `vehicle`: a ramp and a sine (N), read at each communication point; and a start value."""

    def __init__(self, start_values=()):
        self.given = list(start_values)

    def inputs(self):
        return [("vehicle", "F1"), ("vehicle", "F3")]

    def values(self, times):
        return [2.0 * times, 5.0 * np.sin(times)]

    def start_values(self, instance, stage):
        return self.given if instance == "vehicle" and stage == "parameter" else ()


def plant_alone(fmu, **component):
    return System([Component("vehicle", fmu, **component)], stop_time=STOP, step=H)


def test_a_manipulator_feeds_an_input_as_an_input_table_of_its_values_does(plant_fmu, tmp_path):
    """Two routes to the same rows: the table holds the manipulator's values at every communication point
    ("hold"), so the FMU sees the same inputs at the same times: the results agree bit for bit, and they move."""
    times = np.arange(0.0, STOP + H / 2, H)
    table = tmp_path / "thrust.csv"
    rows = np.column_stack([times, *Thrust().values(times)])
    np.savetxt(table, rows, delimiter=",", header="time,F1,F3", comments="", fmt="%.17g")
    by_table = Master(make_plan(plant_alone(plant_fmu, input_table=table, interpolation="hold"))).run(None).result
    by_manipulator = Master(make_plan(plant_alone(plant_fmu)), manipulators=[Thrust()]).run(None).result
    assert by_table.names == by_manipulator.names
    assert np.array_equal(by_table.data, by_manipulator.data)
    assert abs(by_manipulator["vehicle.u"][-1]) > 1e-3, "the thrust moved nothing: the test would show nothing"


def test_a_manipulators_start_value_is_a_setting(plant_fmu):
    """A parameter given by a manipulator's start_values is the same run as the same value in the plan."""
    plan = make_plan(plant_alone(plant_fmu))
    variable = plan.instance("vehicle").variables["z_init"]
    manipulated = Master(plan, manipulators=[Thrust([(variable, 7.5)])]).run(None).result
    set_ = Master(make_plan(plant_alone(plant_fmu, parameters={"z_init": 7.5})), manipulators=[Thrust()]).run(None)
    assert manipulated["vehicle.z"][0] == 7.5
    assert np.array_equal(manipulated.data, set_.result.data)


class Feeds(Manipulator):
    def __init__(self, *pairs):
        self.pairs = pairs

    def inputs(self):
        return self.pairs


@pytest.mark.parametrize(("pairs", "why"), [
    ((("nobody", "F1"),), "no instance 'nobody'"),
    ((("plant", "nothing"),), "plant has no input 'nothing'"),
    ((("plant", "z_init"),), "plant has no input 'z_init'"),  # a parameter, not an input
    ((("plant", "F1"),), "the input is connected"),
    ((("controller", "x"), ("controller", "x")), "already fed"),
])
def test_an_input_a_manipulator_cannot_feed_is_refused_naming_it(plant_fmu, controller_fmu, pairs, why):
    plan = make_plan(paper_system(fmu_dir=plant_fmu.parent, stop_time=0.1))
    if why == "already fed":  # the controller's x is connected in the paper's loop: feed a system without it
        plan = make_plan(System([Component("controller", controller_fmu)], stop_time=0.1, step=H))
    with pytest.raises(ConfigurationError, match=why) as refused:
        Master(plan, manipulators=[Feeds(*pairs)])
    assert f"input {pairs[0][0]}.{pairs[0][1]}" in str(refused.value)
