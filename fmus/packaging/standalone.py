"""The runtime a standalone FMU carries: this CPython's libpython, stripped, and the standard library its code imports.

`qauv build --standalone` (fmus/packaging/build.py) builds each FMU as usual, runs it once through every call its
code serves (qauv.fmus.packaging.ctypes_host `trace`, in a child of this CPython started with -I -S) and packs
what that run imported (docs/standalone.md §1):

- binaries/linux64/libpython3.X.so.1.0: this CPython's shared library, `strip --strip-unneeded`;
  the binding is linked against it and finds it by its RUNPATH $ORIGIN;
- resources/python/python3X.zip: the imported pure-Python standard-library modules, as .pyc
  (unchecked-hash, so the zip is the same from one build to the next);
- resources/python/lib-dynload/: the imported extension modules (math, ...), stripped: an extension
  module cannot be loaded from a zip;
- documentation/licenses/Python-LICENSE.txt: the Python Software Foundation licence of both.
"""
import os
import py_compile
import shutil
import subprocess
import sys
import sysconfig
import tempfile
import zipfile
from collections.abc import Iterable, Mapping
from dataclasses import dataclass
from pathlib import Path

from qauv.errors import BuildError

#: The standard-library zip's name inside resources/python/ (python311.zip for CPython 3.11).
STDLIB_ZIP = f"python{sys.version_info.major}{sys.version_info.minor}.zip"
#: Where a standalone FMU's embedded interpreter has its home.
HOME = "resources/python"
#: The PSF licence inside the FMU.
LICENSE = "documentation/licenses/Python-LICENSE.txt"
#: Modules the embedded interpreter needs in every FMU, whatever a trace finds: the codecs of its UTF-8 mode.
ALWAYS = ("encodings", "encodings.aliases", "encodings.utf_8")


@dataclass(frozen=True)
class StdlibModule:
    """A standard-library module a standalone FMU carries: its name and its file in this CPython."""

    name: str
    path: Path

    @property
    def extension(self) -> bool:
        """Whether it is an extension module (a file of lib-dynload) rather than Python source."""
        return self.path.suffix == ".so"


def _stdlib_dirs() -> tuple[Path, Path]:
    """(this CPython's pure-Python standard library, its lib-dynload folder)."""
    stdlib = Path(sysconfig.get_paths()["stdlib"]).resolve()
    return stdlib, Path(sysconfig.get_config_var("DESTSHARED") or stdlib / "lib-dynload").resolve()


def traced_modules(unzipdir: str | Path) -> dict[str, str]:
    """The modules imported when the extracted (normal) FMU runs through ctypes_host's `exercise`.

    Parameters
    ----------
    unzipdir : str or pathlib.Path
        A normal FMU of this CPython, extracted.

    Returns
    -------
    dict
        {module name: its file, or "" for a built-in or a module without one}.

    Raises
    ------
    BuildError
        The run failed.
    """
    host = Path(__file__).resolve().parent / "ctypes_host.py"
    with tempfile.TemporaryDirectory(prefix="qauv_trace_") as tmp:
        out = Path(tmp) / "modules.txt"
        result = subprocess.run([sys.executable, "-I", "-S", str(host), "trace", str(unzipdir), str(out)],
                                capture_output=True, text=True, timeout=300, cwd=tmp)
        if result.returncode != 0:
            raise BuildError(f"tracing the imports of {unzipdir} failed:\n{result.stderr}")
        return dict(line.split("\t", 1) for line in out.read_text(encoding="utf-8").splitlines())


def stdlib_modules(traced: Mapping[str, str]) -> list[StdlibModule]:
    """The standard-library modules among `traced` (see traced_modules), with ALWAYS, by name.

    Built-in modules (in libpython) and modules outside this CPython's standard library (the FMU's
    own code, pythonfmu, which the FMU carries in its resources) are left out.

    Parameters
    ----------
    traced : dict
        {module name: file}.

    Returns
    -------
    list of StdlibModule
        Sorted by name.
    """
    stdlib, dynload = _stdlib_dirs()
    found = {}
    for name in set(traced) | set(ALWAYS):
        path = Path(traced.get(name) or _source(stdlib, name) or "")
        if not path.name or name in sys.builtin_module_names:
            continue
        path = path.resolve()
        if not _named_as(name, path):
            continue  # an alias (os.path is posixpath, _frozen_importlib is importlib._bootstrap)
        if path.is_relative_to(dynload) or (path.is_relative_to(stdlib) and "site-packages" not in path.parts):
            found[name] = StdlibModule(name, path)
    return [found[n] for n in sorted(found)]


