"""`qauv sweep`: cases as specified, refusals (exit 2), and on a real Dask LocalCluster of worker
processes: 1 and 2 workers agree, a case equals `qauv run` of its row, resume, failing cases."""
import csv
import hashlib
import itertools
import json
import math
import shutil
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from distributed import Client, LocalCluster

from qauv.cli import main
from qauv.controller.trajectories import Line
from qauv.cosim.engine.results import Result, read_result
from qauv.errors import ConfigurationError
from qauv.studies.campaigns.campaign import record_campaign
from qauv.studies.campaigns.sweep import FMUFiles, run_sweep
from qauv.studies.campaigns.sweep_cases import sweep_cases
from qauv.studies.campaigns.sweep_spec import check_spec, load_spec, loads_spec, spec_toml
from qauv.studies.metrics import METRICS, case_metrics
from qauv.studies.tracking import transient_end

STOP = 4.0  # s, the missions of the cluster tests


@pytest.fixture(scope="module")
def cluster():
    """A LocalCluster of 2 worker processes on the loopback interface, for --scheduler."""
    with LocalCluster(n_workers=2, threads_per_worker=1, processes=True, host="127.0.0.1",
                      dashboard_address="127.0.0.1:0") as cluster:
        yield cluster


def spec_file(path, body, stop=STOP, t_steady=2.0):
    path.write_text(f"stop_time = {stop}\nstep = 0.01\nt_steady = {t_steady}\n{body}")
    return path


def read_cases(path):
    """cases.csv by case index (pandas), and its rows as text (csv) by case index."""
    table = pd.read_csv(path).set_index("case").sort_index()
    with open(path, newline="") as f:
        rows = {int(r["case"]): r for r in csv.DictReader(f)}
    return table, rows


def test_grid_is_the_product_and_draws_follow_their_distributions(workdir):
    spec = loads_spec('[grid]\n"controller.delta" = [0.1, -0.1]\nplant.BG_z = [0.1, 0.2, 0.3]\n'
                      '[random]\nsamples = 500\nseed = 3\n[random.parameters]\nplant.m = { relative = 0.2 }\n'
                      'plant.X_u = { uniform = [-30, -20] }\nplant.Iz = { normal = [5.0, 0.5] }\n', "test")
    nominal = check_spec(spec)
    assert nominal["plant.m"] == 40.0  # the FMU's start value
    cases = sweep_cases(spec, nominal)
    assert [c.index for c in cases] == list(range(2 * 3 * 500))
    points = [(c.values["controller.delta"], c.values["plant.BG_z"]) for c in cases[::500]]
    assert points == list(itertools.product([0.1, -0.1], [0.1, 0.2, 0.3]))
    m, X_u, Iz = (np.array([c.values[n] for c in cases]) for n in ("plant.m", "plant.X_u", "plant.Iz"))
    n = len(cases)
    assert 32.0 <= m.min() and m.max() <= 48.0 and abs(m.mean() - 40.0) < 5 * 8.0 / math.sqrt(3 * n)
    assert -30 <= X_u.min() and X_u.max() <= -20 and abs(X_u.mean() + 25.0) < 5 * 5.0 / math.sqrt(3 * n)
    assert abs(Iz.mean() - 5.0) < 5 * 0.5 / math.sqrt(n) and abs(Iz.std() - 0.5) < 5 * 0.5 / math.sqrt(2 * n)
    # a case's draws and seed depend on the spec and its index only
    again = sweep_cases(spec, nominal)
    assert again == cases and len({c.seed for c in cases}) == n


def test_linked_parameters_take_their_leaders_value_in_every_case_and_round_trip(workdir):
    spec = loads_spec('[grid]\n"controller.kappa_u" = [0.01, 0.03]\n"controller.controller_type" = [1, 3]\n'
                      '[random]\nsamples = 2\n[random.parameters]\nplant.m = { relative = 0.1 }\n'
                      '[linked]\n"controller.kappa_r" = "controller.kappa_u"\n"plant.Ix" = "plant.m"\n', "test")
    cases = sweep_cases(spec, check_spec(spec))
    assert len(cases) == 8 and len({c.values["plant.m"] for c in cases}) == 8
    for case in cases:
        assert case.values["controller.kappa_r"] == case.values["controller.kappa_u"]
        assert case.values["plant.Ix"] == case.values["plant.m"]
    assert spec.swept[-2:] == ["controller.kappa_r", "plant.Ix"]  # cases.csv lists them: a row reruns exactly
    assert loads_spec(spec_toml(spec), "again") == spec


