"""Complete the modelDescription.xml that pythonfmu writes, so that it is valid FMI 2.0.

pythonfmu writes no units, no ModelStructure/InitialUnknowns and declares
needsExecutionTool="true". `complete()` adds UnitDefinitions and the unit of
every Real, writes Outputs and InitialUnknowns with their `dependencies`, and
sets the capability flags to what the FMUs built here really offer.

Dependencies (FMI 2.0 ModelStructure): at communication points no output of
any FMU depends on an input (`dependencies=""`): the plant's outputs are its
state and the thrust it applied (the thruster lag's state), the controller's
the command it sampled at the start of the last step and holds, the ocean's
the current it sampled (it has no inputs); all change only in fmi2DoStep.
In Initialization Mode the knowns are the inputs and the
variables with initial="exact" (here: every parameter); INITIAL_DEPENDENCIES
gives, per FMU, the knowns each output is computed from then.

Model Exchange (docs/model-exchange.md): a slave with continuous states
(CONTINUOUS_STATES) also gets a ModelExchange element under the same model
identifier, its local variables der(<state>) the `derivative` attribute, and
ModelStructure/Derivatives. The Outputs' dependencies are those of Model
Exchange, where a state output depends on its state and the plant's applied
thrusts on their commands (FEEDTHROUGH); in co-simulation those outputs change
in fmi2DoStep only, so that the declaration is conservative there.
"""
import xml.etree.ElementTree as ET
from collections.abc import Callable, Iterable, Sequence
from xml.dom.minidom import parseString

from qauv._version import __version__

from .units import UNITS

TYPE_CHECKING = False  # typing.TYPE_CHECKING without importing typing; pyright and ruff take it as True
if TYPE_CHECKING:
    from ..slaves.slave_support import Var

#: Capability flags of the Model Exchange interface (FMI 2.0 ModelExchange attributes).
CAPABILITIES_ME = {
    "needsExecutionTool": "false",
    "completedIntegratorStepNotNeeded": "true",
    "canGetAndSetFMUstate": "true",
    "canSerializeFMUstate": "true",
    "canBeInstantiatedOnlyOncePerProcess": "false",
}
#: Capability flags of the FMUs built here (FMI 2.0 CoSimulation attributes).
CAPABILITIES = {
    "needsExecutionTool": "false",  # a CPython shared library is needed, not a tool
    "canHandleVariableCommunicationStepSize": "true",
    "canGetAndSetFMUstate": "true",
    "canSerializeFMUstate": "true",
    "canBeInstantiatedOnlyOncePerProcess": "false",
}

_ORDER = ("ModelExchange", "CoSimulation", "UnitDefinitions", "TypeDefinitions", "LogCategories", "DefaultExperiment",
          "VendorAnnotations", "ModelVariables", "ModelStructure")


def _plant_initial(output: str, variables: "Sequence[Var]") -> tuple[str, ...]:
    """A state output is its parameter `<state>_init`; an applied thrust its lag's `F<i>_applied_init`."""
    return (f"{output}_init",) if any(v.name == f"{output}_init" for v in variables) else ()


def _controller_initial(output: str, variables: "Sequence[Var]") -> tuple[str, ...]:
    """Every output is the law (ours, the baseline's, or the bridge's peer's) evaluated on the inputs at
    exitInitializationMode, with every parameter."""
    return tuple(v.name for v in variables if v.causality in ("input", "parameter"))


def _ocean_initial(output: str, variables: "Sequence[Var]") -> tuple[str, ...]:
    """Before the first step the current is its mean: speed V_c_mean, direction beta_c_mean, dip alpha_c."""
    return ("V_c_mean", "beta_c_mean", "alpha_c")


def _plant_feedthrough(output: str) -> tuple[str, ...]:
    """In Model Exchange the applied thrust F<i>_applied is the saturated command F<i> (ideal thrusters)."""
    return (output[:-len("_applied")],) if output.endswith("_applied") else ()


