"""Hot kernels of the navigation filter (numba): the Kalman filter's predict and update.

They compute what filterpy's ``KalmanFilter.predict`` and ``update`` compute (the same
equations, the update in Joseph form), in place on contiguous arrays: a 9-state filter step
costs a microsecond here against tens through filterpy's general code (its copies, checks
and ``numpy.linalg.inv``), which at 20 Hz was a tenth of a flight's time.
"""

from __future__ import annotations

import numpy as np
from numba import njit


@njit(cache=True)
def predict(x, P, F, B, Q, tmp, u0, u1, u2):
    """``x = F x + B u``; ``P = F P F^T + Q``, with ``u = (u0, u1, u2)``, for the filter's
    ``F``: ``n = 3 m`` states in ``m`` blocks of three (position, velocity, bias), ``F``
    zero but on the diagonals of its ``3 x 3`` blocks on and above the block diagonal.
    ``x`` ``(n,)``, ``P``, ``F``, ``Q``, ``tmp`` ``(n, n)``, ``B`` ``(n, 3)``; ``x`` and ``P``
    overwritten. (The input as three floats: an array argument costs the call more than the
    product.)

    Each sum runs over the nonzero entries of ``F`` only, in index order from ``+0.0``: the
    products a dense sum adds besides are ``+-0`` (finite inputs), which leave a sum that
    starts at ``+0.0`` unchanged (it is never ``-0.0``), so the result is the dense product
    bit for bit, at a third of the work and of the chain of dependent additions."""
    n = x.shape[0]
    m = n // 3
    xn = np.empty(n)
    for i in range(n):
        d = i % 3
        s = 0.0
        for c in range(i // 3, m):
            k = d + 3 * c
            s += F[i, k] * x[k]
        s += B[i, 0] * u0
        s += B[i, 1] * u1
        s += B[i, 2] * u2
        xn[i] = s
    x[:] = xn
    for i in range(n):  # tmp = F P
        d = i % 3
        for j in range(n):
            s = 0.0
            for c in range(i // 3, m):
                k = d + 3 * c
                s += F[i, k] * P[k, j]
            tmp[i, j] = s
    for i in range(n):  # P = tmp F^T + Q
        for j in range(n):
            d = j % 3
            s = 0.0
            for c in range(j // 3, m):
                k = d + 3 * c
                s += tmp[i, k] * F[j, k]
            P[i, j] = s + Q[i, j]


@njit(cache=True)
def update_position(x, P, R, z):
    """Correct with a direct measurement of ``x[:3]`` (``H = [I 0]``) of covariance ``R``
    ``(3, 3)``: ``K = P H^T (H P H^T + R)^-1``, ``x += K (z - H x)``,
    ``P = (I - K H) P (I - K H)^T + K R K^T``; ``x`` and ``P`` overwritten."""
    n = x.shape[0]
    S = np.empty((3, 3))
    for i in range(3):
        for j in range(3):
            S[i, j] = P[i, j] + R[i, j]
    # the inverse of the 3x3 S by its adjugate
    a, b, c = S[0, 0], S[0, 1], S[0, 2]
    d, e, f = S[1, 0], S[1, 1], S[1, 2]
    g, h, k = S[2, 0], S[2, 1], S[2, 2]
    A = e * k - f * h
    Bc = -(d * k - f * g)
    C = d * h - e * g
    det = a * A + b * Bc + c * C
    SI = np.empty((3, 3))
    SI[0, 0] = A / det
    SI[1, 0] = Bc / det
    SI[2, 0] = C / det
    SI[0, 1] = -(b * k - c * h) / det
    SI[1, 1] = (a * k - c * g) / det
    SI[2, 1] = -(a * h - b * g) / det
    SI[0, 2] = (b * f - c * e) / det
    SI[1, 2] = -(a * f - c * d) / det
    SI[2, 2] = (a * e - b * d) / det
    K = np.empty((n, 3))
    for i in range(n):
        for j in range(3):
            s = 0.0
            for q in range(3):
                s += P[i, q] * SI[q, j]
            K[i, j] = s
    y0, y1, y2 = z[0] - x[0], z[1] - x[1], z[2] - x[2]
    for i in range(n):
        x[i] += K[i, 0] * y0 + K[i, 1] * y1 + K[i, 2] * y2
    # I - K H: the identity less K in the first three columns
    IKH = np.zeros((n, n))
    for i in range(n):
        IKH[i, i] = 1.0
        for j in range(3):
            IKH[i, j] -= K[i, j]
    T = np.empty((n, n))
    for i in range(n):  # T = (I - K H) P
        for j in range(n):
            s = 0.0
            for q in range(n):
                s += IKH[i, q] * P[q, j]
            T[i, j] = s
    KR = np.empty((n, 3))
    for i in range(n):
        for j in range(3):
            KR[i, j] = K[i, 0] * R[0, j] + K[i, 1] * R[1, j] + K[i, 2] * R[2, j]
    for i in range(n):  # P = T (I - K H)^T + K R K^T
        for j in range(n):
            s = 0.0
            for q in range(n):
                s += T[i, q] * IKH[j, q]
            P[i, j] = s + KR[i, 0] * K[j, 0] + KR[i, 1] * K[j, 1] + KR[i, 2] * K[j, 2]


#: rows of the filter's packed matrix (:func:`step`): ``x``, ``P``, ``F``, ``Q``, a scratch
#: ``(9, 9)``, ``R`` (first three columns), ``B`` transposed and the fix ``z`` (first three)
X_ROW, P_ROWS, F_ROWS, Q_ROWS = 0, slice(1, 10), slice(10, 19), slice(19, 28)
TMP_ROWS, R_ROWS, BT_ROWS, Z_ROW, N_ROWS = slice(28, 37), slice(37, 40), slice(40, 43), 43, 44


@njit(cache=True)
def step(M, do_predict, u0, u1, u2, do_update, z0, z1, z2):
    """One filter step on the packed matrix ``M`` ``(44, 9)`` (rows as :data:`X_ROW` ...):
    :func:`predict` with ``u = (u0, u1, u2)`` if ``do_predict``, then :func:`update_position`
    with the fix ``z = (z0, z1, z2)`` if ``do_update``. Returns the position and velocity
    estimate and the position covariance row by row, 15 floats: ``x[0:6]``, ``P[0, 0:3]``,
    ``P[1, 0:3]``, ``P[2, 0:3]``. (One array argument: each array a call is handed costs
    the call more than a 9-state prediction.)"""
    x = M[0]
    P = M[1:10]
    if do_predict:
        predict(x, P, M[10:19], M[40:43].T, M[19:28], M[28:37], u0, u1, u2)
    if do_update:
        z = M[43, :3]
        z[0], z[1], z[2] = z0, z1, z2
        update_position(x, P, M[37:40, :3], z)
    return (
        x[0], x[1], x[2], x[3], x[4], x[5],
        P[0, 0], P[0, 1], P[0, 2], P[1, 0], P[1, 1], P[1, 2], P[2, 0], P[2, 1], P[2, 2],
    )  # fmt: skip


def warm() -> None:
    """Compile (or load from the cache) :func:`step` on a small input, and with it
    :func:`predict` and :func:`update_position` for the array layouts it hands them (the
    only ones a flight uses)."""
    eye = np.eye(9)
    m = np.zeros((N_ROWS, 9))
    m[P_ROWS] = eye
    m[R_ROWS, :3] = np.eye(3)
    step(m, True, 0.0, 0.0, 0.0, True, 0.0, 0.0, 0.0)
