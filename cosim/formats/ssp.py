"""SSP 1.0 export and import of a co-simulated system.

`write_ssp(plan, path)` writes an SSP archive: SystemStructure.ssd with the
components, their connectors (type, unit), the connections, each component's
parameter values inline (ssd:ParameterBindings), the units and the
DefaultExperiment, and the FMUs under resources/. The communication step goes
into the DefaultExperiment as the Open Simulation Platform's FixedStepAlgorithm
annotation, which libcosim reads; the master's own settings (coupling, order,
record) into an annotation of type org.qauv-fmi.master. OMSimulator takes the
system's type and step only from its own annotation, org.openmodelica: the
system carries an oms:FixedStepMaster (a weakly coupled, co-simulation system,
its stepSize the communication step) and the DefaultExperiment OMSimulator's
SimulationInformation (its result file), beside the start and stop time that
every reader takes from the DefaultExperiment (docs/fmi3.md §4). A Model Exchange
instance goes into a system of its own name, as OMSimulator runs such an FMU: a
strongly coupled system (its oms:VariableStepSolver euler or cvode) whose
connectors are the FMU's inputs and outputs, the master's solver in an
org.qauv-fmi.master annotation (docs/model-exchange.md §3). `read_ssp(path)`
returns the Plan, with the FMUs unpacked.
"""
from __future__ import annotations

import atexit
import shutil
import tempfile
import xml.etree.ElementTree as ET
import zipfile
from pathlib import Path
from typing import TYPE_CHECKING

from fmpy.ssp.ssd import Component as SSDComponent
from fmpy.ssp.ssd import System as SSDSystem
from fmpy.ssp.ssd import read_ssd

from qauv.cosim.engine.system import Component, System
from qauv.cosim.formats.exchange import fmu_files, literal, oriented, parse_literal, plan_read, replacing
from qauv.errors import ConfigurationError

if TYPE_CHECKING:
    from os import PathLike

    from qauv.cosim.engine.plan import Plan

NS = {
    "ssd": "http://ssp-standard.org/SSP1/SystemStructureDescription",
    "ssc": "http://ssp-standard.org/SSP1/SystemStructureCommon",
    "ssv": "http://ssp-standard.org/SSP1/SystemStructureParameterValues",
    "osp": "http://opensimulationplatform.com/SSP/OSPAnnotations",
    "qauv": "urn:qauv-fmi:master",
    "oms": "https://raw.githubusercontent.com/OpenModelica/OMSimulator/master/schema/oms.xsd",
}
for _prefix, _uri in NS.items():  # libcosim reads the prefixes literally
    ET.register_namespace(_prefix, _uri)

SSD_NAME = "SystemStructure.ssd"
OSP_ANNOTATION = "com.opensimulationplatform"
MASTER_ANNOTATION = "org.qauv-fmi.master"
OMS_ANNOTATION = "org.openmodelica"
_KINDS = ("input", "output", "parameter")
_BASE_UNIT = ("kg", "m", "s", "A", "K", "mol", "cd", "rad", "factor", "offset")


def _q(tag):
    prefix, local = tag.split(":")
    return f"{{{NS[prefix]}}}{local}"


def _sub(parent, tag, **attributes):
    return ET.SubElement(parent, _q(tag), {k: str(v) for k, v in attributes.items()})


