"""Open Simulation Platform configuration of a co-simulated system, for libcosim.

`write_osp(plan, directory)` writes directory/OspSystemStructure.xml (the
OSP-IS system structure: simulators with their FMU and step size, their
initial values, variable connections, start and end time, the fixed-step
algorithm) and the FMUs beside it. libcosim's fixed-step algorithm steps all
simulators on the values of the previous communication point: the master's
Jacobi coupling. `read_osp(path)` returns the Plan of such a configuration.
"""
from __future__ import annotations

import shutil
import xml.etree.ElementTree as ET
from pathlib import Path
from typing import TYPE_CHECKING

from qauv.cosim.engine.fmu_files import read_model
from qauv.cosim.engine.system import Component, System
from qauv.cosim.formats.exchange import fmu_files, literal, oriented, parse_literal, plan_read, replacing
from qauv.errors import ConfigurationError

if TYPE_CHECKING:
    from collections.abc import Mapping, Sequence
    from os import PathLike
    from typing import Any

    from fmpy.model_description import ModelDescription

    from qauv.cosim.engine.plan import Plan
    from qauv.cosim.engine.system import Connection

NAMESPACE = "http://opensimulationplatform.com/MSMI/OSPSystemStructure"
FILE_NAME = "OspSystemStructure.xml"


def _q(tag: str) -> str:
    return f"{{{NAMESPACE}}}{tag}"


def _local(tag: str) -> str:
    return tag.rpartition("}")[2]


def _sub(parent: ET.Element, tag: str, text: str | None = None, **attributes: object) -> ET.Element:
    element = ET.SubElement(parent, tag, {k: str(v) for k, v in attributes.items()})
    element.text = text
    return element


def write_osp(plan: Plan, directory: str | PathLike[str]) -> Path:
    """Write a system as directory/OspSystemStructure.xml with its FMUs beside it.

    Parameters
    ----------
    plan : qauv.cosim.engine.plan.Plan
        The checked system (`make_plan`, or a reader of `qauv.cosim.formats`).
    directory : path-like
        The folder to write into (made if missing).

    Returns
    -------
    pathlib.Path
        The configuration file written.

    Raises
    ------
    qauv.errors.ConfigurationError
        A file cannot be written, or two different FMUs share a file name, or an instance has inputs
        from an input table, which the export cannot carry (constant inputs are initial values, as parameters).
    """
    directory = Path(directory)
    plan.check_exportable("OSP export", fmi2_only=True)
    files = fmu_files(plan)
    root = ET.Element("OspSystemStructure", xmlns=NAMESPACE, version="0.1")
    for tag, value in (("StartTime", plan.start_time), ("EndTime", plan.stop_time), ("BaseStepSize", plan.step)):
        _sub(root, tag, literal(value))
    _sub(root, "Algorithm", "fixedStep")
    simulators = _sub(root, "Simulators")
    for instance in plan.instances:
        simulator = _sub(simulators, "Simulator", name=instance.name, source=files[instance.name],
                         stepSize=literal(plan.step))
        if instance.parameters or instance.inputs:
            initial = _sub(simulator, "InitialValues")
            for v, value in instance.parameters + instance.inputs:
                _sub(_sub(initial, "InitialValue", variable=v.name), v.type, value=literal(value))
    links = _sub(root, "Connections")
    for c in plan.connections:
        connection = _sub(links, "VariableConnection")
        _sub(connection, "Variable", simulator=c.source, name=c.source_variable)
        _sub(connection, "Variable", simulator=c.target, name=c.target_variable)
    ET.indent(root)
    for instance in plan.instances:
        with replacing(directory / files[instance.name]) as scratch:
            shutil.copyfile(instance.fmu, scratch)
    with replacing(directory / FILE_NAME) as scratch:
        ET.ElementTree(root).write(scratch, encoding="UTF-8", xml_declaration=True)
    return directory / FILE_NAME


def read_osp(path: str | PathLike[str]) -> Plan:
    """The Plan of an OSP configuration (the System of `osp_system`, planned).

    Supports fixed-step configurations of FMU simulators, their initial values
    and variable connections; the coupling is Jacobi, as in libcosim.

    Parameters
    ----------
    path : path-like
        The OspSystemStructure.xml file, or the folder that holds it.

    Returns
    -------
    qauv.cosim.engine.plan.Plan

    Raises
    ------
    qauv.errors.ConfigurationError
        Naming the file and what is at fault.
    """
    return plan_read(path, *osp_system(path))


