"""FMU files extracted once and reused by later runs, keyed by the SHA-256 of their content.

A host that runs many systems of the same FMUs (a sweep's worker) reads each
model description and extracts each FMU once, instead of once per run:
make_plan takes the model descriptions (`models`), Master.run the folders
(`unpacked`) and leaves them in place. The same content under any path shares
one folder; different content never does. With no root the folders live in a
temporary directory that close() deletes; with a root (`qauv run`: the user
cache, qauv.fmus.packaging.cache) they stay there for the next process.

Extraction is atomic: each FMU is extracted into a temporary folder of its
own, a completeness marker is written last, and the folder is renamed to its
digest. A folder is used only when it holds the marker, so an extraction cut
short (a crash, a full disk) is never taken for a complete one; a lock makes
the threads of one process (a Dask worker with several threads) share the
cache safely, and the rename lets processes share a root: the first complete
folder wins.
"""
from __future__ import annotations

import hashlib
import shutil
import tempfile
import threading
from pathlib import Path
from typing import TYPE_CHECKING

from fmpy import extract

from qauv.cosim.engine.fmu_files import read_model

if TYPE_CHECKING:
    from os import PathLike

    from fmpy.model_description import ModelDescription

    from qauv.cosim.engine.plan import Plan
    from qauv.cosim.engine.system import System

#: The file written last into an extracted folder: its presence means the extraction is complete.
COMPLETE = ".qauv-complete"


class ExtractedFMUs:
    """FMU files extracted into folders of one directory, named by the SHA-256 of each file.

    root: a folder kept after close() (made if missing); None: a temporary one that close() deletes.
    """

    def __init__(self, root: str | PathLike[str] | None = None) -> None:
        self.kept = root is not None
        if root is not None:
            Path(root).mkdir(parents=True, exist_ok=True)
        self.root = Path(root) if root is not None else Path(tempfile.mkdtemp(prefix="qauv-extracted-"))
        self.models: dict[str, ModelDescription] = {}  # digest -> fmpy ModelDescription
        self.lock = threading.Lock()

    def prepare(self, system: System) -> tuple[dict[Path, ModelDescription], dict[Path, Path]]:
        """The model descriptions and extracted folders of the FMUs of `system`, each read and extracted once.

        Parameters
        ----------
        system : qauv.cosim.engine.system.System
            Its components' FMU files (read here to hash them).

        Returns
        -------
        tuple of dict
            ({FMU path: fmpy ModelDescription}, {FMU path: folder}), for
            make_plan(system, models) and Master.run(..., unpacked=folders).

        Raises
        ------
        qauv.errors.ConfigurationError
            An FMU file is missing or is not an FMI 2.0 co-simulation FMU (see read_model).
        """
        models: dict[Path, ModelDescription] = {}
        folders: dict[Path, Path] = {}
        for component in system.components:
            fmu = Path(component.fmu)
            if fmu in models:
                continue
            digest = _digest(component.name, fmu)
            with self.lock:
                if digest not in self.models:
                    self.models[digest] = read_model(component.name, fmu)
                models[fmu], folders[fmu] = self.models[digest], self._folder(fmu, digest)
        return models, folders

    def unpacked(self, plan: Plan) -> dict[Path, Path]:
        """The extracted folder of each FMU of a Plan, for Master.run(..., unpacked=...).

        Parameters
        ----------
        plan : qauv.cosim.engine.plan.Plan

        Returns
        -------
        dict
            {FMU path: folder}.
        """
        folders: dict[Path, Path] = {}
        for instance in plan.instances:
            if instance.fmu not in folders:
                with self.lock:
                    folders[instance.fmu] = self._folder(instance.fmu, _digest(instance.name, Path(instance.fmu)))
        return folders

    def _folder(self, fmu: Path, digest: str) -> Path:
        """The complete folder of `digest`, extracted from `fmu` unless a complete one is there."""
        folder = self.root / digest
        if (folder / COMPLETE).is_file():
            return folder
        shutil.rmtree(folder, ignore_errors=True)  # incomplete: never reused
        partial = Path(tempfile.mkdtemp(prefix=f"{digest}.partial-", dir=self.root))
        try:
            extract(str(fmu), unzipdir=str(partial))
            (partial / COMPLETE).write_text(digest)
            partial.rename(folder)
        except OSError:
            if not (folder / COMPLETE).is_file():  # else another process renamed its complete copy first
                raise
        finally:
            shutil.rmtree(partial, ignore_errors=True)
        return folder

    def close(self) -> None:
        """Delete every extracted folder, unless the root is one to keep."""
        if not self.kept:
            shutil.rmtree(self.root, ignore_errors=True)


def _digest(name: str, fmu: Path) -> str:
    """The SHA-256 of FMU file `fmu` (hex); an unreadable file is read_model's ConfigurationError."""
    try:
        return hashlib.sha256(fmu.read_bytes()).hexdigest()
    except OSError:
        read_model(name, fmu)  # names the instance and what is wrong with the file
        raise