def write_ssp(plan: Plan, path: str | PathLike[str]) -> Path:
    """Write a system as an SSP 1.0 archive with its FMUs.

    Parameters
    ----------
    plan : qauv.cosim.engine.plan.Plan
        The checked system (`make_plan`, or a reader of `qauv.cosim.formats`).
    path : path-like
        The archive to write (.ssp); replaced only when writing succeeds.

    Returns
    -------
    pathlib.Path
        `path`.

    Raises
    ------
    qauv.errors.ConfigurationError
        `path` cannot be written, or two different FMUs share a file name, or an instance has inputs
        from an input table, which the export cannot carry (constant inputs are bound as parameters are).
    """
    path = Path(path)
    plan.check_exportable("SSP export")
    sources = {name: f"resources/{file}" for name, file in fmu_files(plan).items()}
    root = ET.Element(_q("ssd:SystemStructureDescription"), version="1.0", name=path.stem,
                      generationTool="qauv-fmi")
    ssd_system = _sub(root, "ssd:System", name=path.stem)
    elements = _sub(ssd_system, "ssd:Elements")
    for instance in plan.instances:
        if instance.solver is None:
            _component(elements, instance, sources[instance.name])
        else:
            connected = {c.target_variable for c in plan.connections if c.target == instance.name}
            _model_exchange_system(elements, instance, sources[instance.name], plan.step, connected)
    links = _sub(ssd_system, "ssd:Connections") if plan.connections else None  # SSD: none, or at least one
    for c in plan.connections:
        _sub(links, "ssd:Connection", startElement=c.source, startConnector=c.source_variable,
             endElement=c.target, endConnector=c.target_variable)
    master = _oms_information(ssd_system)
    _sub(master, "oms:FixedStepMaster", description="oms-ma", stepSize=literal(plan.step))
    _units(root, plan.instances)
    _experiment(root, plan)
    ET.indent(root)
    with replacing(path) as scratch, zipfile.ZipFile(scratch, "w", zipfile.ZIP_DEFLATED) as archive:
        archive.writestr(SSD_NAME, ET.tostring(root, encoding="UTF-8", xml_declaration=True))
        for instance in plan.instances:
            if sources[instance.name] not in archive.namelist():
                archive.write(instance.fmu, sources[instance.name])
    return path


def _component(elements, instance, source, implementation="CoSimulation"):
    element = _sub(elements, "ssd:Component", name=instance.name, source=source,
                   type="application/x-fmu-sharedlibrary", implementation=implementation)
    _connectors(element, [v for v in instance.model.modelVariables if v.causality in _KINDS])
    if instance.parameters or instance.inputs:
        binding = _sub(_sub(element, "ssd:ParameterBindings"), "ssd:ParameterBinding")
        parameter_set = _sub(_sub(binding, "ssd:ParameterValues"), "ssv:ParameterSet",
                             version="1.0", name=instance.name)
        parameters = _sub(parameter_set, "ssv:Parameters")
        for v, value in instance.parameters + instance.inputs:
            _typed(_sub(parameters, "ssv:Parameter", name=v.name), "ssv", v.type, v.unit, value=literal(value),
                   **_enumeration(v))


def _connectors(element, variables):
    """The element's ssd:Connectors: `variables` (model variables)."""
    connectors = _sub(element, "ssd:Connectors")
    for v in variables:
        _typed(_sub(connectors, "ssd:Connector", name=v.name, kind=v.causality), "ssc", v.type, v.unit,
               **_enumeration(v))


def _model_exchange_system(elements, instance, source, step, connected):
    """A Model Exchange instance in a strongly coupled system of its own name (see the module docstring), whose
    connectors are its outputs and its `connected` inputs (the others keep the values bound to the FMU: a system
    connector would feed them 0). OMSimulator has no RK4: under rk4 it is written for OMSimulator's CVode at the
    solver's tolerance."""
    system = _sub(elements, "ssd:System", name=instance.name)
    ports = [v for v in instance.model.modelVariables
             if v.causality == "output" or v.causality == "input" and v.name in connected]
    _connectors(system, ports)
    _component(_sub(system, "ssd:Elements"), instance, source, "ModelExchange")
    links = _sub(system, "ssd:Connections")
    for v in ports:
        if v.causality == "input":
            _sub(links, "ssd:Connection", startConnector=v.name, endElement=instance.name, endConnector=v.name)
        else:
            _sub(links, "ssd:Connection", startElement=instance.name, startConnector=v.name, endConnector=v.name)
    solver = instance.solver
    annotations = _sub(system, "ssd:Annotations")
    information = _sub(_sub(_sub(annotations, "ssc:Annotation", type=OMS_ANNOTATION), "oms:Annotations"),
                       "oms:SimulationInformation")
    largest = literal(solver.step or step)  # OMSimulator's step of each solver call (Euler's step)
    first, least = (largest, largest) if solver.name == "euler" else ("1e-06", "1e-12")  # else its defaults
    _sub(information, "oms:VariableStepSolver", description="euler" if solver.name == "euler" else "cvode",
         relativeTolerance=literal(solver.tolerance), minimumStepSize=least, maximumStepSize=largest,
         initialStepSize=first)
    ours = {"name": solver.name, "tolerance": literal(solver.tolerance)}
    _sub(_sub(annotations, "ssc:Annotation", type=MASTER_ANNOTATION), "qauv:Solver",
         **ours, **({"step": literal(solver.step)} if solver.step else {}))


