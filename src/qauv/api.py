"""The package's main tasks as a few calls, exported from `qauv` itself (docs/python-api.md).

    import qauv
    outcome = qauv.run(qauv.paper_system(stop_time=30.0), "results/api")
    frame = outcome.to_pandas()

Each call is one of the layers' own functions, chosen so that a user can guess
it: `load_system` (qauv.cosim.formats, as `qauv run` reads a system file: our FMUs found by name and
built where missing), `paper_system` (qauv.studies.scenario),
`run` (the master, qauv.cosim.engine.master, building our FMUs first where a
system names them and they are missing or stale), `read_result`
(qauv.cosim.engine.results), `sweep` (qauv.studies.campaigns.sweep, on a Dask cluster),
`build` (qauv.fmus.packaging.build), `linearize` (qauv.plant.linear). `qauv`
imports this module only when one of them is asked for, so that `import qauv`
stays cheap.
"""
from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

from qauv.cosim.commands.prebuild import build_stale
from qauv.cosim.commands.running import planned
from qauv.cosim.engine.master import Master
from qauv.cosim.engine.plan import Plan, make_plan
from qauv.cosim.engine.results import Result, read_result
from qauv.cosim.engine.system import System
from qauv.fmus.packaging.build import main as build_fmus
from qauv.studies.campaigns.sweep_spec import SweepSpec, base_system, load_spec
from qauv.studies.scenario import paper_system as paper

if TYPE_CHECKING:
    from collections.abc import Callable, Iterable
    from os import PathLike

    import control
    import pandas as pd

# read_result is its layer's own; the others below wrap theirs (load_system, run and sweep build our FMUs first;
# sweep and linearize import dask and python-control when called)
__all__ = ["RunOutcome", "build", "linearize", "load_system", "paper_system", "read_result", "run", "sweep"]


@dataclass(frozen=True)
class RunOutcome:
    """What `run` gives back: the rows, the run's provenance and how it ended.

    Attributes
    ----------
    result : qauv.cosim.engine.results.Result
        Every row, columns by name with their units.
    info : dict
        The content of run.json: the facts of the run (versions, FMUs and their hashes, the experiment, the
        columns with units), whether or not it was written.
    path : pathlib.Path or None
        result.csv, where one was written.
    sim_time, wall_time : float
        Simulated and wall-clock seconds.
    ended_by : object or None
        Who ended the run before its stop time (an FMU's terminateSimulation), or None.
    """

    result: Result
    info: dict
    path: Path | None
    sim_time: float
    wall_time: float
    ended_by: object = None

    def to_pandas(self) -> pd.DataFrame:
        """The rows as a pandas.DataFrame (see Result.to_pandas)."""
        return self.result.to_pandas()


def load_system(path: str | PathLike[str]) -> Plan:
    """A system file (TOML, SSP, OSP configuration or one FMU) read and checked into a Plan, as `qauv run SYSTEM`
    reads it: an FMU it names that is not there but is one of the package's own by its file name (e.g.
    fmus/QAUVPlant.fmu) is the one of the FMU folder, which is built there when missing or stale
    (qauv.cosim.commands.prebuild; a note on stderr says so). qauv.cosim.formats.load_system reads the file alone.

    Parameters
    ----------
    path : path-like
        A .toml system file, an .ssp archive, an OspSystemStructure.xml or an .fmu.

    Returns
    -------
    qauv.cosim.engine.plan.Plan

    Raises
    ------
    qauv.errors.ConfigurationError
        What the file's reader or the plan refuses, naming the file.
    qauv.errors.BuildError
        One of our FMUs could not be built.
    """
    return planned(path)


def paper_system(**options: Any) -> System:
    """The paper's closed loop (qauv.studies.scenario.paper_system), our FMUs from the FMU folder.

    Parameters
    ----------
    **options
        paper_system's: controller, fmu_dir, stop_time, step, ocean, sensing.

    Returns
    -------
    qauv.cosim.engine.system.System
    """
    return paper(**options)


