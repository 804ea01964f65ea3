"""Desired trajectories eta1_d(t) with their analytic velocities (docs/model.md §6).

A trajectory is a function of time t (s) returning
(x_d, y_d, z_d, x_d_dot, y_d_dot, z_d_dot) in m and m/s, NED (z down).
Standard library only: this module runs inside the controller FMU.
"""
import math
from dataclasses import dataclass, fields

from ..plant.parameters import require

REFERENCE_SPIRAL = 1  # the paper's eq. (52) with the defaults
REFERENCE_LINE = 2
REFERENCE_CIRCLE = 3
REFERENCE_EXTERNAL = 4  # x_d .. z_d_dot come from the controller's inputs


@dataclass(frozen=True)
class ReferenceParameters:
    """Which trajectory, and its data. Field names are the FMU parameter names."""

    reference: int = REFERENCE_SPIRAL
    ref_radius: float = 40.0  # m, spiral and circle
    ref_omega: float = 0.01 * math.pi  # rad/s, spiral and circle
    ref_z_rate: float = 0.1  # m/s, spiral and line (positive: diving)
    ref_speed: float = 1.0  # m/s, line, horizontal
    ref_heading: float = 0.0  # rad, line, from north towards east
    ref_x0: float = 0.0  # m: centre of spiral and circle, start of the line
    ref_y0: float = 0.0
    ref_z0: float = 0.0

    def validate(self):
        """Raise ParameterError naming the first parameter that is unusable; return self."""
        require(self.reference in REFERENCE_DOC, "reference", self.reference,
                "; ".join(f"{k} ({v})" for k, v in REFERENCE_DOC.items()))
        for f in fields(self):
            value = getattr(self, f.name)
            if f.type is float:
                require(math.isfinite(value), f.name, value, "a finite number")
        require(self.ref_radius > 0, "ref_radius", self.ref_radius, "ref_radius > 0 m")
        return self

    def trajectory(self):
        """The trajectory function t -> eta1_d, eta1_d_dot; None for the external reference."""
        origin = (self.ref_x0, self.ref_y0, self.ref_z0)
        if self.reference == REFERENCE_SPIRAL:
            return helix(self.ref_radius, self.ref_omega, self.ref_z_rate, origin)
        if self.reference == REFERENCE_CIRCLE:
            return helix(self.ref_radius, self.ref_omega, 0.0, origin)
        if self.reference == REFERENCE_LINE:
            return line(self.ref_speed, self.ref_heading, self.ref_z_rate, origin)
        return None


def helix(radius, omega, z_rate, origin):
    """x_d = x0 + R cos(wt), y_d = y0 + R sin(wt), z_d = z0 + z_rate t; a circle for z_rate = 0."""
    x0, y0, z0 = origin

    def trajectory(t):
        c, s = math.cos(omega * t), math.sin(omega * t)
        return (x0 + radius * c, y0 + radius * s, z0 + z_rate * t,
                -radius * omega * s, radius * omega * c, z_rate)
    return trajectory


def line(speed, heading, z_rate, origin):
    """Straight line from origin at horizontal speed along heading, with z changing at z_rate."""
    x0, y0, z0 = origin
    vx, vy = speed * math.cos(heading), speed * math.sin(heading)

    def trajectory(t):
        return (x0 + vx * t, y0 + vy * t, z0 + z_rate * t, vx, vy, z_rate)
    return trajectory


#: {reference value: what it selects}.
REFERENCE_DOC = {REFERENCE_SPIRAL: "spiral", REFERENCE_LINE: "straight line",
                 REFERENCE_CIRCLE: "circle", REFERENCE_EXTERNAL: "external, from the inputs x_d .. z_d_dot"}

#: {name: (unit, description)} of every ReferenceParameters field.
REFERENCE_PARAMETER_DOC = {
    "reference": ("", "desired trajectory: " + "; ".join(f"{k} {v}" for k, v in REFERENCE_DOC.items())),
    "ref_radius": ("m", "radius of the spiral and the circle"),
    "ref_omega": ("rad/s", "angular rate of the spiral and the circle (positive: from north towards east, "
                  "clockwise seen from above)"),
    "ref_z_rate": ("m/s", "rate of change of z_d on the spiral and the line (NED: positive is diving)"),
    "ref_speed": ("m/s", "horizontal speed along the straight line"),
    "ref_heading": ("rad", "direction of the straight line, from north towards east"),
    "ref_x0": ("m", "north coordinate of the spiral's and circle's centre, or of the line's start"),
    "ref_y0": ("m", "east coordinate of the spiral's and circle's centre, or of the line's start"),
    "ref_z0": ("m", "depth of the spiral's and line's start, and of the circle"),
}
REFERENCE_NAMES = tuple(f.name for f in fields(ReferenceParameters))
