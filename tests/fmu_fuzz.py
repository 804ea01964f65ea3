"""A call-sequence fuzzer of one extracted FMU, run as a child process by tests/fmus/test_fmu_fuzz.py so that a
crash is seen as one (docs/binding.md).

    python tests/fmu_fuzz.py UNZIPDIR EXAMPLES

Hypothesis draws sequences of FMI 2.0 calls with random arguments (value references valid and not, NaN,
±inf, huge values and steps, zero-length arrays, get/set/free/serialize of FMU states, reset, terminate)
and runs each on one instance, checking every status against a model of the FMU: the state machine of
tests/fmi2_states.py, plus what the model code is known to refuse (non-finite inputs at a step,
non-finite parameters at exitInitializationMode). Where the outcome depends on the model's numbers (a
huge step, a huge parameter), either fmi2OK or fmi2Error is accepted and the model follows the FMU.
After each sequence the instance is reset and a valid run must reproduce a fresh instance's outputs bit
for bit. Exit status 0: no failure; a failing example is printed, shrunk, by hypothesis.
"""
import copy
import math
import struct
import sys
from dataclasses import dataclass, field

from fmi2_states import ALLOWED, ERROR, INSTANTIATED, NEXT, STEP_COMPLETE, settable_in
from fmi_host import Slave
from fmpy.fmi1 import FMICallException
from fmpy.fmi2 import fmi2Error, fmi2OK
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

H = 0.01  # s
SAFE = (0.0, 0.5, -0.25, 1.25)  # inside every range the models take (|theta| < pi/2 among them)
NON_FINITE = (math.nan, math.inf, -math.inf)
HUGE = (1e300, -1e300)
EITHER = {fmi2OK, fmi2Error}


@dataclass
class Model:
    """What the FMU should be, as far as its statuses go."""

    state: str = INSTANTIATED
    #: vr -> "non-finite" (exitInitializationMode must fail) | "odd" (off its start: the model may refuse)
    parameters: dict = field(default_factory=dict)
    inputs: dict = field(default_factory=dict)  # vr -> "safe" | "non-finite" | "huge"
    wild: bool = False  # a huge step or input was taken: the numbers may have left every range