def test_metrics_of_a_known_signal():
    """The plant 3t, 4t, 0 m off a straight-line reference: |e| = 5t; one command of 50 N (limits ±40) on every
    other point; |F_applied| = 2 N each."""
    h, N = 0.5, 8
    t = h * np.arange(N + 1)
    reference = Line(speed=1.0, heading=0.3, z_rate=0.2, origin=(5.0, -2.0, 1.0))
    x_d, y_d, z_d = np.array([reference(time)[:3] for time in t]).T
    commands = np.where(np.arange(N + 1) % 2 == 0, 50.0, 10.0)
    columns = {"plant.x": x_d + 3 * t, "plant.y": y_d + 4 * t, "plant.z": z_d + 0 * t,
               "controller.F1": commands, **{f"controller.F{i}": 0 * t for i in (2, 3, 4)},
               **{f"plant.F{i}_applied": np.r_[0.0, np.full(N, -2.0)] for i in (1, 2, 3, 4)}}
    result = Result(["time", *columns], [""] * (len(columns) + 1), np.column_stack([t, *columns.values()]))
    m = case_metrics(result, 2.0, -40.0, 40.0, reference)
    assert m["max_error"] == pytest.approx(5 * t[-1], abs=1e-12)
    assert m["steady_error"] == pytest.approx(5 * t[t >= 2.0].mean())
    assert m["max_steady_error"] == pytest.approx(5 * t[-1], abs=1e-12)
    assert m["saturation_fraction"] == 5 / 9  # points 0, 2, 4, 6, 8
    assert m["thrust_integral"] == pytest.approx(4 * 2.0 * N * h)
    assert (m["max_abs_e_x"], m["max_abs_e_y"], m["max_abs_e_z"]) == pytest.approx((3 * t[-1], 4 * t[-1], 0.0),
                                                                                  abs=1e-12)


BAD_SPECS = [
    ('[grid]\n"ship.m" = [1.0]\n', "grid.ship.m: no instance 'ship' (instances: plant, controller)"),
    ('[grid]\n"plant.mass" = [1.0]\n', "grid.plant.mass: plant (QAUVPlant.fmu) has no parameter 'mass'"),
    ('[grid]\n"plant.m" = []\n', "grid.plant.m = []: expected a non-empty list of values"),
    ('[grid]\n"plant.m" = ["heavy"]\n', "grid.plant.m value = 'heavy': expected a value of type Real"),
    ('[random]\nsamples = -1\n[random.parameters]\nplant.m = { relative = 0.1 }\n',
     "random.samples = -1: expected an integer >= 1"),
    ('[random]\nsamples = 2\n[random.parameters]\nplant.m = { lognormal = [1, 2] }\n',
     "random.parameters.plant.m = {'lognormal': [1, 2]}: expected one of"),
    ('[random]\nsamples = 2\n[random.parameters]\nplant.m = { uniform = [50, 30] }\n', "expected low < high"),
    ('[random]\nsamples = 2\n[random.parameters]\nplant.m = { relative = 1.5 }\n',
     "random.parameters.plant.m.relative = 1.5: expected a fraction in (0, 1)"),
    ('[random]\nsamples = 2\n[random.parameters]\nplant.n_substeps = { relative = 0.1 }\n',
     "random.parameters.plant.n_substeps: only Real parameters can be drawn"),
    ('[random]\nsamples = 2\n', "no random.parameters and no random.case_seed"),
    ('[settings]\nplant.m = 41.0\n', "the spec has no cases: give [grid] axes or [random] samples"),
    ('keep = "some"\n[grid]\nplant.m = [40.0]\n', "keep = 'some': expected one of 'none', 'failed', 'all'"),
    ('stoptime = 5\n[grid]\nplant.m = [40.0]\n', "the spec: unknown key 'stoptime'"),
    ('[settings]\nplant.m = 41.0\n[grid]\nplant.m = [40.0]\n', "plant.m is both a setting and swept"),
    ('[settings]\nplant.mass = 41.0\n[grid]\nplant.m = [40.0]\n', "parameter plant.mass: plant has no variable"),
    ('[system]\nocean = true\nfmu_dir = "elsewhere"\n[grid]\nplant.m = [40.0]\n',
     "system.ocean = true: instance ocean needs elsewhere/OceanCurrent.fmu, which does not exist"),
    ('[grid]\nplant.m = [40.0\n', "not valid TOML"),
    ('[grid]\nplant.m = [40.0]\n[linked]\nplant.Ix = "plant.Iy"\n',
     "linked.plant.Ix = 'plant.Iy': expected a parameter swept in [grid], [random.parameters] or random.case_seed"),
    ('[grid]\nplant.m = [40.0]\n[linked]\nplant.n_substeps = "plant.m"\n',
     "linked.plant.n_substeps = 'plant.m': plant.n_substeps is Integer, plant.m is Real"),
    ('[grid]\nplant.m = [40.0]\n[linked]\nplant.mass = "plant.m"\n',
     "linked.plant.mass: plant (QAUVPlant.fmu) has no parameter 'mass'"),
    ('[grid]\nplant.m = [40.0]\nplant.Ix = [1.0]\n[linked]\nplant.Ix = "plant.m"\n', "plant.Ix: swept twice"),
    ('[grid]\n"plant.F_max" = [30.0, 40, 30]\n',
     "grid.plant.F_max = [30.0, 40, 30]: the value 30.0 is given twice (it would run the same cases twice)"),
    ('[grid]\n"plant.F_max" = [30.0]\n[grid.plant]\nF_max = [40.0]\n',
     'grid.plant.F_max: given twice, as "plant.F_max" and as [grid.plant] F_max; expected it once'),
    ('[settings]\n"plant.m" = 41.0\n[settings.plant]\nm = 42.0\n[grid]\nplant.Ix = [1.0]\n',
     'settings.plant.m: given twice, as "plant.m" and as [settings.plant] m'),
    ('[grid]\n"plant.F_max" = ["30"]\n',
     "grid.plant.F_max value = '30': expected a value of type Real, not a string"),
    ('[settings]\n"plant.m" = "41"\n[grid]\nplant.Ix = [1.0]\n',
     "settings.plant.m = '41': expected a value of type Real, not a string"),
    ('[grid]\n"plant.n_substeps" = ["2"]\n',
     "grid.plant.n_substeps value = '2': expected a value of type Integer, not a string"),
]


