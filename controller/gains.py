"""Controller parameters (paper Table 1, docs/model.md §5), validated.

Field names are the FMU parameter names. Standard library only: this module
runs inside the controller FMU.
"""
import math
from dataclasses import dataclass, fields

from ..plant.parameters import require

#: The paper's three controllers (docs/model.md §5.5).
TYPE_DSC = 1  # first-order filters, linear virtual control
TYPE_NO_DSC = 2  # no filters: backward-difference derivative of the virtual control
TYPE_DSC_ARCTAN = 3  # first-order filters, arctan-limited virtual control
TYPE_OBSERVER = 4  # Type 3 with the current observer and disturbance compensation (docs/model.md §11)
#: How Type 2 differentiates its virtual control (docs/model.md §8).
DERIVATIVE_BACKWARD = 1  # backward difference over one controller step
DERIVATIVE_DIRTY = 2  # dirty derivative s / (kappa_d s + 1)


@dataclass(frozen=True)
class ControllerGains:
    """Gains, filter time constants and switches of the tracking law (SI units)."""

    K1_1: float = 2.0
    K1_2: float = 2.0
    K1_3: float = 2.0
    K2_1: float = 5.0
    K2_2: float = 5.0
    K2_3: float = 5.0
    k_phi: float = 4.0
    k_p: float = 4.0
    Ks_1: float = 1.0
    Ks_2: float = 1.0
    Ks_3: float = 1.0
    Ks_4: float = 1.0
    K_xi_1: float = 10.0
    K_xi_2: float = 10.0
    K_xi_3: float = 10.0
    K_xi_4: float = 10.0
    sigma: float = 0.1
    delta: float = 0.1
    # Filter time constants (s). Not in the paper. With 0.05 s the yaw-rate
    # filter destabilises the loop on the paper's spiral (a mode growing from
    # round-off to a limit cycle from t ~ 100 s, for any kappa_r >= 0.04 s;
    # tests/studies/test_closed_loop.py, docs/model.md §8). DSC needs kappa small
    # enough; 0.02 s keeps a margin and is used for all four.
    kappa_u: float = 0.02
    kappa_r: float = 0.02
    kappa_w: float = 0.02
    kappa_p: float = 0.02
    controller_type: int = TYPE_DSC_ARCTAN
    type2_derivative: int = DERIVATIVE_BACKWARD
    kappa_d: float = 0.02  # s, time constant of Type 2's dirty derivative
    use_signum: bool = True
    use_antiwindup: bool = True
    # Type 4's observer (docs/model.md §11): each axis's error obeys s^2 + L_nu s + L_c (or L_d);
    # the defaults put both poles at -1 rad/s (critically damped).
    L_nu: float = 2.0  # 1/s
    L_c: float = 1.0  # 1/s^2
    L_d: float = 1.0  # 1/s^2
    # Type 4's compensation of a first-order thruster lag (docs/model.md §11, controller/lag.py): the
    # assumed time constant and the lead's gain bound.
    T_lag: float = 0.1  # s; 0: none
    g_lag: float = 1.5  # 1; >= 1
    # Type 4's yaw channel (docs/model.md §11): the sway velocity of the hand-position drift low-passed,
    # the time constant from the loop's margins (docs/linearization.md).
    T_v4: float = 2.0  # s
    T_v4_sat: float = 0.1  # s; the sway filter's time constant over a step whose command saturates
    # Type 4 under lasting saturation (docs/model.md §11): the law follows the reference's path offset towards the
    # turn's centre, and the offset returns to the path with this time constant once the command fits.
    T_o4: float = 50.0  # s; 0: no offset
    # Type 4's pose filter (docs/model.md §11, controller/pose_filter.py): the corner frequencies of the measured
    # position and attitude, a decade below the hand-position gain K1; their noise gains in docs/linearization.md.
    L_eta1: float = 0.2  # 1/s
    L_eta2: float = 0.2  # 1/s

    @property
    def K1(self) -> tuple[float, ...]:
        return (self.K1_1, self.K1_2, self.K1_3)

    @property
    def K2(self) -> tuple[float, ...]:
        return (self.K2_1, self.K2_2, self.K2_3)

    @property
    def Ks(self) -> tuple[float, ...]:
        return (self.Ks_1, self.Ks_2, self.Ks_3, self.Ks_4)

    @property
    def K_xi(self) -> tuple[float, ...]:
        return (self.K_xi_1, self.K_xi_2, self.K_xi_3, self.K_xi_4)

    @property
    def kappa(self) -> tuple[float, ...]:
        """Filter time constants (kappa_u, kappa_r, kappa_w, kappa_p) in s."""
        return (self.kappa_u, self.kappa_r, self.kappa_w, self.kappa_p)

    @property
    def sg(self) -> float:
        """sgn(delta) with the signum on; 1 without it (the reference-[15] error)."""
        return math.copysign(1.0, self.delta) if self.use_signum else 1.0

    @property
    def observer_gains(self) -> tuple[float, ...]:
        """(L_nu, L_c, L_d) of Type 4's observer, in 1/s, 1/s^2, 1/s^2."""
        return (self.L_nu, self.L_c, self.L_d)

    @property
    def uses_filters(self) -> bool:
        return self.controller_type != TYPE_NO_DSC

    @property
    def uses_backward_difference(self) -> bool:
        return not self.uses_filters and self.type2_derivative == DERIVATIVE_BACKWARD

    @property
    def uses_arctan(self) -> bool:
        return self.controller_type in (TYPE_DSC_ARCTAN, TYPE_OBSERVER)

    @property
    def uses_observer(self) -> bool:
        return self.controller_type == TYPE_OBSERVER

    def validate(self) -> "ControllerGains":
        """Raise ParameterError naming the first parameter the law cannot use; return self."""
        for f in fields(self):
            value = getattr(self, f.name)
            if f.type is float:
                require(isinstance(value, (int, float)) and math.isfinite(value), f.name, value,
                        "a finite number")
                if f.name in _ZERO_TURNS_OFF:
                    require(value >= 0, f.name, value, f"{f.name} >= 0 s (0: {_ZERO_TURNS_OFF[f.name]})")
                elif f.name == "g_lag":
                    require(value >= 1, f.name, value, "g_lag >= 1 (1: no lead)")
                elif f.name != "delta":
                    require(value > 0, f.name, value, f"{f.name} > 0")
        require(self.delta != 0, "delta", self.delta, "delta != 0 (sgn(delta) and P^-1 need it)")
        require(self.controller_type in (TYPE_DSC, TYPE_NO_DSC, TYPE_DSC_ARCTAN, TYPE_OBSERVER), "controller_type",
                self.controller_type, "1 (DSC), 2 (no DSC), 3 (DSC and arctan) or 4 (Type 3 and current observer)")
        require(self.type2_derivative in (DERIVATIVE_BACKWARD, DERIVATIVE_DIRTY), "type2_derivative",
                self.type2_derivative, "1 (backward difference) or 2 (dirty derivative)")
        for name in ("use_signum", "use_antiwindup"):
            require(isinstance(getattr(self, name), bool), name, getattr(self, name), "true or false")
        return self


