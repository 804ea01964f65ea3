"""The FMU folder (docs/getting-started.md §The FMU folder): the user cache keyed by the sources' hash, QAUV_FMU_DIR
and --fmu-dir; `qauv run` from any folder writes only its results there and a second run extracts nothing."""
import json
import os
import shutil
from pathlib import Path

import pytest

import qauv.cosim.engine.extracted as extracted
import qauv.cosim.engine.master as master
from qauv.cli import main
from qauv.fmus.packaging.cache import cache_root, fmu_dir, sources_digest


def files_under(folder):
    return sorted(p.relative_to(folder).as_posix() for p in folder.rglob("*") if p.is_file())


@pytest.fixture
def extractions(monkeypatch):
    """The FMU files extracted by the engine (both routes: the cache of extracted FMUs and the master's own)."""
    seen = []
    for module in (extracted, master):
        def counting(filename, *args, original=module.extract, **kwargs):
            seen.append(filename)
            return original(filename, *args, **kwargs)
        monkeypatch.setattr(module, "extract", counting)
    return seen


def test_the_folder_is_the_cache_of_these_sources_unless_named(tmp_path, monkeypatch, user_cache):
    assert cache_root() == user_cache / "qauv-fmi"
    assert fmu_dir() == user_cache / "qauv-fmi" / "fmus" / sources_digest()
    assert len(sources_digest()) == 16 and sources_digest() == sources_digest()
    monkeypatch.setenv("QAUV_FMU_DIR", str(tmp_path / "mine"))
    assert fmu_dir() == tmp_path / "mine"
    assert fmu_dir(tmp_path / "asked") == tmp_path / "asked"
    monkeypatch.delenv("XDG_CACHE_HOME")
    monkeypatch.setenv("HOME", str(tmp_path))
    assert cache_root() == tmp_path / ".cache" / "qauv-fmi"


def test_the_digest_follows_every_change_of_a_source(tmp_path, monkeypatch):
    """Read again only when a file's size or time has changed, the digest is still that of the contents."""
    import qauv.fmus.packaging.cache as cache

    source = tmp_path / "model.py"
    monkeypatch.setattr(cache, "QAUV", tmp_path)
    monkeypatch.setattr(cache, "SLAVES", {"Model": None})
    monkeypatch.setattr(cache, "sources", lambda name: [source])
    source.write_text("x = 1\n")
    first = sources_digest()
    source.write_text("x = 22\n")
    assert sources_digest() != first
    source.write_text("x = 1\n")
    os.utime(source, ns=(1, 1))  # the first contents again, at another time
    assert sources_digest() == first
    source.write_text("x = 2\n")  # another contents of the same size
    os.utime(source, ns=(2, 2))
    assert sources_digest() != first


@pytest.mark.slow
def test_run_from_an_empty_folder_builds_into_the_cache_and_a_second_run_extracts_nothing(
        tmp_path, monkeypatch, capsys, plant_fmu, extractions):
    """The plant is in the cache already (found, not rebuilt), the controller is not (built there); the working
    folder gets the results only."""
    cache = fmu_dir()
    cache.mkdir(parents=True)
    shutil.copy(plant_fmu, cache)
    shutil.rmtree(cache_root() / "extracted", ignore_errors=True)  # earlier tests of the session extracted these
    monkeypatch.chdir(tmp_path)
    assert main(["run", "--stop-time", "0.05", "--out", "out"]) == 0
    err = capsys.readouterr().err
    assert f"building {cache / 'QAUVController.fmu'}" in err and "QAUVPlant" not in err, err
    assert (cache / "QAUVController.fmu").is_file()
    assert {p.split("/")[0] for p in files_under(tmp_path)} == {"out"}, files_under(tmp_path)
    assert len(extractions) == 2, "the first run extracts the plant and the controller"
    first = json.loads((tmp_path / "out" / "run.json").read_text())
    assert first["instances"]["plant"]["fmu"] == str(cache / "QAUVPlant.fmu")

    del extractions[:]
    assert main(["run", "--stop-time", "0.05", "--out", "again"]) == 0
    assert "building" not in capsys.readouterr().err
    assert extractions == [], "the second run extracted FMUs again"
    assert (tmp_path / "again" / "result.csv").read_text() == (tmp_path / "out" / "result.csv").read_text()


