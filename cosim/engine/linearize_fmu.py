"""Linearise a co-simulation plant FMU by finite differences over one communication step.

Any FMI 2.0 co-simulation FMU will do whose outputs include its states and
whose parameters set its initial state: `states` maps each state to
(output name, initial-value parameter name), `inputs` names its inputs. From
the operating point (x0, u0) the FMU is stepped once, h seconds, with each
input (restoring the initialised state by get/set FMU state where the FMU offers
it, re-initialising otherwise) and each initial state (re-initialising) moved
by +-delta in turn. The central differences give the discrete-time model
x(k+1) = Ad x(k) + Bd u(k) of the step (inputs held over it), and the matrix
logarithm of [[Ad, Bd], [0, I]] its continuous-time equivalent.
"""
from __future__ import annotations

import shutil
from pathlib import Path
from typing import TYPE_CHECKING

import control
import fmpy
import numpy as np
import scipy.linalg
from fmpy.fmi1 import FMICallException
from fmpy.fmi2 import FMU2Slave

from qauv.cosim.engine.names import did_you_mean, with_article
from qauv.errors import ConfigurationError

if TYPE_CHECKING:
    from collections.abc import Callable, Mapping, Sequence
    from os import PathLike

    from numpy.typing import ArrayLike, NDArray

#: Central-difference step, relative to max(1, |value|). Truncation ~ delta^2 |d3 x(h)| / 6 and
#: rounding ~ 1e-16 |x(h)| / delta balance near 1e-5; both stay below 1e-8 in Ad for this plant.
RELATIVE_STEP = 1e-5


class FmuLinearizationError(ConfigurationError):
    """The FMU cannot be linearised as asked; the message names the FMU and the variable or value at fault.

    Raised by `linearize_fmu` when the file is missing or unreadable, a named variable is missing
    or has another causality than expected, no step is given and the FMU has no DefaultExperiment
    stepSize, the outputs after initialisation do not show the initial state (a wrong state
    mapping), or an FMI call fails; and by `continuous_equivalent` when the step has no real
    matrix logarithm. A ConfigurationError: `qauv` reports it with exit code 2.
    """


def linearize_fmu(path: str | PathLike[str], x0: ArrayLike, u0: ArrayLike, h: float | None = None, *,
                  states: Mapping[str, tuple[str, str]], inputs: Sequence[str],
                  parameters: Mapping[str, float | int | bool] | None = None,
                  relative_step: float = RELATIVE_STEP) -> tuple[control.StateSpace, control.StateSpace]:
    """Linearise a co-simulation FMU at (x0, u0) by central differences over one step of h seconds.

    Each input and each initial state is moved by +-delta in turn, delta = relative_step
    max(1, |value|), and the FMU stepped once from t = 0 with the inputs held; inputs are moved
    from the initialised state restored by get/set FMU state where the FMU offers it, by
    re-initialisation otherwise, and states by re-initialisation. Outputs of both models are the
    states (C = I, D = 0); signal names are the keys of `states` (states), `inputs` (inputs) and
    the output names of `states` (outputs).

    Parameters
    ----------
    path : str or pathlib.Path
        The FMI 2.0 co-simulation FMU (.fmu file).
    x0 : array_like
        The operating state, in the order of `states`, in the FMU's units.
    u0 : array_like
        The operating inputs, in the order of `inputs`, in the FMU's units.
    h : float or None
        The communication step in s; None (or 0): the FMU's DefaultExperiment stepSize.
    states : dict of str to (str, str)
        {state name: (output name, initial-value parameter name)}, from the caller (the QAUV plant's:
        qauv.studies.analysis.linear_report.QAUV_STATES, QAUV_LAGGED_STATES with thruster lag).
    inputs : sequence of str
        The names of the FMU's inputs to perturb, in the order of `u0`.
    parameters : dict of str to float, int or bool, or None
        {name: value} of parameters set before each initialisation (e.g. {"n_substeps": 4});
        the FMU variable's type picks the FMI setter.
    relative_step : float
        The central-difference step relative to max(1, |value|) (RELATIVE_STEP: both truncation
        and rounding stay below 1e-8 in Ad for this plant).

    Returns
    -------
    discrete : control.StateSpace
        x(k+1) = Ad x(k) + Bd u(k), named "fmu_discrete", with dt = h.
    continuous : control.StateSpace
        The continuous-time equivalent (see `continuous_equivalent`), named "fmu_continuous".

    Raises
    ------
    FmuLinearizationError
        If the FMU is missing or unreadable, a variable is missing or of the wrong causality,
        there is no step, the outputs after initialisation are not the initial state, an FMI call
        fails, or the step has no real matrix logarithm.
    """
    x0, u0 = np.asarray(x0, dtype=float), np.asarray(u0, dtype=float)
    try:
        with _SteppedFmu(path, states, inputs, parameters or {}) as fmu:
            h = h or fmu.default_step()
            fmu.restart_at(x0)
            Bd = central_differences(lambda u: fmu.step_from_start(u, h), u0, relative_step)
            Ad = central_differences(lambda x: fmu.step_from(x, u0, h), x0, relative_step)
    except FMICallException as error:
        raise FmuLinearizationError(f"FMU {path}: {error}") from None
    names = dict(states=list(states), inputs=list(inputs), outputs=[out for out, _ in states.values()])
    C, D = np.eye(len(x0)), np.zeros((len(x0), len(u0)))
    A, B = continuous_equivalent(Ad, Bd, h)
    return (control.ss(Ad, Bd, C, D, dt=h, name="fmu_discrete", **names),  # pyright: ignore[reportReturnType] (of matrices: StateSpace)
            control.ss(A, B, C, D, name="fmu_continuous", **names))