def osp_system(path: str | PathLike[str]) -> tuple[System, dict[Path, ModelDescription]]:
    """The System of an OSP configuration, not yet planned.

    Parameters
    ----------
    path : path-like
        The OspSystemStructure.xml file, or the folder that holds it.

    Returns
    -------
    tuple
        (qauv.cosim.engine.system.System, {FMU path: model description}): the descriptions are read to orient
        the connections, so its FMUs must exist.

    Raises
    ------
    qauv.errors.ConfigurationError
        Naming the file and what is at fault.
    """
    path = Path(path)
    if path.is_dir():
        path = path / FILE_NAME
    try:
        return _read(path)
    except ConfigurationError as error:
        raise ConfigurationError(f"{path}: {error}") from None


def _read(path: Path) -> tuple[System, dict[Path, ModelDescription]]:
    """(System, {FMU path: model description}): the descriptions are read here to orient the connections."""
    try:
        root = ET.parse(path).getroot()
    except OSError as error:
        raise ConfigurationError(f"cannot read: {error.strerror or error}") from None
    except ET.ParseError as error:
        raise ConfigurationError(f"not well-formed XML: {error}") from None
    if root.tag != _q("OspSystemStructure"):
        raise ConfigurationError(f"the root element is {root.tag}, expected OspSystemStructure in {NAMESPACE}")
    algorithm = root.findtext(_q("Algorithm"), "fixedStep")
    if algorithm != "fixedStep":
        raise ConfigurationError(f"Algorithm {algorithm!r}: only fixedStep is supported")
    if root.find(_q("Functions")) is not None:
        raise ConfigurationError("Functions are not supported")
    simulators = root.findall(f"{_q('Simulators')}/{_q('Simulator')}")
    components = [_component(path, s) for s in simulators]
    models = {c.fmu: read_model(c.name, c.fmu) for c in components}
    causalities = {(c.name, v.name): v.causality for c in components for v in models[c.fmu].modelVariables}
    links = [_connection(c, causalities) for c in root.iterfind(f"{_q('Connections')}/*")]
    return System(components, links, **_experiment(root, simulators)), models


def _component(path: Path, simulator: ET.Element) -> Component:
    name, source = simulator.get("name"), simulator.get("source")
    if not name or not source:
        raise ConfigurationError("a Simulator without name or source")
    if not (path.parent / source).is_file():
        raise ConfigurationError(f"simulator {name!r}: FMU {source!r} does not exist beside the configuration")
    return Component(name, path.parent / source, _initial_values(name, simulator))


def _initial_values(name: str, simulator: ET.Element) -> dict[str, float | int | bool | str]:
    """{variable: value} of the simulator's initial values, each value of the type the file gives."""
    values: dict[str, float | int | bool | str] = {}
    for initial in simulator.iter(_q("InitialValue")):
        where = f"initial value {name}.{initial.get('variable')}"
        if len(initial) != 1:
            raise ConfigurationError(f"{where}: expected one Real, Integer or Boolean element")
        values[initial.get("variable")] = parse_literal(  # pyright: ignore[reportArgumentType] (None: the plan names it)
            _local(initial[0].tag), initial[0].get("value"), where)
    return values


def _connection(element: ET.Element, causalities: Mapping[tuple[str, str], str]) -> Connection:
    """The Connection from output to input; a VariableConnection may name either end first."""
    if element.tag != _q("VariableConnection"):
        raise ConfigurationError(f"{_local(element.tag)}: only VariableConnection is supported")
    ends = [(e.get("simulator"), e.get("name")) for e in element.findall(_q("Variable"))]
    if len(ends) != 2:
        raise ConfigurationError(f"a VariableConnection with {len(ends)} Variable elements, expected 2")
    return oriented(*ends, causalities.get)  # pyright: ignore[reportCallIssue] (two ends, counted above)


def _experiment(root: ET.Element, simulators: Sequence[ET.Element]) -> dict[str, Any]:
    """start_time, stop_time and step as far as the configuration gives them."""
    found: dict[str, Any] = {}
    for key, tag in (("start_time", "StartTime"), ("stop_time", "EndTime"), ("step", "BaseStepSize")):
        text = root.findtext(_q(tag))
        if text is not None:
            found[key] = parse_literal("Real", text.strip(), tag)
    steps = {parse_literal("Real", s.get("stepSize"), f"simulator {s.get('name')} stepSize")
             for s in simulators if s.get("stepSize") is not None}
    if "step" not in found and len(steps) == 1:
        found["step"] = next(iter(steps))
    if steps - {found.get("step")}:
        raise ConfigurationError(f"simulator step sizes {sorted(steps)} differ from the base step "
                                 f"{found.get('step')}: the master steps all FMUs at one rate")
    return dict(found, coupling="jacobi")
