"""Build the QAUV FMUs: pythonfmu packaging, a completed model description and our FMI binaries.

`build_fmu("QAUVPlant", out_dir)` writes out_dir/QAUVPlant.fmu. pythonfmu's
builder writes the model description of the slave class and collects the
resources; the FMU's binaries are this package's own, compiled here with the
system C compiler: binaries/linux64/<id>.so is fmus/native/loader.c (it loads
this CPython's libpython when the host has none), <id>.binding.so is
fmus/native/binding.c (the FMI functions, calling the slave object directly).
pythonfmu's own wrapper library is not shipped.

`build_fmu(..., fmi_version=3)` builds the same slave as an FMI 3.0 co-simulation FMU: the
model description is the FMI 2.0 one translated (model_description.as_fmi3), the loader has
the FMI 3.0 entry points of fmus/native/fmi3.c over the same binding (docs/fmi3.md).

Builds are reproducible: the same sources, compiler and CPython give the same bytes. The
GUID is a hash of what the FMU is built from instead of pythonfmu's time-based one, the
generation time is omitted (or SOURCE_DATE_EPOCH's, where set), and the archive's members
are written in name order with fixed times and modes (docs/fmus.md, "Reproducible builds").
"""
import hashlib
import os
import shutil
import subprocess
import sys
import sysconfig
import tempfile
import time
import uuid
import xml.etree.ElementTree as ET
import zipfile
from collections.abc import Iterable, Sequence
from pathlib import Path

from qauv.errors import BuildError

from ..layout import PLATFORMS, binding_name
from .compile import compile_package
from .model_description import TIME_NAME, as_fmi3, complete
from .sources import QAUV, SLAVE_FILES, SLAVES, model_files, sources
from .standalone import binding_flags, runtime_files

TYPE_CHECKING = False  # typing.TYPE_CHECKING without importing typing; pyright and ruff take it as True
if TYPE_CHECKING:
    from ..slaves.slave_support import Var

HERE = Path(__file__).resolve().parent.parent  # the fmus folder
PLATFORM = PLATFORMS[2]
#: The FMI versions `build_fmu` builds.
FMI_VERSIONS = (2, 3)


def is_stale(name: str, out_dir: str | Path, standalone: bool = False) -> bool:
    """Whether an FMU must be rebuilt.

    Parameters
    ----------
    name : str
        The FMU's model identifier, a key of SLAVES.
    out_dir : str or pathlib.Path
        Where the FMU is kept.
    standalone : bool
        Whether it is the standalone build (its packing code counts among its sources).

    Returns
    -------
    bool
        True when out_dir/<name>.fmu is missing or older than one of its sources.
    """
    fmu = Path(out_dir) / f"{name}.fmu"
    if not fmu.exists():
        return True
    built = fmu.stat().st_mtime
    return any(f.stat().st_mtime > built for f in sources(name, standalone))


def build_fmu(name: str, out_dir: str | Path = "fmus", source_root: str | Path = QAUV, fmi_version: int = 2,
              standalone: bool = False) -> Path:
    """Build one of the package's FMUs.

    Parameters
    ----------
    name : str
        The model identifier, a key of SLAVES ("QAUVPlant", "QAUVController", ...).
    out_dir : str or pathlib.Path
        Folder of the FMU, made if missing; the FMU replaces any older one atomically.
    source_root : str or pathlib.Path
        The folder whose plant/, controller/ and fmus/slaves/ the FMU carries
        (default: this qauv package).
    fmi_version : int
        2 (FMI 2.0, the default) or 3 (FMI 3.0 co-simulation, docs/fmi3.md).
    standalone : bool
        Carry this CPython's runtime and start it isolated (qauv.fmus.packaging.standalone, docs/standalone.md).

    Returns
    -------
    pathlib.Path
        out_dir/<name>.fmu.

    Raises
    ------
    BuildError
        Unknown name or FMI version, another platform, no C compiler, or a CPython without a shared libpython.
    """
    if name not in SLAVES:
        raise BuildError(f"unknown FMU {name!r}: expected one of {sorted(SLAVES)}")
    if fmi_version not in FMI_VERSIONS:
        raise BuildError(f"fmi_version = {fmi_version!r}: expected one of {', '.join(map(str, FMI_VERSIONS))}")
    if not sys.platform.startswith("linux") or sys.maxsize < 2**32:
        raise BuildError(f"platform {sys.platform!r}: the FMU binaries are built for {PLATFORM} only")
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    with tempfile.TemporaryDirectory(prefix="qauv_build_") as tmp:
        tmp = Path(tmp)
        script, package = _stage(name, Path(source_root), tmp / "stage")
        raw, variables = _pythonfmu_build(name, script, package, tmp / f"{name}.raw.fmu")
        description = _model_description(Path(raw), name, variables, fmi_version,
                                         built_from=(package.name, fmi_version, standalone))
        binaries = _compile_binaries(name, package.name, tmp, fmi_version, description, standalone)
        if standalone:
            binaries.update(_standalone_runtime(name, source_root, tmp, fmi_version))
        target = out_dir / f"{name}.fmu"
        partial = out_dir / f".{name}.fmu.partial"
        _repackage(Path(raw), partial, description, binaries, drop={f"resources/{script.name}"})
        os.replace(partial, target)
    return target


