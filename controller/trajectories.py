"""The desired trajectories eta1_d(t) with their analytic velocities (docs/model.md §6).

A trajectory maps time t (s) to (x_d, y_d, z_d, x_d_dot, y_d_dot, z_d_dot) in
m and m/s, NED (z down): `trajectory(t)`, or `trajectory.at(t)`, the form the
compiled tracker calls. `references.ReferenceParameters.trajectory` picks one.
Standard library only: this module runs inside the controller FMU.
"""
import math


class Trajectory:
    """A desired trajectory; calling it gives `at(t)`, which each kind defines."""

    def __call__(self, t: float) -> tuple[float, ...]:
        return self.at(t)

    def at(self, t: float) -> tuple[float, ...]:
        raise NotImplementedError(f"{type(self).__name__} defines no trajectory")


class Helix(Trajectory):
    """x_d = x0 + R cos(wt), y_d = y0 + R sin(wt), z_d = z0 + z_rate t; a circle for z_rate = 0."""

    def __init__(self, radius: float, omega: float, z_rate: float, origin: tuple[float, ...]) -> None:
        self.radius, self.omega, self.z_rate = radius, omega, z_rate
        self.x0, self.y0, self.z0 = origin

    def at(self, t: float) -> tuple[float, ...]:
        radius, omega = self.radius, self.omega
        c, s = math.cos(omega * t), math.sin(omega * t)
        return (self.x0 + radius * c, self.y0 + radius * s, self.z0 + self.z_rate * t,
                -radius * omega * s, radius * omega * c, self.z_rate)


class Line(Trajectory):
    """Straight line from origin at horizontal speed along heading, with z changing at z_rate."""

    def __init__(self, speed: float, heading: float, z_rate: float, origin: tuple[float, ...]) -> None:
        self.vx, self.vy, self.z_rate = speed * math.cos(heading), speed * math.sin(heading), z_rate
        self.x0, self.y0, self.z0 = origin

    def at(self, t: float) -> tuple[float, ...]:
        return (self.x0 + self.vx * t, self.y0 + self.vy * t, self.z0 + self.z_rate * t, self.vx, self.vy,
                self.z_rate)
