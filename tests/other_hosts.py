"""Hosts that are not this test process: other CPythons found on the machine, and a view of the machine with
every Python installation hidden (a private mount namespace), for docs/standalone.md §4."""
import os
import shutil
import subprocess
import sys
import sysconfig
from pathlib import Path

import pytest


def cpythons(variable, names, pyenv_glob, wanted):
    """{major.minor: executable} of the CPythons that `wanted(version, free_threaded)` accepts, among those listed
    in environment variable `variable` (paths joined by os.pathsep), else `names` on PATH and pyenv's versions
    matching `pyenv_glob` below `pyenv root`."""
    listed = [p for p in os.environ.get(variable, "").split(os.pathsep) if p]
    if not listed:
        listed = [shutil.which(name) for name in names]
        if shutil.which("pyenv"):
            root = subprocess.run(["pyenv", "root"], capture_output=True, text=True).stdout.strip()
            listed += sorted(str(p) for p in Path(root).glob(pyenv_glob))
    found = {}
    for executable in filter(None, listed):
        probe = subprocess.run([executable, "-c", "import sys, sysconfig; print('%d.%d' % sys.version_info[:2], "
                                "sysconfig.get_config_var('Py_GIL_DISABLED'))"], capture_output=True, text=True)
        version, _, disabled = probe.stdout.strip().partition(" ")
        if probe.returncode == 0 and wanted(version, disabled == "1"):
            found.setdefault(version, executable)
    return found


def other_cpythons():
    """CPython executables (with the GIL) of another major.minor than this one: QAUV_OTHER_PYTHONS, else
    python3.N on PATH and in pyenv's versions."""
    own = f"{sys.version_info.major}.{sys.version_info.minor}"
    return cpythons("QAUV_OTHER_PYTHONS", [f"python3.{minor}" for minor in range(6, 20)], "versions/3.*/bin/python3",
                    lambda version, free_threaded: version != own and not free_threaded)


def free_threaded_cpythons():
    """Free-threaded CPython executables: QAUV_FREE_THREADED_PYTHON, else python3.Nt on PATH and pyenv's versions
    whose name ends in `t`."""
    return cpythons("QAUV_FREE_THREADED_PYTHON", [f"python3.{minor}t" for minor in range(13, 20)],
                    "versions/3.*t/bin/python3*t", lambda version, free_threaded: free_threaded)


def python_locations():
    """(folders, files) holding this machine's Python installations, found from the running interpreter.

    Folders: the interpreter's prefixes (sys.base_prefix, sys.prefix), pyenv's root, /usr/lib/python3*,
    /usr/local/lib/python3*; files: every libpython shared library in the system's library folders and in
    this interpreter's LIBDIR, and the python executables of /usr/bin and /usr/local/bin.
    """
    folders = {Path(sys.base_prefix).resolve(), Path(sys.prefix).resolve()}
    if shutil.which("pyenv"):
        root = subprocess.run(["pyenv", "root"], capture_output=True, text=True).stdout.strip()
        if root:
            folders.add(Path(root).resolve())
    for pattern in ("/usr/lib/python3*", "/usr/local/lib/python3*"):
        folders.update(Path(p) for p in sorted(Path("/").glob(pattern.lstrip("/"))) if p.is_dir())
    libraries = {Path(sysconfig.get_config_var("LIBDIR") or "/usr/lib"), Path("/usr/lib"), Path("/usr/local/lib"),
                 Path("/usr/lib/x86_64-linux-gnu"), Path("/lib/x86_64-linux-gnu")}
    files = set()
    for folder in libraries:
        files.update(p.resolve() for p in folder.glob("libpython*") if p.exists())
    for folder in (Path("/usr/bin"), Path("/usr/local/bin")):
        files.update(p.resolve() for p in folder.glob("python*") if p.exists())
    folders = {d for d in folders if not any(d != o and d.is_relative_to(o) for o in folders)}  # outermost only
    files = {f for f in files if not any(f.is_relative_to(d) for d in folders)}
    return sorted(folders), sorted(files)


def without_python(command):
    """`command` (a list) run in a private mount namespace where every Python installation is hidden.

    Empty tmpfs mounts go over the folders of python_locations(), /dev/null over its files. Skips the
    test with the reason when the namespace cannot be made (no unshare, not root).
    """
    if shutil.which("unshare") is None:
        pytest.skip("unshare (util-linux) is not installed: the test hides Python in a private mount namespace")
    probe = subprocess.run(["unshare", "-m", "true"], capture_output=True, text=True)
    if probe.returncode != 0:
        pytest.skip(f"cannot make a private mount namespace (unshare -m: {probe.stderr.strip()}); run as root")
    folders, files = python_locations()
    script = ["mount --make-rprivate /"]
    script += [f"mount -t tmpfs none '{d}'" for d in folders]
    script += [f"mount --bind /dev/null '{f}'" for f in files]
    script.append('exec "$@"')
    return ["unshare", "-m", "sh", "-ec", " && ".join(script), "sh", *map(str, command)]