def _typed(parent, prefix, kind, unit, **attributes):
    """The type element (ssc:Real, ssv:Integer, ...) of a connector or parameter: SSP 1.0's types (FMI 3.0 Float64
    and Float32: Real; Int8 ... UInt64: Integer)."""
    kind = "Real" if kind in ("Float64", "Float32") else "Integer" if kind.startswith(("Int", "UInt")) else kind
    if kind == "Real" and unit:
        attributes["unit"] = unit
    _sub(parent, f"{prefix}:{kind}", **attributes)


def _enumeration(variable):
    """An Enumeration's `name` attribute (SSP 1.0 requires it): its declared type's name."""
    if variable.type != "Enumeration":
        return {}
    return {"name": getattr(variable.declaredType, "name", None) or variable.name}


def _units(root, instances):
    units = {}
    for instance in instances:
        for unit in instance.model.unitDefinitions:
            units.setdefault(unit.name, unit)
    if units:
        node = _sub(root, "ssd:Units")
        for unit in units.values():
            base = {k: getattr(unit.baseUnit, k) for k in _BASE_UNIT}
            _sub(_sub(node, "ssc:Unit", name=unit.name), "ssc:BaseUnit",
                 **{k: value for k, value in base.items() if value != (1.0 if k == "factor" else 0)})


def _experiment(root, plan):
    """Start and stop time; the step for libcosim; coupling, stepping order and recorded variables."""
    experiment = _sub(root, "ssd:DefaultExperiment", startTime=literal(plan.start_time),
                      stopTime=literal(plan.stop_time))
    annotations = _sub(experiment, "ssd:Annotations")
    osp = _sub(annotations, "ssc:Annotation", type=OSP_ANNOTATION)
    _sub(_sub(osp, "osp:Algorithm"), "osp:FixedStepAlgorithm", baseStepSize=literal(plan.step))
    master = {"coupling": plan.coupling, "order": " ".join(plan.order),
              "record": " ".join(f"{instance}.{name}" for instance, name in plan.record)}
    _sub(_sub(annotations, "ssc:Annotation", type=MASTER_ANNOTATION), "qauv:Master", **master)
    oms = _sub(_sub(annotations, "ssc:Annotation", type=OMS_ANNOTATION), "oms:Annotations")
    _sub(oms, "oms:SimulationInformation", resultFile=f"{root.get('name')}_res.mat")


def _oms_information(element):
    """The oms:SimulationInformation of a new org.openmodelica annotation at the end of `element`."""
    annotation = _sub(_sub(element, "ssd:Annotations"), "ssc:Annotation", type=OMS_ANNOTATION)
    return _sub(_sub(annotation, "oms:Annotations"), "oms:SimulationInformation")


def read_ssp(path: str | PathLike[str], unpack_dir: str | PathLike[str] | None = None) -> Plan:
    """The Plan of an SSP archive, its FMUs unpacked (the System of `ssp_system`, planned).

    Supports what write_ssp writes and the like: FMU components of one system,
    component-level inline or .ssv parameter values, connections without transformations.

    Parameters
    ----------
    path : path-like
        The .ssp archive.
    unpack_dir : path-like, optional
        Where the FMUs are unpacked (default: a temporary folder removed at exit).

    Returns
    -------
    qauv.cosim.engine.plan.Plan

    Raises
    ------
    qauv.errors.ConfigurationError
        Naming the file and the element, connector or parameter at fault.
    """
    return plan_read(path, *ssp_system(path, unpack_dir))


