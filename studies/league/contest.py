"""The controller league of `qauv compare`: controller FMUs run through the same robustness studies.

Each contestant is a controller FMU file (ours with parameter settings, or any
other tool's) that takes the place of instance `controller` in the paper's
closed loop; it must fit the controller contract (docs/controllers.md §1),
checked here before anything runs. Every (contestant, study) is a sweep
(qauv.studies.campaigns.sweep.run_sweep) into DIR/<contestant>/<study>/, with the same
cases and seeds for every contestant, all on one Dask cluster; its FMU folder
DIR/fmus/<contestant>/ links the plant, the ocean current and the contestant's
FMU under the names of the paper's system. DIR/league.toml records the league,
so that the same command finishes an interrupted league (each sweep resumes)
and another league in that folder is refused. DIR/league.csv gathers the cases;
qauv.studies.league.report writes DIR/league.md and the figures.
"""
from __future__ import annotations

import hashlib
import json
import re
import tempfile
from collections.abc import Callable, Iterable, Mapping, Sequence
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any, cast

from qauv.cosim.engine.fmu_files import read_model
from qauv.cosim.engine.plan import coerce
from qauv.errors import CasesNotRun, ConfigurationError, Interrupted
from qauv.studies.campaigns import WAIT_WORKERS
from qauv.studies.campaigns.cases_table import Tally
from qauv.studies.campaigns.sweep_cases import sweep_cases
from qauv.studies.campaigns.sweep_spec import SweepSpec, check_spec, spec_fmus
from qauv.studies.robustness.study import study_spec
from qauv.studies.scenario import fmu_folder

#: How a contestant is given on the command line.
CONTESTANT_FORM = "NAME=PATH.fmu[:PARAM=VALUE,...]"
#: The contestants of `qauv compare` without --controller: the paper's law and the baseline, their FMU files in
#: the paper's FMU folder (default_contestants).
DEFAULT_CONTESTANTS = ("type3=QAUVController.fmu:controller_type=3", "baseline=QAUVBaseline.fmu")
#: What every contestant must output (Real, N): the commanded thrusts, before saturation.
THRUSTS = tuple(f"F{i}" for i in range(1, 5))
#: --quick: at most this many values per grid axis (first, middle, last).
QUICK_AXIS = 3
LEAGUE_FILE, CSV_FILE, FMUS_DIR = "league.toml", "league.csv", "fmus"


def default_contestants() -> list[str]:
    """DEFAULT_CONTESTANTS as --controller values, with their FMUs in scenario.fmu_folder().

    Returns
    -------
    list of str
    """
    folder = fmu_folder()
    return [f"{name}={folder / rest}" for name, rest in (text.split("=", 1) for text in DEFAULT_CONTESTANTS)]


_NAME = re.compile(r"[A-Za-z0-9][A-Za-z0-9_-]*")
#: The FMU files of the paper's system: the contestant's goes in as the controller's.
_CONTROLLER_FILE, _SHARED_FILES = "QAUVController.fmu", ("QAUVPlant.fmu", "OceanCurrent.fmu")


@dataclass(frozen=True)
class Contestant:
    """A controller FMU in the league: its name, file and parameter settings {name: value}."""

    name: str
    fmu: Path
    parameters: dict[str, Any] = field(default_factory=dict)


def parse_contestant(text: str) -> Contestant:
    """The Contestant of a --controller value.

    Parameters
    ----------
    text : str
        NAME=PATH.fmu[:PARAM=VALUE,...]; NAME of letters, digits, '_' and '-'.

    Returns
    -------
    Contestant
        Its parameter values still text (check_league coerces them).
    """
    name, eq, rest = text.partition("=")
    path, colon, settings = rest.partition(".fmu:")
    path += ".fmu" if colon else ""
    if not eq or not _NAME.fullmatch(name) or not path.endswith(".fmu") or path == ".fmu":
        raise ConfigurationError(f"--controller {text!r}: expected {CONTESTANT_FORM} (NAME: letters, digits, "
                                 "'_', '-')")
    parameters = {}
    for item in settings.split(",") if colon else ():
        key, eq, value = item.partition("=")
        if not eq or not key or key in parameters:
            raise ConfigurationError(f"--controller {text!r}: setting {item!r}: expected PARAM=VALUE, each "
                                     "parameter once")
        parameters[key] = value
    return Contestant(name, Path(path), parameters)


