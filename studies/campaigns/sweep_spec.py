"""Sweep specifications (TOML): read, check against the FMUs before anything runs, write back.

A spec names the base system (the paper's closed loop, optionally with the
ocean-current FMU), the experiment, parameter settings common to all cases,
grid axes (the cases are their product) and random draws; docs/campaigns.md
has a complete example. Every problem is a ConfigurationError
(exit code 2) naming the key, its value and what was expected.
"""
from __future__ import annotations

import json
import math
from collections.abc import Iterable, Mapping
from dataclasses import dataclass, field
from os import PathLike
from pathlib import Path
from typing import TYPE_CHECKING, Any, cast

from qauv.cosim.engine.names import refuse_unknown_keys
from qauv.cosim.engine.plan import coerce, make_plan
from qauv.cosim.engine.settings import parse_setting
from qauv.cosim.formats.system_file import tomllib  # the TOML reader of the system files (tomli before 3.11)
from qauv.errors import ConfigurationError
from qauv.sensors import SUITES
from qauv.studies.metrics import COLUMNS
from qauv.studies.scenario import paper_system, scenario_reference
from qauv.studies.tracking import TRANSIENT, transient_length

if TYPE_CHECKING:
    import numpy as np
    from fmpy.model_description import ModelVariable

    from qauv.cosim.engine.plan import Plan
    from qauv.cosim.engine.system import System

KEEP = ("none", "failed", "all")
DISTRIBUTIONS = ("uniform", "normal", "relative")
_TOP = {"stop_time", "step", "t_steady", "keep", "mcap", "system", "settings", "grid", "random", "linked"}
_SYSTEM = {"ocean", "sensing", "fmu_dir"}
_RANDOM = {"samples", "seed", "case_seed", "parameters"}


@dataclass(frozen=True)
class Distribution:
    """How one parameter is drawn: uniform [a, b], normal (mean a, std b), or relative ±a of its nominal value."""

    kind: str
    a: float
    b: float | None = None

    def draw(self, rng: np.random.Generator, nominal: float) -> float:
        """One value from numpy Generator `rng`; `nominal` is the value the case has without the draw."""
        if self.kind == "uniform":
            assert self.b is not None  # uniform and normal have both numbers (_distribution)
            return float(rng.uniform(self.a, self.b))
        if self.kind == "normal":
            assert self.b is not None
            return float(rng.normal(self.a, self.b))
        return float(nominal * (1.0 + rng.uniform(-self.a, self.a)))

    def as_toml(self) -> dict[str, object]:
        return {"relative": self.a} if self.kind == "relative" else {self.kind: [self.a, self.b]}


@dataclass
class SweepSpec:
    """A parsed spec; parameters are keyed "instance.parameter"."""

    stop_time: float = 600.0  # s
    step: float = 0.01  # s
    t_steady: float = TRANSIENT  # s; parse_spec's default: transient_length(stop_time), as `qauv run` takes it
    keep: str = "none"  # which cases keep their result.csv
    mcap: bool = False  # the kept cases keep their ROS 2 recording too (run.mcap, docs/ros2.md)
    ocean: bool = False
    sensing: str | None = None  # the sensing loop's suite (qauv.sensors.SUITES) between plant and controller, or None
    fmu_dir: Path | None = None  # None: the paper's FMU folder (scenario.fmu_folder) where the case runs
    settings: dict[str, Any] = field(default_factory=dict)
    grid: dict[str, list[Any]] = field(default_factory=dict)  # name -> list of values
    samples: int | None = None  # random draws per grid point; None: no [random] table
    seed: int = 0
    case_seed: str | None = None  # an Integer parameter that gets each case's derived seed
    distributions: dict[str, Distribution] = field(default_factory=dict)  # name -> Distribution
    # name -> the swept parameter whose value it takes in every case
    linked: dict[str, str] = field(default_factory=dict)

    @property
    def swept(self) -> list[str]:
        """The parameters that vary from case to case, in cases.csv order (the linked ones last)."""
        return (list(self.grid) + list(self.distributions) + ([self.case_seed] if self.case_seed else [])
                + list(self.linked))