def _stage(name: str, root: Path, dest: Path) -> tuple[Path, Path]:
    """Copy what FMU `name` carries under a package name unique to these sources; return (script, package dir).

    The package, qauv_<hash of the sources>, holds the model packages and the
    slave modules with their relative imports intact, so the FMU runs the code it
    carries whatever the host process has imported (the installed qauv, or
    another FMU's copy). The script is what pythonfmu's builder imports to write
    the model description; the FMU does not carry it.
    """
    spec = SLAVES[name]
    files = {f"{package}/{f.name}": f.read_bytes()
             for package in spec.packages for f in model_files(package, root)}
    files["__init__.py"] = b'"""The model code of one QAUV FMU build, under a name of its own."""\n'
    files["fmus/__init__.py"] = b""
    for f in SLAVE_FILES + spec.files + (f"{spec.module}.py",):
        files[f"fmus/slaves/{f}"] = (root / "fmus" / "slaves" / f).read_bytes()
    files.update(_pythonfmu_files())
    digest = hashlib.sha256()
    for arc in sorted(files):
        digest.update(arc.encode() + b"\0" + files[arc] + b"\0")
    package = dest / f"qauv_{digest.hexdigest()[:16]}"
    for arc, data in files.items():
        (package / arc).parent.mkdir(parents=True, exist_ok=True)
        (package / arc).write_bytes(data)
    compile_package(package, reuse=True)
    script = dest / f"{package.name}_build.py"
    script.write_text(f"from {package.name}.fmus.slaves.{spec.module} import {name}  # noqa: F401\n")
    return script, package


def _pythonfmu_files() -> dict[str, bytes]:
    """{pythonfmu/<module>.py: bytes} of the installed pythonfmu, which the FMU carries inside its package.

    As <package>.pythonfmu (its modules import each other relatively) it cannot be shadowed by a host's
    pythonfmu, as a top-level copy in the resources could (fmus/slaves/slave_support.py). Its __main__ (the
    builder's command line) stays out.
    """
    folder = Path(_pythonfmu().__file__).parent
    return {f"pythonfmu/{f.name}": f.read_bytes() for f in sorted(folder.glob("*.py")) if f.name != "__main__.py"}


def _pythonfmu():  # unannotated: pyright infers the module pythonfmu, more precise than ModuleType
    """The installed pythonfmu: its builder and the modules every FMU carries."""
    import pythonfmu  # inside: pythonfmu (~20 ms), only to build; every run imports build.py (prebuild)

    return pythonfmu


def _pythonfmu_build(name: str, script: Path, package: Path, dest: Path) -> "tuple[Path, tuple[Var, ...]]":
    """(pythonfmu's FMU of `script` with `package` in its resources, the staged slave's VARIABLES).

    sys.path and sys.modules are restored after. While the builder imports the slave, the package's own
    pythonfmu is the installed one it is a copy of, whose Fmi2Slave the builder looks for; a package of the
    same name already imported (an FMU of this build run in this process, with its own copy) is set aside
    meanwhile, so that the builder imports the staged one.
    """
    pythonfmu = _pythonfmu()
    ours = package.name
    aside = {m: sys.modules.pop(m) for m in list(sys.modules) if m == ours or m.startswith(f"{ours}.")}
    path, modules = list(sys.path), set(sys.modules)
    sys.modules[f"{ours}.pythonfmu"] = pythonfmu
    try:
        raw = pythonfmu.FmuBuilder.build_FMU(script, dest=dest, project_files=[package])
        return raw, getattr(sys.modules[f"{ours}.fmus.slaves.{SLAVES[name].module}"], name).VARIABLES
    finally:
        sys.path[:] = path
        for module in set(sys.modules) - modules:
            if module.startswith(ours):
                del sys.modules[module]
        sys.modules.update(aside)