#: Per FMU with a Model Exchange interface: output name -> the inputs it depends on directly in Model Exchange
#: (none for QAUVPlantLag: its applied thrusts are states).
FEEDTHROUGH = {"QAUVPlant": _plant_feedthrough}
#: Per FMU: (output name, the slave's Var declarations) -> names of the knowns it depends on at initialization.
INITIAL_DEPENDENCIES = {"QAUVPlant": _plant_initial, "QAUVPlantLag": _plant_initial,
                        "QAUVController": _controller_initial, "OceanCurrent": _ocean_initial,
                        "QAUVBaseline": _controller_initial,
                        "QAUVBridge": _controller_initial,
                        # the first samples and the filter's estimate from them: every input and parameter
                        "QAUVSensors": _controller_initial, "QAUVNavigation": _controller_initial}


def complete(xml_bytes: bytes, variables: "Sequence[Var]", name: str) -> bytes:
    """Return the completed model description (bytes) of FMU `name` for the slave's Var declarations."""
    root = ET.fromstring(xml_bytes)
    root.set("version", __version__)
    co_simulation = _find(root, "CoSimulation")
    co_simulation.attrib.update(CAPABILITIES)
    states = [v.name[4:-1] for v in variables if v.causality == "local" and v.name.startswith("der(")]
    if states:
        root.set("numberOfEventIndicators", "0")
        ET.SubElement(root, "ModelExchange", {"modelIdentifier": _get(co_simulation, "modelIdentifier"),
                                              **CAPABILITIES_ME})
    declared = {v.name: v for v in variables}
    used_units = []
    scalars = _find(root, "ModelVariables").findall("ScalarVariable")
    for sv in scalars:
        unit = declared[sv.get("name")].unit
        real = sv.find("Real")
        if real is not None and unit:
            real.set("unit", unit)
            if unit not in used_units:
                used_units.append(unit)
    _replace(root, _unit_definitions(used_units))
    index = {sv.get("name"): i for i, sv in enumerate(scalars, start=1)}
    for state in states:
        _find(next(sv for sv in scalars if sv.get("name") == f"der({state})"), "Real").set("derivative",
                                                                                           str(index[state]))
    _replace(root, _model_structure(scalars, lambda output: INITIAL_DEPENDENCIES[name](output, variables), states,
                                    FEEDTHROUGH.get(name, lambda output: ())))
    root[:] = sorted(root, key=lambda e: _ORDER.index(e.tag) if e.tag in _ORDER else -1)
    return parseString(ET.tostring(root, "UTF-8")).toprettyxml(indent="  ", encoding="UTF-8")


def _replace(root: ET.Element, element: ET.Element) -> None:
    for old in root.findall(element.tag):
        root.remove(old)
    root.append(element)


def _unit_definitions(names: Iterable[str]) -> ET.Element:
    defs = ET.Element("UnitDefinitions")
    for name in names:
        unit = ET.SubElement(defs, "Unit", name=name)
        ET.SubElement(unit, "BaseUnit", {k: str(v) for k, v in UNITS[name].items()})
    return defs


