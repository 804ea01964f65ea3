"""OwnController: a minimal controller FMU for the QAUV, written with pythonfmu and built by its own builder.

The example of docs/controllers.md §5 (bring your own controller). It knows the
scenario's spiral itself (eq. (52), the parameters below) and closes simple
loops from the plant's outputs: heading to the line of sight towards a point
ahead on the spiral, surge speed to the spiral's speed plus the along-track
error, depth by PD, roll by PD. It allocates the four forces to the thrusters
with the inverse of the X layout (docs/model.md §4). Standard library only.

Build: ``pythonfmu build -f own_controller.py`` (writes OwnController.fmu).
"""
import math

from pythonfmu import Fmi2Causality, Fmi2Slave, Fmi2Variability, Real

STATES = ("x", "y", "z", "phi", "theta", "psi", "u", "v", "w", "p", "q", "r")
# Vehicle data (paper Table 1): thruster tilt (rad), arms (m), masses (kg, kg m^2) and linear dampings.
ALPHA, X0, Y0 = math.pi / 6, 0.4, 0.2
M_SURGE, M_HEAVE, M_ROLL, M_YAW = 40.7664, 79.5712, 1.3709, 6.2182
D_SURGE, D_HEAVE, D_YAW = 24.336, 77.76, 37.9469


class OwnController(Fmi2Slave):
    """Line-of-sight heading, surge, depth and roll loops on the paper's spiral."""

    author = "a user of qauv-fmi"
    description = "A minimal QAUV controller built with pythonfmu's own builder"

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        for name in STATES:
            setattr(self, name, 0.0)
            self.register_variable(Real(name, causality=Fmi2Causality.input))
        for i in range(1, 5):
            setattr(self, f"F{i}", 0.0)
            self.register_variable(Real(f"F{i}", causality=Fmi2Causality.output))
        self.radius, self.omega, self.z_rate, self.look_ahead = 40.0, 0.01 * math.pi, 0.1, 3.0
        for name in ("radius", "omega", "z_rate", "look_ahead"):
            self.register_variable(Real(name, causality=Fmi2Causality.parameter, variability=Fmi2Variability.tunable))

    def exit_initialization_mode(self):
        self.command(0.0)

    def do_step(self, current_time, step_size):
        self.command(current_time)
        return True

    def command(self, t):
        """Set F1..F4 (N) from the inputs at time t (s)."""
        c, s = math.cos(self.omega * t), math.sin(self.omega * t)
        x_d, y_d, z_d = self.radius * c, self.radius * s, self.z_rate * t
        speed = abs(self.radius * self.omega)
        tx, ty = -s * math.copysign(1.0, self.omega), c * math.copysign(1.0, self.omega)
        psi_los = math.atan2(y_d + self.look_ahead * ty - self.y, x_d + self.look_ahead * tx - self.x)
        e_psi = math.atan2(math.sin(psi_los - self.psi), math.cos(psi_los - self.psi))
        u_d = speed + 1.0 * (tx * (x_d - self.x) + ty * (y_d - self.y))
        surge = D_SURGE * u_d + 2.0 * M_SURGE * (u_d - self.u)
        heave = D_HEAVE * self.z_rate + M_HEAVE * (1.0 * (z_d - self.z) + 2.0 * (self.z_rate - self.w))
        roll = -M_ROLL * (4.0 * self.phi + 4.0 * self.p)
        yaw = D_YAW * self.omega + M_YAW * (2.0 * e_psi + 2.0 * (self.omega - self.r))
        pitch = yaw * X0 * math.tan(ALPHA) / Y0  # the pitch moment that brings this yaw moment (N = beta M)
        ca, sa = math.cos(ALPHA), math.sin(ALPHA)
        for i, (a, b) in enumerate(((1, 1), (1, -1), (-1, -1), (-1, 1)), 1):
            setattr(self, f"F{i}", surge / (4 * ca) + a * b * heave / (4 * sa) + a * roll / (4 * Y0 * sa)
                    - b * pitch / (4 * X0 * sa))
