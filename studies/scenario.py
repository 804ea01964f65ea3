"""The paper's closed loop as a System: plant and controller from the FMU folder, docs/model.md §6 scenario.

The FMU folder is `fmu_folder()` (qauv.fmus.packaging.cache: --fmu-dir, QAUV_FMU_DIR or
the user cache). Instance `plant` (QAUVPlant.fmu) starts on the spiral at eta1 = (40, 0, 0) m,
heading along it (psi = pi/2 rad), at rest; instance `controller`
(QAUVController.fmu) tracks the spiral of eq. (52) with its default
(Table 1) gains and Type 3. They connect by name; Gauss-Seidel with the
controller first: F_c(t) drives the plant over [t, t + h]. 600 s at 0.01 s.
With an ocean, instance `ocean` (OceanCurrent.fmu) feeds the plant's
current inputs by name and steps first (as in the sweeps): over [t, t + h] the
plant sees the current the ocean sampled at t + h. With sensing, instances
`sensors` (QAUVSensors.fmu) and `navigation` (QAUVNavigation.fmu) come between
plant and controller, which takes the filter's estimate (docs/sensing.md §5).
"""
from __future__ import annotations

import math

from qauv.controller.references import REFERENCE_EXTERNAL, REFERENCE_NAMES, REFERENCE_SPIRAL, ReferenceParameters
from qauv.controller.tracker import OUTPUTS
from qauv.cosim.engine.system import Component, Connection, System
from qauv.errors import ConfigurationError
from qauv.fmus.packaging.cache import fmu_dir as package_fmu_dir
from qauv.navigation import FLAG_INPUTS, MEASUREMENT_INPUTS
from qauv.plant import CURRENT_NAMES, STATE_NAMES

TYPE_CHECKING = False  # typing.TYPE_CHECKING without loading typing; pyright and ruff take it as True
if TYPE_CHECKING:
    from collections.abc import Mapping
    from pathlib import Path

    from qauv.controller.trajectories import Trajectory
    from qauv.cosim.engine.plan import Plan

#: The instances of the paper's closed loop and the model identifier of the FMU each runs.
FMUS = {"ocean": "OceanCurrent", "plant": "QAUVPlant", "controller": "QAUVController", "sensors": "QAUVSensors",
        "navigation": "QAUVNavigation"}
#: docs/model.md §6 (a choice): on the spiral at t = 0, heading along it, at rest (plant parameters).
INITIAL_STATE = {"x_init": 40.0, "y_init": 0.0, "z_init": 0.0, "psi_init": math.pi / 2}
#: White noise (standard deviation per step, m and rad) on the controller's inputs that Type 4 is to hold the
#: spiral under with no filter in front of it: 1 cm on x and y, 3 mm on z, 0.2 deg on psi (docs/sensing.md §7).
WHITE_NOISE = {"x": 0.01, "y": 0.01, "z": 0.003, "psi": math.radians(0.2)}


def fmu_folder(fmu_dir: str | Path | None = None) -> Path:
    """The folder of the paper's FMUs: `fmu_dir` if given, else --fmu-dir / QAUV_FMU_DIR, else the user cache.

    Parameters
    ----------
    fmu_dir : str or pathlib.Path, optional

    Returns
    -------
    pathlib.Path
        See qauv.fmus.packaging.cache.fmu_dir.
    """
    return package_fmu_dir(fmu_dir)


def paper_fmu(instance: str, fmu_dir: str | Path | None = None) -> Path:
    """The FMU file of the paper's instance `instance` ("plant", "controller", "ocean") in fmu_folder(fmu_dir)."""
    return fmu_folder(fmu_dir) / f"{FMUS[instance]}.fmu"


def paper_system(controller: Mapping[str, object] | None = None, fmu_dir: str | Path | None = None,
                 stop_time: float = 600.0, step: float = 0.01, ocean: Mapping[str, object] | None = None,
                 sensing: Mapping[str, object] | None = None) -> System:
    """The System of the paper's Section 5; `controller`: controller parameters to set, by FMU name.

    fmu_dir: the folder of the FMUs (default: fmu_folder()). ocean: None for
    still water (the paper), else the OceanCurrent parameters to set ({} for
    its defaults) to add the instance `ocean`. sensing: None (the controller
    takes the plant's states), else the QAUVSensors parameters to set ({} for
    the default suite, qauv.sensors.SUITES) to add the instances `sensors` and
    `navigation` (the filter's prior: the initial position, `navigation_prior`);
    order [ocean,] controller, plant, sensors, navigation, so that the sensors
    sample the plant's state at t + h and the controller's command at t comes
    from the filter's estimate at t.
    """
    settings = {"plant": dict(INITIAL_STATE), "controller": dict(controller or {}),
                "ocean": None if ocean is None else dict(ocean),
                "sensors": None if sensing is None else {"communication_step": step, **sensing},
                "navigation": None if sensing is None else navigation_prior(INITIAL_STATE)}
    components = [Component(name, paper_fmu(name, fmu_dir), settings[name]) for name in FMUS
                  if settings[name] is not None]
    order = ["ocean", "controller", "plant"][ocean is None:]
    order += ["sensors", "navigation"] if sensing is not None else []
    return System(components=components, start_time=0.0, stop_time=stop_time, step=step, coupling="gauss-seidel",
                  order=order, connections=None if sensing is None else sensing_connections(ocean is not None))


