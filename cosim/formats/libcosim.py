"""Run an OSP configuration or an SSP archive in libcosim, the Open Simulation Platform's engine.

Needs the PyPI package libcosimpy (Linux x86-64 and Windows wheels; it bundles
libcosimc). libcosim's fixed-step algorithm steps every simulator on the values
of the previous communication point, as the master's Jacobi coupling does, and
keeps time in integer nanoseconds.
"""
from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from qauv.cosim.formats.loading import load_system
from qauv.errors import ConfigurationError, SimulationError

if TYPE_CHECKING:
    from collections.abc import Sequence
    from os import PathLike

    from libcosimpy import CosimExecution
    from numpy.typing import NDArray

NANOSECONDS = 1_000_000_000


def run_libcosim(path: str | PathLike[str], variables: Sequence[str],
                 stop_time: float | None = None) -> dict[str, NDArray[np.float64]]:
    """Run an OSP configuration or an SSP archive in libcosim and sample variables after each step.

    Parameters
    ----------
    path : path-like
        An OspSystemStructure.xml (or its folder) or an .ssp archive; read and checked first.
    variables : list of str
        "instance.variable" names of Real variables to sample.
    stop_time : float, optional
        s; default: the system's stop time.

    Returns
    -------
    dict
        {"time": array of t (s), "instance.variable": array of values} at every communication point.

    Raises
    ------
    qauv.errors.ConfigurationError
        The file cannot run (checked before libcosim starts), or is an SSP archive without connections,
        which libcosim's parser cannot take (it ends the process).
    qauv.errors.SimulationError
        libcosim failed; the message is libcosim's.
    """
    from libcosimpy import (  # inside: an optional package (wheels for Python 3.11+, Linux x86-64 and Windows)
        CosimEnums,
        CosimExecution,
        CosimLogging,
        CosimObserver,
        _internal,
    )

    path = Path(path)
    plan = load_system(path)
    if path.suffix == ".ssp" and not plan.connections:  # libcosim's SSP parser aborts the process on such a file
        raise ConfigurationError(f"{path}: libcosim cannot load an SSP archive without connections; "
                                 "export the system as OSP (qauv export --osp DIR) for libcosim")
    stop = plan.stop_time if stop_time is None else stop_time
    n_steps = round((stop - plan.start_time) / plan.step)
    CosimLogging.log_output_level(CosimLogging.CosimLogLevel.ERROR)
    try:
        execution = (CosimExecution.CosimExecution.from_ssp_file(str(path), _ns(plan.step)) if path.suffix == ".ssp"
                     else CosimExecution.CosimExecution.from_osp_config_file(str(path)))
    except AssertionError:
        raise SimulationError(f"libcosim cannot load {path}: {_internal.get_last_error_message()}") from None
    observer = CosimObserver.CosimObserver.create_time_series(buffer_size=n_steps + 1)
    execution.add_observer(observer)
    references = [_reference(execution, name) for name in variables]
    for index, reference in references:
        observer.start_time_series(index, reference, CosimEnums.CosimVariableType.REAL)
    if not execution.simulate_until(_ns(plan.start_time) + n_steps * _ns(plan.step)):
        raise SimulationError(f"libcosim failed running {path}: {_internal.get_last_error_message()}")
    result = {}
    for name, (index, reference) in zip(variables, references):
        # from step 1: libcosimpy 0.0.6 trims as many samples as there are step numbers equal to 0
        times, _, values = observer.time_series_real_samples(index, reference, 1, n_steps)
        result["time"], result[name] = np.array(times) / NANOSECONDS, np.array(values)
    return result


def _ns(seconds: float) -> int:
    return round(seconds * NANOSECONDS)


def _reference(execution: CosimExecution.CosimExecution, name: str) -> tuple[int, int]:
    """(slave index, value reference) of "instance.variable" in `execution`."""
    instance, _, variable = name.partition(".")
    index = execution.slave_index_from_instance_name(instance)
    if index is None:
        raise SimulationError(f"libcosim: no simulator named {instance!r}")
    for description in execution.slave_variables(index):
        if description.name.decode() == variable:
            return index, description.reference
    raise SimulationError(f"libcosim: simulator {instance!r} has no variable {variable!r}")