def ssp_system(path: str | PathLike[str], unpack_dir: str | PathLike[str] | None = None) -> tuple[System, None]:
    """The System of an SSP archive, its FMUs unpacked, not yet planned.

    Parameters
    ----------
    path : path-like
        The .ssp archive.
    unpack_dir : path-like, optional
        Where the FMUs are unpacked (default: a temporary folder removed at exit).

    Returns
    -------
    tuple
        (qauv.cosim.engine.system.System, None): no model description is read yet.

    Raises
    ------
    qauv.errors.ConfigurationError
        Naming the file and the element, connector or parameter at fault.
    """
    path = Path(path)
    try:
        return _read(path, unpack_dir), None
    except ConfigurationError as error:
        raise ConfigurationError(f"{path}: {error}") from None


def _read(path: Path, unpack_dir: str | PathLike[str] | None) -> System:
    if not path.is_file():
        raise ConfigurationError("no such file")
    try:
        path.open("rb").close()
    except OSError as error:  # is_zipfile says False for a file it cannot open
        raise ConfigurationError(f"cannot read: {error.strerror}") from None
    if not zipfile.is_zipfile(path):
        raise ConfigurationError(f"not an SSP archive (a zip file with {SSD_NAME})")
    with zipfile.ZipFile(path) as archive:
        names = set(archive.namelist())
        if SSD_NAME not in names:
            raise ConfigurationError(f"the archive has no {SSD_NAME}")
        try:
            ssd = read_ssd(str(path))
        except Exception as error:  # fmpy raises a bare Exception listing the schema violations
            raise ConfigurationError(" ".join(str(error).split())) from None
        root = ET.fromstring(archive.read(SSD_NAME))
        system = ssd.system
        if system is None:  # the schema requires one
            raise ConfigurationError(f"{SSD_NAME} has no ssd:System")
        if system.parameterBindings or system.connectors:
            raise ConfigurationError("system-level connectors and parameter bindings are not supported")
        unpack_dir = Path(unpack_dir) if unpack_dir is not None else _temporary_folder()
        components = []
        for element in system.elements:
            interface, solver = None, {}
            if isinstance(element, SSDSystem):
                element, solver = _model_exchange_component(element, root)
                interface = "model-exchange"
            if not isinstance(element, SSDComponent):
                raise ConfigurationError(f"element {element.name!r} is not an FMU component "
                                         "(signal dictionaries are not supported)")
            if element.name is None:  # the schema requires one
                raise ConfigurationError(f"the component of FMU {element.source!r} has no name")
            if element.source not in names:
                raise ConfigurationError(f"component {element.name!r}: FMU {element.source!r} is not in the archive")
            components.append(Component(element.name, Path(archive.extract(element.source, unpack_dir)),
                                        _parameters(element), interface=interface, solver=solver))
    links = [_connection(c, system.elements) for c in system.connections]
    return System(components, links, **_experiment_of(root))


def _model_exchange_component(system, root):
    """(the FMU component, its solver) of a nested system as write_ssp writes a Model Exchange instance: one component
    of the system's name, connected to the system's connectors of the same names only."""
    what = f"nested system {system.name!r}"
    inner = [e for e in system.elements if isinstance(e, SSDComponent)]
    if len(system.elements) != 1 or len(inner) != 1 or inner[0].name != system.name:
        raise ConfigurationError(f"{what}: expected one FMU component of the same name (a Model Exchange FMU in its "
                                 "strongly coupled system, as qauv export writes it); other nested systems are not "
                                 "supported")
    for c in system.connections:
        ends = {(c.startElement, c.startConnector), (c.endElement, c.endConnector)}
        if c.startConnector != c.endConnector or ends != {(None, c.startConnector), (system.name, c.startConnector)}:
            raise ConfigurationError(f"{what}: connection {c.startElement}.{c.startConnector} -> {c.endElement}."
                                     f"{c.endConnector}: expected the system's connectors to the component's of the "
                                     "same name only")
    node = root.find(f"{_q('ssd:System')}/{_q('ssd:Elements')}/{_q('ssd:System')}[@name='{system.name}']")
    for annotation in node.iter(_q("ssc:Annotation")):
        solver = annotation.find(_q("qauv:Solver")) if annotation.get("type") == MASTER_ANNOTATION else None
        if solver is not None:
            return inner[0], {k: solver.get(k) if k == "name" else parse_literal("Real", solver.get(k), f"{what} "
                                                                                 f"solver {k}")
                              for k in ("name", "step", "tolerance") if solver.get(k) is not None}
    return inner[0], _oms_solver(node, what)