#: The time constants (s) whose zero turns their part of Type 4 off: {name: what zero means}.
_ZERO_TURNS_OFF = {"T_lag": "no lag compensation", "T_o4": "no path offset"}

#: {name: (unit, description)} of every ControllerGains field. With the arctan
#: (Type 3) K1 multiplies arctan(z1 / 1 m) and so is in m/s.
GAIN_DOC = {
    **{f"K1_{i}": ("1/s", f"position gain K1 on z1_{i}") for i in (1, 2, 3)},
    "K2_1": ("N.s/m", "velocity gain K2 on the surge error u - u_f"),
    "K2_2": ("N.m.s", "velocity gain K2 on the yaw-rate error r - r_f"),
    "K2_3": ("N.s/m", "velocity gain K2 on the heave error w - w_f"),
    "k_phi": ("1/s", "roll-angle gain of the virtual roll rate p_d"),
    "k_p": ("N.m.s", "roll-rate gain on p_e = p - p_f"),
    **{f"Ks_{i}": ("1/s", f"anti-windup gain Ks of xi_{i} in the thrust command") for i in (1, 2, 3, 4)},
    **{f"K_xi_{i}": ("1/s", f"decay rate K_xi of the anti-windup state xi_{i}") for i in (1, 2, 3, 4)},
    "sigma": ("N.s", "dead-zone radius of the anti-windup state norm |xi|"),
    "delta": ("m", "hand-position distance ahead of the vehicle (nonzero; its sign selects sgn(delta))"),
    "kappa_u": ("s", "time constant of the surge-velocity filter (Types 1, 3)"),
    "kappa_r": ("s", "time constant of the yaw-rate filter (Types 1, 3)"),
    "kappa_w": ("s", "time constant of the heave-velocity filter (Types 1, 3)"),
    "kappa_p": ("s", "time constant of the roll-rate filter (Types 1, 3)"),
    "controller_type": ("", "1: DSC filters; 2: no filters (backward difference); 3: DSC filters and arctan; "
                            "4: Type 3 with current observer and disturbance compensation"),
    "type2_derivative": ("", "Type 2's derivative of the virtual control: 1 backward difference over a step; "
                                 "2 dirty derivative with time constant kappa_d"),
    "kappa_d": ("s", "time constant of Type 2's dirty derivative (type2_derivative = 2)"),
    "use_signum": ("", "true: z1 uses sgn(delta) (this paper); false: sgn taken as 1 (reference [15])"),
    "use_antiwindup": ("", "true: anti-windup state xi active; false: xi = 0"),
    "L_nu": ("1/s", "Type 4 observer: gain on the velocity prediction error nu - nu_hat"),
    "L_c": ("1/s2", "Type 4 observer: gain of the current estimate (error poles: s^2 + L_nu s + L_c)"),
    "L_d": ("1/s2", "Type 4 observer: gain of the roll and yaw disturbance estimates (s^2 + L_nu s + L_d)"),
    "T_lag": ("s", "Type 4: assumed thruster time constant of its lag model; the observer uses the predicted "
                   "thrust and the command leads it (0: no lag model)"),
    "T_v4": ("s", "Type 4: time constant of the low-pass filter of the sway velocity v in the hand-position drift"),
    "T_v4_sat": ("s", "Type 4: time constant of the sway velocity's filter over a step whose command saturates"),
    "T_o4": ("s", "Type 4: time constant with which the path offset of a lasting saturation returns to the path once "
             "the command fits (0: no offset)"),
    "L_eta1": ("1/s", "Type 4: corner frequency of the pose filter's position correction (below it the measured "
                      "position, above it the integrated velocity)"),
    "L_eta2": ("1/s", "Type 4: corner frequency of the pose filter's attitude correction (below it the measured "
                      "attitude, above it the integrated body rates)"),
    "g_lag": ("1", "Type 4: gain bound of the lag compensation, F_c = F_hat + g_lag (F_law - F_hat) (1: no lead)"),
}
GAIN_NAMES = tuple(f.name for f in fields(ControllerGains))