def _named_as(name: str, path: Path) -> bool:
    """Whether `path` is the file of a module called `name` (and not of another module it aliases)."""
    last = name.rsplit(".", 1)[-1]
    return (path.parent.name if path.name == "__init__.py" else path.name.split(".")[0]) == last


def _source(stdlib: Path, name: str) -> Path | None:
    """The file of standard-library module `name` when a trace gives none (a module of ALWAYS)."""
    base = stdlib.joinpath(*name.split("."))
    for candidate in (base / "__init__.py", base.with_suffix(".py")):
        if candidate.exists():
            return candidate
    return None


def stdlib_zip(modules: Iterable[StdlibModule], target: Path) -> Path:
    """Write the pure-Python `modules` to zip `target` as unchecked-hash .pyc, stored (no zlib needed to read it).

    Parameters
    ----------
    modules : list of StdlibModule
    target : pathlib.Path

    Returns
    -------
    pathlib.Path
        target.
    """
    with tempfile.TemporaryDirectory(prefix="qauv_pyc_") as tmp, \
            zipfile.ZipFile(target, "w", zipfile.ZIP_STORED) as zf:
        for module in modules:
            if module.extension:
                continue
            arc = "/".join(module.name.split("."))
            arc += "/__init__.pyc" if module.path.name == "__init__.py" else ".pyc"
            pyc = Path(tmp) / "module.pyc"
            py_compile.compile(str(module.path), cfile=str(pyc), dfile=arc[:-1], doraise=True,
                               invalidation_mode=py_compile.PycInvalidationMode.UNCHECKED_HASH)
            info = zipfile.ZipInfo(arc, date_time=(1980, 1, 1, 0, 0, 0))
            zf.writestr(info, pyc.read_bytes())
    return target


def _stripped(source: Path, target: Path) -> Path:
    """Copy `source` to `target` with `strip --strip-unneeded` (a plain copy where strip is missing)."""
    shutil.copyfile(source, target)
    strip = shutil.which(os.environ.get("STRIP", "strip"))
    if strip is not None:
        result = subprocess.run([strip, "--strip-unneeded", str(target)], capture_output=True, text=True)
        if result.returncode != 0:
            raise BuildError(f"strip --strip-unneeded {source} failed: {result.stderr.strip()}")
    return target


def license_file() -> Path:
    """This CPython's LICENSE.txt (the PSF licence and those it includes).

    Raises
    ------
    BuildError
        This CPython's installation has no LICENSE.txt.
    """
    path = Path(sysconfig.get_paths()["stdlib"]) / "LICENSE.txt"
    if not path.exists():
        raise BuildError(f"{path} does not exist: a standalone FMU must carry the Python licence")
    return path


def runtime_files(unzipdir: Path, libpython: Path, binaries: str, tmp: Path) -> dict[str, Path]:
    """{archive name: file} of the runtime a standalone FMU carries (module docstring).

    Parameters
    ----------
    unzipdir : pathlib.Path
        The normal build of the same FMU, extracted: it is run to trace the imports.
    libpython : pathlib.Path
        This CPython's shared library.
    binaries : str
        The FMU's binaries folder ("binaries/linux64", or "binaries/x86_64-linux" for FMI 3.0).
    tmp : pathlib.Path
        A folder for the files.

    Returns
    -------
    dict
    """
    modules = stdlib_modules(traced_modules(unzipdir))
    folder = Path(tmp) / "runtime"
    (folder / "lib-dynload").mkdir(parents=True, exist_ok=True)
    files = {f"{binaries}/{libpython.name}": _stripped(libpython, folder / libpython.name),
             f"{HOME}/{STDLIB_ZIP}": stdlib_zip(modules, folder / STDLIB_ZIP),
             LICENSE: license_file()}
    for module in modules:
        if module.extension:
            files[f"{HOME}/lib-dynload/{module.path.name}"] = _stripped(module.path,
                                                                       folder / "lib-dynload" / module.path.name)
    return files


def binding_flags(libpython: Path) -> list[str]:
    """The C compiler flags of a standalone binding: fmus/native/standalone.c, linked against `libpython`.

    Parameters
    ----------
    libpython : pathlib.Path
        This CPython's shared library; the FMU carries a copy beside the binding (RUNPATH $ORIGIN).

    Returns
    -------
    list of str
    """
    library = sysconfig.get_config_var("LDLIBRARY") or libpython.name
    name = library.removeprefix("lib").split(".so")[0]
    return ["-DQAUV_STANDALONE", f'-DQAUV_STDLIB_ZIP="{STDLIB_ZIP}"',
            str(Path(__file__).resolve().parents[1] / "native" / "standalone.c"),
            f"-L{libpython.parent}", f"-l{name}", "-Wl,-rpath,$ORIGIN", "-ldl"]