def load_spec(path: str | PathLike[str]) -> SweepSpec:
    """The SweepSpec in the TOML file at `path` (not yet checked against the FMUs)."""
    try:
        text = Path(path).read_text()
    except OSError as error:
        raise ConfigurationError(f"sweep spec {path}: {error.strerror}") from None
    return loads_spec(text, path)


def loads_spec(text: str, where: str | PathLike[str]) -> SweepSpec:
    """The SweepSpec in TOML `text` (from `where`, named in errors)."""
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as error:
        raise ConfigurationError(f"sweep spec {where}: not valid TOML: {error}") from None
    return parse_spec(data)


def parse_spec(data: Mapping[str, Any]) -> SweepSpec:
    """A SweepSpec from the TOML tables in `data`; ConfigurationError for any key or value out of place."""
    refuse_unknown_keys(data, _TOP, "the spec")
    spec = SweepSpec()
    for key in ("stop_time", "step", "t_steady"):
        if key in data:
            setattr(spec, key, _number(data[key], key))
    if "t_steady" not in data:
        spec.t_steady = transient_length(spec.stop_time)
    spec.keep = data.get("keep", spec.keep)
    if spec.keep not in KEEP:
        raise ConfigurationError(f"keep = {spec.keep!r}: expected one of {', '.join(map(repr, KEEP))}")
    spec.mcap = data.get("mcap", False)
    if not isinstance(spec.mcap, bool):
        raise ConfigurationError(f"mcap = {spec.mcap!r}: expected true or false")
    if spec.mcap and spec.keep == "none":
        raise ConfigurationError("mcap = true with keep = 'none': a case's recording is kept with its result.csv; "
                                 "expected keep = 'failed' or 'all'")
    system = _table(data, "system")
    refuse_unknown_keys(system, _SYSTEM, "[system]")
    spec.ocean = system.get("ocean", False)
    if not isinstance(spec.ocean, bool):
        raise ConfigurationError(f"system.ocean = {spec.ocean!r}: expected true or false")
    spec.sensing = sensing_suite(system.get("sensing"), "system.sensing")
    spec.fmu_dir = Path(system["fmu_dir"]) if "fmu_dir" in system else None
    spec.settings = _parameters(_table(data, "settings"), "settings")
    spec.grid = _parameters(_table(data, "grid"), "grid")
    for name, values in spec.grid.items():
        if not isinstance(values, list) or not values:
            raise ConfigurationError(f"grid.{name} = {values!r}: expected a non-empty list of values")
    if "random" in data:
        _random(_table(data, "random"), spec)
    spec.linked = _parameters(_table(data, "linked"), "linked")
    _check_cases(spec)
    return spec