def league_specs(names: Iterable[str], stop_time: float | None = None, quick: bool = False,
                 sensing: str | None = None) -> dict[str, SweepSpec]:
    """The SweepSpecs of the robustness studies a league runs.

    Parameters
    ----------
    names : list of str
        Study names (qauv.studies.robustness.study.STUDIES).
    stop_time : float, optional
        Length of every run (s); t_steady becomes at most half of it. Not with `quick`
        (ConfigurationError, qauv.studies.robustness.study.check_quick).
    quick : bool
        The robustness study's --quick (10-s runs, at most 4 samples), and at most
        QUICK_AXIS values per grid axis (first, middle, last).
    sensing : str, optional
        The suite of the sensing loop between plant and contestant (--sensing).

    Returns
    -------
    dict
        {name: SweepSpec}, not yet checked.
    """
    specs = {}
    for name in names:
        spec = study_spec(name, stop_time, quick, sensing)
        if quick:
            spec.grid = {axis: _thinned(values) for axis, values in spec.grid.items()}
        specs[name] = spec
    return specs


def check_league(contestants: Sequence[Contestant], specs: Mapping[str, SweepSpec],
                 fmu_dir: str | Path | None = None) -> list[Contestant]:
    """Check the contestants against the contract and every study; their settings as the FMUs' types.

    Parameters
    ----------
    contestants : list of Contestant
        As parse_contestant gives them.
    specs : dict
        {study name: SweepSpec}, each run on the paper's closed loop with the FMUs of `fmu_dir`.
    fmu_dir : path
        Where the plant (and ocean-current) FMUs are.

    Returns
    -------
    list of Contestant
        The contestants with their parameter values coerced to the FMU's declared types.

    Raises
    ------
    ConfigurationError
        One line naming the contestant and what does not fit: two contestants with one name, a
        missing or unreadable file, a missing F1..F4 output, a parameter the FMU lacks, or a study
        whose check fails with it (e.g. an input that nothing feeds and that has no start value).
    """
    if not contestants:
        raise ConfigurationError("no contestants: give --controller NAME=PATH.fmu at least once")
    names = [c.name for c in contestants]
    twice = sorted({n for n in names if names.count(n) > 1})
    if twice:
        raise ConfigurationError(f"--controller {twice[0]}: two contestants with one name; give each its own")
    checked = [_checked_contestant(c) for c in contestants]
    with tempfile.TemporaryDirectory(prefix="qauv-league-") as tmp:
        for contestant in checked:
            folder = stage_fmus(contestant, fmu_dir, Path(tmp) / contestant.name)
            for study, spec in specs.items():
                try:
                    check_spec(contestant_spec(spec, contestant, folder))
                except ConfigurationError as error:
                    raise ConfigurationError(f"contestant {contestant.name} ({contestant.fmu}), study {study}: "
                                             f"{error}") from None
    return checked


def contestant_spec(spec: SweepSpec, contestant: Contestant, folder: str | Path) -> SweepSpec:
    """The SweepSpec of a study for one contestant.

    Parameters
    ----------
    spec : SweepSpec
        The study's spec.
    contestant : Contestant
        The contestant; its parameters become settings "controller.<name>", before the study's own.
    folder : path
        The contestant's FMU folder (stage_fmus).

    Returns
    -------
    SweepSpec
        A copy; `spec` is left as it is.
    """
    settings = {f"controller.{name}": value for name, value in contestant.parameters.items()}
    return replace(spec, fmu_dir=Path(folder), settings={**settings, **spec.settings},
                   grid=dict(spec.grid), distributions=dict(spec.distributions), linked=dict(spec.linked))


