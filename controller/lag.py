"""Type 4's compensation of a first-order thruster lag (docs/model.md §11), as pure functions.

The controller runs the lag model it is told, T_lag F_hat_dot + F_hat = sat(F_c),
so F_hat is the thrust it predicts the thrusters apply (N). The observer is
given B F_hat, and the command sent leads the prediction towards the law's
command F_law with a bounded gain g_lag >= 1:

    F_c = F_hat + g_lag (F_law - F_hat)

which is, unsaturated, F_c = (T_lag s + 1) / (T_lag / g_lag s + 1) F_law: a lead
whose gain at any frequency is at most g_lag, and, with T_lag right, applied
thrust = F_law / (T_lag / g_lag s + 1). Standard library only: this module runs
inside the controller FMU.
"""


def command(thrust: tuple[float, ...], F_law: tuple[float, ...], g_lag: float) -> tuple[float, ...]:
    """F_c = F_hat + g_lag (F_law - F_hat), N, for each of the four thrusters."""
    return (thrust[0] + g_lag * (F_law[0] - thrust[0]), thrust[1] + g_lag * (F_law[1] - thrust[1]),
            thrust[2] + g_lag * (F_law[2] - thrust[2]), thrust[3] + g_lag * (F_law[3] - thrust[3]))


def predicted_thrust(thrust: tuple[float, ...], applied_command: tuple[float, ...], decay: float) -> tuple[float, ...]:
    """F_hat after one step with sat(F_c) held: sat(F_c) + (F_hat - sat(F_c)) decay, decay = exp(-h / T_lag)."""
    return (applied_command[0] + (thrust[0] - applied_command[0]) * decay,
            applied_command[1] + (thrust[1] - applied_command[1]) * decay,
            applied_command[2] + (thrust[2] - applied_command[2]) * decay,
            applied_command[3] + (thrust[3] - applied_command[3]) * decay)
