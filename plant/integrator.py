"""Fixed-step classical Runge-Kutta (RK4). Standard library only."""


def rk4(f, x, h, n_substeps=1):
    """Advance state x by h seconds with n_substeps RK4 steps of dx/dt = f(x)."""
    dt = h / n_substeps
    half, sixth = 0.5 * dt, dt / 6.0
    for _ in range(n_substeps):
        k1 = f(x)
        k2 = f([xi + half * k for xi, k in zip(x, k1)])
        k3 = f([xi + half * k for xi, k in zip(x, k2)])
        k4 = f([xi + dt * k for xi, k in zip(x, k3)])
        x = tuple([xi + sixth * (a + 2.0 * (b + c) + d) for xi, a, b, c, d in zip(x, k1, k2, k3, k4)])
    return x
