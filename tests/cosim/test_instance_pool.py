"""FMU instances kept from case to case and reset between them (qauv.cosim.engine.instance_pool): the same numbers
as fresh instances, in-process and on a real Dask LocalCluster of worker processes (in each worker's case
process)."""
import pandas as pd
import pytest
from distributed import Client, LocalCluster

from qauv.cosim.engine.extracted import ExtractedFMUs
from qauv.cosim.engine.instance_pool import InstancePool
from qauv.studies.campaigns.case_run import run_case
from qauv.studies.campaigns.sweep import FMUFiles, instance_counts, run_sweep
from qauv.studies.campaigns.sweep_cases import sweep_cases
from qauv.studies.campaigns.sweep_spec import apply_parameters, check_spec, loads_spec
from qauv.studies.metrics import COLUMNS, METRICS
from qauv.studies.scenario import paper_system

#: Cases in turn: one that fails at initialization, and parameters that a later case leaves at their defaults.
CASES = [{"plant.m": 45.0, "controller.delta": -0.1}, {"plant.m": -1.0}, {}, {"plant.X_u": -30.0},
         {"controller.controller_type": 1}, {}]


def system_of(fmu_dir, values, stop=3.0):
    system = paper_system(fmu_dir=fmu_dir, stop_time=stop)
    apply_parameters(system, values)
    system.record = list(COLUMNS)
    return system


def test_reset_instances_give_the_numbers_of_fresh_ones(workdir):
    fmus, pool = ExtractedFMUs(), InstancePool()
    try:
        pooled = [run_case(system_of(workdir / "fmus", v), None, 1.0, fmus, pool) for v in CASES]
        fresh = [run_case(system_of(workdir / "fmus", v), None, 1.0, fmus) for v in CASES]
    finally:
        pool.close()
        fmus.close()
    assert pooled == fresh  # every metric equal, bit for bit, and the failure's message
    assert "expected m > 0" in pooled[1]["status"] and all(r["status"] == "ok" for i, r in enumerate(pooled) if i != 1)
    assert pooled[2] != pooled[0], "the cases differ, so that equal rows are not a given"
    # the failed case's instances were freed; every other case reused the two instances before it
    assert pool.created == 4 and pool.reused == 2 * (len(CASES) - 1) - 2
    assert pool.idle == {} and pool.keys == {}


def test_an_instance_of_a_folder_the_master_extracts_itself_is_not_kept(workdir):
    from qauv.cosim.engine.master import Master
    from qauv.cosim.engine.plan import make_plan

    pool = InstancePool()
    Master(make_plan(system_of(workdir / "fmus", {}, stop=0.1))).run(None, pool=pool)
    assert pool.created == 0 and pool.idle == {}


@pytest.mark.slow
def test_a_sweep_on_workers_keeping_their_instances_gives_the_fresh_numbers(workdir):
    spec = loads_spec('stop_time = 3.0\nt_steady = 1.0\n[grid]\n"controller.delta" = [0.1, -0.1]\n'
                      '"plant.BG_z" = [0.02, 0.05, 0.08]\n', "test")
    with LocalCluster(n_workers=2, threads_per_worker=1, processes=True, host="127.0.0.1",
                      dashboard_address="127.0.0.1:0") as cluster, Client(cluster) as client:
        run_sweep(spec, workdir / "out", scheduler=cluster.scheduler_address, figures=False)
        counts = client.run(lambda dask_worker: [p.cases.run(instance_counts, (p.directory,))
                                                 for p in dask_worker.plugins.values() if isinstance(p, FMUFiles)])
    table = pd.read_csv(workdir / "out" / "cases.csv").set_index("case").sort_index()
    assert sum(reused for c in counts.values() for _, reused in c) > 0, "no worker reused an instance"
    fmus = ExtractedFMUs()
    try:
        for case in sweep_cases(spec, check_spec(spec)):
            fresh = run_case(system_of(workdir / "fmus", {**spec.settings, **case.values}), None, spec.t_steady, fmus)
            assert [table.loc[case.index, m] for m in METRICS] == [fresh[m] for m in METRICS], case
    finally:
        fmus.close()
