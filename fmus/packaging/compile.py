"""Compile the model code with Cython 3: an extension module beside each Python module it speeds up.

The equations are written once, as standard-library Python, in plant/ and
controller/. Beside each module of `COMPILED_MODULES` an augmenting .pxd
(Cython's pure-Python mode) declares the C types of its hot functions and
classes, so the .py stays plain Python that runs without Cython.
`compile_package` compiles a package folder in place, with the folder's name
as the top-level package, so that the module names inside the extensions are
those the code is imported under:

- the FMU build compiles the copy each FMU carries (qauv_<hash>, fmus/packaging/build.py);
- `compile_installed` (run by `qauv build`) compiles a copy of the installed
  model packages (qauv.plant, qauv.controller, qauv.ocean, qauv.sensors,
  qauv.navigation: sources.MODEL_PACKAGES) into a cache folder named by the hash
  of their sources, and `use_compiled_model` (run when qauv is imported) makes
  Python import their modules of COMPILED_MODULES from there. An edited source has
  another hash, so a stale extension is never loaded: the .py runs until the
  next `qauv build`. QAUV_PURE_PYTHON=1 in the environment keeps qauv on the .py.

Each extension is named with this CPython's tag (dynamics.cpython-311-x86_64-
linux-gnu.so): another CPython finds no extension of its own and imports the .py
(see fmus/slaves/compiled.py). Floating point: -ffp-contract=off (no fused
multiply-add), -fno-builtin-pow (x ** 2 calls the C library's pow, as CPython
does, rather than becoming x * x, which differs from glibc's pow in the last
bit for some x) and the C double arithmetic in source order give the
pure-Python results bit for bit.
"""
import hashlib
import importlib.machinery
import importlib.util
import os
import shutil
import subprocess
import sys
import sysconfig
import tempfile
from collections.abc import Sequence
from pathlib import Path
from types import ModuleType

from qauv.errors import BuildError

from ..slaves.compiled import COMPILED_MODULES
from .sources import MODEL_PACKAGES, QAUV, model_files

#: This CPython's extension-module suffix, e.g. '.cpython-311-x86_64-linux-gnu.so'.
SUFFIX = importlib.machinery.EXTENSION_SUFFIXES[0]
#: C compiler flags: no contraction into fused multiply-adds and pow called as CPython calls it, so results match
#: CPython's bit for bit.
CFLAGS = ("-shared", "-fPIC", "-s", "-O2", "-ffp-contract=off", "-fno-builtin-pow", "-fno-strict-aliasing", "-fwrapv")
#: Set to 1 in the environment to import the model packages from their .py sources.
PURE_PYTHON_VARIABLE = "QAUV_PURE_PYTHON"


class CompileError(BuildError):
    """The model code cannot be compiled here; the message says why."""


def compile_package(package_dir: str | os.PathLike[str], reuse: bool = False) -> list[Path]:
    """Compile in place the modules of COMPILED_MODULES under a package folder.

    Parameters
    ----------
    package_dir : path-like
        A folder with an __init__.py holding plant/ (and controller/); its name is the
        top-level package name compiled into the extensions.
    reuse : bool
        True when the folder's name identifies its contents (an FMU's qauv_<hash of its files>):
        the extensions are kept in `cache_dir()` and copied from there on the next build of that name.

    Returns
    -------
    list of pathlib.Path
        The extension modules written, <module><SUFFIX> beside each <module>.py.
    """
    package_dir = Path(package_dir)
    sources = [package_dir / f"{name.replace('.', '/')}.py" for name in COMPILED_MODULES]
    sources = [s for s in sources if s.exists()]
    if not sources:  # a folder without model packages
        return []
    outputs = [s.with_name(s.stem + SUFFIX) for s in sources]
    kept = cache_dir() / "packages" / f"{package_dir.name}-{_compiler_digest()}"
    if reuse and all((kept / out.relative_to(package_dir)).exists() for out in outputs):
        for out in outputs:
            shutil.copy2(kept / out.relative_to(package_dir), out)
        return outputs
    _compile(sources, outputs, package_dir)
    if reuse:
        _keep(package_dir, outputs, kept)
    return outputs


def _compile(sources: list[Path], outputs: list[Path], package_dir: Path) -> None:
    """Cython, then the C compiler (one process per module, in parallel), for each source .py -> its output.

    The C files name themselves (__FILE__) by their path, which is under a build's temporary folder: the folder
    holding `package_dir` is mapped to "." so that the same sources compile to the same bytes (docs/fmus.md,
    "Reproducible builds").
    """
    _cythonize(sources, Path(package_dir).resolve().parent)
    compiler = os.environ.get("CC", "cc")
    if shutil.which(compiler) is None:
        raise CompileError(f"C compiler {compiler!r} not found: install gcc (or set CC) to compile the model code")
    include = f"-I{sysconfig.get_paths()['include']}"
    prefix = f"-ffile-prefix-map={Path(package_dir).resolve().parent}=."
    jobs = [(out, subprocess.Popen([compiler, *CFLAGS, prefix, include, str(s.with_suffix(".c")), "-o", str(out)],
                                   stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True))
            for s, out in zip(sources, outputs)]
    results = [(out, job.communicate()[0], job.returncode) for out, job in jobs]  # read, then wait: no full pipe
    failures = [f"{out.name}:\n{text}" for out, text, code in results if code != 0]
    for s in sources:
        s.with_suffix(".c").unlink()
    if failures:
        raise CompileError("compiling the model code failed:\n" + "\n".join(failures))