def central_differences(function: Callable[[NDArray[np.float64]], NDArray[np.float64]], centre: NDArray[np.float64],
                        relative_step: float) -> NDArray[np.float64]:
    """The Jacobian of `function` at `centre` by central differences, a column per entry of `centre`.

    Column j is (function(centre + d e_j) - function(centre - d e_j)) / (2 d), with d = relative_step
    max(1, |centre_j|) and 2 d taken as the difference of the two perturbed entries as stored.

    Parameters
    ----------
    function : callable
        From an array like `centre` to a 1-D array.
    centre : numpy.ndarray
        The point, a 1-D float array (not changed).
    relative_step : float
        The step relative to max(1, |centre_j|).

    Returns
    -------
    numpy.ndarray
        len(function(centre)) x len(centre).
    """
    columns = []
    for j, value in enumerate(centre):
        delta = relative_step * max(1.0, abs(value))
        up, down = centre.copy(), centre.copy()
        up[j] += delta
        down[j] -= delta
        columns.append((function(up) - function(down)) / (up[j] - down[j]))
    return np.column_stack(columns)


def continuous_equivalent(Ad: NDArray[np.float64], Bd: NDArray[np.float64],
                          h: float) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """The continuous-time (A, B) whose zero-order-hold discretisation over h is (Ad, Bd).

    The solution of exp([[A, B], [0, 0]] h) = [[Ad, Bd], [0, I]] by the principal matrix
    logarithm, which is the answer when every eigenvalue of A h has |imaginary part| < pi.

    Parameters
    ----------
    Ad : numpy.ndarray
        Discrete state matrix, n x n.
    Bd : numpy.ndarray
        Discrete input matrix, n x m (inputs held over the step).
    h : float
        The step in s.

    Returns
    -------
    A, B : numpy.ndarray
        n x n (1/s) and n x m (units of x per unit of u, per s).

    Raises
    ------
    FmuLinearizationError
        If the logarithm is not real (imaginary part above 1e-9 of its largest entry): an
        eigenvalue of Ad on the negative real axis; a smaller h is then needed.
    """
    n, m = Bd.shape
    log = scipy.linalg.logm(np.block([[Ad, Bd], [np.zeros((m, n)), np.eye(m)]])) / h  # pyright: ignore[reportOperatorIssue] (an array: disp is True)
    if np.abs(np.imag(log)).max() > 1e-9 * np.abs(log).max():
        raise FmuLinearizationError(f"step h = {h!r} s: the discrete model has no real matrix logarithm "
                                    "(an eigenvalue of Ad on the negative real axis); take a smaller h")
    log = np.real(log)
    return log[:n, :n], log[:n, n:]


