"""MkDocs hook: the API reference reads the package `qauv` from this source tree, whatever is installed.

The import package `qauv` is assembled from several top-level folders
(pyproject.toml's [tool.setuptools.package-dir]), which griffe cannot follow in
an editable install. At import (before any page is rendered) this hook lays
that package out as symbolic links under build/api-src/, the `paths` that
mkdocs.yml gives mkdocstrings.
"""
import shutil
from pathlib import Path

try:
    import tomllib
except ModuleNotFoundError:  # Python < 3.11
    import tomli as tomllib

ROOT = Path(__file__).resolve().parent
API_SRC = ROOT / "build" / "api-src"


def lay_out_package(root=ROOT, out=API_SRC):
    """Link each package-dir entry of `root`/pyproject.toml into `out` as the import package; `out`."""
    package_dir = tomllib.loads((root / "pyproject.toml").read_text())["tool"]["setuptools"]["package-dir"]
    shutil.rmtree(out, ignore_errors=True)
    top = out / "qauv"
    top.mkdir(parents=True)
    for entry in (root / package_dir["qauv"]).iterdir():
        if entry.name != "__pycache__":
            (top / entry.name).symlink_to(entry)
    for name, folder in package_dir.items():
        if name != "qauv":
            (out / name.replace(".", "/")).symlink_to(root / folder, target_is_directory=True)
    return out


lay_out_package()