class Fuzzer:
    def __init__(self, unzipdir):
        self.unzipdir = unzipdir
        self.slave = Slave(unzipdir, "fuzzed", logging_on=False)
        self.variables = {v.valueReference: v for v in self.slave.variables.values()}
        self.inputs = sorted(vr for vr, v in self.variables.items() if v.causality == "input")
        self.outputs = sorted(vr for vr, v in self.variables.items() if v.causality == "output")
        self.start = self.valid_run(self.slave)
        self.states = []  # [(fmpy state, Model or None for a corrupt one)]

    # ---- the reference run ---------------------------------------------------------------
    def valid_run(self, slave):
        """The outputs, as bytes, of a valid run from instantiated: 5 steps with safe inputs."""
        fmu = slave.fmu
        fmu.setupExperiment(startTime=0.0)
        fmu.enterInitializationMode()
        fmu.exitInitializationMode()
        outputs = []
        for k in range(5):
            if self.inputs:
                fmu.setReal(self.inputs, [SAFE[(k + i) % len(SAFE)] for i in range(len(self.inputs))])
            fmu.doStep(k * H, H)
            outputs += fmu.getReal(self.outputs)
        return struct.pack(f"{len(outputs)}d", *outputs)

    # ---- one call ---------------------------------------------------------------------------
    def run(self, model, op):
        """Make call `op`, check its status against `model`, update the model."""
        call, args = op
        allowed = model.state in ALLOWED[call]
        expected = self.expected(model, call, args) if allowed else fmi2Error
        status = self.status(call, args, model)
        assert status in (expected if isinstance(expected, set) else {expected}), (
            f"{call}{args} in state {model.state} ({model}): status {status}, expected {expected}; "
            f"log {self.slave.log[-3:]}")
        if allowed:
            self.follow(model, call, args, status)
        del self.slave.log[:]

    def status(self, call, args, model):
        fmu = self.slave.fmu
        try:
            if call == "fmi2GetFMUstate":
                self.states.append((fmu.getFMUstate(), copy.deepcopy(model)))
            elif call == "fmi2SetFMUstate":
                fmu.setFMUstate(self.states[args[0] % len(self.states)][0])
            elif call == "fmi2FreeFMUstate":
                fmu.freeFMUstate(self.states.pop(args[0] % len(self.states))[0])
            elif call == "fmi2DeSerializeFMUstate":
                state, kept = self.states[args[0] % len(self.states)]
                data = fmu.serializeFMUstate(state) if args[1] is None else args[1]
                self.states.append((fmu.deSerializeFMUstate(data), copy.deepcopy(kept) if args[1] is None else None))
            else:
                getattr(fmu, METHODS[call])(*args)
        except FMICallException as refused:
            return refused.status
        return fmi2OK

    def kinds(self, vrs, kind):
        return all(vr in self.variables and self.variables[vr].type == kind for vr in vrs)

    def expected(self, model, call, args):
        """The status of an allowed call: fmi2OK, fmi2Error, or EITHER where the model's numbers decide."""
        if call in GETS:
            return fmi2OK if self.kinds(args[0], GETS[call]) else fmi2Error
        if call in SETS:
            vrs = args[0]
            if not self.kinds(vrs, SETS[call]):
                return fmi2Error
            settable = all(model.state in settable_in(self.variables[vr].causality, self.variables[vr].variability,
                                                      self.variables[vr].initial) for vr in vrs)
            return fmi2OK if settable else fmi2Error
        if call == "fmi2ExitInitializationMode":
            if "non-finite" in model.parameters.values():
                return fmi2Error
            return EITHER if self.odd(model) else fmi2OK
        if call == "fmi2DoStep":
            t, h = args[0], args[1]
            if not (math.isfinite(t) and math.isfinite(h) and h > 0) or "non-finite" in model.inputs.values():
                return fmi2Error
            return EITHER if model.wild or h > 1.0 or "huge" in model.inputs.values() else fmi2OK
        if call == "fmi2SetFMUstate":
            return fmi2OK if self.states[args[0] % len(self.states)][1] is not None else fmi2Error
        if call == "fmi2DeSerializeFMUstate" and args[1] is not None:
            return EITHER  # garbage: refused now, or later by fmi2SetFMUstate
        return fmi2OK

    def follow(self, model, call, args, status):
        """Update `model` after an allowed call that returned `status`."""
        if call == "fmi2Reset" and status == fmi2OK:
            model.__init__()
        elif call == "fmi2ExitInitializationMode":
            model.state = STEP_COMPLETE if status == fmi2OK else ERROR
            model.wild = self.odd(model)
        elif call == "fmi2SetFMUstate" and status == fmi2OK:
            restored = self.states[args[0] % len(self.states)][1]
            model.__dict__.update(copy.deepcopy(restored).__dict__)
        elif call == "fmi2DoStep" and status == fmi2OK and (args[1] > 1.0 or "huge" in model.inputs.values()):
            model.wild = True
        elif call in SETS and status == fmi2OK:
            for vr, value in zip(*args):
                variable = self.variables[vr]
                if variable.causality == "input":
                    model.inputs[vr] = ("non-finite" if not math.isfinite(value) else
                                        "huge" if abs(value) > 1e6 else "safe")
                elif variable.type == "Real" and not math.isfinite(value):
                    model.parameters[vr] = "non-finite"
                elif variable.type != "Boolean" and float(value) != float(variable.start):
                    model.parameters[vr] = "odd"
                else:
                    model.parameters.pop(vr, None)
        elif status == fmi2OK and call in NEXT and NEXT[call] is not None:
            model.state = NEXT[call]

    @staticmethod
    def odd(model):
        """Whether a parameter or input is off the values the model is known to take."""
        return bool(model.parameters) or any(kind != "safe" for kind in model.inputs.values())

    def check_reset_reproduces(self):
        """After fmi2Reset, a valid run gives a fresh instance's outputs bit for bit."""
        self.slave.fmu.reset()
        assert self.valid_run(self.slave) == self.start, "a valid run after fmi2Reset differs from a fresh one"
        self.slave.fmu.reset()
        for state, _ in self.states:
            self.slave.fmu.freeFMUstate(state)
        self.states = []


METHODS = {"fmi2SetDebugLogging": "setDebugLogging", "fmi2SetupExperiment": "setupExperiment",
           "fmi2EnterInitializationMode": "enterInitializationMode",
           "fmi2ExitInitializationMode": "exitInitializationMode", "fmi2Terminate": "terminate",
           "fmi2Reset": "reset", "fmi2GetReal": "getReal", "fmi2GetInteger": "getInteger",
           "fmi2GetBoolean": "getBoolean", "fmi2SetReal": "setReal", "fmi2SetInteger": "setInteger",
           "fmi2SetBoolean": "setBoolean", "fmi2DoStep": "doStep"}
GETS = {"fmi2GetReal": "Real", "fmi2GetInteger": "Integer", "fmi2GetBoolean": "Boolean"}
SETS = {"fmi2SetReal": "Real", "fmi2SetInteger": "Integer", "fmi2SetBoolean": "Boolean"}


