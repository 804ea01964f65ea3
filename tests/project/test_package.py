"""The installed package is one import package, qauv, and nothing in the repository shadows it."""
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]


def python(code, cwd):
    return subprocess.run([sys.executable, "-c", code], cwd=cwd, capture_output=True, text=True)


@pytest.mark.parametrize("name", ["plant", "controller", "cosim", "fmus", "ocean"])
def test_only_qauv_is_a_top_level_package(name, tmp_path):
    run = python(f"import qauv.{name}\nimport {name}", tmp_path)
    assert f"No module named '{name}'" in run.stderr, run.stderr


def test_the_repository_root_does_not_shadow_the_installed_package():
    """Commands run from the repository root (as the README says) and their child processes import qauv
    with the current folder first on sys.path."""
    run = python("import qauv.fmus.packaging.build, qauv.cosim.engine.csv_sink, qauv.ocean; print(qauv.__version__)",
                 ROOT)
    assert run.returncode == 0, run.stderr
    assert run.stdout.strip() == __import__("qauv").__version__
