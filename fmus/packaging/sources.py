"""What each of the package's FMUs is built from: its slave module, the model packages it carries, and the
list of every source file whose change calls for a rebuild (fmus/packaging/build.py builds,
fmus/packaging/cache.py hashes them, fmus/packaging/compile.py compiles the model packages)."""
from dataclasses import dataclass
from pathlib import Path

HERE = Path(__file__).resolve().parent.parent  # the fmus folder
#: The qauv package folder: the model packages an FMU carries are its subpackages.
QAUV = HERE.parent


@dataclass(frozen=True)
class SlaveSpec:
    """What goes into one FMU: its slave module (in qauv.fmus.slaves), the model packages it imports and the other
    modules of qauv.fmus.slaves it imports (file names)."""

    module: str
    packages: tuple
    files: tuple = ()


SLAVES = {
    "QAUVPlant": SlaveSpec("qauv_plant", ("plant",)),
    "QAUVPlantLag": SlaveSpec("qauv_plant", ("plant",)),
    "QAUVController": SlaveSpec("qauv_controller", ("plant", "controller")),
    "OceanCurrent": SlaveSpec("ocean_current", ("plant", "ocean")),
    "QAUVBaseline": SlaveSpec("qauv_baseline", ("plant", "controller")),
    "QAUVBridge": SlaveSpec("qauv_bridge", ("plant",), ("wire.py",)),
    "QAUVSensors": SlaveSpec("qauv_sensors", ("plant", "ocean", "sensors")),
    "QAUVNavigation": SlaveSpec("qauv_navigation", ("plant", "navigation")),
}
SLAVE_FILES = ("__init__.py", "slave_support.py", "compiled.py")
#: The model packages compiled with Cython (fmus/packaging/compile.py): in each FMU and for the installed qauv.
MODEL_PACKAGES = ("plant", "controller", "ocean", "sensors", "navigation")


def sources(name: str, standalone: bool = False) -> list[Path]:
    """Every file whose change calls for a rebuild of an FMU.

    Parameters
    ----------
    name : str
        The FMU's model identifier, a key of SLAVES.
    standalone : bool
        For its standalone build: with the code that packs the runtime (docs/standalone.md).

    Returns
    -------
    list of pathlib.Path
    """
    spec = SLAVES[name]
    packaging = ("build.py", "model_description.py", "units.py", "compile.py")
    packaging += ("standalone.py", "ctypes_host.py") if standalone else ()
    files = [HERE / "slaves" / f"{spec.module}.py", *sorted((HERE / "native").glob("*.[ch]")), Path(__file__).resolve(),
             HERE / "layout.py", *(HERE / "packaging" / f for f in packaging)]
    files += [HERE / "slaves" / s for s in SLAVE_FILES + spec.files]
    for package in spec.packages:
        files += model_files(package)
    return files


def model_files(package: str, root: str | Path = QAUV) -> list[Path]:
    """The files of a model package that an FMU carries and compiles.

    Parameters
    ----------
    package : str
        The model package's folder name ("plant", "controller").
    root : str or pathlib.Path
        The folder holding it (default: this qauv package).

    Returns
    -------
    list of pathlib.Path
        Its Python sources, then the augmenting .pxd files that give the compiled build its C
        types (see fmus/packaging/compile.py).
    """
    return sorted((Path(root) / package).glob("*.py")) + sorted((Path(root) / package).glob("*.pxd"))