class _SteppedFmu:
    """One instance of a plant FMU, initialised at chosen states and stepped once from there."""

    def __init__(self, path: str | PathLike[str], states: Mapping[str, tuple[str, str]], inputs: Sequence[str],
                 parameters: Mapping[str, float | int | bool]) -> None:
        if not Path(path).is_file():
            raise FmuLinearizationError(f"FMU {path} does not exist")
        try:
            self.md = fmpy.read_model_description(str(path))
        except Exception as error:  # fmpy raises plain Exceptions for broken archives
            raise FmuLinearizationError(f"FMU {path} cannot be read: {error}") from None
        self.variables = {v.name: v for v in self.md.modelVariables}
        self.outputs = [self._reference(out, "output") for out, _ in states.values()]
        self.initial = [self._reference(init, "parameter") for _, init in states.values()]
        self.inputs = [self._reference(name, "input") for name in inputs]
        self.parameters = [(self.variables[self._check(n, "parameter")], v) for n, v in parameters.items()]
        self.mapping = list(states.items())
        self.unzipped = fmpy.extract(str(path))
        self.fmu = FMU2Slave(guid=self.md.guid, unzipDirectory=self.unzipped,
                             modelIdentifier=self.md.coSimulation.modelIdentifier, instanceName="linearize")  # pyright: ignore[reportOptionalMemberAccess] (a co-simulation FMU, as documented)
        self.fmu.instantiate()
        self.initialized = False
        self.start, self.saved = None, None  # state of restart_at and its FMU state

    def __enter__(self) -> _SteppedFmu:
        return self

    def __exit__(self, *exc: object) -> None:
        if self.saved is not None:
            self.fmu.freeFMUstate(self.saved)
        if self.initialized:
            self.fmu.terminate()
        self.fmu.freeInstance()
        shutil.rmtree(self.unzipped, ignore_errors=True)

    def _check(self, name: str, causality: str) -> str:
        v = self.variables.get(name)
        if v is None or v.causality != causality:
            found = "missing" if v is None else with_article(v.causality)
            hint = did_you_mean(name, self.variables) if v is None else ""
            raise FmuLinearizationError(f"FMU {self.md.modelName}: variable {name!r} is {found}, "
                                        f"expected {with_article(causality)}{hint}")
        return name

    def _reference(self, name: str, causality: str) -> int:
        return self.variables[self._check(name, causality)].valueReference

    def default_step(self) -> float:
        step = getattr(self.md.defaultExperiment, "stepSize", None)
        if not step:
            raise FmuLinearizationError(f"FMU {self.md.modelName} has no DefaultExperiment stepSize: give h")
        return float(step)

    def initialize(self, x: NDArray[np.float64]) -> None:
        """Reset (after the first time), set parameters and the initial state x, initialise."""
        if self.initialized:
            self.fmu.reset()
        self.fmu.setupExperiment(startTime=0.0)
        for v, value in self.parameters:
            setter = {"Integer": self.fmu.setInteger, "Boolean": self.fmu.setBoolean}.get(v.type, self.fmu.setReal)
            setter([v.valueReference], [value])
        self.fmu.setReal(self.initial, list(x))
        self.fmu.enterInitializationMode()
        self.fmu.exitInitializationMode()
        self.initialized = True
        read = self.fmu.getReal(self.outputs)
        wrong = [f"state {name}: output {out} = {r!r} with {init} = {float(s)!r}"
                 for (name, (out, init)), r, s in zip(self.mapping, read, x)
                 if not np.isclose(r, s, rtol=1e-12, atol=0.0)]
        if wrong:
            raise FmuLinearizationError(f"FMU {self.md.modelName}: after initialisation the outputs do not "
                                        f"show the initial state ({'; '.join(wrong)}); check the state mapping")

    def step(self, u: NDArray[np.float64], h: float) -> NDArray[np.float64]:
        """Set inputs u, do one step of h seconds from t = 0, return the state outputs."""
        self.fmu.setReal(self.inputs, list(u))
        self.fmu.doStep(currentCommunicationPoint=0.0, communicationStepSize=h)
        return np.array(self.fmu.getReal(self.outputs))

    def step_from(self, x: NDArray[np.float64], u: NDArray[np.float64], h: float) -> NDArray[np.float64]:
        """x(h) from initial state x under inputs u."""
        self.initialize(x)
        return self.step(u, h)

    def restart_at(self, x: NDArray[np.float64]) -> None:
        """Initialise at x and remember that state, so that step_from_start can return to it."""
        self.initialize(x)
        self.start = np.array(x)
        if self.md.coSimulation.canGetAndSetFMUstate:  # pyright: ignore[reportOptionalMemberAccess] (as in __init__)
            self.saved = self.fmu.getFMUstate()

    def step_from_start(self, u: NDArray[np.float64], h: float) -> NDArray[np.float64]:
        """x(h) from the state of restart_at under inputs u (get/set FMU state, or re-initialisation)."""
        if self.saved is not None:
            self.fmu.setFMUstate(self.saved)
        else:
            assert self.start is not None  # restart_at came first
            self.initialize(self.start)
        return self.step(u, h)