def _model_structure(scalars: Sequence[ET.Element], initial_dependencies: Callable[[str], Iterable[str]],
                     states: Sequence[str] = (),
                     feedthrough: Callable[[str], Iterable[str]] = lambda output: ()) -> ET.Element:
    """Outputs (no input feeds through within a step; in Model Exchange those of `feedthrough(output)`),
    Derivatives of the continuous `states` and InitialUnknowns (`initial_dependencies(output)`; a derivative: every
    input and parameter).

    Every output and derivative is an initial unknown (initial="calculated"); indices are 1-based ScalarVariable
    positions. A state output depends on its state; a derivative's dependencies are left out (all knowns).
    """
    index = {sv.get("name"): i for i, sv in enumerate(scalars, start=1)}
    outputs = [_get(sv, "name") for sv in scalars if sv.get("causality") == "output"]
    structure = ET.Element("ModelStructure")
    node = ET.SubElement(structure, "Outputs")
    for output in outputs:
        knowns = [output] if output in states else list(feedthrough(output)) if states else []
        ET.SubElement(node, "Unknown", index=str(index[output]), dependencies=" ".join(str(index[k]) for k in knowns))
    if states:
        node = ET.SubElement(structure, "Derivatives")
        for state in states:
            ET.SubElement(node, "Unknown", index=str(index[f"der({state})"]))
    node = ET.SubElement(structure, "InitialUnknowns")
    knowns_of_derivatives = sorted(index[sv.get("name")] for sv in scalars
                                   if sv.get("causality") in ("input", "parameter"))
    unknowns = [(index[o], sorted(index[k] for k in initial_dependencies(o))) for o in outputs]
    unknowns += [(index[f"der({s})"], knowns_of_derivatives) for s in states]
    for position, knowns in sorted(unknowns):
        ET.SubElement(node, "Unknown", index=str(position), dependencies=" ".join(map(str, knowns)))
    return structure


#: The name of the FMI 3.0 FMUs' independent variable.
TIME_NAME = "time"
#: FMI 3.0 element of each FMI 2.0 variable type.
_FMI3_TYPES = {"Real": "Float64", "Integer": "Int32", "Boolean": "Boolean", "String": "String"}
#: Capability flags of the FMUs built here as FMI 3.0 co-simulation FMUs (docs/fmi3.md §1).
CAPABILITIES_FMI3 = {
    "needsExecutionTool": "false",
    "canBeInstantiatedOnlyOncePerProcess": "false",
    "canGetAndSetFMUState": "true",
    "canSerializeFMUState": "true",
    "canHandleVariableCommunicationStepSize": "true",
    "hasEventMode": "false",
    "providesIntermediateUpdate": "false",
    "canReturnEarlyAfterIntermediateUpdate": "false",
}
#: Capability flags of their FMI 3.0 Model Exchange interface (docs/model-exchange.md §1).
CAPABILITIES_ME_FMI3 = {
    "needsExecutionTool": "false",
    "canBeInstantiatedOnlyOncePerProcess": "false",
    "canGetAndSetFMUState": "true",
    "canSerializeFMUState": "true",
    "needsCompletedIntegratorStep": "false",
    "providesEvaluateDiscreteStates": "false",
}
_FMI3_ORDER = ("ModelExchange", "CoSimulation", "UnitDefinitions", "LogCategories", "DefaultExperiment",
               "ModelVariables", "ModelStructure")


def time_reference(fmi2_xml: bytes) -> int:
    """The value reference of the FMI 3.0 FMU's independent variable `time`: one above the slave's highest.

    Parameters
    ----------
    fmi2_xml : bytes
        The completed FMI 2.0 model description (`complete`).

    Returns
    -------
    int
    """
    root = ET.fromstring(fmi2_xml)
    return 1 + max(int(_get(sv, "valueReference")) for sv in _find(root, "ModelVariables").findall("ScalarVariable"))


