"""Changes to a System before it is planned: experiment settings and INSTANCE.NAME=VALUE parameters."""
from qauv.errors import ConfigurationError


def apply_settings(system, stop_time=None, step=None, coupling=None, parameters=()):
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


def set_parameter(system, text):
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
        `text` is not of that form, or names no instance of `system`.
    """
    instance, name, value = parse_setting(text)
    components = {c.name: c for c in system.components}
    if instance not in components:
        raise ConfigurationError(f"--set {text!r}: no instance {instance!r} (instances: {', '.join(components)})")
    components[instance].parameters[name] = value


def parse_setting(text):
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
