"""Still water and ideal thrusters: the plant computes bit for bit what it computed before the ocean
current and the thruster lag were added.

tests/data/still_water_reference.json holds exact floats (a float's JSON repr reads back to the same
float) written by `python tests/plant/test_still_water_reference.py PLANT.fmu` on the code before that
change; the tests recompute every number and compare with ==.
"""
import json
import sys
from pathlib import Path

from fmi_host import Slave
from fmpy import extract

from qauv.plant import PlantSimulator, Vehicle, VehicleParameters
from qauv.plant.analysis import derivative
from qauv.plant.linear import linearize
from qauv.studies.in_process import closed_loop
from qauv.studies.scenario import INITIAL_STATE

REFERENCE = Path(__file__).resolve().parents[1] / "data" / "still_water_reference.json"
H = 0.01  # s
EVERY = 50  # keep every 50th row: the later rows depend on every earlier bit anyway
STATE = (1.0, -2.0, 3.0, 0.1, -0.2, 1.0, 0.5, -0.1, 0.2, 0.3, -0.2, 0.1)
THRUSTS = (12.0, -7.5, 30.0, 55.0)  # F4 beyond F_max = 40 N
FMU_PARAMETERS = {"phi_init": 0.1, "theta_init": -0.2, "psi_init": 1.0, "u_init": 0.5, "q_init": 0.3,
                  "z_init": 2.0, "m": 42.0, "n_substeps": 2}
FMU_OUTPUTS = ("x", "y", "z", "phi", "theta", "psi", "u", "v", "w", "p", "q", "r",
               "F1_applied", "F2_applied", "F3_applied", "F4_applied")


def in_process_loop():
    """The paper's closed loop in-process, 10 s: states and commands every EVERY rows."""
    states, commands = closed_loop(INITIAL_STATE, 1000, H)
    return {"states": states[::EVERY].tolist(), "commands": commands[::EVERY].tolist()}


def simulator_run():
    """PlantSimulator with 3 RK4 substeps and another mass, a saturated thruster, 2 s."""
    sim = PlantSimulator(Vehicle(VehicleParameters(m=42.0, BG_z=0.15)), STATE, n_substeps=3)
    rows = []
    for k in range(200):
        sim.step(THRUSTS, H, k * H)
        if k % 20 == 19:
            rows.append(list(sim.state) + list(sim.F_applied))
    return rows


def model_views():
    """plant.analysis.derivative at STATE and the A, B of plant.linear.linearize at the default cruise."""
    linear, _ = linearize()
    return {"derivative": derivative(STATE, THRUSTS).tolist(), "A": linear.A.tolist(), "B": linear.B.tolist()}


def fmu_run(unzipdir):
    """The plant FMU, 300 steps of held thrust: its outputs every 30 steps."""
    slave = Slave(unzipdir, "reference", FMU_PARAMETERS)
    try:
        slave.initialize()
        rows = [slave.get(FMU_OUTPUTS)]
        for k in range(300):
            slave.set(dict(zip(("F1", "F2", "F3", "F4"), THRUSTS)))
            slave.step(k * H, H)
            if k % 30 == 29:
                rows.append(slave.get(FMU_OUTPUTS))
        return rows
    finally:
        slave.free()


def reference():
    return json.loads(REFERENCE.read_text())


def test_in_process_closed_loop_is_unchanged():
    assert in_process_loop() == reference()["in_process_loop"]


def test_plant_simulator_is_unchanged():
    assert simulator_run() == reference()["simulator_run"]


def test_derivative_and_linearization_are_unchanged():
    assert model_views() == reference()["model_views"]


def test_plant_fmu_is_unchanged(plant_dir):
    assert fmu_run(plant_dir) == reference()["fmu_run"]


if __name__ == "__main__":
    import tempfile

    with tempfile.TemporaryDirectory() as tmp:
        data = {"in_process_loop": in_process_loop(), "simulator_run": simulator_run(),
                "model_views": model_views(), "fmu_run": fmu_run(extract(sys.argv[1], unzipdir=tmp))}
    REFERENCE.write_text(json.dumps(data) + "\n")
