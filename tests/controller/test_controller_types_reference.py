"""Types 1-3 compute bit for bit what they computed before Type 4 (the current observer) was added.

tests/data/controller_types_reference.json holds exact floats written by
`python tests/controller/test_controller_types_reference.py` on the code before that change: every
output of the controller every EVERY samples of the in-process closed loop, for each of
the paper's controller types, in still water and in a constant current.
"""
import json
from pathlib import Path

import pytest

from qauv.controller import ControllerGains, ReferenceParameters, Tracker
from qauv.plant import STATE_NAMES, PlantSimulator, Vehicle
from qauv.studies.scenario import INITIAL_STATE

REFERENCE = Path(__file__).resolve().parents[1] / "data" / "controller_types_reference.json"
H = 0.01  # s
STEPS = 1500  # 15 s: the start-up's saturation and the anti-windup included
EVERY = 50
CASES = {"type1": {"controller_type": 1}, "type2": {"controller_type": 2},
         "type2_dirty": {"controller_type": 2, "type2_derivative": 2}, "type3": {"controller_type": 3}}
CURRENTS = {"still": None, "current": (0.07, -0.05, 0.01)}  # m/s, NED
BEFORE = 26  # the outputs the controller had then; Type 4's estimates follow them


def outputs(settings, current):
    """The controller's first BEFORE outputs every EVERY samples of the closed loop, and the rest of each sample's."""
    vehicle = Vehicle()
    plant = PlantSimulator(vehicle, [float(INITIAL_STATE.get(f"{n}_init", 0.0)) for n in STATE_NAMES])
    tracker = Tracker(ControllerGains(**settings), vehicle, ReferenceParameters())
    rows, rest = [], set()
    for k in range(STEPS + 1):
        sample = tracker.sample(k * H, plant.state)
        if k % EVERY == 0:
            rows.append(list(sample.outputs[:BEFORE]))
        rest.update(sample.outputs[BEFORE:])
        tracker.advance(sample, H)
        plant.step(sample.outputs[:4], H, k * H, current)
    return rows, rest


@pytest.mark.parametrize("case", CASES)
@pytest.mark.parametrize("water", CURRENTS)
def test_controller_type_is_unchanged(case, water):
    rows, rest = outputs(CASES[case], CURRENTS[water])
    assert rows == json.loads(REFERENCE.read_text())[case][water]
    assert rest == {0.0}  # no estimate outside Type 4


if __name__ == "__main__":
    REFERENCE.write_text(json.dumps({case: {water: outputs(settings, current)[0] for water, current in CURRENTS.items()}
                                     for case, settings in CASES.items()}) + "\n")