def check_spec(spec: SweepSpec) -> dict[str, Any]:
    """Check `spec` against the FMUs; return the nominal value of every swept parameter by name.

    Each setting, grid value and random parameter must be a settable parameter of
    its instance, of the right type; the metrics' columns must exist.
    """
    base = base_system(spec)
    if spec.ocean and not Path(base.components[0].fmu).is_file():
        raise ConfigurationError(f"system.ocean = true: instance ocean needs {base.components[0].fmu}, which does "
                                 "not exist (this version of the package may not have the ocean-current FMU)")
    plan = make_plan(base)
    for name in spec.swept:
        if name in spec.settings:
            raise ConfigurationError(f"{name} is both a setting and swept: give it in one place")
    for name, value in spec.settings.items():
        _typed(_variable(plan, name, "settings"), value, f"settings.{name}")
    for name, values in spec.grid.items():
        variable = _variable(plan, name, "grid")
        spec.grid[name] = [_typed(variable, v, f"grid.{name} value") for v in values]
        repeated = next((v for k, v in enumerate(spec.grid[name]) if v in spec.grid[name][:k]), None)
        if repeated is not None:
            raise ConfigurationError(f"grid.{name} = {values!r}: the value {repeated!r} is given twice "
                                     "(it would run the same cases twice); expected distinct values")
    for name in spec.distributions:
        if _variable(plan, name, "random.parameters").type != "Real":
            raise ConfigurationError(f"random.parameters.{name}: only Real parameters can be drawn")
    if spec.case_seed and _variable(plan, spec.case_seed, "random.case_seed").type != "Integer":
        raise ConfigurationError(f"random.case_seed = {spec.case_seed!r}: expected an Integer parameter")
    for name, leader in spec.linked.items():
        kind, leader_kind = _variable(plan, name, "linked").type, _variable(plan, leader, "linked").type
        if kind != leader_kind:
            raise ConfigurationError(f"linked.{name} = {leader!r}: {name} is {kind}, {leader} is {leader_kind}")
    recorded = {f"{i}.{v}" for i, v in plan.record}
    missing = [c for c in COLUMNS if c not in recorded]
    if missing:
        raise ConfigurationError(f"the metrics need the outputs {', '.join(missing)}, which the system lacks")
    scenario_reference(plan)  # the metrics' reference trajectory: refused here if the study does not know it
    return {name: plan.instance(name.partition(".")[0]).parameter_value(name.partition(".")[2])
            for name in spec.swept}


def with_settings(spec: SweepSpec, texts: Iterable[str]) -> SweepSpec:
    """`spec` with the command line's "INSTANCE.NAME=VALUE" texts added to its settings, VALUE read as a TOML
    value (4, 0.5, true; anything else stays text), as the spec's own settings are; the spec check then
    judges its type. A parameter the spec already sets or sweeps is refused."""
    for text in texts:
        instance, name, value = parse_setting(text)
        key = f"{instance}.{name}"
        if key in spec.settings:
            raise ConfigurationError(f"--set {text!r}: the spec sets {key} = {spec.settings[key]!r} already")
        try:
            spec.settings[key] = tomllib.loads(f"v = {value}")["v"]
        except tomllib.TOMLDecodeError:
            spec.settings[key] = value
    return spec


def sensing_suite(name: object, where: str) -> str | None:
    """`name` when it names a sensing suite (qauv.sensors.SUITES), None for None or false; else a
    ConfigurationError naming `where` (the spec's key or the option)."""
    if name is None or name is False:
        return None
    if name not in SUITES:
        raise ConfigurationError(f"{where} = {name!r}: expected a sensing suite, one of {', '.join(SUITES)}")
    return cast(str, name)  # a key of SUITES


def base_system(spec: SweepSpec, fmu_dir: str | Path | None = None) -> System:
    """The System every case starts from: the paper's closed loop (+ ocean, + the sensing loop), the experiment
    and settings.

    `fmu_dir` replaces the spec's FMU folder (a worker's local copy).
    """
    system = paper_system(fmu_dir=fmu_dir or spec.fmu_dir, stop_time=spec.stop_time, step=spec.step,
                          ocean={} if spec.ocean else None,
                          sensing=None if spec.sensing is None else dict(SUITES[spec.sensing]))
    apply_parameters(system, spec.settings)
    return system


def apply_parameters(system: System, values: Mapping[str, Any]) -> None:
    """Set {"instance.parameter": value} on the components of `system`."""
    components = {c.name: c for c in system.components}
    for name, value in values.items():
        instance, _, parameter = name.partition(".")
        if instance not in components:
            raise ConfigurationError(f"{name}: no instance {instance!r} (instances: {', '.join(components)})")
        components[instance].parameters[parameter] = value


def spec_fmus(specs: Iterable[SweepSpec]) -> dict[str, Path]:
    """{instance name: FMU path} of the base systems of `specs`, for their reports' provenance.

    Parameters
    ----------
    specs : iterable of SweepSpec

    Returns
    -------
    dict
    """
    return {c.name: Path(c.fmu) for spec in specs for c in base_system(spec).components}


