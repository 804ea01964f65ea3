"""QAUVPlant: the 6-DOF QAUV with X-shaped thrusters as an FMI 2.0 co-simulation slave.

Inputs F1..F4 (thrust commands, saturated here), outputs the 12 states and the
applied thrusts, parameters under the paper's symbols. The equations are those
of the `plant` package, carried inside the FMU. Standard library only.
"""
from plant import PARAMETER_NAMES, STATE_NAMES, STATE_UNITS, PlantSimulator, Vehicle, VehicleParameters
from slave_support import QAUVSlave, Var, real

_DEFAULTS = VehicleParameters()
_PARAMETER_DOC = {
    "m": ("kg", "rigid-body mass"),
    "Ix": ("kg.m2", "moment of inertia about body x"),
    "Iy": ("kg.m2", "moment of inertia about body y"),
    "Iz": ("kg.m2", "moment of inertia about body z"),
    "X_udot": ("kg", "added-mass derivative in surge (negative)"),
    "Y_vdot": ("kg", "added-mass derivative in sway (negative)"),
    "Z_wdot": ("kg", "added-mass derivative in heave (negative)"),
    "K_pdot": ("kg.m2", "added-inertia derivative in roll (negative)"),
    "M_qdot": ("kg.m2", "added-inertia derivative in pitch (negative)"),
    "N_rdot": ("kg.m2", "added-inertia derivative in yaw (negative)"),
    "X_u": ("N.s/m", "linear damping derivative in surge (negative)"),
    "Y_v": ("N.s/m", "linear damping derivative in sway (negative)"),
    "Z_w": ("N.s/m", "linear damping derivative in heave (negative)"),
    "K_p": ("N.m.s", "linear damping derivative in roll (negative)"),
    "M_q": ("N.m.s", "linear damping derivative in pitch (negative)"),
    "N_r": ("N.m.s", "linear damping derivative in yaw (negative)"),
    "W": ("N", "weight, equal to buoyancy (neutral vehicle)"),
    "BG_z": ("m", "distance from centre of buoyancy down to centre of gravity"),
    "alpha": ("rad", "thruster tilt angle in the body x-z plane"),
    "x0": ("m", "thruster arm along body x"),
    "y0": ("m", "thruster arm along body y"),
    "F_max": ("N", "upper thrust limit of each thruster"),
    "F_min": ("N", "lower thrust limit of each thruster"),
}
_STATE_DOC = ("north position", "east position", "depth (down)", "roll angle", "pitch angle",
              "yaw angle", "surge velocity", "sway velocity", "heave velocity", "roll rate",
              "pitch rate", "yaw rate")


class QAUVPlant(QAUVSlave):
    """The QAUV plant: RK4 over each communication step, thrust held constant."""

    description = "6-DOF quadrotor-like AUV with X-shaped thrusters (Cheng et al., JMSE 2025)"
    author = "qauv-fmi contributors"
    license = "MIT"
    VARIABLES = (
        tuple(real(f"F{i}", "input", "N", f"thrust command of thruster {i}; saturated to [F_min, F_max]")
              for i in range(1, 5))
        + tuple(real(n, "output", u, d) for n, u, d in zip(STATE_NAMES, STATE_UNITS, _STATE_DOC))
        + tuple(real(f"F{i}_applied", "output", "N", f"thrust of thruster {i} after saturation")
                for i in range(1, 5))
        + tuple(real(n, "parameter", *_PARAMETER_DOC[n], getattr(_DEFAULTS, n)) for n in PARAMETER_NAMES)
        + tuple(real(f"{n}_init", "parameter", u, f"initial {d}") for n, u, d in zip(STATE_NAMES, STATE_UNITS, _STATE_DOC))
        + (Var("n_substeps", int, "parameter", "", "RK4 steps per communication step (>= 1)", 1),)
    )

    def output_getters(self):
        getters = {n: self._state_getter(i, n) for i, n in enumerate(STATE_NAMES)}
        getters.update({f"F{i + 1}_applied": self._thrust_getter(i) for i in range(4)})
        return getters

    def _state_getter(self, i, name):
        initial = f"{name}_init"
        return lambda: self.sim.state[i] if self.started else getattr(self, initial)

    def _thrust_getter(self, i):
        return lambda: self.sim.F_applied[i] if self.started else 0.0

    def start(self):
        values = self.parameters()
        vehicle = Vehicle(VehicleParameters(**{n: float(values[n]) for n in PARAMETER_NAMES}))
        initial = [float(values[f"{n}_init"]) for n in STATE_NAMES]
        self.sim = PlantSimulator(vehicle, initial, int(values["n_substeps"]))

    def step(self, t, h):
        self.sim.step((self.F1, self.F2, self.F3, self.F4), h, t)

    def snapshot(self):
        return {"state": list(self.sim.state), "F_applied": list(self.sim.F_applied)}

    def restore(self, snapshot):
        self.sim.state = tuple(snapshot["state"])
        self.sim.F_applied = tuple(snapshot["F_applied"])