def libpython_path() -> Path:
    """Absolute path of this CPython's shared library, which the FMU loads when its host has no Python.

    Returns
    -------
    pathlib.Path

    Raises
    ------
    BuildError
        This CPython has no shared library.
    """
    if not sysconfig.get_config_var("Py_ENABLE_SHARED"):
        raise BuildError(f"{sys.executable} is a CPython built without --enable-shared: the FMU "
                         "needs libpython as a shared library; use a CPython that has one")
    path = Path(sysconfig.get_config_var("LIBDIR")) / sysconfig.get_config_var("INSTSONAME")
    if not path.exists():
        raise BuildError(f"libpython {path} does not exist")
    return path


def libpython_soname() -> str:
    """The soname of this CPython's shared library (e.g. libpython3.11.so.1.0).

    The FMU asks the dynamic loader for it when the recorded path is gone.

    Returns
    -------
    str
    """
    return sysconfig.get_config_var("INSTSONAME")


def python_executable() -> Path:
    """The executable of this CPython (its base installation's, not a virtual environment's).

    The binding starts CPython as that program in a host that has none, so that the standard library it
    finds is this CPython's (fmus/native/binding.c, docs/binding.md §2).

    Returns
    -------
    pathlib.Path
    """
    return Path(sysconfig.get_config_var("BINDIR")) / f"python{sysconfig.get_config_var('VERSION')}"


def python_version() -> str:
    """The CPython the FMU is built for, "major.minor": its loader checks its host's against it (fmus/native/loader.c).

    Returns
    -------
    str

    Raises
    ------
    BuildError
        This CPython is a free-threaded build, for which the binding is not made.
    """
    if sysconfig.get_config_var("Py_GIL_DISABLED"):
        raise BuildError(f"{sys.executable} is a free-threaded CPython: the FMU binding needs a CPython with the GIL")
    return f"{sys.version_info.major}.{sys.version_info.minor}"


def _model_description(raw: Path, name: str, variables: "Sequence[Var]", fmi_version: int,
                       built_from: tuple[object, ...]) -> bytes:
    """The model description (bytes) of FMU `name`: pythonfmu's in `raw` completed, as FMI `fmi_version`.

    `built_from` names the rest of what the binaries are made of (the staged package, whose name is the hash of
    the model code, the FMI version, standalone or not); with the native sources and the description itself it
    makes the GUID.
    """
    with zipfile.ZipFile(raw) as src:
        root = ET.fromstring(complete(src.read("modelDescription.xml"), variables, name))
    del root.attrib["generationDateAndTime"]
    root.set("guid", "")
    digest = hashlib.sha256(ET.tostring(root) + repr(built_from).encode())
    for source in sorted((HERE / "native").rglob("*.[ch]")):
        digest.update(source.read_bytes())
    root.set("guid", f"{{{uuid.uuid5(uuid.NAMESPACE_URL, f'qauv-fmi:{name}:{digest.hexdigest()}')}}}")
    if os.environ.get("SOURCE_DATE_EPOCH"):
        root.set("generationDateAndTime", time.strftime("%Y-%m-%dT%H:%M:%SZ", _source_date()))
    description = ET.tostring(root, xml_declaration=True, encoding="UTF-8")
    return as_fmi3(description) if fmi_version == 3 else description


def _source_date() -> time.struct_time:
    """The time (UTC struct_time) the archive's members carry: SOURCE_DATE_EPOCH's where set, else 1980-01-01."""
    return time.gmtime(max(int(os.environ.get("SOURCE_DATE_EPOCH") or 315532800), 315532800))


def _standalone_runtime(name: str, source_root: str | Path, tmp: Path, fmi_version: int) -> dict[str, Path]:
    """{archive name: file} of the runtime of standalone FMU `name`, traced on its normal FMI 2.0 build."""
    normal = build_fmu(name, tmp / "normal", source_root)
    with zipfile.ZipFile(normal) as zf:
        zf.extractall(tmp / "normal" / name)
    return runtime_files(tmp / "normal" / name, libpython_path(), f"binaries/{PLATFORMS[fmi_version]}", tmp)