def stage_fmus(contestant: Contestant, fmu_dir: str | Path | None, folder: str | Path) -> Path:
    """Make `folder` the FMU folder of the contestant's closed loop, with symbolic links.

    Parameters
    ----------
    contestant : Contestant
        Its FMU becomes folder/QAUVController.fmu, the controller of the paper's system.
    fmu_dir : path
        Where QAUVPlant.fmu (and OceanCurrent.fmu) are; linked under their names.
    folder : path
        Made if missing; links there are replaced.

    Returns
    -------
    pathlib.Path
        `folder`.
    """
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    links = {_CONTROLLER_FILE: Path(contestant.fmu)}
    shared = fmu_folder(fmu_dir)
    links.update({name: shared / name for name in _SHARED_FILES if (shared / name).exists()})
    for name, target in links.items():
        link = folder / name
        if link.is_symlink() or link.exists():
            link.unlink()
        link.symlink_to(target.resolve())
    return folder


def run_league(contestants: Sequence[Contestant], specs: Mapping[str, SweepSpec], out: str | Path,
               scheduler: str | None = None, workers: int | None = None,
               progress: Callable[[float, str], object] | None = None, fmu_dir: str | Path | None = None,
               v_star: Mapping[str, float | None] | None = None, wait_workers: float = WAIT_WORKERS,
               summary: Callable[[Tally], object] | None = None, case_timeout: float | None = None) -> list[Path]:
    """Run every checked contestant through every study into `out`; write league.csv, league.md, figures.

    Every sweep is qauv.studies.campaigns.sweep.run_sweep, on one cluster for the whole league
    (qauv.studies.campaigns.cluster.cluster_address), with its fault handling (docs/campaigns.md).

    Parameters
    ----------
    contestants : list of Contestant
        As check_league returns them.
    specs : dict
        {study name: SweepSpec}.
    out : path
        The output folder; a folder of the same league is resumed, one of another is refused.
    scheduler : str, optional
        Address of a running Dask scheduler; default a LocalCluster of `workers` processes.
    workers : int, optional
        Worker processes of the local cluster (default: the cores).
    progress : callable, optional
        progress(fraction of the league, detail naming the contestant and study) after each case.
    fmu_dir : path
        Where the plant (and ocean-current) FMUs are.
    v_star : dict, optional
        {label: speed in m/s} of the current speed the thrusters can hold (`qauv limit`), for league.md.
    wait_workers : float
        Seconds to wait for a first worker (s).
    summary : callable, optional
        summary(tally) with the cases_table.Tally of each sweep as it ends, then with the league's
        (its str `N cases: K ok, F failed, R not run → DIR/league.csv`).
    case_timeout : float, optional
        Wall-time limit of each case (s); default from its pace (run_sweep).

    Returns
    -------
    list of Path
        league.csv, league.md, then the figures.

    Raises
    ------
    CasesNotRun
        A sweep had cases not run: the league stops there, after league.csv and league.md of the cases
        so far; the message is the league's closing line.
    Interrupted
        SIGINT; the rows so far are on disk.
    """
    from qauv.studies.campaigns import campaign, cluster, sweep  # inside: distributed loads only to run the league
    from qauv.studies.league import report  # inside: pandas and matplotlib load only to report

    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    campaign.record_campaign(out / LEAGUE_FILE, _league_record(contestants, specs), "league")
    sweeps = [(contestant, study) for contestant in contestants for study in specs]
    total, ended = Tally(0, 0, 0, out / CSV_FILE), []

    def sweep_summary(tally: Tally) -> None:
        ended.append(tally)
        if summary:
            summary(tally)

    def report_files() -> list[Path]:
        table = report.league_table(out, [c.name for c in contestants], specs)
        table.to_csv(out / CSV_FILE, index=False)
        # the studies' FMUs but their controller, which each contestant replaces
        shared = {name: fmu for name, fmu in spec_fmus(specs.values()).items() if name != "controller"}
        fmus = {**shared, **{c.name: Path(c.fmu) for c in contestants}}
        return [out / CSV_FILE, *report.write_league_report(out, table, specs, v_star, fmus)]

    with cluster.cluster_address(scheduler, workers) as address:
        for n, (contestant, study) in enumerate(sweeps):
            folder = stage_fmus(contestant, fmu_dir, out / FMUS_DIR / contestant.name)
            where = f"{contestant.name}/{study}"
            sweep_progress = progress and (lambda fraction, detail, n=n, where=where:
                                           progress((n + fraction) / len(sweeps), f"{where}: {detail}"))
            try:
                sweep.run_sweep(contestant_spec(specs[study], contestant, folder), out / contestant.name / study,
                                address, None, sweep_progress, wait_workers, sweep_summary, figures=False,
                                case_timeout=case_timeout)
            except CasesNotRun as error:
                later = sum(_size(contestant_spec(specs[s], contestant, folder)) for _, s in sweeps[n + 1:])
                tally = cast(Tally, error.tally)  # run_sweep's CasesNotRun carries its sweep's Tally
                total += replace(tally, total=tally.total + later)
                report_files()  # the cases so far, ranked, with the league's closing line saying what is missing
                raise CasesNotRun(f"{where}: {error}\n{total}; run the same command to run them", total) from None
            except Interrupted as error:
                raise Interrupted(f"{where}: {error}") from None
            total += ended[-1]
    paths = report_files()
    if summary:
        summary(total)
    return paths