def test_fmu_dir_names_the_folder_for_the_command(tmp_path, monkeypatch, capsys, plant_fmu, controller_fmu):
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "cache"))
    mine = tmp_path / "mine"
    mine.mkdir()
    for fmu in (plant_fmu, controller_fmu):
        shutil.copy2(fmu, mine)  # newer than the sources: not rebuilt
    monkeypatch.chdir(tmp_path)
    seen = []
    real_run = master.Master.run

    def run(self, *args, **kwargs):
        seen.append((os.environ.get("QAUV_FMU_DIR"), fmu_dir()))
        return real_run(self, *args, **kwargs)
    monkeypatch.setattr(master.Master, "run", run)
    assert main(["run", "--stop-time", "0.05", "--fmu-dir", "mine", "--out", "out"]) == 0
    assert seen == [(None, mine)], "--fmu-dir went through the environment (its child processes would inherit it)"
    assert fmu_dir() == cache_root() / "fmus" / sources_digest(), "--fmu-dir outlived its command"
    assert "building" not in capsys.readouterr().err
    info = json.loads((tmp_path / "out" / "run.json").read_text())
    assert {name: i["fmu"] for name, i in info["instances"].items()} == {
        "plant": str(mine / "QAUVPlant.fmu"), "controller": str(mine / "QAUVController.fmu")}
    assert not (cache_root() / "fmus").exists(), "the cache was used although --fmu-dir named a folder"
    assert "QAUV_FMU_DIR" not in os.environ, "--fmu-dir outlived its command"



def test_a_standalone_build_counts_its_packing_code_among_its_sources(tmp_path):
    """The standalone build's sources are the normal build's and the code that packs the runtime
    (qauv.fmus.packaging.standalone, ctypes_host): an FMU older than that code is stale as a standalone build."""
    from qauv.fmus.packaging import ctypes_host, standalone
    from qauv.fmus.packaging.build import is_stale
    from qauv.fmus.packaging.sources import sources

    packing = {Path(standalone.__file__).resolve(), Path(ctypes_host.__file__).resolve()}
    assert set(sources("QAUVPlant", standalone=True)) - set(sources("QAUVPlant")) == packing
    fmu = tmp_path / "QAUVPlant.fmu"
    fmu.write_bytes(b"")
    newest = max(f.stat().st_mtime for f in sources("QAUVPlant", standalone=True))
    os.utime(fmu, (newest + 1, newest + 1))
    assert not is_stale("QAUVPlant", tmp_path) and not is_stale("QAUVPlant", tmp_path, standalone=True)
    older = min(f.stat().st_mtime for f in packing) - 1
    os.utime(fmu, (older, older))
    assert is_stale("QAUVPlant", tmp_path, standalone=True)


def test_our_fmus_are_named_by_their_file_name_wherever_a_system_file_looks_for_them(workdir, capsys):
    """A system file naming fmus/QAUVPlant.fmu beside it, where no file is, runs the FMU folder's (here the
    workdir's fmus/, QAUV_FMU_DIR), with a note; a file that is there is used as it is."""
    from qauv.cosim.commands.prebuild import our_fmu

    (workdir / "elsewhere").mkdir()
    system = workdir / "elsewhere" / "system.toml"
    system.write_text('stop_time = 0.05\ncoupling = "gauss-seidel"\norder = ["controller", "plant"]\n'
                      '[components.plant]\nfmu = "fmus/QAUVPlant.fmu"\n'
                      '[components.controller]\nfmu = "QAUVController.fmu"\n')
    assert main(["run", str(system), "--out", "out"]) == 0
    err = capsys.readouterr().err
    assert f"{workdir / 'elsewhere' / 'fmus' / 'QAUVPlant.fmu'}: not there; using the package's own " \
           f"{Path('fmus') / 'QAUVPlant.fmu'}" in err, err
    info = json.loads((workdir / "out" / "run.json").read_text())
    assert info["instances"]["controller"]["fmu"] == str(Path("fmus") / "QAUVController.fmu")
    assert our_fmu(workdir / "fmus" / "QAUVPlant.fmu") == workdir / "fmus" / "QAUVPlant.fmu"
    assert our_fmu(workdir / "Other.fmu") == workdir / "Other.fmu", "not one of ours: left for the plan to refuse"
