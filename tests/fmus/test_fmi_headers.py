"""The FMU binaries compile against the FMI 2.0 headers vendored in fmus/native/fmi2/ (the Modelica Association's
published headers with their licence, docs/binding.md), never against another package's copy (fmpy's c-code)."""
import shutil
from pathlib import Path

import fmpy
import pytest

from qauv.fmus.packaging import build

NATIVE = Path(build.__file__).resolve().parent.parent / "native"
FMPY = Path(fmpy.__file__).resolve().parent


def included_headers(command):
    """The header files the compiler reads for compile command `command` (its -M dependency list, resolved)."""
    import subprocess

    drop = {"-shared", "-ldl", "-pthread"}
    kept = [a for i, a in enumerate(command) if a not in drop and a != "-o" and (i == 0 or command[i - 1] != "-o")]
    listed = subprocess.run([*kept, "-M"], capture_output=True, text=True, check=True).stdout
    paths = listed.replace("\\\n", " ").split(":", 1)[1].split()
    return {Path(p).resolve() for p in paths if p.endswith(".h")}


@pytest.mark.skipif(shutil.which("cc") is None, reason="no C compiler (cc)")
@pytest.mark.parametrize("fmi_version", [2, 3])
def test_the_binaries_read_the_vendored_fmi_headers_and_none_of_fmpy(monkeypatch, tmp_path, fmi_version):
    commands = []
    monkeypatch.setattr(build, "_compile", commands.append)
    description = (b'<fmiModelDescription><ModelVariables><Float64 name="time" valueReference="0"/>'
                   b'</ModelVariables></fmiModelDescription>')
    build._compile_binaries("QAUVPlant", "qauv", tmp_path, fmi_version, description)
    assert len(commands) == 2, "the loader and the binding"
    headers = set().union(*(included_headers(c) for c in commands))
    fmi = {h for h in headers if h.name.startswith(("fmi2", "fmi3"))}
    assert {h.name for h in fmi} >= {"fmi2Functions.h", "fmi2FunctionTypes.h", "fmi2TypesPlatform.h"}
    assert all(h.parent in (NATIVE / "fmi2", NATIVE / "fmi3") for h in fmi), sorted(map(str, fmi))
    assert not [h for h in headers if FMPY in h.parents]
    assert not [a for c in commands for a in c if str(FMPY) in a], "no include path into fmpy"


def test_the_vendored_headers_carry_the_standards_licence():
    licence = (NATIVE / "fmi2" / "LICENSE.txt").read_text()
    assert "Modelica Association" in licence and "BSD 2-Clause" in licence
    for name in ("fmi2Functions.h", "fmi2FunctionTypes.h", "fmi2TypesPlatform.h"):
        text = (NATIVE / "fmi2" / name).read_text()
        assert name in licence and "2-clause BSD" in text.replace("2-Clause", "2-clause")
