"""`qauv export --standalone` packs standalone FMUs into the SSP, OSP and container exports, which run as the
normal exports do; an FMI 3.0 standalone FMU runs with no Python as the FMI 2.0 one (docs/standalone.md §5)."""
import io
import shutil
import zipfile
from pathlib import Path

import numpy as np
import pytest
from fmi_host import host_binary, run_c_host
from other_hosts import without_python

from qauv.cli import main
from qauv.fmus.packaging.build import build_fmu, libpython_path

LIBPYTHON = libpython_path().name


def _carries_libpython(data):
    with zipfile.ZipFile(io.BytesIO(data)) as fmu:
        return any(n.endswith(f"/{LIBPYTHON}") for n in fmu.namelist())


def _inner_fmus(archive):
    """{member name: bytes} of the FMUs inside an SSP archive or a container FMU."""
    with zipfile.ZipFile(archive) as zf:
        return {n: zf.read(n) for n in zf.namelist() if n.endswith(".fmu")}


def _packed(path):
    """{FMU name: bytes} of the FMUs of an export (an SSP or container archive, or an OSP folder)."""
    if Path(path).is_dir():
        return {p.name: p.read_bytes() for p in Path(path).glob("*.fmu")}
    inner = _inner_fmus(path)
    if inner:
        return inner
    with zipfile.ZipFile(path) as zf:  # the container keeps its FMUs unpacked, one folder each
        names = {n.split("/")[1] for n in zf.namelist() if n.startswith("resources/") and n.count("/") > 2}
        return {name: _repack(zf, f"resources/{name}/") for name in names}


def _repack(zf, prefix):
    buffer = io.BytesIO()
    with zipfile.ZipFile(buffer, "w") as out:
        for n in zf.namelist():
            if n.startswith(prefix) and not n.endswith("/"):
                out.writestr(n[len(prefix):], zf.read(n))
    return buffer.getvalue()


@pytest.mark.slow
def test_standalone_exports_carry_the_standalone_fmus_and_run_as_the_normal_exports(
        workdir, standalone_plant_dir, standalone_controller_dir, standalone_fmu_dir):
    (workdir / "fmus" / "standalone").mkdir()
    for name in ("QAUVPlant", "QAUVController"):  # newer than the normal ones: not rebuilt
        shutil.copy(standalone_fmu_dir / f"{name}.fmu", workdir / "fmus" / "standalone")
    targets = {"ssp": "loop.ssp", "osp": "osp", "container": "loop.fmu"}
    for prefix, extra in (("normal/", []), ("standalone/", ["--standalone"])):
        (workdir / prefix).mkdir()  # the same file names: the container names its columns by its own
        args = [a for kind, target in targets.items() for a in (f"--{kind}", prefix + target)]
        assert main(["export", *extra, *args]) == 0
    for kind, target in targets.items():
        normal, own = _packed(workdir / "normal" / target), _packed(workdir / "standalone" / target)
        assert len(own) == 2 and sorted(own) == sorted(normal), kind
        assert all(_carries_libpython(data) for data in own.values()), kind
        assert not any(_carries_libpython(data) for data in normal.values()), kind
    runs = {}
    for prefix in ("normal/", "standalone/"):
        for kind, target in targets.items():
            system = workdir / (prefix + target)
            system = system / "OspSystemStructure.xml" if kind == "osp" else system
            out = workdir / "runs" / f"{prefix}{kind}"
            assert main(["run", str(system), "--stop-time", "3", "--out", str(out)]) == 0
            runs[prefix, kind] = (out / "result.csv").read_text()
    for kind in targets:
        assert runs["standalone/", kind] == runs["normal/", kind], kind
        assert len(runs["normal/", kind].splitlines()) > 300, kind


@pytest.mark.slow
def test_an_fmi3_standalone_plant_with_no_python_gives_the_fmi2_plants_rows(plant_dir, tmp_path, tmp_path_factory):
    from fmpy import extract

    fmu = build_fmu("QAUVPlant", tmp_path, fmi_version=3, standalone=True)
    unzipdir = extract(fmu, unzipdir=tmp_path / "plant3")
    assert (Path(unzipdir) / "binaries" / "x86_64-linux" / LIBPYTHON).exists()
    inputs, outputs = {"F1": 2.0, "F3": -1.0}, ("x", "z", "theta", "u", "q")
    fmi2 = run_c_host(host_binary(tmp_path_factory), plant_dir, 0.0, 0.01, 100, inputs, {}, outputs)
    fmi3 = run_c_host(host_binary(tmp_path_factory, fmi_version=3), unzipdir, 0.0, 0.01, 100, inputs, {}, outputs,
                      wrap=without_python)
    assert fmi2.returncode == 0 and fmi3.returncode == 0, fmi3.log
    for name in outputs:
        assert np.array_equal(fmi3.outputs[name], fmi2.outputs[name]), name
    assert np.ptp(fmi2.outputs["x"]) > 0
    # its Model Exchange interface, integrated by the C host's RK4 (docs/model-exchange.md §4)
    me2 = run_c_host(host_binary(tmp_path_factory, program="me_host"), plant_dir, 0.0, 0.01, 100, inputs, {},
                     outputs, extra=["nx:12"])
    me3 = run_c_host(host_binary(tmp_path_factory, fmi_version=3, program="me_host"), unzipdir, 0.0, 0.01, 100,
                     inputs, {}, outputs, wrap=without_python, extra=["nx:12"])
    assert me2.returncode == 0 and me3.returncode == 0, me3.log
    for name in outputs:
        assert np.array_equal(me3.outputs[name], me2.outputs[name]), name
        assert np.max(np.abs(me2.outputs[name] - fmi2.outputs[name])) <= 1e-9 * max(1.0, np.max(np.abs(
            fmi2.outputs[name]))), name
