"""One entry to every system format: the reader chosen by the file's suffix."""
from pathlib import Path

from qauv.cosim.engine.system import Component, System
from qauv.cosim.formats.exchange import plan_read
from qauv.cosim.formats.osp import read_osp
from qauv.cosim.formats.ssp import read_ssp
from qauv.cosim.formats.system_file import read_toml
from qauv.errors import ConfigurationError


def read_fmu(path, prepare=None):
    """The Plan of one FMU run alone, as instance `<file name without .fmu>` (dots made underscores).

    Its inputs are unconnected: each takes its start value, unless set (a
    parameter entry, `--set`) or given by an input table, as in any system.
    The experiment comes from its DefaultExperiment unless set.

    Parameters
    ----------
    path : path-like
        The .fmu file.
    prepare : callable, optional
        prepare(system) is called on the System before it is planned.

    Returns
    -------
    qauv.cosim.engine.plan.Plan
    """
    path = Path(path)
    return plan_read(path, System(components=[Component(path.stem.replace(".", "_"), path)]), prepare)


#: Reader of each system-file suffix; each returns a Plan. A folder is read as an OSP configuration.
READERS = {".toml": read_toml, ".ssp": read_ssp, ".xml": read_osp, ".fmu": read_fmu}


def load_system(path, prepare=None):
    """The Plan of a system file: TOML (.toml), SSP archive (.ssp), OSP configuration (.xml or its folder)
    or one FMU (.fmu, see read_fmu).

    Parameters
    ----------
    path : path-like
        The system file.
    prepare : callable, optional
        prepare(system) is called on the System read before it is planned, e.g. to
        change its settings or build its FMUs.

    Returns
    -------
    qauv.cosim.engine.plan.Plan
        The system checked once against its FMUs' model descriptions.

    Raises
    ------
    qauv.errors.ConfigurationError
        An unknown suffix, or what the reader refuses, naming the file.
    """
    path = Path(path)
    if path.is_dir():
        return read_osp(path, prepare=prepare)
    if path.suffix not in READERS:
        raise ConfigurationError(f"system file {path}: unknown kind {path.suffix!r} (expected {', '.join(READERS)})")
    return READERS[path.suffix](path, prepare=prepare)
