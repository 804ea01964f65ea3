"""The FMUs' ModelStructure read back with fmpy, and what it declares checked against the FMUs' behaviour.

FMI 2.0: `dependencies` of an output lists the inputs it depends on at a
communication point ("" for none); of an initial unknown, the knowns of
Initialization Mode it is computed from (inputs and variables with
initial="exact", which are our parameters).
"""
import math

import pytest
from fmi_host import Slave
from fmpy import read_model_description

from qauv.plant import APPLIED_NAMES, STATE_NAMES


def knowns_of_initialization(model):
    """Inputs and variables whose `initial` is exact (explicitly, or the default of a parameter)."""
    return {v for v in model.modelVariables
            if v.causality == "input" or v.initial == "exact" or (v.causality == "parameter" and v.initial is None)}


@pytest.mark.parametrize("fmu", ["plant_fmu", "controller_fmu", "ocean_fmu"])
def test_outputs_depend_on_no_input_and_initial_unknowns_only_on_knowns(fmu, request):
    model = read_model_description(str(request.getfixturevalue(fmu)))
    outputs = [v for v in model.modelVariables if v.causality == "output"]
    assert [u.variable for u in model.outputs] == outputs
    # Model Exchange (the plant): a state output depends on its state, an applied thrust on its command
    expected = {v.name: [v.name] if v.name in STATE_NAMES and model.modelExchange else
                [v.name[:-len("_applied")]] if v.name in APPLIED_NAMES and model.modelExchange else []
                for v in outputs}
    assert {u.variable.name: [d.name for d in u.dependencies] for u in model.outputs} == expected
    derivatives = [d.variable for d in model.derivatives]
    assert [u.variable for u in model.initialUnknowns] == outputs + derivatives
    knowns = knowns_of_initialization(model)
    for unknown in model.initialUnknowns:
        assert unknown.dependencies is not None, f"{unknown.variable.name}: no dependencies attribute"
        strays = [v.name for v in unknown.dependencies if v not in knowns]
        assert not strays, f"{unknown.variable.name} depends on {strays}, which are not knowns of initialization"


def initial_outputs(unzipdir, parameters, inputs=None):
    """The outputs of a fresh instance right after initialization with `parameters` and `inputs`."""
    slave = Slave(unzipdir, "changed_knowns", parameters)
    try:
        slave.set(inputs or {})
        slave.initialize()
        names = [n for n, v in slave.variables.items() if v.causality == "output"]
        return dict(zip(names, slave.get(names)))
    finally:
        slave.free()


def changed_parameters(model, chosen):
    """Every parameter not in `chosen` moved off its start (Reals by 10 %, plus 0.05; Integers to 2)."""
    return {v.name: 1.1 * float(v.start) + 0.05 if v.type == "Real" else 2 for v in model.modelVariables
            if v.causality == "parameter" and v.name not in chosen}


def test_plant_initial_unknowns_come_from_their_listed_knowns_only(plant_fmu, plant_dir):
    """Every known changed: each state output is its listed `<state>_init`, each applied thrust its lag's start.
    (The derivatives, initial unknowns of Model Exchange, are declared on every input and parameter.)"""
    model = read_model_description(str(plant_fmu))
    listed = {u.variable.name: [v.name for v in u.dependencies] for u in model.initialUnknowns
              if u.variable.causality == "output"}
    assert listed == {n: [f"{n}_init"] for n in STATE_NAMES + APPLIED_NAMES}
    initial = {f"{n}_init": 0.1 * (k + 1) for k, n in enumerate(STATE_NAMES + APPLIED_NAMES)}
    values = initial_outputs(plant_dir, {**initial, **changed_parameters(model, initial)},
                             {f"F{i}": 7.0 * i for i in range(1, 5)})
    assert values == {n: initial[f"{n}_init"] for n in STATE_NAMES + APPLIED_NAMES}


def test_ocean_initial_unknowns_depend_on_the_listed_parameters_only(ocean_fmu, ocean_dir):
    """Changing every unlisted parameter leaves the initial current as it is; changing a listed one moves it."""
    model = read_model_description(str(ocean_fmu))
    listed = {u.variable.name: {v.name for v in u.dependencies} for u in model.initialUnknowns}
    knowns = set.union(*listed.values())
    assert all(names == knowns for names in listed.values())
    base = {"V_c_mean": 0.5, "beta_c_mean": 0.3, "alpha_c": 0.1}
    unlisted = {"V_c_std": 0.2, "V_c_tau": 50.0, "V_c_min": 0.1, "V_c_max": 1.5, "beta_c_std": 0.1,
                "beta_c_tau": 50.0, "seed": 3}
    parameters = {v.name for v in model.modelVariables if v.causality == "parameter"}
    assert set(base) | set(unlisted) == parameters
    reference = initial_outputs(ocean_dir, base)
    assert initial_outputs(ocean_dir, {**base, **{n: v for n, v in unlisted.items() if n not in knowns}}) == reference
    for name in sorted(knowns):
        moved = {**base, name: 1.2 * {**base, **unlisted}[name]}
        assert initial_outputs(ocean_dir, moved) != reference, f"{name} is listed but does not act"


@pytest.mark.parametrize("fmu, inputs, changed", [
    ("plant_dir", {f"F{i}": 10.0 for i in range(1, 5)}, {f"F{i}": -30.0 for i in range(1, 5)}),
    ("controller_dir", {"x": 40.0, "psi": math.pi / 2}, {"x": 41.0, "y": 2.0, "z": 1.0, "psi": 1.0, "u": 0.5}),
])
def test_outputs_change_only_in_do_step(fmu, inputs, changed, request):
    """Inputs set after a step leave every output as it was until the next fmi2DoStep (no feedthrough)."""
    unzipdir = request.getfixturevalue(fmu)
    slave = Slave(unzipdir, f"feedthrough_{fmu}")
    try:
        outputs = [n for n, v in slave.variables.items() if v.causality == "output"]
        slave.set(inputs)
        slave.initialize()
        slave.step(0.0, 0.01)
        before = slave.get(outputs)
        slave.set(changed)
        assert slave.get(outputs) == before, "an output changed when an input was set"
        slave.step(0.01, 0.01)
        after_step = slave.get(outputs)
    finally:
        slave.free()
    assert after_step != before, "the test cannot see the inputs act at all"