def spec_toml(spec: SweepSpec) -> str:
    """`spec` as TOML text that load_spec reads back to the same spec."""
    lines = [f"{key} = {_toml_value(getattr(spec, key))}" for key in ("stop_time", "step", "t_steady", "keep")]
    lines += ["mcap = true"] if spec.mcap else []  # only when set: the sweep.toml of earlier sweeps stays as it was
    lines += ["", "[system]", f"ocean = {_toml_value(spec.ocean)}"]
    lines += [] if spec.sensing is None else [f"sensing = {_toml_value(spec.sensing)}"]  # only when set, as mcap
    lines += [] if spec.fmu_dir is None else [f"fmu_dir = {_toml_value(str(spec.fmu_dir))}"]
    for table, values in (("settings", spec.settings), ("grid", spec.grid)):
        lines += ["", f"[{table}]"] + [f"{_toml_key(n)} = {_toml_value(v)}" for n, v in values.items()]
    if spec.samples is not None:
        lines += ["", "[random]", f"samples = {spec.samples}", f"seed = {spec.seed}"]
        if spec.case_seed:
            lines.append(f"case_seed = {_toml_value(spec.case_seed)}")
        lines += ["", "[random.parameters]"] + [f"{_toml_key(n)} = {_toml_value(d.as_toml())}"
                                                for n, d in spec.distributions.items()]
    if spec.linked:
        lines += ["", "[linked]"] + [f"{_toml_key(n)} = {_toml_value(v)}" for n, v in spec.linked.items()]
    return "\n".join(lines) + "\n"


def _random(table: Mapping[str, Any], spec: SweepSpec) -> None:
    refuse_unknown_keys(table, _RANDOM, "[random]")
    spec.samples = _integer(table.get("samples"), "random.samples", 1)
    spec.seed = _integer(table.get("seed", 0), "random.seed", 0)
    spec.case_seed = table.get("case_seed")
    if spec.case_seed is not None and (not isinstance(spec.case_seed, str) or "." not in spec.case_seed):
        raise ConfigurationError(f"random.case_seed = {spec.case_seed!r}: expected \"instance.parameter\"")
    parameters = _parameters(_table(table, "parameters", "random.parameters"), "random.parameters")
    spec.distributions = {name: _distribution(value, f"random.parameters.{name}")
                          for name, value in parameters.items()}
    if not spec.distributions and not spec.case_seed:
        raise ConfigurationError(f"random.samples = {spec.samples}: no random.parameters and no random.case_seed, "
                                 "so every sample would be the same case")


def _distribution(value: object, where: str) -> Distribution:
    if not isinstance(value, dict) or len(value) != 1 or next(iter(value)) not in DISTRIBUTIONS:
        raise ConfigurationError(f"{where} = {value!r}: expected one of {{ uniform = [low, high] }}, "
                                 "{ normal = [mean, std] }, { relative = r } (uniform within ±r of the nominal value)")
    kind, args = next(iter(value.items()))
    if kind == "relative":
        r = _number(args, f"{where}.relative")
        if not 0 < r < 1:
            raise ConfigurationError(f"{where}.relative = {r!r}: expected a fraction in (0, 1)")
        return Distribution(kind, r)
    if not isinstance(args, list) or len(args) != 2:
        raise ConfigurationError(f"{where}.{kind} = {args!r}: expected two numbers")
    a, b = (_number(x, f"{where}.{kind}") for x in args)
    if kind == "uniform" and not a < b:
        raise ConfigurationError(f"{where}.uniform = {args!r}: expected low < high")
    if kind == "normal" and not b > 0:
        raise ConfigurationError(f"{where}.normal = {args!r}: expected a standard deviation > 0")
    return Distribution(kind, a, b)


