"""Hot kernel of the spatially consistent channel (numba): unit Gaussian fields on the plane.

A field is a sum of ``M`` cosines ``z(p) = sqrt(2 / M) sum_m cos(k_m . p + phi_m)`` with random
phases and wave vectors drawn from the spectrum of the wanted correlation (random Fourier
features): for ``exp(-d / d_corr)`` in 2-D the spectrum is isotropic with
``P(|k| <= x) = 1 - 1 / sqrt(1 + (x d_corr)^2)``, so that ``E[z(p) z(p + d)] =
exp(-|d| / d_corr)`` exactly over the draws, and ``z`` is close to Gaussian for large ``M``
(the central limit theorem over the cosines). A field is a function of the place alone: any
track, in any blocks, in any order, reads the same value at the same point.

:func:`evaluate_where` is what the link reads: per point and field, the ``M`` phases
``k_m . p + phi_m`` (contiguous over ``m``), their cosines by :func:`cos_kernel`, a cosine
written in arithmetic alone so that the compiler vectorises the loop over the features (the
C library's ``cos`` is a call per element), then the sum in four fixed partial sums. Each
point's value depends on that point alone (never on the block it came in or its neighbours),
so the field stays a function of the place. :func:`evaluate` and :func:`evaluate_where_plain`
are the plain form (``math.cos`` and one running sum), kept as the reference the tests hold
the fast kernel to (and the benchmark times it against).

:func:`cos_kernel`'s error: the phase is reduced by ``n = round(x 2 / pi)`` with ``pi / 2``
split in three parts (Cody-Waite: the first two 33-bit parts, so ``n`` times each is exact
for ``|n| < 2^20``, the third the rest, so that the three hold ``pi / 2`` to about 1e-37),
leaving ``r`` in ``[-pi/4, pi/4]``
to within a few units of 10^-16 absolute; then the degree-12/13 minimax polynomials of
``cos`` and ``sin`` on that interval (fdlibm's ``__kernel_cos`` / ``__kernel_sin``
coefficients, error under 2^-58), and the quadrant's sign. The result is within 4e-16 of the
true cosine for ``|x| < 2^20 pi / 2`` (about 1.6e6 rad; the tests measure 2.2e-16 against
``math.cos``); beyond that the kernel falls back to ``math.cos``. A field of ``M`` cosines
scaled by ``sqrt(2 / M)`` is then within ``sqrt(2 M) 4e-16 + M eps`` (about 3e-14 for
``M = 128``, summation included) of :func:`evaluate`'s: float rounding, six orders below
anything the link resolves (the field enters the SNR times a shadow spread of a few dB).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit
from numpy.typing import NDArray

#: Cosines per field.
FEATURES = 128

# Cody-Waite reduction by pi / 2 (the first two parts 33 bits each) and fdlibm's minimax
# coefficients of cos and sin on [-pi/4, pi/4] (k_cos.c, k_sin.c)
_TWO_OVER_PI = 6.36619772367581382433e-01
_PIO2_1 = 1.57079632673412561417e00
_PIO2_2 = 6.07710050630396597660e-11
_PIO2_3 = 2.02226624879595063154e-21
#: Largest ``|x|`` the reduction is exact for (``|n| < 2^20``); beyond it: ``math.cos``.
REDUCTION_LIMIT = 2.0**20 * 1.5707963267948966
_C1 = 4.16666666666666019037e-02
_C2 = -1.38888888888741095749e-03
_C3 = 2.48015872894767294178e-05
_C4 = -2.75573143513906633035e-07
_C5 = 2.08757232129817482790e-09
_C6 = -1.13596475577881948265e-11
_S1 = -1.66666666666666324348e-01
_S2 = 8.33333333332248946124e-03
_S3 = -1.98412698298579493134e-04
_S4 = 2.75573137070700676789e-06
_S5 = -2.50507602534068634195e-08
_S6 = 1.58969099521155010221e-10


@njit(cache=True, inline="always")
def cos_kernel(x):
    """``cos(x)`` in arithmetic and selects only (vectorisable; see the module docstring),
    within 4e-16 of the true value for ``|x| <`` :data:`REDUCTION_LIMIT`."""
    n = math.floor(x * _TWO_OVER_PI + 0.5)
    r = ((x - n * _PIO2_1) - n * _PIO2_2) - n * _PIO2_3
    z = r * r
    c = 1.0 - (0.5 * z - z * z * (_C1 + z * (_C2 + z * (_C3 + z * (_C4 + z * (_C5 + z * _C6))))))
    s = r + r * z * (_S1 + z * (_S2 + z * (_S3 + z * (_S4 + z * (_S5 + z * _S6)))))
    q = n - 4.0 * math.floor(n * 0.25)  # the quadrant, 0-3
    v = s if (q == 1.0 or q == 3.0) else c
    return -v if (q == 1.0 or q == 2.0) else v


@njit(cache=True)
def cosines(x, out):
    """:func:`cos_kernel` of ``x`` ``(N,)`` into ``out`` ``(N,)`` (``math.cos`` where
    ``|x| >=`` :data:`REDUCTION_LIMIT`)."""
    far = False
    for i in range(x.shape[0]):
        out[i] = cos_kernel(x[i])
        far |= abs(x[i]) >= REDUCTION_LIMIT
    if far:
        for i in range(x.shape[0]):
            if not abs(x[i]) < REDUCTION_LIMIT:
                out[i] = math.cos(x[i])
    return out


def draw_features(
    rng: np.random.Generator, decorrelation_m: NDArray[np.float64], features: int = FEATURES
) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
    """Wave vectors ``kx, ky`` and phases ``(F, M)`` of ``F`` fields with the given
    correlation distances ``(F,)`` (m)."""
    d = np.asarray(decorrelation_m, dtype=np.float64).reshape(-1, 1)
    u = rng.random((len(d), features))
    theta = rng.random((len(d), features)) * (2.0 * math.pi)
    phase = rng.random((len(d), features)) * (2.0 * math.pi)
    k = np.sqrt(1.0 / (1.0 - u) ** 2 - 1.0) / d
    return k * np.cos(theta), k * np.sin(theta), phase


@njit(cache=True)
def evaluate(x, y, kx, ky, phase):
    """The ``F`` fields at the points ``(x, y)`` ``(N,)``: ``(N, F)`` (the plain reference:
    ``math.cos``, one running sum)."""
    n = x.shape[0]
    f = kx.shape[0]
    m = kx.shape[1]
    scale = math.sqrt(2.0 / m)
    out = np.empty((n, f))
    for i in range(n):
        for j in range(f):
            s = 0.0
            for q in range(m):
                s += math.cos(kx[j, q] * x[i] + ky[j, q] * y[i] + phase[j, q])
            out[i, j] = scale * s
    return out


@njit(cache=True)
def evaluate_where_plain(x, y, kx, ky, phase, mask):
    """:func:`evaluate` where ``mask`` ``(N, F)`` is true, 0 elsewhere (the plain reference
    of :func:`evaluate_where`: the same floats as :func:`evaluate`'s)."""
    n = x.shape[0]
    f = kx.shape[0]
    m = kx.shape[1]
    scale = math.sqrt(2.0 / m)
    out = np.zeros((n, f))
    for i in range(n):
        for j in range(f):
            if not mask[i, j]:
                continue
            s = 0.0
            for q in range(m):
                s += math.cos(kx[j, q] * x[i] + ky[j, q] * y[i] + phase[j, q])
            out[i, j] = scale * s
    return out


@njit(cache=True)
def evaluate_where(x, y, kx, ky, phase, mask):
    """The ``F`` fields at the points ``(x, y)`` ``(N,)`` where ``mask`` ``(N, F)`` is true,
    0 elsewhere: ``(N, F)``, :func:`evaluate`'s values to float rounding (see the module
    docstring), each point's from that point alone."""
    n = x.shape[0]
    f = kx.shape[0]
    m = kx.shape[1]
    scale = math.sqrt(2.0 / m)
    out = np.zeros((n, f))
    arg = np.empty(m)
    c = np.empty(m)
    tail = m - m % 4
    for i in range(n):
        xi = x[i]
        yi = y[i]
        for j in range(f):
            if not mask[i, j]:
                continue
            for q in range(m):
                arg[q] = kx[j, q] * xi + ky[j, q] * yi + phase[j, q]
            cosines(arg, c)
            s0 = s1 = s2 = s3 = 0.0
            for q in range(0, tail, 4):
                s0 += c[q]
                s1 += c[q + 1]
                s2 += c[q + 2]
                s3 += c[q + 3]
            for q in range(tail, m):
                s0 += c[q]
            out[i, j] = scale * ((s0 + s1) + (s2 + s3))
    return out


def warm_up() -> None:
    """Load the kernels (numba's cache, or compile them)."""
    z = np.zeros(1)
    one = np.zeros((1, 1))
    evaluate(z, z, one, one, one)
    evaluate_where(z, z, one, one, one, np.ones((1, 1), dtype=np.bool_))
    cosines(z, np.empty(1))