def _keep(package_dir: Path, outputs: list[Path], kept: Path) -> None:
    """Copy the extensions under package_dir to the folder `kept`, all or none (a folder renamed into place)."""
    kept.parent.mkdir(parents=True, exist_ok=True)
    with tempfile.TemporaryDirectory(prefix=".partial-", dir=kept.parent) as tmp:
        for out in outputs:
            (Path(tmp) / out.relative_to(package_dir)).parent.mkdir(parents=True, exist_ok=True)
            shutil.copy2(out, Path(tmp) / out.relative_to(package_dir))
        try:
            os.replace(tmp, kept)
        except OSError:  # another build kept the same name first
            return
        os.mkdir(tmp)  # for TemporaryDirectory's clean-up


def _compiler_digest() -> str:
    """sha256 (hex, 8 digits) of what, besides the sources, makes the extensions: this step, Cython, the CPython."""
    text = Path(__file__).read_bytes() + f"{_cython_version() or 'none'} {sys.version} {SUFFIX}".encode()
    return hashlib.sha256(text).hexdigest()[:8]


def _cython_version() -> str | None:
    """The version of the Cython this CPython imports (which `python -m cython` runs), None where it has none."""
    try:
        import Cython  # inside: optional, and only to compile (compile.py loads at every qauv start-up)
    except ImportError:
        return None
    # the ignore: Cython re-exports __version__ (Cython.Shadow's) without marking it public
    return Cython.__version__  # pyright: ignore[reportPrivateImportUsage]


def _cythonize(sources: list[Path], root: Path) -> None:
    """Cython on each source, run in `root` (the folder holding the package) on paths relative to it: the C files
    name their sources by those paths (for tracebacks), whatever the folder a build runs from."""
    version = _cython_version()
    if version is None:
        raise CompileError("Cython is not installed: the model code needs it to compile (pip install 'cython>=3')")
    if int(version.split(".")[0]) < 3:
        raise CompileError(f"Cython {version} is installed: the model code needs Cython >= 3")
    # annotation_typing=False: the .pxd files alone give the C types; the annotations of the .py are for readers and
    # pyright, and must not change the compiled code
    relative = [str(s.resolve().relative_to(root)) for s in sources]
    command = [sys.executable, "-m", "cython", "-3", "--fast-fail", "-X", "annotation_typing=False", *relative]
    result = subprocess.run(command, capture_output=True, text=True, cwd=root)
    if result.returncode != 0:
        raise CompileError(f"Cython failed on the model code:\n{result.stdout}{result.stderr}")


def source_digest() -> str:
    """sha256 (hex, 16 digits) of the installed model sources (.py and .pxd) and of this compile step."""
    digest = hashlib.sha256()
    files = [Path(__file__).resolve(), QAUV / "fmus" / "slaves" / "compiled.py"]
    for package in MODEL_PACKAGES:
        files += model_files(package)
    for f in files:
        digest.update(f.name.encode() + b"\0" + f.read_bytes() + b"\0")
    return digest.hexdigest()[:16]


def cache_dir() -> Path:
    """Folder of the compiled copies of the installed model code ($XDG_CACHE_HOME or ~/.cache, then qauv-fmi)."""
    return Path(os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache") / "qauv-fmi" / "compiled"


def installed_copy() -> Path:
    """The package folder of the compiled copy of the installed model code (it may not exist yet)."""
    return cache_dir() / f"{source_digest()}{SUFFIX.removesuffix('.so')}" / "qauv"


def compile_installed() -> Path:
    """Compile a copy of the installed model packages (unless done); return its package folder."""
    target = installed_copy()
    if _complete(target):
        return target
    target.parent.parent.mkdir(parents=True, exist_ok=True)
    with tempfile.TemporaryDirectory(prefix=".partial-", dir=target.parent.parent) as tmp:
        package = Path(tmp) / "qauv"
        for name in MODEL_PACKAGES:
            (package / name).mkdir(parents=True)
            for f in model_files(name):
                shutil.copy2(f, package / name / f.name)
        (package / "__init__.py").write_text("")
        compile_package(package)
        shutil.rmtree(target.parent, ignore_errors=True)
        os.replace(tmp, target.parent)
        os.mkdir(tmp)  # for TemporaryDirectory's clean-up
    return target


def _complete(package: Path) -> bool:
    return all((package / f"{name.replace('.', '/')}{SUFFIX}").exists() for name in COMPILED_MODULES)


class _CompiledModelFinder:
    """Import finder: qauv.<module of COMPILED_MODULES> from the extension modules of `package`."""

    def __init__(self, package: Path) -> None:
        self.package = package

    def find_spec(self, fullname: str, path: Sequence[str] | None = None,
                  target: ModuleType | None = None) -> importlib.machinery.ModuleSpec | None:
        name = fullname.removeprefix("qauv.")
        if name not in COMPILED_MODULES:
            return None
        return importlib.util.spec_from_file_location(fullname, self.package / f"{name.replace('.', '/')}{SUFFIX}")


def use_compiled_model() -> bool:
    """Import the model modules compiled from now on, where `compile_installed` compiled these sources.

    Returns
    -------
    bool
        True when the compiled copy is used; False (the .py sources) when there is none for
        these sources, or QAUV_PURE_PYTHON=1 is set.
    """
    if any(isinstance(f, _CompiledModelFinder) for f in sys.meta_path):
        return True
    package = installed_copy()
    if os.environ.get(PURE_PYTHON_VARIABLE) == "1" or not _complete(package):
        return False
    sys.meta_path.insert(0, _CompiledModelFinder(package))
    return True
