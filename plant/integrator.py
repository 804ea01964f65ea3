"""Fixed-step classical Runge-Kutta (RK4) of the plant's state. Standard library only."""
from . import dynamics


def rk4(vehicle: dynamics.Vehicle, x: list[float], F: tuple[float, ...], T: float, current: tuple[float, ...] | None,
        h: float, n_substeps: int = 1) -> None:
    """Advance the plant state x in place by h seconds with n_substeps RK4 steps of `dynamics.write_derivative`.

    Parameters
    ----------
    vehicle : Vehicle
    x : list of float
        The 12 states, then with a thruster lag (T > 0) the four applied thrusts in N;
        16 entries (with T = 0 the last four are not used).
    F, T, current
        Held over the step, as in `dynamics.write_derivative`.
    h : float
        The step in s.
    n_substeps : int
        RK4 steps of h / n_substeps each.
    """
    size = 16 if T else 12
    dt = h / n_substeps
    half, sixth = 0.5 * dt, dt / 6.0
    # the stage state and the four slopes: C arrays of the largest state in the compiled build
    y = [0.0] * 16
    k1 = [0.0] * 16
    k2 = [0.0] * 16
    k3 = [0.0] * 16
    k4 = [0.0] * 16
    for _ in range(n_substeps):
        dynamics.write_derivative(vehicle, x, F, T, current, k1)
        for i in range(size):
            y[i] = x[i] + half * k1[i]
        dynamics.write_derivative(vehicle, y, F, T, current, k2)
        for i in range(size):
            y[i] = x[i] + half * k2[i]
        dynamics.write_derivative(vehicle, y, F, T, current, k3)
        for i in range(size):
            y[i] = x[i] + dt * k3[i]
        dynamics.write_derivative(vehicle, y, F, T, current, k4)
        for i in range(size):
            x[i] = x[i] + sixth * (k1[i] + 2.0 * (k2[i] + k3[i]) + k4[i])
