"""Changes to a System before it is planned: experiment settings, INSTANCE.NAME=VALUE parameters, input tables."""
from __future__ import annotations

from pathlib import Path

from qauv.cosim.engine.names import did_you_mean
from qauv.errors import ConfigurationError

TYPE_CHECKING = False  # typing.TYPE_CHECKING without loading typing; pyright and ruff take it as True
if TYPE_CHECKING:
    from collections.abc import Iterable

    from qauv.cosim.engine.system import System



class UnknownInstance(ConfigurationError):
    """A setting or input table for an instance the system does not have; `instance` names it."""

    def __init__(self, message: str, instance: str) -> None:
        super().__init__(message)
        self.instance = instance


def apply_settings(system: System, stop_time: float | None = None, step: float | None = None,
                   coupling: str | None = None, parameters: Iterable[str] = ()) -> None:
    """Change `system` in place; the plan then checks every value against the FMUs.

    Parameters
    ----------
    system : qauv.cosim.engine.system.System
        The system to change.
    stop_time : float, optional
        Stop time in s (None: keep the system's).
    step : float, optional
        Communication step in s (None: keep the system's).
    coupling : str, optional
        "jacobi" or "gauss-seidel" (None: keep the system's).
    parameters : iterable of str
        "INSTANCE.NAME=VALUE" texts, applied in order; VALUE is parsed by the variable's type.

    Raises
    ------
    qauv.errors.ConfigurationError
        A text that is not INSTANCE.NAME=VALUE, or an unknown instance.
    """
    for name, value in (("stop_time", stop_time), ("step", step), ("coupling", coupling)):
        if value is not None:
            setattr(system, name, value)
    for text in parameters:
        set_parameter(system, text)


def refuse_repeats(settings: Iterable[tuple[str, str]]) -> None:
    """Refuse one name given two values in one command (``--type 3 --set controller.controller_type=4``).

    Parameters
    ----------
    settings : iterable of (str, str)
        (the option as the user wrote it, its "INSTANCE.NAME=VALUE"), in the order given.

    Raises
    ------
    qauv.errors.ConfigurationError
        Two settings of one INSTANCE.NAME whose values differ (as numbers where both are numbers, else as text).
    """
    seen = {}
    for option, text in settings:
        instance, name, value = parse_setting(text)
        first_option, first_value = seen.setdefault((instance, name), (option, value))
        if not _same_value(first_value, value):
            raise ConfigurationError(f"{first_option} and {option}: two values for {instance}.{name} "
                                     f"({first_value}, {value}); expected one")


def _same_value(a: str, b: str) -> bool:
    """Whether two value texts are one value: equal numbers (4 and 4.0), else equal texts."""
    try:
        return float(a) == float(b)
    except ValueError:
        return a == b


def set_parameter(system: System, text: str) -> None:
    """Apply one "INSTANCE.NAME=VALUE" (a parameter, or an unconnected input to hold) to `system`.

    Parameters
    ----------
    system : qauv.cosim.engine.system.System
        The system to change.
    text : str
        The setting, e.g. "controller.delta=-0.1".

    Raises
    ------
    qauv.errors.ConfigurationError
        `text` is not of that form; UnknownInstance when it names no instance of `system`.
    """
    instance, name, value = parse_setting(text)
    components = {c.name: c for c in system.components}
    if instance not in components:
        raise UnknownInstance(f"--set {text!r}: no instance {instance!r}{did_you_mean(instance, components)} "
                              f"(instances: {', '.join(components)})", instance)
    components[instance].parameters[name] = value


def set_input_table(system: System, text: str) -> None:
    """Feed unconnected inputs of one instance from a CSV table: "[INSTANCE=]FILE.csv".

    Parameters
    ----------
    system : qauv.cosim.engine.system.System
        The system to change.
    text : str
        "INSTANCE=FILE.csv", or "FILE.csv" when the system has one instance (a single FMU):
        columns `time` and input names, Real columns linearly interpolated.

    Raises
    ------
    qauv.errors.ConfigurationError
        No instance named, or an unknown one; the plan then checks the table itself.
    """
    components = {c.name: c for c in system.components}
    instance, equals, table = text.rpartition("=")
    if not equals:
        if len(components) != 1:
            raise ConfigurationError(f"--inputs {text!r}: expected INSTANCE=FILE.csv (instances: "
                                     f"{', '.join(components)})")
        instance = next(iter(components))
    if instance not in components:
        raise UnknownInstance(f"--inputs {text!r}: no instance {instance!r}{did_you_mean(instance, components)} "
                              f"(instances: {', '.join(components)})", instance)
    components[instance].input_table = Path(table)


def parse_setting(text: str) -> tuple[str, str, str]:
    """Split one "INSTANCE.NAME=VALUE" setting.

    Parameters
    ----------
    text : str
        The setting, e.g. "controller.controller_type=4".

    Returns
    -------
    tuple of str
        (instance, name, value text); the value is parsed later, by the variable's type.

    Raises
    ------
    qauv.errors.ConfigurationError
        `text` is not of that form.
    """
    target, equals, value = text.partition("=")
    instance, dot, name = target.partition(".")
    if not (equals and dot and instance and name):
        raise ConfigurationError(f"--set {text!r}: expected INSTANCE.NAME=VALUE")
    return instance, name, value