def as_fmi3(fmi2_xml: bytes) -> bytes:
    """The FMI 3.0 model description of the FMU whose FMI 2.0 one is `fmi2_xml` (bytes).

    Co-simulation, and Model Exchange where the FMI 2.0 one has it. The same
    variables (names, value references, units, start values, causalities,
    variabilities, descriptions) as Float64, Int32, Boolean and String, plus the
    independent variable `time` (`time_reference`, unit s); the same dependencies
    and derivatives, given by value reference; the instantiationToken is the FMI
    2.0 guid.

    Parameters
    ----------
    fmi2_xml : bytes
        The completed FMI 2.0 model description (`complete`).

    Returns
    -------
    bytes
    """
    old = ET.fromstring(fmi2_xml)
    root = ET.Element("fmiModelDescription", {k: v for k, v in old.attrib.items()
                                              if k not in ("fmiVersion", "guid", "numberOfEventIndicators")})
    root.set("fmiVersion", "3.0")
    root.set("instantiationToken", _get(old, "guid"))
    identifier = _get(_find(old, "CoSimulation"), "modelIdentifier")
    if old.find("ModelExchange") is not None:
        ET.SubElement(root, "ModelExchange", {"modelIdentifier": identifier, **CAPABILITIES_ME_FMI3})
    ET.SubElement(root, "CoSimulation", {"modelIdentifier": identifier, **CAPABILITIES_FMI3})
    units = old.find("UnitDefinitions")
    if units is None:
        units = ET.Element("UnitDefinitions")
    if not any(u.get("name") == "s" for u in units):
        units.extend(_unit_definitions(["s"]))
    root.append(units)
    for tag in ("LogCategories", "DefaultExperiment"):
        found = old.find(tag)
        if found is not None:
            root.append(found)
    for category in root.iter("Category"):
        category.set("description", category.get("description", "").replace("fmi2", "fmi3"))
    scalars = _find(old, "ModelVariables").findall("ScalarVariable")
    variables = ET.SubElement(root, "ModelVariables")
    ET.SubElement(variables, "Float64", name=TIME_NAME, valueReference=str(time_reference(fmi2_xml)),
                  causality="independent", variability="continuous", unit="s",
                  description="the independent variable: simulation time")
    references = [_get(sv, "valueReference") for sv in scalars]
    for sv in scalars:
        variable = _variable_fmi3(sv)
        derivative = variable.get("derivative")
        if derivative:  # FMI 3.0 names the state by value reference
            variable.set("derivative", references[int(derivative) - 1])
        variables.append(variable)
    root.append(_model_structure_fmi3(_find(old, "ModelStructure"), [_get(sv, "valueReference") for sv in scalars]))
    root[:] = sorted(root, key=lambda e: _FMI3_ORDER.index(e.tag))
    return parseString(ET.tostring(root, "UTF-8")).toprettyxml(indent="  ", encoding="UTF-8")


def _variable_fmi3(sv: ET.Element) -> ET.Element:
    """The FMI 3.0 element of one FMI 2.0 ScalarVariable: its attributes and its type's."""
    typed = next(child for child in sv if child.tag in _FMI3_TYPES)
    variable = ET.Element(_FMI3_TYPES[typed.tag], {k: v for k, v in sv.attrib.items()
                                                    if k in ("name", "valueReference", "description", "causality",
                                                             "variability", "initial")})
    for key, value in typed.attrib.items():
        if typed.tag == "String" and key == "start":
            ET.SubElement(variable, "Start", value=value)
        else:
            variable.set(key, value)
    return variable


def _model_structure_fmi3(structure: ET.Element, references: Sequence[str]) -> ET.Element:
    """FMI 3.0 ModelStructure: the FMI 2.0 Outputs, Derivatives (ContinuousStateDerivative) and InitialUnknowns,
    indices given as value references."""
    result = ET.Element("ModelStructure")
    for group, tag in (("Outputs", "Output"), ("Derivatives", "ContinuousStateDerivative"),
                       ("InitialUnknowns", "InitialUnknown")):
        for unknown in structure.findall(f"{group}/Unknown"):
            node = ET.SubElement(result, tag, valueReference=references[int(_get(unknown, "index")) - 1])
            dependencies = unknown.get("dependencies")
            if dependencies is not None:  # absent: on every known, as in FMI 2.0
                node.set("dependencies", " ".join(references[int(i) - 1] for i in dependencies.split()))
    return result


def _find(parent: ET.Element, path: str) -> ET.Element:
    """parent.find(path), which the model descriptions read here always have."""
    found = parent.find(path)
    assert found is not None, f"<{parent.tag}> has no {path}"
    return found


def _get(element: ET.Element, key: str) -> str:
    """element.get(key), an attribute the model descriptions read here always give."""
    value = element.get(key)
    assert value is not None, f"<{element.tag}> has no attribute {key}"
    return value