def run(system: System | Plan | str | PathLike[str], out: str | PathLike[str] | None = None,
        progress: Callable[[float], object] | None = None) -> RunOutcome:
    """Run a system to its stop time and give back its rows and provenance.

    Parameters
    ----------
    system : System, Plan or path-like
        A System (our FMUs it names are built first where missing or stale), a checked Plan, or a system file
        (as `load_system` reads it).
    out : path-like, optional
        A folder for result.csv and run.json; None: nothing is written.
    progress : callable, optional
        progress(fraction) after every chunk of steps.

    Returns
    -------
    RunOutcome

    Raises
    ------
    qauv.errors.ConfigurationError
        Before anything runs, naming what cannot run.
    qauv.errors.SimulationError
        When an FMU fails, after every completed row is written (with `out`).
    """
    if isinstance(system, System):
        build_stale(system)
        plan = make_plan(system)
    else:
        plan = system if isinstance(system, Plan) else load_system(system)
    path = None if out is None else Path(out) / "result.csv"
    if path is not None:
        path.parent.mkdir(parents=True, exist_ok=True)
    done = Master(plan).run(path, progress, keep=True)
    return RunOutcome(done.result, done.info, path, done.sim_time, done.wall_time, done.ended_by)


def sweep(spec: SweepSpec | str | PathLike[str], out: str | PathLike[str], workers: int | None = None,
          **options: Any) -> list[Path]:
    """Run a sweep's cases on a Dask cluster, as `qauv sweep` does (qauv.studies.campaigns.sweep.run_sweep); a folder of
    the same sweep is resumed.

    Parameters
    ----------
    spec : SweepSpec or path-like
        A spec (qauv.studies.campaigns.sweep_spec) or its TOML file (docs/campaigns.md); our FMUs it uses are built
        first where missing or stale.
    out : path-like
        The output folder: sweep.toml, cases.csv and the figures.
    workers : int, optional
        Worker processes of the local cluster (default: the cores).
    **options
        run_sweep's: scheduler, progress, wait_workers, summary, figures, case_timeout.

    Returns
    -------
    list of pathlib.Path
        The files written: cases.csv, then the figures.
    """
    from qauv.studies.campaigns.sweep import run_sweep  # inside: dask and distributed, only to sweep

    spec = spec if isinstance(spec, SweepSpec) else load_spec(spec)
    build_stale(base_system(spec), by_name=False)  # the spec's fmu_dir names its FMUs' folder
    return run_sweep(spec, Path(out), workers=workers, **options)


def build(names: Iterable[str] | None = None, out_dir: str | Path = "fmus", fmi_version: int = 2,
          standalone: bool = False) -> list[Path]:
    """Build the package's FMUs, as `qauv build` does (qauv.fmus.packaging.build).

    Parameters
    ----------
    names : list of str, optional
        Model identifiers (QAUVPlant, QAUVController, ...); default: all.
    out_dir : path-like
        The folder of the FMUs.
    fmi_version : int
        2 or 3.
    standalone : bool
        FMUs that carry their own Python runtime (docs/standalone.md).

    Returns
    -------
    list of pathlib.Path
    """
    return build_fmus(names, out_dir, fmi_version, standalone)


def linearize(speed: float = 1.0, depth: float = 10.0, yaw_rate: float = 0.0,
              **options: Any) -> tuple[control.StateSpace, control.OperatingPoint]:
    """The vehicle trimmed and linearised there, as a python-control StateSpace (qauv.plant.linear.linearize).

    Parameters
    ----------
    speed : float
        Surge speed in m/s.
    depth : float
        Depth in m (positive down).
    yaw_rate : float
        Yaw rate in rad/s; 0: straight cruise.
    **options
        linearize's: params, T_thruster, current.

    Returns
    -------
    tuple
        (control.StateSpace, control.OperatingPoint): the linear model and the trim point.
    """
    from qauv.plant.linear import linearize as trim_and_linearize  # inside: python-control, only to linearise

    return trim_and_linearize(speed, depth, yaw_rate, **options)
