"""The linear Kalman filter's steps on small dense matrices held flat, standard library only.

The navigation filter (navigation.filter) is a cascade of filters of 2 or 3 states; these are their
steps, written once: the innovation and the Joseph-form update K = P H^T S^-1, x += K nu,
P = (I - K H) P (I - K H)^T + K R K^T for a scalar or 3-vector measurement, and the closed forms of a
(value, bias) pair's prediction and update (docs/navigation.md §2).

Layout: a matrix of up to 3 x 3 is a flat sequence by rows of 3 (element (i, j) at 3 i + j); pair i of
an array of (value, bias) pairs has its state at 2 i, 2 i + 1 and its 2 x 2 covariance by rows at 4 i to
4 i + 3. The functions write their results into the sequences they are given: in the compiled build
(kalman.pxd) these are C arrays of doubles and nothing is allocated per call. Each sum of products adds
its terms in order from the first.
"""
from __future__ import annotations

from typing import TYPE_CHECKING

from ..plant.kinematics import wrap

if TYPE_CHECKING:
    from collections.abc import MutableSequence, Sequence


def copy(source: Sequence[float], target: MutableSequence[float], n: int) -> None:
    """target[:n] = source[:n]."""
    for i in range(n):
        target[i] = source[i]


def inverse(S: Sequence[float], m: int, out: MutableSequence[float]) -> None:
    """out = S^-1 of the m x m (m = 1 or 3) symmetric positive-definite S."""
    if m == 1:
        out[0] = 1.0 / S[0]
        return
    a, b, c, d, e, f, g, h, i = S[0], S[1], S[2], S[3], S[4], S[5], S[6], S[7], S[8]
    A, B, C = e * i - f * h, -(d * i - f * g), d * h - e * g
    det = a * A + b * B + c * C
    out[0], out[1], out[2] = A / det, -(b * i - c * h) / det, (b * f - c * e) / det
    out[3], out[4], out[5] = B / det, (a * i - c * g) / det, -(a * f - c * d) / det
    out[6], out[7], out[8] = C / det, -(a * h - b * g) / det, (a * e - b * d) / det


def _times(a: Sequence[float], b: Sequence[float], out: MutableSequence[float], n: int, m: int, p: int,
           transposed: bool) -> None:
    """out = a b (a: n x m, b: m x p), or a b^T with b p x m when `transposed`."""
    for i in range(n):
        for j in range(p):
            s = 0.0
            for k in range(m):
                s += a[3 * i + k] * (b[3 * j + k] if transposed else b[3 * k + j])
            out[3 * i + j] = s


def innovation(x: Sequence[float], P: Sequence[float], H: Sequence[float], R: Sequence[float], z: Sequence[float],
               n: int, m: int, angular: bool, nu: MutableSequence[float], S_inv: MutableSequence[float]) -> float:
    """The NIS of measurement z (m values) of the n-state filter (x, P), model z = H x + v, v ~ N(0, R); writes
    the innovation into nu and S^-1 into S_inv. angular: nu is wrapped to (-pi, pi] (an angle's residual)."""
    HP, S = [0.0] * 9, [0.0] * 9  # C arrays in the compiled build
    for i in range(m):
        s = 0.0
        for k in range(n):
            s += H[3 * i + k] * x[k]
        nu[i] = wrap(z[i] - s) if angular else z[i] - s
    _times(H, P, HP, m, n, n, False)
    _times(HP, H, S, m, n, m, True)
    for i in range(m):
        for j in range(m):
            S[3 * i + j] = S[3 * i + j] + R[3 * i + j]
    inverse(S, m, S_inv)
    nis = 0.0
    for i in range(m):
        for j in range(m):
            nis += nu[i] * S_inv[3 * i + j] * nu[j]
    return nis


def update(x: MutableSequence[float], P: MutableSequence[float], H: Sequence[float], R: Sequence[float],
           nu: Sequence[float], S_inv: Sequence[float], n: int, m: int) -> None:
    """The Joseph-form update of the n-state filter (x, P), in place, by innovation nu of m values with
    S^-1 = S_inv: x + K nu, (I - K H) P (I - K H)^T + K R K^T with K = (P H^T) S^-1, each product as written."""
    PHt, K, A, AP, KR, APAt, KRKt = [0.0] * 9, [0.0] * 9, [0.0] * 9, [0.0] * 9, [0.0] * 9, [0.0] * 9, [0.0] * 9
    _times(P, H, PHt, n, n, m, True)
    _times(PHt, S_inv, K, n, m, m, False)
    _times(K, H, A, n, m, n, False)  # K H, then I - K H
    for i in range(n):
        for j in range(n):
            A[3 * i + j] = (1.0 if i == j else 0.0) - A[3 * i + j]
    _times(A, P, AP, n, n, n, False)
    _times(K, R, KR, n, m, m, False)
    _times(AP, A, APAt, n, n, n, True)
    _times(KR, K, KRKt, n, m, n, True)
    for i in range(n):
        s = 0.0
        for k in range(m):
            s += K[3 * i + k] * nu[k]
        x[i] = x[i] + s
    for i in range(n):
        for j in range(n):
            P[3 * i + j] = APAt[3 * i + j] + KRKt[3 * i + j]


def predict_integrator(P: MutableSequence[float], i: int, c: float, q_value: float, q_bias: float) -> None:
    """F P F^T + Q of pair i, in place, with F = [[1, -c], [0, 1]], Q = diag(q_value, q_bias): closed form.

    The covariance step of an angle driven by a biased gyro, or a velocity by a biased accelerometer, over
    one step (c: the step times the gain of the bias on the value's rate).
    """
    o = 4 * i
    a, b, d = P[o], P[o + 1], P[o + 3]
    b_new = b - c * d
    P[o] = a - 2.0 * c * b + c * c * d + q_value
    P[o + 1] = b_new
    P[o + 2] = b_new
    P[o + 3] = d + q_bias


def update_value(x: Sequence[float], P: Sequence[float], i: int, z: float, R: float, angular: bool,
                 x_out: MutableSequence[float], P_out: MutableSequence[float]) -> float:
    """The update of pair i by a measurement z = value + v, v ~ N(0, R): closed form, written into pair i of
    x_out and P_out (which may be x and P). Returns the NIS; angular as for `innovation`."""
    o, p = 2 * i, 4 * i
    a, b, d = P[p], P[p + 1], P[p + 3]
    nu = wrap(z - x[o]) if angular else z - x[o]
    S = a + R
    k0, k1 = a / S, b / S
    x_out[o], x_out[o + 1] = x[o] + k0 * nu, x[o + 1] + k1 * nu
    P_out[p], P_out[p + 1], P_out[p + 2], P_out[p + 3] = a - k0 * a, b - k0 * b, b - k1 * a, d - k1 * b
    return nu * nu / S
