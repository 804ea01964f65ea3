"""An FMU file's model description, read for the master, refusing what it cannot run: a missing file, one
that is no FMI 2.0 or 3.0 FMU, an FMI 3.0 feature outside fixed-step co-simulation, no binary for this
platform."""
from __future__ import annotations

import zipfile
from typing import TYPE_CHECKING

from fmpy import platform, platform_tuple, read_model_description, sharedLibraryExtension

from qauv.errors import ConfigurationError

if TYPE_CHECKING:
    from pathlib import Path

    from fmpy.model_description import ModelDescription

#: FMI 3.0 features outside fixed-step co-simulation: (test on the model description, what to say). Event mode is
#: the importer's choice (eventModeUsed): an FMU that offers it runs without it.
_FMI3_REFUSED = (
    (lambda m: any(v.type == "Clock" for v in m.modelVariables), "has clocks"),
)
#: The FMI versions read_model accepts.
FMI_VERSIONS = ("2.0", "3.0")


def read_model(name: str, fmu: Path) -> ModelDescription:
    """The fmpy ModelDescription of FMU file `fmu` of instance `name`.

    Parameters
    ----------
    name : str
        The instance's name, for the error message.
    fmu : pathlib.Path
        The FMU file.

    Returns
    -------
    fmpy.model_description.ModelDescription

    Raises
    ------
    qauv.errors.ConfigurationError
        The file is missing or a directory, unreadable, or not an FMI 2.0 or 3.0 co-simulation FMU, or an
        FMI 3.0 one that needs more than fixed-step co-simulation (clocks), or it has no binary for this
        platform.
    """
    if fmu.is_dir():
        raise ConfigurationError(f"instance {name}: FMU path {fmu} is a directory, expected an .fmu file")
    if not fmu.is_file():
        raise ConfigurationError(f"instance {name}: FMU file {fmu} does not exist (export it there from the tool "
                                 "that makes it; `qauv build` writes the package's own)")
    try:
        # fmpy's validation would refuse any input without a start value, also a connected one
        model = read_model_description(str(fmu), validate=False)
    except Exception as error:  # fmpy raises plain Exceptions for malformed FMUs
        detail = "; ".join(line.strip() for line in str(error).splitlines() if line.strip())
        raise ConfigurationError(f"instance {name}: {fmu} is not a readable FMU: {detail}") from None
    if model.fmiVersion not in FMI_VERSIONS or (model.coSimulation is None and model.modelExchange is None):
        raise ConfigurationError(f"instance {name}: {fmu} is not an FMI 2.0 or 3.0 co-simulation or Model Exchange "
                                 f"FMU (fmiVersion {model.fmiVersion}, co-simulation "
                                 f"{'yes' if model.coSimulation else 'no'}, Model Exchange "
                                 f"{'yes' if model.modelExchange else 'no'})")
    for refused, what in _FMI3_REFUSED:
        if model.fmiVersion == "3.0" and refused(model):
            raise ConfigurationError(f"instance {name}: {fmu} {what}, which fixed-step co-simulation does not "
                                     "run (docs/fmi3.md §3)")
    _check_binary(name, fmu, model)
    return model


def _check_binary(name: str, fmu: Path, model: ModelDescription) -> None:
    """Refuse an FMU that has no binary for this platform (binaries/<platform>/<model identifier>.so)."""
    interface = model.coSimulation or model.modelExchange
    if interface is None:  # neither interface: refused where the instance is made, naming that
        return
    folder = platform if model.fmiVersion == "2.0" else platform_tuple
    binary = f"binaries/{folder}/{interface.modelIdentifier}{sharedLibraryExtension}"
    with zipfile.ZipFile(fmu) as archive:
        names = archive.namelist()
    if binary not in names:
        there = sorted({n.split("/")[1] for n in names if n.startswith("binaries/") and n.count("/") > 1})
        raise ConfigurationError(f"instance {name}: {fmu} has no binary for this platform ({binary}); it has "
                                 f"{', '.join(there) if there else 'none'}: rebuild or export it for {folder}")
