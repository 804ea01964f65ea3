"""The robustness study: four sweeps shipped with the package, on the paper's 600-s scenario (Type 3).

- current: constant ocean current 0-0.3 m/s in 0.05 m/s steps, 0.4 and 0.5 m/s, × 8 directions;
- gauss_markov: Gauss-Markov currents around 0.2 m/s, 32 realisations;
- model: the plant's masses, inertias, hydrodynamic derivatives and BG_z each
  within ±20 % (uniform), the controller nominal, 64 samples;
- thruster_lag: thruster time constant T_thruster 0, 0.05, 0.1, 0.2, 0.5 s.

Each is a sweep spec (studies/robustness/specs/<name>.toml) run into
DIR/<name>/ (qauv.studies.robustness.campaign); DIR/robustness.md reports them (qauv.studies.robustness.report).
This module has the studies, for `qauv robustness` to parse its arguments without distributed or pandas.
"""
from __future__ import annotations

from collections.abc import Iterable, Sequence
from importlib.resources import files

from qauv.errors import ConfigurationError
from qauv.studies.campaigns.sweep_spec import SweepSpec, check_spec, loads_spec, sensing_suite, with_settings

#: Study name -> what it varies (the report's headings).
STUDIES = {"current": "Constant ocean current: speed × direction",
           "gauss_markov": "Gauss–Markov ocean current around 0.2 m/s",
           "model": "Model mismatch: plant parameters ±20 %, controller nominal",
           "thruster_lag": "Thruster lag T_thruster"}
#: --quick: the stop time (s) and at most this many random samples.
QUICK = {"stop_time": 10.0, "samples": 4}


def study_spec(name: str, stop_time: float | None = None, quick: bool = False,
               sensing: str | None = None) -> SweepSpec:
    """The SweepSpec of study `name`, with the stop time replaced (t_steady at most half of it) or --quick, and
    under the sensing loop of suite `sensing` (--sensing) when given; ConfigurationError for both a stop time and
    --quick (check_quick)."""
    check_quick(stop_time, quick)
    if name not in STUDIES:
        raise ConfigurationError(f"study {name!r}: expected one of {', '.join(STUDIES)}")
    spec = loads_spec((files("qauv.studies.robustness") / "specs" / f"{name}.toml").read_text(), f"study {name}")
    spec.sensing = sensing_suite(sensing, "--sensing")
    if quick:
        stop_time = QUICK["stop_time"]
        if spec.samples:
            spec.samples = min(spec.samples, QUICK["samples"])
    if stop_time is not None:
        spec.stop_time = stop_time
        spec.t_steady = min(spec.t_steady, stop_time / 2)
    return spec


def check_quick(stop_time: float | None, quick: bool, quick_stop: float = QUICK["stop_time"]) -> None:
    """ConfigurationError when both --stop-time `stop_time` (s) and --quick, which sets runs of `quick_stop` s, are
    given: one of them would be dropped."""
    if quick and stop_time is not None:
        raise ConfigurationError(f"--quick with --stop-time {stop_time:g}: --quick sets {quick_stop:g}-s runs; "
                                 "give one of them")


def checked_studies(names: Iterable[str], stop_time: float | None = None, quick: bool = False,
                    settings: Sequence[str] = (), sensing: str | None = None) -> dict[str, SweepSpec]:
    """{name: SweepSpec} of the studies `names`, each checked against the FMUs; the first refusal names its study.

    settings: "INSTANCE.NAME=VALUE" texts added to every study's settings (`qauv robustness --set`); sensing: the
    suite of the sensing loop every study runs under (--sensing), or None.
    """
    specs = {}
    for name in names:
        spec = with_settings(study_spec(name, stop_time, quick, sensing), settings)
        try:
            check_spec(spec)
        except ConfigurationError as error:
            raise ConfigurationError(f"study {name}: {error}") from None
        specs[name] = spec
    return specs
