"""A co-simulated system as one FMI 2.0 co-simulation FMU: fmpy's container FMU around its FMUs.

`write_container(plan, path)` writes an FMU whose binary is fmpy's
container_fmu and whose resources hold the system's FMUs and the container's
configuration. The container steps its FMUs at the system's step with Jacobi
coupling: in each internal step every FMU steps on the values of the previous
point, then the connections are updated (also once before the FMUs leave
initialization mode). A host's communication step must be a multiple of that
step. Exposed as `instance.variable`: every output of every FMU; every
parameter, starting at the system's value or else the FMU's; and the inputs
that no connection feeds, as inputs of the container.

fmpy's own packer (container_fmu.cli) is not used: it leaves a stray
Container.zip in the FMU and ships container binaries for platforms on which
the FMUs inside cannot run. Only the Linux x86-64 binary goes in here.
"""
from __future__ import annotations

import json
import shutil
import tempfile
import uuid
import zipfile
from pathlib import Path
from typing import TYPE_CHECKING

import fmpy.container_fmu
from fmpy.container_fmu import write_configuration
from fmpy.container_fmu.config import Component, Configuration, Connection
from fmpy.model_description import (
    CoSimulation,
    DefaultExperiment,
    ModelDescription,
    ModelVariable,
    Unknown,
    write_model_description,
)

from qauv.cosim.formats.exchange import fmu_files, literal, replacing

if TYPE_CHECKING:
    from os import PathLike

    from qauv.cosim.engine.plan import Plan

PLATFORM = ("x86_64-linux", "linux64", "container_fmu.so")  # fmpy's folder, FMI 2.0 folder, binary
_CONTAINER_TYPES = {"Real": "Float64", "Integer": "Int32"}


def write_container(plan: Plan, path: str | PathLike[str]) -> Path:
    """Write a system as one FMI 2.0 co-simulation FMU, fmpy's container around its FMUs.

    Parameters
    ----------
    plan : qauv.cosim.engine.plan.Plan
        The checked system (`make_plan`, or a reader of `qauv.cosim.formats`); its FMUs
        couple Jacobi-wise inside, at its step, whatever its coupling.
    path : path-like
        The FMU to write; its stem is the model name.

    Returns
    -------
    pathlib.Path
        `path`.

    Raises
    ------
    qauv.errors.ConfigurationError
        `path` cannot be written, or two different FMUs share a file name, or an instance has inputs
        set by the master (constants or an input table), which the export cannot carry.
    """
    path = Path(path)
    plan.check_exportable("the container FMU", fmi2_only=True, constants=False)
    configuration = _configuration(plan, path.stem)
    files = fmu_files(plan)
    with tempfile.TemporaryDirectory(prefix="qauv_container_") as tmp, replacing(path) as scratch:
        tmp = Path(tmp)
        (tmp / "resources").mkdir()
        write_model_description(configuration.modelDescription, tmp / "modelDescription.xml")
        write_configuration(configuration, tmp / "resources" / "container.json")
        _fix_connection_types(tmp / "resources" / "container.json")
        for instance in {files[i.name]: i for i in plan.instances}.values():
            with zipfile.ZipFile(instance.fmu) as fmu:
                fmu.extractall(tmp / "resources" / Path(files[instance.name]).stem)
        binaries = tmp / "binaries" / PLATFORM[1]
        binaries.mkdir(parents=True)
        shutil.copy(_container_binary(), binaries / PLATFORM[2])
        _zip(tmp, scratch)
    return path


def _fix_connection_types(config: Path) -> None:
    """Name FMI 2.0 connection types as the container expects (Float64, Int32).

    fmpy 0.3.32's write_configuration maps them for the variables but not for
    the connections, which the container then refuses to read.
    """
    data = json.loads(config.read_text(encoding="utf-8"))
    for connection in data["connections"]:
        connection["variableType"] = _CONTAINER_TYPES.get(connection["variableType"], connection["variableType"])
    config.write_text(json.dumps(data, indent=4), encoding="utf-8")


