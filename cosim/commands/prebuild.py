"""Build the package's own FMUs that a system uses, in the FMU folder (qauv.fmus.packaging.cache), when needed."""
import sys
from pathlib import Path

from qauv.fmus.packaging.build import build_fmu, is_stale
from qauv.fmus.packaging.cache import fmu_dir, is_cache
from qauv.fmus.packaging.sources import SLAVES


def build_stale(system, log=None):
    """Build each FMU of `system` that lies in the FMU folder (qauv.fmus.packaging.cache.fmu_dir), missing or stale.

    In the cache (keyed by the sources' hash) an FMU is built when missing; in a
    folder the user named (--fmu-dir, QAUV_FMU_DIR) also when older than its
    sources. Only the FMUs `qauv build` makes: an FMU elsewhere is used as it is.
    A lock in the folder makes concurrent commands build each FMU once.

    Parameters
    ----------
    system : qauv.cosim.engine.system.System
        Its components' FMU paths.
    log : file, optional
        Where "building PATH" lines go (default: stderr).
    """
    folder = fmu_dir()
    cache = is_cache(folder)
    wanted = [Path(c.fmu) for c in system.components
              if Path(c.fmu).resolve().parent == folder.resolve() and Path(c.fmu).suffix == ".fmu"
              and Path(c.fmu).stem in SLAVES]

    def needed(path):
        return not path.exists() if cache else is_stale(path.stem, folder)

    if not any(needed(p) for p in wanted):
        return
    from filelock import FileLock  # imported only to build: a twentieth of a second at every start otherwise

    folder.mkdir(parents=True, exist_ok=True)
    with FileLock(folder / ".build.lock"):
        for path in dict.fromkeys(wanted):
            if needed(path):
                print(f"building {path}", file=log or sys.stderr)
                build_fmu(path.stem, folder)
