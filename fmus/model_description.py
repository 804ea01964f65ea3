"""Complete the modelDescription.xml that pythonfmu writes, so that it is valid FMI 2.0.

pythonfmu writes no units, no ModelStructure/InitialUnknowns and declares
needsExecutionTool="true". `complete()` adds UnitDefinitions and the unit of
every Real, writes Outputs and InitialUnknowns, and sets the capability flags
to what the FMUs built here really offer.
"""
import xml.etree.ElementTree as ET
from xml.dom.minidom import parseString

from qauv.fmus.units import UNITS

#: Capability flags of the FMUs built here (FMI 2.0 CoSimulation attributes).
CAPABILITIES = {
    "needsExecutionTool": "false",  # a CPython shared library is needed, not a tool
    "canHandleVariableCommunicationStepSize": "true",
    "canGetAndSetFMUstate": "true",
    "canSerializeFMUstate": "true",
    "canBeInstantiatedOnlyOncePerProcess": "false",
}

_ORDER = ("UnitDefinitions", "TypeDefinitions", "LogCategories", "DefaultExperiment",
          "VendorAnnotations", "ModelVariables", "ModelStructure")


def complete(xml_bytes, variables):
    """Return the completed model description (bytes) for the slave's Var declarations."""
    root = ET.fromstring(xml_bytes)
    root.find("CoSimulation").attrib.update(CAPABILITIES)
    declared = {v.name: v for v in variables}
    used_units = []
    scalars = root.find("ModelVariables").findall("ScalarVariable")
    for sv in scalars:
        unit = declared[sv.get("name")].unit
        real = sv.find("Real")
        if real is not None and unit:
            real.set("unit", unit)
            if unit not in used_units:
                used_units.append(unit)
    _replace(root, _unit_definitions(used_units))
    _replace(root, _model_structure(scalars))
    root[:] = sorted(root, key=lambda e: _ORDER.index(e.tag) if e.tag in _ORDER else -1)
    return parseString(ET.tostring(root, "UTF-8")).toprettyxml(indent="  ", encoding="UTF-8")


def _replace(root, element):
    for old in root.findall(element.tag):
        root.remove(old)
    root.append(element)


def _unit_definitions(names):
    defs = ET.Element("UnitDefinitions")
    for name in names:
        unit = ET.SubElement(defs, "Unit", name=name)
        ET.SubElement(unit, "BaseUnit", {k: str(v) for k, v in UNITS[name].items()})
    return defs


def _model_structure(scalars):
    """Outputs and InitialUnknowns: every output (1-based index), depending on all inputs and parameters."""
    structure = ET.Element("ModelStructure")
    outputs = [str(i) for i, sv in enumerate(scalars, start=1) if sv.get("causality") == "output"]
    for tag in ("Outputs", "InitialUnknowns"):
        node = ET.SubElement(structure, tag)
        for index in outputs:
            ET.SubElement(node, "Unknown", index=index)
    return structure
