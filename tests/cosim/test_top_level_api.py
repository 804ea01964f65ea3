"""The calls of `qauv` itself (qauv.api, docs/python-api.md): each the same numbers as the layer it stands for,
and `import qauv` without them loaded."""
import json
import subprocess
import sys

import numpy as np
import pandas as pd
import pytest

import qauv
from qauv.cosim.engine.master import run_system
from qauv.cosim.engine.results import read_result
from qauv.studies.scenario import paper_system


@pytest.fixture
def fmus(monkeypatch, plant_fmu):
    monkeypatch.setenv("QAUV_FMU_DIR", str(plant_fmu.parent))


def test_run_gives_the_masters_rows_the_written_files_and_run_json(fmus, tmp_path):
    outcome = qauv.run(qauv.paper_system(stop_time=2.0), tmp_path / "api")
    direct = run_system(paper_system(stop_time=2.0), tmp_path / "direct" / "result.csv")
    assert np.array_equal(outcome.result.data, read_result(direct.path).data)
    assert np.array_equal(read_result(outcome.path).data, outcome.result.data)
    on_disk = json.loads((tmp_path / "api" / "run.json").read_text())
    assert outcome.info == on_disk and on_disk["ended"] == "stop time"
    assert outcome.sim_time == 2.0 and outcome.ended_by is None


def test_run_in_memory_writes_nothing_and_keeps_the_provenance(fmus, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    outcome = qauv.run(qauv.paper_system(stop_time=0.5))
    assert outcome.path is None and list(tmp_path.iterdir()) == []
    assert outcome.info["stop_time"] == 0.5 and outcome.info["columns"][0]["name"] == "time"
    assert len(outcome.result.data) == 51


def test_to_pandas_is_what_pandas_reads_from_result_csv_with_the_units(fmus, tmp_path):
    outcome = qauv.run(qauv.paper_system(stop_time=1.0), tmp_path)
    frame = outcome.to_pandas()
    pd.testing.assert_frame_equal(frame, pd.read_csv(outcome.path), check_exact=True)
    assert frame.attrs["units"]["plant.u"] == "m/s" and frame.attrs["units"]["time"] == "s"


def test_a_system_file_and_its_plan_run_the_same(fmus, tmp_path, plant_fmu):
    path = tmp_path / "plant.toml"
    path.write_text(f'stop_time = 0.3\nstep = 0.01\n[components.plant]\nfmu = "{plant_fmu}"\n'
                    '[components.plant.parameters]\nF1 = 10.0\n')
    by_path = qauv.run(path)
    by_plan = qauv.run(qauv.load_system(path))
    assert np.array_equal(by_path.result.data, by_plan.result.data)
    assert by_path.result["plant.u"][-1] > 0  # F1 alone pushes it forward


def test_linearize_is_the_layers_own():
    from qauv.plant.linear import linearize

    ours, point = qauv.linearize(1.0, 10.0, 0.05)
    theirs, trimmed = linearize(1.0, 10.0, 0.05)
    assert np.array_equal(ours.A, theirs.A) and np.array_equal(ours.B, theirs.B)
    assert np.array_equal(point.states, trimmed.states) and np.array_equal(point.inputs, trimmed.inputs)


def test_build_writes_the_fmus_asked_for(tmp_path):
    paths = qauv.build(["OceanCurrent"], tmp_path)
    assert paths == [tmp_path / "OceanCurrent.fmu"] and paths[0].is_file()


def test_qauv_offers_every_call_of_its_api_and_takes_the_light_ones_as_they_are():
    from qauv import api

    assert sorted(qauv.API) == sorted(api.__all__)
    assert qauv.read_result is read_result


def test_load_system_finds_our_fmus_by_name_as_qauv_run_does(fmus, tmp_path, plant_fmu, capsys):
    """A system file naming fmus/QAUVPlant.fmu in a folder without fmus/: the FMU folder's, with a note; the same plan
    as the formats' reader gives the file that names it where it is."""
    from qauv.cosim.formats import load_system

    (tmp_path / "there").mkdir()
    body = 'stop_time = 0.3\nstep = 0.01\n[components.plant]\nfmu = "{}"\n[components.plant.parameters]\nF1 = 10.0\n'
    named = tmp_path / "named.toml"
    named.write_text(body.format("fmus/QAUVPlant.fmu"))
    direct = tmp_path / "there" / "direct.toml"
    direct.write_text(body.format(plant_fmu))
    ours, theirs = qauv.load_system(named), load_system(direct)
    assert ours.instance("plant").fmu.resolve() == theirs.instance("plant").fmu.resolve() == plant_fmu.resolve()
    assert "fmus/QAUVPlant.fmu: not there; using the package's own" in capsys.readouterr().err
    with pytest.raises(qauv.errors.ConfigurationError, match="does not exist"):
        load_system(named)  # the reader alone finds nothing there


def test_import_qauv_loads_no_api_until_asked_and_unknown_names_are_refused():
    code = ("import sys, qauv\nbefore = 'qauv.api' in sys.modules\nqauv.run\n"
            "print(before, 'qauv.api' in sys.modules, 'run' in dir(qauv))")
    shown = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout
    assert shown.split() == ["False", "True", "True"]
    with pytest.raises(AttributeError, match="module 'qauv' has no attribute 'runn'"):
        qauv.runn  # noqa: B018


SPEC = 'stop_time = 2.0\nt_steady = 1.0\n[grid]\n"controller.delta" = [0.1, 0.2]\n'


@pytest.mark.slow
def test_sweep_of_a_spec_file_and_of_its_spec_give_the_same_cases_on_a_local_cluster(fmus, tmp_path):
    from qauv.studies.campaigns.sweep_spec import loads_spec

    (tmp_path / "spec.toml").write_text(SPEC)
    by_file = qauv.sweep(tmp_path / "spec.toml", tmp_path / "file", workers=2, figures=False)
    by_spec = qauv.sweep(loads_spec(SPEC, "the spec"), tmp_path / "spec", workers=2, figures=False)
    assert by_file == [tmp_path / "file" / "cases.csv"]
    first, second = (pd.read_csv(p).sort_values("case").reset_index(drop=True) for p in (by_file[0], by_spec[0]))
    assert (first["status"] == "ok").all() and len(first) == 2
    metrics = ["controller.delta", "steady_error", "max_error"]
    pd.testing.assert_frame_equal(first[metrics], second[metrics], check_exact=True)
