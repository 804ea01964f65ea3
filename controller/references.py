"""Which desired trajectory eta1_d(t) the controller tracks, and its data (docs/model.md §6).

The trajectories themselves are in `controller.trajectories`.
Standard library only: this module runs inside the controller FMU.
"""
import math
from dataclasses import dataclass, fields

from ..plant.parameters import require
from .trajectories import Helix, Line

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

    def validate(self) -> "ReferenceParameters":
        """Raise ParameterError naming the first parameter that is unusable; return self."""
        require(self.reference in REFERENCE_DOC, "reference", self.reference,
                "; ".join(f"{k} ({v})" for k, v in REFERENCE_DOC.items()))
        for f in fields(self):
            value = getattr(self, f.name)
            if f.type is float:
                require(math.isfinite(value), f.name, value, "a finite number")
        require(self.ref_radius > 0, "ref_radius", self.ref_radius, "ref_radius > 0 m")
        return self

    def trajectory(self) -> Helix | Line | None:
        """The trajectory function t -> eta1_d, eta1_d_dot; None for the external reference."""
        origin = (self.ref_x0, self.ref_y0, self.ref_z0)
        if self.reference == REFERENCE_SPIRAL:
            return Helix(self.ref_radius, self.ref_omega, self.ref_z_rate, origin)
        if self.reference == REFERENCE_CIRCLE:
            return Helix(self.ref_radius, self.ref_omega, 0.0, origin)
        if self.reference == REFERENCE_LINE:
            return Line(self.ref_speed, self.ref_heading, self.ref_z_rate, origin)
        return None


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
