"""Whether the model code of a package runs compiled: the extension modules `qauv build` puts beside the sources.

`fmus/packaging/compile.py` compiles each module of COMPILED_MODULES into
<module><suffix> next to <module>.py, the suffix naming the CPython that built
it (e.g. dynamics.cpython-311-x86_64-linux-gnu.so). Python imports the
extension when its suffix is this interpreter's and the .py source otherwise,
so a model package runs under any CPython; `compilation_note` says which route
it took. Standard library only: this module runs inside the FMUs.
"""
from __future__ import annotations

import importlib.machinery
import importlib.util
import sys
from pathlib import Path

#: The model modules (relative to the package that holds plant/, controller/, ocean/, sensors/ and navigation/) that
#: are compiled; an FMU compiles those of the packages it carries.
#: Order: a module after those it cimports.
COMPILED_MODULES = ("plant.kinematics", "plant.thrusters", "plant.dynamics", "plant.integrator", "plant.simulator",
                    "controller.lag", "controller.law", "controller.observer", "controller.path_offset",
                    "controller.pose_filter", "controller.trajectories", "controller.tracker", "controller.baseline",
                    "ocean.current", "sensors.suite", "navigation.kalman", "navigation.filter")


def c_entry(model: object, name: str) -> tuple[object, object] | None:
    """A compiled model's function in its C form, for the FMU binding (docs/binding.md): the Model Exchange
    right-hand side or the co-simulation step, which the binding calls on its Real slots.

    Parameters
    ----------
    model : object
        An instance of a cdef class of a compiled model module, the function's first argument.
    name : str
        A module-level cdef function of that module declared in its .pxd, returning 0 done, 1 refused, -1
        raised: the right-hand side int f(model, double time, double *states, double *inputs, double *dx) or
        the step int f(model, double t, double h, double *inputs, double *outputs) (the binding checks the C
        type that the capsule names).

    Returns
    -------
    tuple or None
        (the function's capsule from the module's __pyx_capi__, `model`), or None when the module runs
        from its source (it has no __pyx_capi__): then the binding calls the slave's Python method.
    """
    capsule = getattr(sys.modules[type(model).__module__], "__pyx_capi__", {}).get(name)
    return None if capsule is None else (capsule, model)


def compilation_note(package: str) -> str | None:
    """None when every model module of `package` runs compiled, else one sentence saying what runs from source.

    Parameters
    ----------
    package : str
        Name of the imported package holding plant/ (and controller/), e.g. 'qauv' or an FMU's 'qauv_<hash>'.

    Returns
    -------
    str or None
        The note (which modules run from their Python source, and for which CPython the
        compiled ones beside them were built, if any), or None when all run compiled.
    """
    from_source = []
    for name in COMPILED_MODULES:
        try:
            spec = importlib.util.find_spec(f"{package}.{name}")
        except ModuleNotFoundError:  # an FMU without this subpackage (the plant has no controller)
            continue
        if spec is not None and not _is_extension(spec.origin):
            assert spec.origin is not None  # a module's spec names its file
            from_source.append(Path(spec.origin))
    if not from_source:
        return None
    others = sorted({so.name[len(source.stem) + 1:] for source in from_source
                     for so in source.parent.glob(f"{source.stem}.*.so")})
    built_for = f" (compiled modules there are for {', '.join(others)})" if others else " (no compiled modules there)"
    modules = ", ".join(f"{s.parent.name}/{s.name}" for s in from_source)
    return (f"model code runs from its Python source, not compiled, for this CPython ({_suffix()}): "
            f"{modules}{built_for}; each step is several times slower")


def _is_extension(origin: str | None) -> bool:
    return origin is not None and origin.endswith(tuple(importlib.machinery.EXTENSION_SUFFIXES))


def _suffix() -> str:
    """This interpreter's extension-module tag, e.g. 'cpython-311-x86_64-linux-gnu.so'."""
    return importlib.machinery.EXTENSION_SUFFIXES[0].lstrip(".")
