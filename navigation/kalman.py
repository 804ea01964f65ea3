"""The linear Kalman filter's steps on small dense matrices (lists of rows), standard library only.

The navigation filter (navigation.filter) is a cascade of filters of 2 or 3 states; these are their
steps, written once: the innovation and the Joseph-form update K = P H^T S^-1, x += K nu,
P = (I - K H) P (I - K H)^T + K R K^T for a scalar or 3-vector measurement, and the closed forms of a
(value, bias) pair's prediction and update (docs/navigation.md §2). Each sum of products adds its
terms in order from the first; the loops are typed in the compiled build (kalman.pxd), where they run
on C doubles.
"""
from __future__ import annotations

from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from collections.abc import Callable


def inverse(S: list[list[float]]) -> list[list[float]]:
    """The inverse of a 1x1, 2x2 or 3x3 symmetric positive-definite matrix."""
    n = len(S)
    if n == 1:
        return [[1.0 / S[0][0]]]
    if n == 2:
        (a, b), (c, d) = S
        det = a * d - b * c
        return [[d / det, -b / det], [-c / det, a / det]]
    (a, b, c), (d, e, f), (g, h, i) = S
    A, B, C = e * i - f * h, -(d * i - f * g), d * h - e * g
    det = a * A + b * B + c * C
    return [[A / det, -(b * i - c * h) / det, (b * f - c * e) / det],
            [B / det, (a * i - c * g) / det, -(a * f - c * d) / det],
            [C / det, -(a * h - b * g) / det, (a * e - b * d) / det]]


def _flat(a: list[list[float]], n: int, m: int, out: list[float]) -> None:
    """Copy the n x m matrix a (a list of rows) into out by rows of 3 (a C array in the compiled build)."""
    for i in range(n):
        row = a[i]
        for j in range(m):
            out[3 * i + j] = row[j]


def _times(a: list[float], b: list[float], out: list[float], n: int, m: int, p: int, transposed: bool) -> None:
    """out = a b (a: n x m, b: m x p), or a b^T with b p x m when `transposed`; matrices by rows of 3 (C arrays in
    the compiled build); each sum of products from its first term."""
    for i in range(n):
        for j in range(p):
            s = 0.0
            for k in range(m):
                s += a[3 * i + k] * (b[3 * j + k] if transposed else b[3 * k + j])
            out[3 * i + j] = s


def innovation(x: list[float], P: list[list[float]], H: list[list[float]], R: list[list[float]], z: list[float],
               residual: Callable[[float, float], float] | None = None
               ) -> tuple[list[float], list[list[float]], list[list[float]], float]:
    """(nu, S, S^-1, NIS) of measurement z (a list) with model z = H x + v, v ~ N(0, R).

    residual: nu = residual(z, H x) instead of z - H x (e.g. an angle wrapped to (-pi, pi]).
    """
    n, m = len(x), len(z)
    # P, H, H P and H P H^T by rows of 3: C arrays in the compiled build
    Pf, Hf, HP, HPHt = [0.0] * 9, [0.0] * 9, [0.0] * 9, [0.0] * 9
    _flat(P, n, n, Pf)
    _flat(H, m, n, Hf)
    nu = []
    for i in range(m):
        s = 0.0
        for k in range(n):
            s += Hf[3 * i + k] * x[k]
        nu.append(residual(z[i], s) if residual else z[i] - s)
    _times(Hf, Pf, HP, m, n, n, False)
    _times(HP, Hf, HPHt, m, n, m, True)
    S = [[HPHt[3 * i + j] + R[i][j] for j in range(m)] for i in range(m)]
    S_inv = inverse(S)
    nis = 0.0
    for i in range(m):
        for j in range(m):
            nis += nu[i] * S_inv[i][j] * nu[j]
    return nu, S, S_inv, nis


def update(x: list[float], P: list[list[float]], H: list[list[float]], R: list[list[float]], nu: list[float],
           S_inv: list[list[float]]) -> tuple[list[float], list[list[float]]]:
    """The Joseph-form update by innovation nu with S^-1 = S_inv: (x + K nu, (I - K H) P (I - K H)^T + K R K^T).

    K = (P H^T) S^-1; the products are formed as written, each sum from its first term.
    """
    n, m = len(x), len(nu)
    # the operands and the products (A = I - K H) by rows of 3: C arrays in the compiled build
    Pf, Hf, Rf, Sf = [0.0] * 9, [0.0] * 9, [0.0] * 9, [0.0] * 9
    PHt, K, A, AP, KR, APAt, KRKt = [0.0] * 9, [0.0] * 9, [0.0] * 9, [0.0] * 9, [0.0] * 9, [0.0] * 9, [0.0] * 9
    _flat(P, n, n, Pf)
    _flat(H, m, n, Hf)
    _flat(R, m, m, Rf)
    _flat(S_inv, m, m, Sf)
    _times(Pf, Hf, PHt, n, n, m, True)
    _times(PHt, Sf, K, n, m, m, False)
    updated = []
    for i in range(n):
        s = 0.0
        for k in range(m):
            s += K[3 * i + k] * nu[k]
        updated.append(x[i] + s)
    _times(K, Hf, A, n, m, n, False)  # K H, then I - K H
    for i in range(n):
        for j in range(n):
            A[3 * i + j] = (1.0 if i == j else 0.0) - A[3 * i + j]
    _times(A, Pf, AP, n, n, n, False)
    _times(K, Rf, KR, n, m, m, False)
    _times(AP, A, APAt, n, n, n, True)
    _times(KR, K, KRKt, n, m, n, True)
    return updated, [[APAt[3 * i + j] + KRKt[3 * i + j] for j in range(n)] for i in range(n)]


def predict_integrator(P: list[list[float]], c: float, q_value: float, q_bias: float) -> list[list[float]]:
    """F P F^T + Q of the pair (value, bias) with F = [[1, -c], [0, 1]], Q = diag(q_value, q_bias): closed form.

    The covariance step of an angle driven by a biased gyro, or a velocity by a biased accelerometer, over
    one step (c: the step times the gain of the bias on the value's rate).
    """
    (a, b), (_, d) = P
    b_new = b - c * d
    return [[a - 2.0 * c * b + c * c * d + q_value, b_new], [b_new, d + q_bias]]


def update_value(x: list[float], P: list[list[float]], z: float, R: float,
                 residual: Callable[[float, float], float] | None = None
                 ) -> tuple[list[float], list[list[float]], float]:
    """The update of the pair (value, bias) by a measurement z = value + v, v ~ N(0, R): closed form.

    Returns (x, P, NIS); residual as for `innovation`.
    """
    (a, b), (_, d) = P
    nu = residual(z, x[0]) if residual else z - x[0]
    S = a + R
    k0, k1 = a / S, b / S
    x = [x[0] + k0 * nu, x[1] + k1 * nu]
    return x, [[a - k0 * a, b - k0 * b], [b - k1 * a, d - k1 * b]], nu * nu / S