def _check_cases(spec: SweepSpec) -> None:
    if spec.samples is None and not spec.grid:
        raise ConfigurationError("the spec has no cases: give [grid] axes or [random] samples")
    if not spec.t_steady >= 0 or not spec.t_steady < spec.stop_time:
        raise ConfigurationError(f"t_steady = {spec.t_steady!r} s: expected 0 <= t_steady < stop_time "
                                 f"= {spec.stop_time!r} s")
    overlap = set(spec.grid) & set(spec.distributions) | ({spec.case_seed} & (set(spec.grid) | set(spec.distributions)))
    if overlap:
        names = sorted(cast("set[str]", overlap))  # names only: case_seed is in it only when it is swept too
        raise ConfigurationError(f"{', '.join(names)}: swept twice (grid, random.parameters, case_seed)")
    leaders = set(spec.grid) | set(spec.distributions) | ({spec.case_seed} - {None})
    for name, leader in spec.linked.items():
        if name in leaders:
            raise ConfigurationError(f"linked.{name}: swept twice (grid, random.parameters, case_seed, linked)")
        if not isinstance(leader, str) or leader not in leaders:
            raise ConfigurationError(f"linked.{name} = {leader!r}: expected a parameter swept in [grid], "
                                     "[random.parameters] or random.case_seed")


def _variable(plan: Plan, name: str, where: str) -> ModelVariable:
    instance, _, parameter = name.partition(".")
    names = [i.name for i in plan.instances]
    if instance not in names:
        raise ConfigurationError(f"{where}.{name}: no instance {instance!r} (instances: {', '.join(names)})")
    variable = plan.instance(instance).variables.get(parameter)
    if variable is None or variable.causality != "parameter":
        raise ConfigurationError(f"{where}.{name}: {instance} ({plan.instance(instance).fmu.name}) has no "
                                 f"parameter {parameter!r}")
    return variable


def _typed(variable: ModelVariable, value: object, what: str) -> object:
    """`value` as the type of `variable` (coerce); a string is refused for a Real, Integer or Boolean."""
    if isinstance(value, str) and variable.type in ("Real", "Integer", "Boolean"):
        raise ConfigurationError(f"{what} = {value!r}: expected a value of type {variable.type}, not a string")
    return coerce(variable, value, what)


def _parameters(table: Mapping[str, Any], where: str) -> dict[str, Any]:
    """{"instance.parameter": value} from a table keyed "instance.parameter" or by instance, then parameter."""
    flat = {}
    for key, value in table.items():
        if "." in key:
            items = {key: value}
        elif isinstance(value, dict) and value:
            items = {f"{key}.{name}": v for name, v in value.items()}
        else:
            raise ConfigurationError(f"{where}.{key} = {value!r}: expected \"instance.parameter\" keys")
        for name, v in items.items():
            if name in flat:
                instance, _, parameter = name.partition(".")
                raise ConfigurationError(f"{where}.{name}: given twice, as \"{name}\" and as [{where}.{instance}] "
                                         f"{parameter}; expected it once")
            flat[name] = v
    return flat


def _table(data: Mapping[str, Any], key: str, where: str | None = None) -> dict[str, Any]:
    value = data.get(key, {})
    if not isinstance(value, dict):
        raise ConfigurationError(f"{where or key} = {value!r}: expected a table")
    return value


def _number(value: object, where: str) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
        raise ConfigurationError(f"{where} = {value!r}: expected a finite number")
    return float(value)


def _integer(value: object, where: str, minimum: int) -> int:
    if isinstance(value, bool) or not isinstance(value, int) or value < minimum:
        raise ConfigurationError(f"{where} = {value!r}: expected an integer >= {minimum}")
    return value


def _toml_key(name: str) -> str:
    return json.dumps(name)


def _toml_value(value: object) -> str:
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, (int, float)):
        return repr(value)
    if isinstance(value, str):
        return json.dumps(value)
    if isinstance(value, list):
        return "[" + ", ".join(_toml_value(v) for v in value) + "]"
    if isinstance(value, dict):
        return "{ " + ", ".join(f"{k} = {_toml_value(v)}" for k, v in value.items()) + " }"
    raise TypeError(f"no TOML form for {value!r}")
