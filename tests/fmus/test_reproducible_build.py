"""Builds are reproducible: the same sources give the same bytes, whoever builds them and whatever the cache holds
(docs/fmus.md, "Reproducible builds")."""
import hashlib
import tempfile
import zipfile

import pytest
from fmpy import read_model_description

from qauv.fmus.packaging.build import build_fmu


def _digest(path):
    return hashlib.sha256(path.read_bytes()).hexdigest()


@pytest.mark.slow
@pytest.mark.parametrize("version", [2, 3])
def test_building_again_with_an_empty_cache_gives_the_same_bytes(plant_fmu, fmi3_dir, tmp_path, monkeypatch, version):
    """The model code is compiled anew (a cache of its own) in another temporary folder, at another time, run from
    the folder that holds that temporary folder (Cython names a source by its path from there)."""
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "cache"))
    (tmp_path / "tmp").mkdir()
    monkeypatch.setattr(tempfile, "tempdir", str(tmp_path / "tmp"))
    monkeypatch.chdir(tmp_path)
    first = plant_fmu if version == 2 else fmi3_dir / "QAUVPlant.fmu"
    again = build_fmu("QAUVPlant", tmp_path / "again", fmi_version=version)
    with zipfile.ZipFile(first) as a, zipfile.ZipFile(again) as b:
        assert a.namelist() == b.namelist() == sorted(a.namelist())
        assert [n for n in a.namelist() if a.read(n) != b.read(n)] == []
        assert {i.date_time for i in a.infolist()} == {(1980, 1, 1, 0, 0, 0)}
    assert _digest(first) == _digest(again)


def test_the_guid_follows_the_contents_and_no_generation_time_is_written(plant_fmu, controller_fmu, monkeypatch):
    plant, controller = read_model_description(str(plant_fmu)), read_model_description(str(controller_fmu))
    assert plant.guid != controller.guid and plant.guid.startswith("{") and len(plant.guid) == 38
    assert plant.generationDateAndTime is None and controller.generationDateAndTime is None


@pytest.mark.slow
def test_source_date_epoch_sets_the_generation_time_and_the_members_times(tmp_path, monkeypatch, plant_fmu):
    monkeypatch.setenv("SOURCE_DATE_EPOCH", "1700000000")  # 2023-11-14T22:13:20Z
    fmu = build_fmu("QAUVPlant", tmp_path)
    assert read_model_description(str(fmu)).generationDateAndTime == "2023-11-14T22:13:20Z"
    with zipfile.ZipFile(fmu) as zf:
        assert {i.date_time for i in zf.infolist()} == {(2023, 11, 14, 22, 13, 20)}
    assert read_model_description(str(fmu)).guid == read_model_description(str(plant_fmu)).guid

