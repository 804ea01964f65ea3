"""FMU files extracted once and reused by every run of a process, keyed by the SHA-256 of their content.

A host that runs many systems of the same FMUs (a sweep's worker) reads each
model description and extracts each FMU once, instead of once per run:
make_plan takes the model descriptions (`models`), Master.run the folders
(`unpacked`) and leaves them in place. The same content under any path shares
one folder; different content never does. close() deletes the folders.

Extraction is atomic: each FMU is extracted into a temporary folder of its
own, a completeness marker is written last, and the folder is renamed to its
digest. A folder is used only when it holds the marker, so an extraction cut
short (a crash, a full disk) is never taken for a complete one; a lock makes
the threads of one process (a Dask worker with several threads) share the
cache safely.
"""
import hashlib
import shutil
import tempfile
import threading
from pathlib import Path

from fmpy import extract

from qauv.cosim.engine.plan import read_model

#: The file written last into an extracted folder: its presence means the extraction is complete.
COMPLETE = ".qauv-complete"


class ExtractedFMUs:
    """FMU files extracted into folders of one temporary directory, named by the SHA-256 of each file."""

    def __init__(self):
        self.root = Path(tempfile.mkdtemp(prefix="qauv-extracted-"))
        self.models = {}  # digest -> fmpy ModelDescription
        self.lock = threading.Lock()

    def prepare(self, system):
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
        models, folders = {}, {}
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

    def _folder(self, fmu, digest):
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
        finally:
            shutil.rmtree(partial, ignore_errors=True)
        return folder

    def close(self):
        """Delete every extracted folder."""
        shutil.rmtree(self.root, ignore_errors=True)


def _digest(name, fmu):
    """The SHA-256 of FMU file `fmu` (hex); an unreadable file is read_model's ConfigurationError."""
    try:
        return hashlib.sha256(fmu.read_bytes()).hexdigest()
    except OSError:
        read_model(name, fmu)  # names the instance and what is wrong with the file
        raise