def _oms_solver(node, what):
    """The solver of OMSimulator's annotation of a strongly coupled system (its oms:VariableStepSolver): euler at
    its maximumStepSize, cvode at its relativeTolerance, steps up to its maximumStepSize; rk4 (the master's default)
    when there is none."""
    solver = node.find(f".//{_q('oms:VariableStepSolver')}")
    if solver is None:
        return {}
    name = solver.get("description")
    if name not in ("euler", "cvode"):
        raise ConfigurationError(f"{what}: OMSimulator solver {name!r}: expected euler or cvode")
    values = {"name": name, "step": parse_literal("Real", solver.get("maximumStepSize"), f"{what} maximumStepSize")}
    if name == "cvode":
        values["tolerance"] = parse_literal("Real", solver.get("relativeTolerance"), f"{what} relativeTolerance")
    return values


def _temporary_folder():
    folder = tempfile.mkdtemp(prefix="qauv_ssp_")
    atexit.register(shutil.rmtree, folder, ignore_errors=True)
    return Path(folder)


def _parameters(element):
    """{name: value} of the component's parameter bindings, each value of the type the ssv gives."""
    values = {}
    for binding in element.parameterBindings:
        if binding.parameterMapping:
            raise ConfigurationError(f"component {element.name!r}: parameter mappings are not supported")
        prefix = binding.prefix or ""
        for p in (p for parameter_set in binding.parameterValues for p in parameter_set.parameters):
            if not p.name.startswith(prefix):
                raise ConfigurationError(f"component {element.name!r}: parameter {p.name!r} does not start "
                                         f"with the binding's prefix {prefix!r}")
            name = p.name[len(prefix):]
            values[name] = parse_literal(p.type, p.value, f"parameter {element.name}.{name}")
    return values


def _connection(c, elements):
    """The Connection from output to input; an SSP connection's start and end do not imply a direction."""
    what = f"connection {c.startElement}.{c.startConnector} -> {c.endElement}.{c.endConnector}"
    if c.startElement is None or c.endElement is None:
        raise ConfigurationError(f"{what}: connections to the system's own connectors are not supported")
    if getattr(c, "linearTransformation", None) is not None:
        raise ConfigurationError(f"{what}: transformations are not supported")
    kinds = {(e.name, k.name): k.kind for e in elements for k in e.connectors}
    start, end = (c.startElement, c.startConnector), (c.endElement, c.endConnector)
    for element, connector in (start, end):
        if (element, connector) not in kinds:
            raise ConfigurationError(f"{what}: the ssd declares no connector {connector!r} of {element!r}")
    return oriented(start, end, kinds.get)


def _experiment_of(root):
    """start_time, stop_time, step, coupling, order, record as far as the ssd gives them."""
    found = {}
    experiment = root.find(_q("ssd:DefaultExperiment"))
    if experiment is None:
        return found
    for key, attribute in (("start_time", "startTime"), ("stop_time", "stopTime")):
        if experiment.get(attribute) is not None:
            found[key] = parse_literal("Real", experiment.get(attribute), f"DefaultExperiment {attribute}")
    for annotation in experiment.iter(_q("ssc:Annotation")):
        if annotation.get("type") == OSP_ANNOTATION:
            algorithm = annotation.find(f"{_q('osp:Algorithm')}/{_q('osp:FixedStepAlgorithm')}")
            if algorithm is not None:
                found["step"] = parse_literal("Real", algorithm.get("baseStepSize"),
                                              "FixedStepAlgorithm baseStepSize")
        elif annotation.get("type") == MASTER_ANNOTATION:
            master = annotation.find(_q("qauv:Master"))
            if master is not None:
                found.update({k: master.get(k).split() if k != "coupling" else master.get(k)
                              for k in ("coupling", "order", "record") if master.get(k) is not None})
    return found
