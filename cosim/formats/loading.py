"""One entry to every system format: the reader chosen by the file's suffix."""
from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING

from qauv.cosim.engine.plan import Plan
from qauv.cosim.engine.system import Component, System
from qauv.cosim.formats.exchange import plan_read
from qauv.cosim.formats.osp import osp_system
from qauv.cosim.formats.ssp import ssp_system
from qauv.cosim.formats.system_file import toml_system
from qauv.errors import ConfigurationError

if TYPE_CHECKING:
    from os import PathLike

    from fmpy.model_description import ModelDescription


def fmu_system(path: str | PathLike[str]) -> tuple[System, None]:
    """(System, None) of one FMU run alone, as instance `<file name without .fmu>` (dots made underscores).

    Its inputs are unconnected: each takes its start value, unless set (a
    parameter entry, `--set`) or given by an input table, as in any system.
    The experiment comes from its DefaultExperiment unless set.

    Parameters
    ----------
    path : path-like
        The .fmu file.

    Returns
    -------
    tuple
        (qauv.cosim.engine.system.System, None): no model description is read yet.
    """
    path = Path(path)
    return System(components=[Component(path.stem.replace(".", "_"), path)]), None


#: Reader of each system-file suffix: path -> (System, {FMU path: model description read} or None).
#: A folder is read as an OSP configuration.
READERS = {".toml": toml_system, ".ssp": ssp_system, ".xml": osp_system, ".fmu": fmu_system}


def read_system(path: str | PathLike[str]) -> tuple[System, dict[Path, ModelDescription] | None]:
    """The System of a system file, not yet planned: TOML (.toml), SSP archive (.ssp), OSP configuration (.xml
    or its folder) or one FMU (.fmu, see fmu_system).

    Parameters
    ----------
    path : path-like
        The system file.

    Returns
    -------
    tuple
        (qauv.cosim.engine.system.System, models): models are the model descriptions the reader read, by FMU
        path (or None), for `plan_read(path, system, models)` after the System is changed or its FMUs built.

    Raises
    ------
    qauv.errors.ConfigurationError
        An unknown suffix, or what the reader refuses, naming the file.
    """
    path = Path(path)
    if path.is_dir():
        return osp_system(path)
    if path.suffix not in READERS:
        raise ConfigurationError(f"system file {path}: unknown kind {path.suffix!r} (expected {', '.join(READERS)})")
    return READERS[path.suffix](path)


def load_system(path: str | PathLike[str]) -> Plan:
    """The Plan of a system file (see read_system), checked once against its FMUs' model descriptions.

    Parameters
    ----------
    path : path-like
        The system file.

    Returns
    -------
    qauv.cosim.engine.plan.Plan

    Raises
    ------
    qauv.errors.ConfigurationError
        An unknown suffix, or what the reader or the check refuses, naming the file.
    """
    return plan_read(path, *read_system(path))