@pytest.mark.parametrize("body, message", BAD_SPECS, ids=[m[:40] for _, m in BAD_SPECS])
def test_bad_specs_are_refused_before_anything_runs(workdir, capsys, body, message):
    (workdir / "elsewhere").mkdir()
    for fmu in ("QAUVPlant.fmu", "QAUVController.fmu"):
        shutil.copy(workdir / "fmus" / fmu, workdir / "elsewhere")
    assert main(["sweep", str(spec_file(workdir / "bad.toml", body)), "--out", "out"]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and message in err, err
    assert not (workdir / "out").exists(), "a refused spec must not start a sweep"


def test_t_steady_must_lie_in_the_run(workdir, capsys):
    path = spec_file(workdir / "bad.toml", "[grid]\nplant.m = [40.0]\n", stop=4.0, t_steady=4.0)
    assert main(["sweep", str(path), "--out", "out"]) == 2
    assert "t_steady = 4.0 s: expected 0 <= t_steady < stop_time = 4.0 s" in capsys.readouterr().err


@pytest.mark.parametrize("stop", [4.0, 150.0, 600.0])
def test_t_steady_defaults_to_the_start_of_the_steady_state_of_qauv_run(stop):
    spec = loads_spec(f"stop_time = {stop}\n[grid]\nplant.m = [40.0]\n", "test")
    assert spec.t_steady == transient_end(np.linspace(0.0, stop, 401))  # the rule of `qauv run`'s report
    assert spec.t_steady == min(100.0, stop / 2)
    assert loads_spec(spec_toml(spec), "again") == spec


SPEC = ('[grid]\n"controller.delta" = [0.1, -0.1]\n"controller.controller_type" = [1, 3]\n'
        '[random]\nsamples = 2\nseed = 11\n[random.parameters]\nplant.BG_z = { relative = 0.2 }\n'
        'plant.X_u = { uniform = [-30, -20] }\n')


def independent_metrics(result, t_steady, F_min=-40.0, F_max=40.0):
    """The metrics straight from their definitions, on a result read back from `qauv run`: the plant's position
    against the paper's spiral, eq. (52) (radius 40 m, 0.01π rad/s, diving at 0.1 m/s)."""
    t = result.time
    spiral = {"x": 40 * np.cos(0.01 * np.pi * t), "y": 40 * np.sin(0.01 * np.pi * t), "z": 0.1 * t}
    error = {a: result[f"plant.{a}"] - spiral[a] for a in "xyz"}
    e = np.sqrt(sum(error[a] ** 2 for a in "xyz"))
    F = [result[f"controller.F{i}"] for i in (1, 2, 3, 4)]
    saturated = np.zeros(len(t), bool)
    for f in F:
        saturated |= (f < F_min) | (f > F_max)
    applied = sum(np.abs(result[f"plant.F{i}_applied"]) for i in (1, 2, 3, 4))
    return {"max_error": e.max(), "steady_error": e[t >= t_steady].mean(), "max_steady_error": e[t >= t_steady].max(),
            "saturation_fraction": saturated.sum() / len(t),
            "thrust_integral": sum(applied[k] * (t[k] - t[k - 1]) for k in range(1, len(t))),
            **{f"max_abs_e_{a}": max(abs(error[a])) for a in "xyz"}}


@pytest.mark.slow
def test_one_and_two_workers_agree_and_a_case_equals_qauv_run(workdir, capsys):
    path = spec_file(workdir / "s.toml", SPEC)
    for n in (1, 2):
        assert main(["sweep", str(path), "--out", f"out{n}", "--workers", str(n)]) == 0
    one, rows = read_cases(workdir / "out1" / "cases.csv")
    two, _ = read_cases(workdir / "out2" / "cases.csv")
    assert list(one.index) == list(range(8)) and (one["status"] == "ok").all()
    assert two["worker"].nunique() == 2, "the 2-worker sweep ran on one worker only"
    for metric in METRICS:
        assert one[metric].tolist() == two[metric].tolist(), metric
    assert one["plant.BG_z"].tolist() == two["plant.BG_z"].tolist()
    row = rows[5]  # rerun from its row, as written
    sets = [f"{name}={row[name]}" for name in ("controller.delta", "controller.controller_type", "plant.BG_z",
                                               "plant.X_u")]
    assert main(["run", "--stop-time", str(STOP), "--out", "run5", *[a for s in sets for a in ("--set", s)]]) == 0
    expected = independent_metrics(read_result(workdir / "run5" / "result.csv"), 2.0)
    for metric in METRICS:
        assert one.loc[5, metric] == pytest.approx(expected[metric], rel=1e-12, abs=1e-12), metric
    assert len(list(workdir.glob("out1/metrics_vs_*.png"))) == 4 and (workdir / "out1" / "metrics.png").exists()
    facts = json.loads((workdir / "out1" / "run.json").read_text())  # the sweep's provenance, read back
    assert facts["command"] == f"qauv sweep {path} --out out1 --workers 1"
    assert facts["system"] == f"the sweep of {Path('out1') / 'sweep.toml'}"
    assert {name: f["sha256"] for name, f in facts["fmus"].items()} == {
        name: hashlib.sha256((workdir / "fmus" / f"{fmu}.fmu").read_bytes()).hexdigest()
        for name, fmu in (("plant", "QAUVPlant"), ("controller", "QAUVController"))}


@pytest.mark.slow
def test_resume_runs_only_the_missing_cases(workdir, cluster):
    spec = load_spec(spec_file(workdir / "s.toml", SPEC))
    out = workdir / "out"
    run_sweep(spec, out, scheduler=cluster.scheduler_address)
    cases = out / "cases.csv"
    full = cases.read_text().splitlines(keepends=True)
    kept = full[:3]  # header and the first two cases to finish, then an interrupted line
    cases.write_text("".join(kept) + full[3][:20])
    run_sweep(load_spec(workdir / "s.toml"), out, scheduler=cluster.scheduler_address)
    again = cases.read_text().splitlines(keepends=True)
    assert again[:3] == kept, "rows of cases already done were rewritten"
    table, _ = read_cases(cases)
    assert sorted(table.index) == list(range(8)) and len(again) == 9, "a case ran twice or not at all"
    before = pd.read_csv(pd.io.common.StringIO("".join(full))).set_index("case").sort_index()
    for metric in METRICS:
        assert table[metric].tolist() == before[metric].tolist()
    # another spec in the same folder is refused, nothing runs
    other = spec_file(workdir / "other.toml", SPEC.replace("seed = 11", "seed = 12"))
    assert main(["sweep", str(other), "--out", str(out), "--scheduler", cluster.scheduler_address]) == 2
    assert cases.read_text().splitlines(keepends=True) == again


@pytest.mark.slow
def test_a_failing_case_is_a_row_and_the_others_complete(workdir, cluster):
    spec = load_spec(spec_file(workdir / "s.toml", 'keep = "failed"\n[grid]\nplant.m = [40.0, -1.0, 45.0]\n'))
    run_sweep(spec, workdir / "out", scheduler=cluster.scheduler_address)
    table, rows = read_cases(workdir / "out" / "cases.csv")
    assert table["status"].tolist()[0] == "ok" and table["status"].tolist()[2] == "ok"
    assert "parameter m = -1.0: expected m > 0" in table.loc[1, "status"]
    assert table.loc[1, list(METRICS)].isna().all() and table.loc[[0, 2], list(METRICS)].notna().all().all()
    assert rows[1]["max_error"] == ""
    kept = sorted(p.parent.name for p in (workdir / "out" / "cases").glob("*/result.csv"))
    assert kept == ["1"], "keep = 'failed' keeps the failed case's result.csv only"
    assert pd.api.types.is_float_dtype(table["max_error"]) and pd.api.types.is_float_dtype(table["plant.m"])


def extracted_on_workers(client):
    """{worker address: {folder name: (inode, mtime in ns) of its modelDescription.xml}} of every FMUFiles."""
    def stamps(dask_worker):
        plugins = [p for p in dask_worker.plugins.values() if isinstance(p, FMUFiles)]
        files = [(f.name, (f / "modelDescription.xml").stat()) for p in plugins for f in p.extracted.root.iterdir()]
        return {name: (stat.st_ino, stat.st_mtime_ns) for name, stat in files}
    return client.run(stamps)


@pytest.mark.slow
def test_a_worker_extracts_each_fmu_once_for_its_later_cases_and_sweeps(workdir, cluster):
    spec = load_spec(spec_file(workdir / "s.toml", SPEC))
    digests = {hashlib.sha256((workdir / "fmus" / name).read_bytes()).hexdigest()
               for name in ("QAUVPlant.fmu", "QAUVController.fmu")}
    with Client(cluster) as client:
        run_sweep(spec, workdir / "first", scheduler=cluster.scheduler_address)
        before = extracted_on_workers(client)
        run_sweep(spec, workdir / "second", scheduler=cluster.scheduler_address)
        after = extracted_on_workers(client)
    first, _ = read_cases(workdir / "first" / "cases.csv")
    second, _ = read_cases(workdir / "second" / "cases.csv")
    for worker in set(first["worker"]) | set(second["worker"]):
        assert digests <= set(before[worker]), f"{worker} ran cases without a folder per FMU content"
    assert after == before, "a later case extracted an FMU again"
    assert (first["status"] == "ok").all()
    for metric in METRICS:
        assert first[metric].tolist() == second[metric].tolist(), metric


def test_the_documented_example_spec_is_a_valid_sweep_of_32_cases(workdir):
    page = (Path(__file__).parents[2] / "docs" / "campaigns.md").read_text()
    section = page[page.index("## The spec"):]
    example = section[section.index("```toml\n") + 8:section.index("```\n", section.index("```toml\n"))]
    spec = loads_spec(example, "docs/campaigns.md")
    cases = sweep_cases(spec, check_spec(spec))
    assert len(cases) == 32 and spec.keep == "failed"
    assert {(c.values["controller.delta"], c.values["plant.F_max"]) for c in cases} == {
        (d, f) for d in (0.1, -0.1) for f in (30.0, 40.0)}


def test_a_campaign_record_is_written_kept_or_refused_naming_the_first_line_that_differs(tmp_path):
    path = tmp_path / "league.toml"
    record_campaign(path, "a = 1\nb = 2\n", "league")
    record_campaign(path, "a = 1\nb = 2\n", "league")  # the same campaign resumes
    assert path.read_text() == "a = 1\nb = 2\n"
    with pytest.raises(ConfigurationError, match=r"another league .*line 2 is 'b = 2' there, 'b = 3' here"):
        record_campaign(path, "a = 1\nb = 3\n", "league")
    with pytest.raises(ConfigurationError, match=r"line 3 is '\(the end\)' there, 'c = 4' here"):
        record_campaign(path, "a = 1\nb = 2\nc = 4\n", "league")
    assert path.read_text() == "a = 1\nb = 2\n", "a refused record was written"
