"""ExtractedFMUs: each FMU content extracted once and reused by later runs, with the numbers of a run that
extracts its own; different content never shares a folder; threads share the cache safely and an incomplete
folder is never used."""
import shutil
import threading
import zipfile

import numpy as np
import pytest
from fmpy import read_model_description

from qauv.cosim.engine.extracted import COMPLETE, ExtractedFMUs
from qauv.cosim.engine.master import Master
from qauv.cosim.engine.plan import make_plan
from qauv.cosim.engine.system import Component, System
from qauv.errors import ConfigurationError
from qauv.studies.scenario import paper_system


def stamps(folders):
    """{FMU path: (inode, mtime in ns) of the modelDescription.xml extracted for it}."""
    return {fmu: ((folder / "modelDescription.xml").stat().st_ino, (folder / "modelDescription.xml").stat().st_mtime_ns)
            for fmu, folder in folders.items()}


def test_a_second_run_reuses_the_folders_and_both_equal_a_run_that_extracts_its_own(workdir):
    system = paper_system(fmu_dir=workdir / "fmus", stop_time=2.0)
    own = Master(make_plan(system)).run(None).result
    fmus = ExtractedFMUs()
    try:
        runs, seen = [], []
        for _ in range(2):
            models, folders = fmus.prepare(system)
            seen.append((stamps(folders), {fmu: id(model) for fmu, model in models.items()}))
            runs.append(Master(make_plan(system, models)).run(None, unpacked=folders).result)
            assert all(folder.is_dir() for folder in folders.values()), "the master deleted a folder it was given"
        assert seen[1] == seen[0], "the second run extracted or read an FMU again"
        assert sorted(p.name for p in fmus.root.iterdir()) == sorted(folders[fmu].name for fmu in folders)
        for result in runs:
            assert result.names == own.names and np.array_equal(result.data, own.data)
    finally:
        fmus.close()
    assert not fmus.root.exists()


def test_different_content_under_one_file_name_never_shares_a_folder(tmp_path, plant_fmu, controller_fmu):
    for folder, fmu in (("a", plant_fmu), ("b", controller_fmu), ("c", plant_fmu)):
        (tmp_path / folder).mkdir()
        shutil.copy(fmu, tmp_path / folder / "Model.fmu")
    a, b, c = (tmp_path / f / "Model.fmu" for f in "abc")
    system = System(components=[Component("p", a), Component("k", b), Component("q", c)])
    fmus = ExtractedFMUs()
    try:
        models, folders = fmus.prepare(system)
        assert folders[a] == folders[c] != folders[b], "the same content shares one folder, other content not"
        for fmu, expected in ((a, plant_fmu), (b, controller_fmu)):
            extracted = read_model_description(str(folders[fmu] / "modelDescription.xml"))
            original = read_model_description(str(expected))
            assert (models[fmu].guid, extracted.guid, extracted.modelName) == (
                original.guid, original.guid, original.modelName)
        # a file rewritten with other content is that content's FMU, not the folder its path had
        shutil.copy(controller_fmu, a)
        models, folders = fmus.prepare(System(components=[Component("p", a)]))
        assert models[a].modelName == "QAUVController" and folders[a] == fmus.prepare(system)[1][b]
    finally:
        fmus.close()


def test_a_missing_fmu_is_refused_naming_its_instance(tmp_path):
    fmus = ExtractedFMUs()
    try:
        with pytest.raises(ConfigurationError, match=r"instance plant: FMU file .*Nothing\.fmu does not exist"):
            fmus.prepare(System(components=[Component("plant", tmp_path / "Nothing.fmu")]))
    finally:
        fmus.close()


def test_threads_sharing_the_cache_get_one_complete_folder_per_content(workdir):
    """Eight threads prepare the same system at once: one folder per FMU, each complete, nothing partial left."""
    system = paper_system(fmu_dir=workdir / "fmus", stop_time=2.0)
    fmus = ExtractedFMUs()
    start, results, errors = threading.Barrier(8), [], []

    def prepare():
        start.wait()
        try:
            results.append(fmus.prepare(system)[1])
        except Exception as error:
            errors.append(error)

    threads = [threading.Thread(target=prepare) for _ in range(8)]
    try:
        for thread in threads:
            thread.start()
        for thread in threads:
            thread.join()
        assert not errors, errors
        assert all(folders == results[0] for folders in results)
        assert sorted(p.name for p in fmus.root.iterdir()) == sorted(f.name for f in results[0].values())
        for fmu, folder in results[0].items():
            with zipfile.ZipFile(fmu) as archive:
                expected = {name for name in archive.namelist() if not name.endswith("/")}
            found = {str(p.relative_to(folder)) for p in folder.rglob("*") if p.is_file()}
            assert found == expected | {COMPLETE}, f"{folder} is not the complete extraction of {fmu.name}"
    finally:
        fmus.close()


def test_a_folder_without_its_completeness_marker_is_never_reused(workdir):
    system = paper_system(fmu_dir=workdir / "fmus", stop_time=2.0)
    own = Master(make_plan(system)).run(None).result
    fmus = ExtractedFMUs()
    try:
        _, folders = fmus.prepare(system)
        plant = folders[workdir / "fmus" / "QAUVPlant.fmu"]
        (plant / COMPLETE).unlink()  # as an extraction cut short leaves it: some files, no marker
        shutil.rmtree(plant / "binaries")
        models, again = fmus.prepare(system)
        assert again == folders and (plant / COMPLETE).is_file() and (plant / "binaries").is_dir()
        run = Master(make_plan(system, models)).run(None, unpacked=again).result
        assert np.array_equal(run.data, own.data)
    finally:
        fmus.close()