def _container_binary() -> Path:
    return Path(fmpy.container_fmu.__file__).parent / "binaries" / PLATFORM[0] / PLATFORM[2]


def _zip(folder: Path, target: Path) -> None:
    with zipfile.ZipFile(target, "w", zipfile.ZIP_DEFLATED) as archive:
        for file in sorted(p for p in folder.rglob("*") if p.is_file()):
            archive.write(file, file.relative_to(folder).as_posix())


def _configuration(plan: Plan, model_name: str) -> Configuration:
    """fmpy's container Configuration: the nested FMUs, their connections and the exposed variables."""
    components = {i.name: Component(name=i.name, filename=i.fmu.resolve(), modelDescription=i.model)
                  for i in plan.instances}
    fed = {(c.target, c.target_variable) for c in plan.connections}
    mappings = {}
    for instance in plan.instances:
        starts = {v.name: literal(value) for v, value in instance.parameters}
        for v in instance.model.modelVariables:
            free_input = v.causality == "input" and (instance.name, v.name) not in fed
            if v.causality in ("output", "parameter") or free_input:
                mappings[_exposed(instance.name, v, starts.get(v.name, v.start))] = [(components[instance.name], v)]
    nested = [Connection(components[c.source], [plan.instance(c.source).variables[c.source_variable]],
                         components[c.target], [plan.instance(c.target).variables[c.target_variable]])
              for c in plan.connections]
    return Configuration(parallelDoStep=False, components=list(components.values()), connections=nested,
                         variableMappings=mappings,
                         modelDescription=_model_description(plan, list(mappings), model_name))


def _exposed(instance: str, v: ModelVariable, start: str | None) -> ModelVariable:
    """The container's ModelVariable for variable `v` of `instance`."""
    return ModelVariable(name=f"{instance}.{v.name}", type=v.type, causality=v.causality,
                         variability=v.variability, initial=v.initial, description=v.description,
                         unit=v.unit, start=None if v.causality == "output" else start)


def _model_description(plan: Plan, exposed: list[ModelVariable], model_name: str) -> ModelDescription:
    time = ModelVariable(name="time", type="Real", causality="independent", variability="continuous",
                         description="simulation time")
    variables = [time] + exposed  # the container addresses time as 0, then its variables in order
    for reference, v in enumerate(variables):
        v.valueReference = reference
    outputs = [Unknown(variable=v) for v in exposed if v.causality == "output"]
    used = {v.unit for v in exposed}
    units = {u.name: u for i in plan.instances for u in i.model.unitDefinitions if u.name in used}
    token = uuid.uuid5(uuid.NAMESPACE_URL, "qauv-fmi container " + " ".join(  # pyright: ignore[reportCallIssue]
        [i.model.guid for i in plan.instances] + [f"{v.name}={v.start}" for v in variables] + [repr(plan.step)]))  # pyright: ignore[reportArgumentType] (FMI 2.0 requires a guid)
    names = ", ".join(f"{i.name} ({i.model.modelName})" for i in plan.instances)
    return ModelDescription(
        fmiVersion="2.0", modelName=model_name, instantiationToken=f"{{{token}}}",
        description=f"{names}, coupled Jacobi-wise every {plan.step:g} s",
        generationTool="qauv-fmi (fmpy container_fmu)", variableNamingConvention="structured",
        unitDefinitions=list(units.values()),
        defaultExperiment=DefaultExperiment(startTime=repr(plan.start_time), stopTime=repr(plan.stop_time),
                                            stepSize=repr(plan.step)),
        coSimulation=CoSimulation(modelIdentifier=PLATFORM[2].split(".")[0], fixedInternalStepSize=plan.step),
        modelVariables=variables, outputs=outputs, initialUnknowns=list(outputs))
