"""Build the package's own FMUs that a system uses, in the FMU folder (qauv.fmus.packaging.cache), when needed."""
from __future__ import annotations

import difflib
import sys
from pathlib import Path

from filelock import FileLock

from qauv.errors import ConfigurationError
from qauv.fmus.packaging.build import build_fmu, is_stale
from qauv.fmus.packaging.cache import fmu_dir, is_cache
from qauv.fmus.packaging.sources import SLAVES

TYPE_CHECKING = False  # typing.TYPE_CHECKING without loading typing; pyright and ruff take it as True
if TYPE_CHECKING:
    from os import PathLike
    from typing import TextIO

    from qauv.cosim.engine.system import System


def our_fmu(path: str | PathLike[str], log: TextIO | None = None) -> Path:
    """`path`, or the package's own FMU of that file name in the FMU folder when no file is at `path`.

    So that QAUVController.fmu, fmus/QAUVPlant.fmu or ../../fmus/QAUVPlant.fmu name the package's FMUs
    whether or not `qauv build` has written them there: build_stale then builds them in the FMU folder
    (the user cache unless --fmu-dir names one) when they are missing.

    Parameters
    ----------
    path : path-like
        An FMU file as a system file, --controller or a sweep spec names it.
    log : file, optional
        Where a "PATH: not there; the package's own FMUDIR/NAME.fmu" note goes (default: stderr).

    Returns
    -------
    pathlib.Path
    """
    path = Path(path)
    if path.exists() or path.suffix != ".fmu":
        return path
    if path.stem not in SLAVES:
        # a misspelt one of ours (a letter or two: an FMU of another name is someone else's)
        if close := difflib.get_close_matches(path.name, [f"{name}.fmu" for name in SLAVES], n=1, cutoff=0.9):
            raise ConfigurationError(f"FMU file {path} does not exist; did you mean {close[0]!r}, one of the "
                                     "package's own (found by name)?")
        return path
    ours = fmu_dir() / path.name
    if ours.resolve() != path.resolve():
        print(f"{path}: not there; using the package's own {ours}", file=log or sys.stderr)
    return ours


def build_stale(system: System, log: TextIO | None = None, by_name: bool = True) -> None:
    """Build each FMU of `system` that lies in the FMU folder (qauv.fmus.packaging.cache.fmu_dir), missing or stale.

    With `by_name`, a component whose FMU file is missing but named as one of the package's own FMUs is pointed
    at that FMU in the FMU folder first (our_fmu); a sweep spec, whose fmu_dir names the folder itself, does
    without.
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
    by_name : bool
        Point missing FMUs named as ours at the FMU folder's.
    """
    for component in system.components if by_name else ():
        component.fmu = our_fmu(component.fmu, log)
    folder = fmu_dir()
    cache = is_cache(folder)
    wanted = [Path(c.fmu) for c in system.components
              if Path(c.fmu).resolve().parent == folder.resolve() and Path(c.fmu).suffix == ".fmu"
              and Path(c.fmu).stem in SLAVES]

    def needed(path: Path) -> bool:
        return not path.exists() if cache else is_stale(path.stem, folder)

    if not any(needed(p) for p in wanted):
        return
    folder.mkdir(parents=True, exist_ok=True)
    with FileLock(folder / ".build.lock"):
        for path in dict.fromkeys(wanted):
            if needed(path):
                print(f"building {path}", file=log or sys.stderr)
                build_fmu(path.stem, folder)
