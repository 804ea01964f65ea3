"""FMU files extracted once and reused by every run of a process, keyed by the SHA-256 of their content.

A host that runs many systems of the same FMUs (a sweep's worker) reads each
model description and extracts each FMU once, instead of once per run:
make_plan takes the model descriptions (`models`), Master.run the folders
(`unpacked`) and leaves them in place. The same content under any path shares
one folder; different content never does. close() deletes the folders.
"""
import hashlib
import shutil
import tempfile
from pathlib import Path

from fmpy import extract

from qauv.cosim.engine.plan import read_model


class ExtractedFMUs:
    """FMU files extracted into folders of one temporary directory, named by the SHA-256 of each file."""

    def __init__(self):
        self.root = Path(tempfile.mkdtemp(prefix="qauv-extracted-"))
        self.models = {}  # digest -> fmpy ModelDescription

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
            if digest not in self.models:
                self.models[digest] = read_model(component.name, fmu)
            models[fmu], folders[fmu] = self.models[digest], self._folder(fmu, digest)
        return models, folders

    def _folder(self, fmu, digest):
        folder = self.root / digest
        if not folder.is_dir():
            partial = self.root / f"{digest}.partial"
            shutil.rmtree(partial, ignore_errors=True)
            extract(str(fmu), unzipdir=str(partial))
            partial.rename(folder)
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