def navigation_prior(initial_state: Mapping[str, float], std: float = 2.0) -> dict[str, float]:
    """QAUVNavigation parameters of a prior at the plant's initial position, `std` m per axis (a surface fix).

    initial_state: {name: value} of the plant's *_init parameters (x_init, y_init, z_init in m).
    """
    return {"position_init_x": initial_state.get("x_init", 0.0), "position_init_y": initial_state.get("y_init", 0.0),
            "position_init_z": initial_state.get("z_init", 0.0), "position_init_std": std}


def sensing_connections(ocean: bool = False) -> list[Connection]:
    """The connections of the sensing loop: plant -> sensors -> navigation -> controller -> plant, by name.

    The filter's estimate, not the plant's states, feeds the controller; with `ocean`, the ocean's current
    feeds the plant. A list of Connection.
    """
    links = [("plant", n, "sensors") for n in STATE_NAMES]
    links += [("sensors", n, "navigation")
              for n in (*(n for n, _ in MEASUREMENT_INPUTS), *FLAG_INPUTS)]
    links += [("navigation", n, "controller") for n in STATE_NAMES]
    links += [("controller", f"F{i}", "plant") for i in range(1, 5)]
    links += [("ocean", n, "plant") for n in CURRENT_NAMES] if ocean else []
    return [Connection(source, name, target, name) for source, name, target in links]


#: The variables (name: causality) by which a system's instance is recognised as our plant or controller.
PLANT_INTERFACE = {**{f"F{i}": "input" for i in range(1, 5)}, **{s: "output" for s in STATE_NAMES},
                   **{f"F{i}_applied": "output" for i in range(1, 5)}, "F_min": "parameter", "F_max": "parameter"}
CONTROLLER_INTERFACE = {**{s: "input" for s in STATE_NAMES}, **{name: "output" for name, _, _ in OUTPUTS}}


def interface_mismatch(plan: Plan, name: str, interface: Mapping[str, str], what: str) -> str | None:
    """None when instance `name` of the Plan has every Real variable of `interface`; else why not (one line)."""
    if name not in [i.name for i in plan.instances]:
        return f"no instance {name!r} ({what})"
    variables = plan.instance(name).variables
    missing = [n for n, causality in interface.items()
               if n not in variables or variables[n].causality != causality or variables[n].type != "Real"]
    if missing:
        return (f"instance {name!r} is not {what}: it lacks the Real {interface[missing[0]]} {missing[0]}"
                + (f" and {len(missing) - 1} more" if len(missing) > 1 else ""))
    return None


def scenario_reference(plan: Plan) -> Trajectory:
    """The scenario's reference trajectory of a Plan: t (s) -> (x_d, y_d, z_d, x_d_dot, y_d_dot, z_d_dot), m and m/s.

    The paper's spiral (eq. (52), the defaults of controller.references), with
    each reference parameter (`reference`, `ref_*`) that the system sets on
    instance `controller`, so that a study of our controller's trajectories
    measures against the one it tracked (docs/controllers.md §2). The defaults
    are this package's, not read back from a model description, whose decimal
    start values need not be the same doubles. ConfigurationError for the
    external reference, which the study does not know, and for a parameter
    of another type than our controller's (reference Integer, ref_* Real).
    """
    names = [i.name for i in plan.instances]
    settings = plan.instance("controller").parameters if "controller" in names else []
    values = {v.name: value for v, value in settings if v.name in REFERENCE_NAMES}
    reference = values.pop("reference", REFERENCE_SPIRAL)
    if isinstance(reference, bool) or not isinstance(reference, int):
        raise ConfigurationError(f"controller.reference = {reference!r}: expected an Integer")
    parameters = ReferenceParameters(reference, **{n: _number(f"controller.{n}", value) for n, value in values.items()})
    if parameters.reference == REFERENCE_EXTERNAL:
        raise ConfigurationError(f"controller.reference = {REFERENCE_EXTERNAL} (external): the metrics need the "
                                 "scenario's trajectory, which an external reference does not give")
    trajectory = parameters.validate().trajectory()
    assert trajectory is not None  # only the external reference, refused above, has none
    return trajectory


def thrust_limits(plan: Plan) -> tuple[float, float]:
    """(F_min, F_max) in N of the instance `plant` of a Plan; ConfigurationError when there is no such instance,
    when it has no parameter F_min or F_max, or when they are not numbers."""
    if "plant" not in [i.name for i in plan.instances]:
        raise ConfigurationError("no instance 'plant': the thrust limits F_min, F_max are the plant's")
    plant = plan.instance("plant")
    missing = [n for n in ("F_min", "F_max") if n not in plant.variables]
    if missing:
        raise ConfigurationError(f"instance 'plant' has no variable {missing[0]}: the thrust limits F_min, F_max "
                                 "are the plant's")
    F_min, F_max = (_number(f"plant.{n}", plant.parameter_value(n)) for n in ("F_min", "F_max"))
    return F_min, F_max


def _number(name: str, value: float | int | bool | str) -> float:
    """The value of the Real (or Integer) parameter `name`; ConfigurationError for a Boolean or String one."""
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise ConfigurationError(f"{name} = {value!r}: expected a number")
    return value