def _compile_binaries(name: str, package: str, tmp: Path, fmi_version: int, description: bytes,
                      standalone: bool = False) -> dict[str, Path]:
    """{archive name: file} of the loader (no CPython references) and the binding (CPython's C API).

    FMI 3.0: the loader has fmi3.c's entry points instead of the FMI 2.0 ones; `description` gives the
    value reference of its independent variable and the number of its continuous states (Model Exchange).
    Standalone: both built with QAUV_STANDALONE, the binding linked against libpython
    (qauv.fmus.packaging.standalone.binding_flags).
    """
    compiler = os.environ.get("CC", "cc")
    if shutil.which(compiler) is None:
        raise BuildError(f"C compiler {compiler!r} not found: install gcc (or set CC) to build the FMU binaries")
    native = HERE / "native"
    common = [compiler, "-shared", "-fPIC", "-O2", "-fvisibility=hidden", "-Wall", "-Werror",
              f"-I{native / 'fmi2'}", f"-I{native}"]  # the vendored FMI 2.0 headers (fmus/native/fmi2/LICENSE.txt)
    loader, binding = tmp / f"{name}.so", tmp / binding_name(name)
    fmi3 = []
    if fmi_version == 3:
        variables = ET.fromstring(description).find("ModelVariables")
        if variables is None:
            raise BuildError(f"{name}: the FMI 3.0 model description has no ModelVariables")
        time_vr = next(v.get("valueReference") for v in variables if v.get("name") == TIME_NAME)
        n_states = len(ET.fromstring(description).findall("ModelStructure/ContinuousStateDerivative"))
        fmi3 = [f"-I{native / 'fmi3'}", "-DQAUV_FMI3", f"-DQAUV_TIME_VR={time_vr}", f"-DQAUV_N_STATES={n_states}",
                str(native / "fmi3.c")]
    own = ["-DQAUV_STANDALONE", "-Wl,-z,nodelete"] if standalone else []  # nodelete: docs/standalone.md §2
    _compile(common + own + [f'-DQAUV_LIBPYTHON="{libpython_path()}"',
                       f'-DQAUV_LIBPYTHON_SONAME="{libpython_soname()}"',
                       f'-DQAUV_BINDING="{binding_name(name)}"', f'-DQAUV_PYTHON_VERSION="{python_version()}"',
                       str(native / "loader.c"), *fmi3,
                       "-o", str(loader), "-ldl"])
    _compile(common + [f"-I{sysconfig.get_paths()['include']}", f'-DQAUV_PACKAGE="{package}"',
                       f'-DQAUV_MODULE="fmus.slaves.{SLAVES[name].module}"', f'-DQAUV_CLASS="{name}"',
                       str(native / "binding.c"), "-o", str(binding), "-pthread",
                       *(binding_flags(libpython_path()) if standalone
                         else [f'-DQAUV_PYTHON_EXECUTABLE="{python_executable()}"'])])
    folder = f"binaries/{PLATFORMS[fmi_version]}"
    return {f"{folder}/{loader.name}": loader, f"{folder}/{binding.name}": binding}


def _compile(command: list[str]) -> None:
    result = subprocess.run(command, capture_output=True, text=True)
    if result.returncode != 0:
        raise BuildError(f"compiling an FMU binary failed:\n{' '.join(command)}\n{result.stderr}")


def _repackage(raw: Path, target: Path, description: bytes, binaries: dict[str, Path], drop: Iterable[str]) -> None:
    """Copy pythonfmu's FMU with our model description and binaries, without pythonfmu's wrapper, the top-level
    copy of pythonfmu its builder adds (the FMU's package carries its own) or `drop`.

    The members go in name order, each with the same time and a mode of 644 (755 for binaries), so that the same
    contents make the same archive.
    """
    drop = set(drop) | {"resources/slavemodule.txt"}
    with zipfile.ZipFile(raw) as src:
        members = {item.filename: src.read(item) for item in src.infolist()
                   if not item.is_dir() and not item.filename.startswith(("binaries/", "resources/pythonfmu/"))
                   and item.filename not in drop}
    members["modelDescription.xml"] = description
    members.update({arc: Path(path).read_bytes() for arc, path in binaries.items()})
    stamp = _source_date()[:6]
    with zipfile.ZipFile(target, "w") as dst:
        for arc in sorted(members):
            info = zipfile.ZipInfo(arc, date_time=stamp)
            info.compress_type = zipfile.ZIP_DEFLATED
            info.external_attr = (0o100755 if arc.startswith("binaries/") else 0o100644) << 16
            dst.writestr(info, members[arc])


def main(names: Iterable[str] | None = None, out_dir: str | Path = "fmus", fmi_version: int = 2,
         standalone: bool = False) -> list[Path]:
    """Build several of the package's FMUs.

    Parameters
    ----------
    names : list of str, optional
        Model identifiers (keys of SLAVES); default: all.
    out_dir : str or pathlib.Path
        Folder of the FMUs.
    fmi_version : int
        2 or 3, see `build_fmu`.
    standalone : bool
        Standalone FMUs, see `build_fmu`.

    Returns
    -------
    list of pathlib.Path
    """
    return [build_fmu(n, out_dir, fmi_version=fmi_version, standalone=standalone) for n in (names or SLAVES)]
