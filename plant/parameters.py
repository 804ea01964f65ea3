"""Vehicle parameters of the QAUV (paper Table 1, docs/model.md §3), SI units.

The hydrodynamic derivatives are stored with their usual (negative) signs; the
diagonal masses m1..m6 and dampings d1..d6 of the dynamics are derived here.
`ParameterError` and `require` are the parameter check of every model package
(controller, ocean, sensors, navigation too). Standard library only: this module
runs inside every FMU.
"""
import math
from dataclasses import dataclass, fields


class ParameterError(ValueError):
    """A parameter value the model cannot use; the message names it."""


def require(condition: bool, name: str, value: object, expected: str) -> None:
    """Raise ParameterError "parameter NAME = VALUE: expected EXPECTED" unless condition holds."""
    if not condition:
        raise ParameterError(f"parameter {name} = {value!r}: expected {expected}")


#: (rigid-body, added) terms of m1..m6 = rigid - added, and the derivatives of d1..d6 = -derivative.
MASS_TERMS = (("m", "X_udot"), ("m", "Y_vdot"), ("m", "Z_wdot"), ("Ix", "K_pdot"), ("Iy", "M_qdot"), ("Iz", "N_rdot"))
DAMPING_TERMS = ("X_u", "Y_v", "Z_w", "K_p", "M_q", "N_r")


@dataclass(frozen=True)
class VehicleParameters:
    """Rigid-body, hydrodynamic, hydrostatic and thruster data (SI units)."""

    m: float = 40.0  # kg
    Ix: float = 1.34  # kg m^2
    Iy: float = 5.31
    Iz: float = 5.31
    X_udot: float = -0.7664  # kg
    Y_vdot: float = -1.5206
    Z_wdot: float = -39.5712
    K_pdot: float = -0.0309  # kg m^2
    M_qdot: float = -3.1477
    N_rdot: float = -0.9082
    X_u: float = -24.3360  # N s/m
    Y_v: float = -77.7600
    Z_w: float = -77.7600
    K_p: float = -5.3603  # N m s
    M_q: float = -37.9469
    N_r: float = -37.9469
    W: float = 392.0  # N, weight = buoyancy
    BG_z: float = 0.2  # m, centre of buoyancy to centre of gravity, downwards
    alpha: float = math.pi / 6  # rad, thruster tilt
    x0: float = 0.4  # m, thruster arm along body x
    y0: float = 0.2  # m, thruster arm along body y
    F_max: float = 40.0  # N
    F_min: float = -40.0  # N

    @property
    def masses(self) -> tuple[float, ...]:
        """(m1..m6): rigid-body plus added mass/inertia, kg and kg m^2."""
        return tuple([getattr(self, rigid) - getattr(self, added) for rigid, added in MASS_TERMS])

    @property
    def dampings(self) -> tuple[float, ...]:
        """(d1..d6): linear damping, N s/m and N m s."""
        return tuple([-getattr(self, derivative) for derivative in DAMPING_TERMS])

    def validate(self) -> "VehicleParameters":
        """Raise ParameterError naming the first parameter the model cannot use."""
        for f in fields(self):
            value = getattr(self, f.name)
            require(math.isfinite(value), f.name, value, "a finite number")
        require(self.m > 0, "m", self.m, "m > 0")
        for i, (mi, (rigid, added)) in enumerate(zip(self.masses, MASS_TERMS), start=1):
            require(mi > 0, f"m{i} = {rigid} - {added}", mi, f"> 0 (rigid-body plus added mass; "
                    f"{rigid} = {getattr(self, rigid)!r}, {added} = {getattr(self, added)!r})")
        for i, (di, derivative) in enumerate(zip(self.dampings, DAMPING_TERMS), start=1):
            require(di >= 0, f"d{i} = -{derivative}", di,
                    f">= 0, i.e. {derivative} = {getattr(self, derivative)!r} <= 0")
        require(self.F_min < self.F_max, "F_min", self.F_min, f"F_min < F_max = {self.F_max!r}")
        require(0 < self.alpha < math.pi / 2, "alpha", self.alpha, "0 < alpha < pi/2 rad")
        require(self.x0 > 0, "x0", self.x0, "x0 > 0 m")
        require(self.y0 > 0, "y0", self.y0, "y0 > 0 m")
        return self


PARAMETER_NAMES = tuple(f.name for f in fields(VehicleParameters))
#: {name: (unit, description)} of every VehicleParameters field, for interfaces and docs.
PARAMETER_DOC = {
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