def operations(fuzzer):
    """The strategy of one call: (FMI function, its arguments)."""
    known = sorted(fuzzer.variables)
    vr = st.one_of(st.sampled_from(known), st.sampled_from([max(known) + 1, 2**31, 2**32 - 1]))
    mixed = st.lists(vr, max_size=4)

    def of(kind):
        """Value references of one kind (most calls), or of any (and none)."""
        refs = [r for r in known if fuzzer.variables[r].type == kind]
        return st.one_of(st.lists(st.sampled_from(refs), min_size=1, max_size=4), mixed) if refs else mixed
    start = {v.valueReference: v.start for v in fuzzer.variables.values()}

    def real_values(refs):
        def value(r):
            real = r in fuzzer.variables and fuzzer.variables[r].type == "Real" and start[r] is not None
            typical = [float(start[r])] * 3 if real else []
            return st.sampled_from(typical + list(SAFE) + list(NON_FINITE) + list(HUGE))
        return st.tuples(*(value(r) for r in refs)).map(list)

    def integer_values(refs):
        def value(r):
            integer = r in fuzzer.variables and fuzzer.variables[r].type == "Integer" and start[r] is not None
            typical = [int(start[r])] * 3 if integer else []
            return st.sampled_from(typical + [0, 1, -1, 2**31 - 1, -2**31])
        return st.tuples(*(value(r) for r in refs)).map(list)

    sets = {
        "fmi2SetReal": of("Real").flatmap(lambda refs: st.tuples(st.just(refs), real_values(refs))),
        "fmi2SetInteger": of("Integer").flatmap(lambda refs: st.tuples(st.just(refs), integer_values(refs))),
        "fmi2SetBoolean": of("Boolean").flatmap(
            lambda refs: st.tuples(st.just(refs), st.lists(st.booleans(), min_size=len(refs), max_size=len(refs)))),
    }
    time = st.sampled_from([0.0, 0.01, 1.0, 599.99, -1.0, math.nan, math.inf])
    step = st.sampled_from([H, H, H, 0.1, 0.0, -H, 5e-324, 1e6, math.nan, math.inf])
    garbage = st.one_of(st.none(), st.binary(max_size=40))
    calls = [
        st.tuples(st.just("fmi2SetDebugLogging"), st.tuples(st.booleans(), st.just([]))),
        st.tuples(st.just("fmi2SetupExperiment"), st.tuples(st.sampled_from([None, 1e-6]), time)),
        st.tuples(st.just("fmi2EnterInitializationMode"), st.just(())),
        st.tuples(st.just("fmi2ExitInitializationMode"), st.just(())),
        st.tuples(st.just("fmi2Terminate"), st.just(())),
        st.tuples(st.just("fmi2Reset"), st.just(())),
        st.tuples(st.just("fmi2DoStep"), st.tuples(time, step)),
        *[st.tuples(st.just("fmi2DoStep"), st.tuples(st.just(0.0), st.just(H)))] * 4,
        *[st.tuples(st.just("fmi2GetFMUstate"), st.just(()))] * 2,
        *[st.tuples(st.just("fmi2SetFMUstate"), st.tuples(st.integers(0, 7)))] * 2,
        st.tuples(st.just("fmi2FreeFMUstate"), st.tuples(st.integers(0, 7))),
        st.tuples(st.just("fmi2DeSerializeFMUstate"), st.tuples(st.integers(0, 7), garbage)),
        *[st.tuples(st.just(call), of(kind).map(lambda refs: (refs,))) for call, kind in GETS.items()],
        *[st.tuples(st.just(call), strategy) for call, strategy in sets.items()],
    ]
    return st.sampled_from(calls).flatmap(lambda call: call)  # each kind of call as likely (one_of is not)


def main(unzipdir, examples):
    fuzzer = Fuzzer(unzipdir)

    started = [("fmi2SetupExperiment", (None, 0.0)), ("fmi2EnterInitializationMode", ()),
               ("fmi2ExitInitializationMode", ())]

    @settings(max_examples=examples, deadline=None, database=None, derandomize=examples <= 200,
              suppress_health_check=list(HealthCheck))

    @given(st.sampled_from([[], started, started]), st.lists(operations(fuzzer), max_size=40))
    def sequences(prefix, ops):
        model = Model()
        try:
            for op in prefix + ops:
                if op[0] in ("fmi2SetFMUstate", "fmi2FreeFMUstate", "fmi2DeSerializeFMUstate") and not fuzzer.states:
                    continue  # no state to use yet
                fuzzer.run(model, op)
            fuzzer.check_reset_reproduces()
        finally:
            fuzzer.slave.fmu.reset()
            for state, _ in fuzzer.states:
                fuzzer.slave.fmu.freeFMUstate(state)
            fuzzer.states = []

    sequences()
    fuzzer.slave.free()
    print(f"{examples} call sequences on {unzipdir}: every status as the model gives it")


if __name__ == "__main__":
    main(sys.argv[1], int(sys.argv[2]))