def _size(spec: SweepSpec) -> int:
    """The number of cases of a SweepSpec."""
    return len(sweep_cases(spec, check_spec(spec)))


def _checked_contestant(contestant: Contestant) -> Contestant:
    where = f"contestant {contestant.name}"
    try:
        model = read_model(contestant.name, contestant.fmu)
    except ConfigurationError as error:  # its message names the instance: name the contestant instead
        raise ConfigurationError(f"{where}: {str(error).removeprefix(f'instance {contestant.name}: ')}") from None
    variables = {v.name: v for v in model.modelVariables}
    for name in THRUSTS:
        variable = variables.get(name)
        if variable is None or variable.causality != "output" or variable.type != "Real":
            raise ConfigurationError(f"{where} ({contestant.fmu}): no Real output {name}; a controller outputs "
                                     "F1..F4, the commanded thrusts in N (docs/controllers.md §1)")
    parameters = {}
    for name, value in contestant.parameters.items():
        variable = variables.get(name)
        if variable is None or variable.causality != "parameter":
            raise ConfigurationError(f"{where} ({contestant.fmu}): {model.modelName} has no parameter {name!r}")
        parameters[name] = coerce(variable, value, f"{where} parameter {name}")
    return replace(contestant, parameters=parameters)


def _thinned(values: Sequence[Any]) -> list[Any]:
    if len(values) <= QUICK_AXIS:
        return list(values)
    return [values[0], values[(len(values) - 1) // 2], values[-1]]


def _league_record(contestants: Iterable[Contestant], specs: Mapping[str, SweepSpec]) -> str:
    """The text of league.toml: the studies, their stop times and each contestant with its FMU's SHA-256."""
    lines = [f"studies = {json.dumps(list(specs))}",
             "stop_time = { " + ", ".join(f"{n} = {s.stop_time!r}" for n, s in specs.items()) + " }"]
    for c in contestants:
        digest = hashlib.sha256(Path(c.fmu).read_bytes()).hexdigest()
        settings = ", ".join(f"{json.dumps(k)} = {json.dumps(v)}" for k, v in c.parameters.items())
        lines += ["", "[[contestant]]", f"name = {json.dumps(c.name)}", f"fmu = {json.dumps(str(c.fmu))}",
                  f"sha256 = {json.dumps(digest)}", f"parameters = {{ {settings} }}"]
    return "\n".join(lines) + "\n"
