"""Build the package's own FMUs that a system uses when they are missing or older than their sources."""
import sys
from pathlib import Path

from qauv.fmus.build import SLAVES, build_fmu, is_stale

from qauv.cosim.studies.scenario import FMU_DIR


def build_stale(system, log=None):
    """(Re)build each fmus/<name>.fmu (relative to the working directory) of `system` that is stale.

    Only the FMUs `qauv build` makes, and only in fmus/: an FMU elsewhere is used as it is.
    """
    fmu_dir = FMU_DIR.resolve()
    for component in system.components:
        path = Path(component.fmu).resolve()
        if path.parent == fmu_dir and path.suffix == ".fmu" and path.stem in SLAVES and is_stale(path.stem, fmu_dir):
            print(f"building {FMU_DIR / path.name}", file=log or sys.stderr)
            build_fmu(path.stem, fmu_dir)
