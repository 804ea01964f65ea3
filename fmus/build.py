"""Build the QAUV FMUs: pythonfmu packaging, a completed model description and a loader binary.

`build_fmu("QAUVPlant", out_dir)` writes out_dir/QAUVPlant.fmu. The FMU's
binaries/linux64/<id>.so is fmus/native/python_loader.c compiled here with the
system C compiler against this CPython's libpython, with pythonfmu's own
wrapper beside it, so that the FMU runs in hosts that have no Python.
"""
import os
import shutil
import subprocess
import sys
import sysconfig
import tempfile
import zipfile
from dataclasses import dataclass
from pathlib import Path

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent


class BuildError(RuntimeError):
    """The FMU cannot be built here; the message says what is missing."""


@dataclass(frozen=True)
class SlaveSpec:
    """What goes into one FMU: the slave script and the packages it imports."""

    script: str
    packages: tuple


SLAVES = {
    "QAUVPlant": SlaveSpec("slaves/qauv_plant.py", ("plant",)),
    "QAUVController": SlaveSpec("slaves/qauv_controller.py", ("plant", "controller")),
}
SUPPORT = ("slaves/slave_support.py",)
PLATFORM = "linux64"


def sources(name):
    """Every file whose change calls for a rebuild of FMU `name`."""
    spec = SLAVES[name]
    files = [HERE / spec.script, HERE / "native" / "python_loader.c", Path(__file__).resolve(),
             HERE / "model_description.py", HERE / "units.py"] + [HERE / s for s in SUPPORT]
    for package in spec.packages:
        files += sorted((ROOT / package).glob("*.py"))
    return files


def is_stale(name, out_dir):
    """True when out_dir/<name>.fmu is missing or older than one of its sources."""
    fmu = Path(out_dir) / f"{name}.fmu"
    if not fmu.exists():
        return True
    built = fmu.stat().st_mtime
    return any(f.stat().st_mtime > built for f in sources(name))


def build_fmu(name, out_dir="fmus"):
    """Build FMU `name` (a key of SLAVES) into out_dir; return its path."""
    from pythonfmu import FmuBuilder

    if name not in SLAVES:
        raise BuildError(f"unknown FMU {name!r}: expected one of {sorted(SLAVES)}")
    if not sys.platform.startswith("linux") or sys.maxsize < 2**32:
        raise BuildError(f"platform {sys.platform!r}: the FMU loader is built for {PLATFORM} only")
    spec = SLAVES[name]
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    with tempfile.TemporaryDirectory(prefix="qauv_build_") as tmp:
        tmp = Path(tmp)
        staged = _stage_packages(spec.packages, tmp / "packages")
        script = HERE / spec.script
        raw = FmuBuilder.build_FMU(script, dest=tmp / f"{name}.raw.fmu",
                                   project_files=staged + [HERE / s for s in SUPPORT])
        loader = _compile_loader(name, tmp)
        variables = _slave_variables(name)
        target = out_dir / f"{name}.fmu"
        partial = out_dir / f".{name}.fmu.partial"
        _repackage(Path(raw), partial, name, loader, variables)
        os.replace(partial, target)
    return target


def _stage_packages(packages, dest):
    """Copy the source packages without byte-code caches."""
    staged = []
    for package in packages:
        target = dest / package
        shutil.copytree(ROOT / package, target, ignore=shutil.ignore_patterns("__pycache__", "*.pyc"))
        staged.append(target)
    return staged


def _slave_variables(name):
    """The VARIABLES declaration of the slave class `name`."""
    sys.path.insert(0, str(HERE / "slaves"))
    try:
        import importlib
        module = importlib.import_module(Path(SLAVES[name].script).stem)
    finally:
        sys.path.pop(0)
    return getattr(module, name).VARIABLES


def libpython_path():
    """Absolute path of this CPython's shared library, which the FMU loads."""
    if not sysconfig.get_config_var("Py_ENABLE_SHARED"):
        raise BuildError(f"{sys.executable} is a CPython built without --enable-shared: the FMU "
                         "needs libpython as a shared library; use a CPython that has one")
    path = Path(sysconfig.get_config_var("LIBDIR")) / sysconfig.get_config_var("INSTSONAME")
    if not path.exists():
        raise BuildError(f"libpython {path} does not exist")
    return path


def _wrapper_name(name):
    return f"{name}.pythonfmu.so"


def _compile_loader(name, tmp):
    import fmpy

    compiler = os.environ.get("CC", "cc")
    if shutil.which(compiler) is None:
        raise BuildError(f"C compiler {compiler!r} not found: install gcc (or set CC) to build the FMU loader")
    out = tmp / f"{name}.so"
    command = [compiler, "-shared", "-fPIC", "-O2", "-fvisibility=hidden",
               f"-I{Path(fmpy.__file__).parent / 'c-code'}",
               f'-DPYTHONFMU_LIBPYTHON="{libpython_path()}"',
               f'-DPYTHONFMU_WRAPPER="{_wrapper_name(name)}"',
               str(HERE / "native" / "python_loader.c"), "-o", str(out), "-ldl", "-pthread"]
    result = subprocess.run(command, capture_output=True, text=True)
    if result.returncode != 0:
        raise BuildError(f"compiling the FMU loader failed:\n{' '.join(command)}\n{result.stderr}")
    return out


def _repackage(raw, target, name, loader, variables):
    """Copy pythonfmu's FMU with our model description and binaries; drop untested platforms."""
    from .model_description import complete

    wrapper_arc = f"binaries/{PLATFORM}/{name}.so"
    with zipfile.ZipFile(raw) as src, zipfile.ZipFile(target, "w", zipfile.ZIP_DEFLATED) as dst:
        for item in src.infolist():
            arc = item.filename
            if arc.startswith("binaries/"):
                if arc == wrapper_arc:
                    dst.writestr(f"binaries/{PLATFORM}/{_wrapper_name(name)}", src.read(item))
                continue
            data = src.read(item)
            if arc == "modelDescription.xml":
                data = complete(data, variables)
            dst.writestr(arc, data)
        dst.write(loader, wrapper_arc)


def main(names=None, out_dir="fmus"):
    """Build the named FMUs (default: all) and return their paths."""
    return [build_fmu(n, out_dir) for n in (names or SLAVES)]
