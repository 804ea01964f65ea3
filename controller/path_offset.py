"""Type 4 under lasting saturation: the path offset towards the turn's centre (docs/model.md §11), as pure functions.

A vehicle whose thrusters cannot follow a turn at the reference's speed falls
behind along the track, and a hand-position law then chases its reference on a
pursuit curve metres behind it. Orbiting in phase on a path inside the turn is
closer: that path is shorter. So while the command saturates, Type 4's law
follows the reference offset by d (m, to the right of its horizontal direction;
towards the centre of a turn from north towards east) with the offset path's
velocity, and d adapts over one period of the turn until the radius given up
equals the along-track lag beyond the hand position's own:

    saturated:  d_dot = (psi_dot max(lag - delta sg, 0) - |psi_dot| d) / (2 pi)
    otherwise:  d_dot = -d / T_o4

psi_dot (rad/s) is the reference's turn rate and lag (m) the vehicle's distance
behind the offset reference along the reference's horizontal direction, its
excess counted up to half the turn's radius (V / |psi_dot|). Averaged
over a turn, a saturation that comes once per revolution (a current) moves the
path little; one that lasts (a plant that cannot hold the turn) moves it until
neither error dominates. On a straight line psi_dot = 0: d is held while
saturated, since no offset shortens a line. Standard library only: this module
runs inside the controller FMU.
"""
import math


def offset_reference(x_d: float, y_d: float, x_d_dot: float, y_d_dot: float, d: float,
                     turn_rate: float) -> tuple[float, ...]:
    """(x, y, x_dot, y_dot) of the reference offset by d (m) to the right of its horizontal direction, in m and
    m/s, for a reference at (x_d, y_d) moving at (x_d_dot, y_d_dot) and turning at turn_rate (rad/s).

    The offset path's velocity for a constant d: (1 - d turn_rate / V) times the reference's (V its horizontal
    speed). The rate of d itself is left out: fed forward it would turn the along-track lag into a lateral
    command. Unchanged where the reference stands still.
    """
    speed = math.sqrt(x_d_dot * x_d_dot + y_d_dot * y_d_dot)
    if speed == 0.0:
        return x_d, y_d, x_d_dot, y_d_dot
    c, s = x_d_dot / speed, y_d_dot / speed
    scale = 1.0 - d * turn_rate / speed
    return x_d - d * s, y_d + d * c, x_d_dot * scale, y_d_dot * scale


def offset_rate(d: float, dx: float, dy: float, x_d_dot: float, y_d_dot: float, turn_rate: float, hand_lag: float,
                saturated: bool, T_o4: float) -> float:
    """d_dot (m/s) of the module's law for the vehicle (dx, dy) m behind the offset reference (north, east).

    The lag is (dx, dy) along the reference's horizontal velocity (x_d_dot, y_d_dot) in m/s; hand_lag = delta sg
    (m) is the lag of the law's own equilibrium; turn_rate in rad/s, T_o4 in s (> 0). The lag's excess counts up
    to half the turn's radius, so that the offset path keeps at least that radius.
    """
    if not saturated:
        return -d / T_o4
    speed = math.sqrt(x_d_dot * x_d_dot + y_d_dot * y_d_dot)
    if turn_rate == 0.0 or speed == 0.0:
        return 0.0
    excess = min(max((dx * x_d_dot + dy * y_d_dot) / speed - hand_lag, 0.0), 0.5 * speed / abs(turn_rate))
    return (turn_rate * excess - abs(turn_rate) * d) / (2.0 * math.pi)
