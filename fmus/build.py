"""Build the QAUV FMUs: pythonfmu packaging, a completed model description and a loader binary.

`build_fmu("QAUVPlant", out_dir)` writes out_dir/QAUVPlant.fmu. The FMU's
binaries/linux64/<id>.so is fmus/native/python_loader.c compiled here with the
system C compiler against this CPython's libpython, with pythonfmu's own
wrapper beside it, so that the FMU runs in hosts that have no Python.
"""
import hashlib
import importlib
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
#: The qauv package folder: the model packages an FMU carries are its subpackages.
QAUV = HERE.parent


class BuildError(RuntimeError):
    """The FMU cannot be built here; the message says what is missing."""


@dataclass(frozen=True)
class SlaveSpec:
    """What goes into one FMU: its slave module (in qauv.fmus.slaves) and the model packages it imports."""

    module: str
    packages: tuple


SLAVES = {
    "QAUVPlant": SlaveSpec("qauv_plant", ("plant",)),
    "QAUVController": SlaveSpec("qauv_controller", ("plant", "controller")),
}
SLAVE_FILES = ("__init__.py", "slave_support.py")
PLATFORM = "linux64"


def sources(name):
    """Every file whose change calls for a rebuild of FMU `name`."""
    spec = SLAVES[name]
    files = [HERE / "slaves" / f"{spec.module}.py", HERE / "native" / "python_loader.c", Path(__file__).resolve(),
             HERE / "model_description.py", HERE / "units.py"] + [HERE / "slaves" / s for s in SLAVE_FILES]
    for package in spec.packages:
        files += sorted((QAUV / package).glob("*.py"))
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
    if name not in SLAVES:
        raise BuildError(f"unknown FMU {name!r}: expected one of {sorted(SLAVES)}")
    if not sys.platform.startswith("linux") or sys.maxsize < 2**32:
        raise BuildError(f"platform {sys.platform!r}: the FMU loader is built for {PLATFORM} only")
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    with tempfile.TemporaryDirectory(prefix="qauv_build_") as tmp:
        tmp = Path(tmp)
        script, package = _stage(name, tmp / "stage")
        raw = _pythonfmu_build(script, package, tmp / f"{name}.raw.fmu")
        loader = _compile_loader(name, tmp)
        variables = _slave_variables(name)
        target = out_dir / f"{name}.fmu"
        partial = out_dir / f".{name}.fmu.partial"
        _repackage(Path(raw), partial, name, loader, variables, script)
        os.replace(partial, target)
    return target


def _stage(name, dest):
    """Copy what FMU `name` carries under a package name unique to these sources; return (script, package dir).

    The package, qauv_<hash of the sources>, holds the model packages and the
    slave modules with their relative imports intact, so the FMU runs the code it
    carries whatever the host process has imported (the installed qauv, or
    another FMU's copy). The script is the module pythonfmu loads: it puts the
    slave module in its own place in sys.modules, so that what pythonfmu's
    wrapper holds is a module the package keeps alive too.
    """
    spec = SLAVES[name]
    files = {f"{package}/{f.relative_to(QAUV / package)}": f.read_bytes()
             for package in spec.packages for f in sorted((QAUV / package).glob("*.py"))}
    files["__init__.py"] = b'"""The model code of one QAUV FMU build, under a name of its own."""\n'
    files["fmus/__init__.py"] = b""
    for f in SLAVE_FILES + (f"{spec.module}.py",):
        files[f"fmus/slaves/{f}"] = (HERE / "slaves" / f).read_bytes()
    digest = hashlib.sha256()
    for arc in sorted(files):
        digest.update(arc.encode() + b"\0" + files[arc] + b"\0")
    package = dest / f"qauv_{digest.hexdigest()[:16]}"
    for arc, data in files.items():
        (package / arc).parent.mkdir(parents=True, exist_ok=True)
        (package / arc).write_bytes(data)
    script = dest / f"{package.name}_build.py"
    script.write_text(f'"""Entry module of {name}: it stands for the slave module of this build\'s own package."""\n'
                      f"import sys\n\nfrom {package.name}.fmus.slaves import {spec.module}\n"
                      f"from {package.name}.fmus.slaves.{spec.module} import {name}  # noqa: F401\n\n"
                      f"sys.modules[__name__] = {spec.module}\n")
    return script, package


def _pythonfmu_build(script, package, dest):
    """pythonfmu's FMU of `script` with `package` in its resources; sys.path is restored after.

    pythonfmu imports `script` by its module name at build time. The FMU loads
    it under another name (see `_repackage`): pythonfmu's wrapper keeps the module
    it loaded, and an FMU of these sources run in this process must not hand
    its copy to the build.
    """
    from pythonfmu import FmuBuilder

    path = list(sys.path)
    try:
        return FmuBuilder.build_FMU(script, dest=dest, project_files=[package])
    finally:
        sys.path[:] = path
        sys.modules.pop(script.stem, None)


def _slave_variables(name):
    """The VARIABLES declaration of the slave class `name`."""
    module = importlib.import_module(f"qauv.fmus.slaves.{SLAVES[name].module}")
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


def _repackage(raw, target, name, loader, variables, script):
    """Copy pythonfmu's FMU with our model description and binaries; drop untested platforms.

    The entry module `script` is renamed qauv_<hash>_<slave module> (see `_pythonfmu_build`).
    """
    from qauv.fmus.model_description import complete

    wrapper_arc = f"binaries/{PLATFORM}/{name}.so"
    entry = script.stem.removesuffix("_build") + "_" + SLAVES[name].module
    renamed = {f"resources/{script.name}": f"resources/{entry}.py"}
    with zipfile.ZipFile(raw) as src, zipfile.ZipFile(target, "w", zipfile.ZIP_DEFLATED) as dst:
        for item in src.infolist():
            arc = item.filename
            if arc.startswith("binaries/"):
                if arc == wrapper_arc:
                    dst.writestr(f"binaries/{PLATFORM}/{_wrapper_name(name)}", src.read(item))
                continue
            data = src.read(item)
            if arc == "modelDescription.xml":
                data = complete(data, variables, name)
            elif arc == "resources/slavemodule.txt":
                data = entry.encode()
            dst.writestr(renamed.get(arc, arc), data)
        dst.write(loader, wrapper_arc)


def main(names=None, out_dir="fmus"):
    """Build the named FMUs (default: all) and return their paths."""
    return [build_fmu(n, out_dir) for n in (names or SLAVES)]
