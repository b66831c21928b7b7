"""The state carried along one straight step of a path (numba kernels, no state kept).

A *state* at a point of a path is ``(in_cover, c, run)``:

* ``in_cover``: the point is covered;
* ``c``: connected length (metres) of the current connected stretch, saturated at ``m_r``
  (``tau_min`` as a length). A stretch that does not follow an outage is exempt from
  ``tau_min`` and starts saturated. With ``m_r = 0`` every ``c`` is 0;
* ``run``: when uncovered, the length of the outage run so far (0 when covered).

All coverage comes from :func:`planning._kernels.segment_cover`, the checker's own kernel.
The tests here are strict (``run <= d_max``, ``c >= m_r`` with no slack) while the checker
allows ``1e-6`` m, so a path the planners accept always passes the checker.
:func:`step_run` is the paper-dp step rule on a grid step's precomputed profile (with the
checker's slack), shared by ``paper-dp`` and ``grid-exact``.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from planning._kernels import segment_cover

#: ``pad_ok`` False for :func:`apply_profile`, typed ``bool``: a plain ``False`` in a kernel's
#: call is typed ``Literal[bool](False)`` and would compile :func:`apply_profile` a second
#: time beside the wind search's ``bool`` (the same code; one specialisation for both)
NO_PAD = np.bool_(False)


@njit(cache=True)
def step_state(ax, ay, bx, by, cx, cy, r, lo, hi, in_cover, c, run, d_max, m_r):
    """Carry a state ``(in_cover, c, run)`` along segment A->B (metres).

    Returns ``(ok, in_cover, c, run, length)``: ``ok`` is False when the step makes an outage
    run exceed ``d_max`` or ends a connected stretch that follows an outage before it reaches
    ``m_r``. The stretch still open at B is not judged (it may end at the finish, exempt).
    """
    dx = bx - ax
    dy = by - ay
    seg = math.sqrt(dx * dx + dy * dy)
    n = segment_cover(ax, ay, bx, by, cx, cy, r, lo, hi)
    pos = 0.0
    for k in range(n):
        a = lo[k]
        b = hi[k]
        if a > pos or not in_cover:
            if in_cover:
                if c < m_r:
                    return False, in_cover, c, run, seg
                run = a - pos
            else:
                run += a - pos
            if run > d_max:
                return False, in_cover, c, run, seg
            in_cover = True
            c = b - a
            run = 0.0
        else:
            c += b - pos
        pos = b
    if pos < seg:
        if in_cover:
            if c < m_r:
                return False, in_cover, c, run, seg
            run = seg - pos
            in_cover = False
        else:
            run += seg - pos
        if run > d_max:
            return False, in_cover, c, run, seg
    if c > m_r:
        c = m_r
    if not in_cover:
        c = 0.0
    return True, in_cover, c, run, seg


@njit(cache=True, inline="always")
def point_covered(x, y, cx, cy, r, lo, hi):
    """True when the point is covered (the checker's zero-length-segment rule)."""
    return segment_cover(x, y, x, y, cx, cy, r, lo, hi) > 0


@njit(cache=True)
def step_profile(ax, ay, bx, by, cx, cy, r, lo, hi, out):
    """Everything :func:`step_state` needs of segment A->B, into ``out`` (shape ``(8,)``):
    ``(length, n_cover, prefix, first_len, min_mid, max_gap, last_len, suffix)`` in metres
    (``min_mid``: shortest covered interval with a gap on both sides, ``inf`` if none)."""
    dx = bx - ax
    dy = by - ay
    seg = math.sqrt(dx * dx + dy * dy)
    fill_step_profile(seg, segment_cover(ax, ay, bx, by, cx, cy, r, lo, hi), lo, hi, out)


@njit(cache=True)
def fill_step_profile(seg, n, lo, hi, out):
    """:func:`step_profile`'s row ``out`` ``(8,)`` for a segment of length ``seg`` whose
    covered intervals are ``lo[:n], hi[:n]`` (merged, in order)."""
    out[0] = seg
    out[1] = n
    if n == 0:
        out[2] = seg
        out[3] = 0.0
        out[4] = np.inf
        out[5] = 0.0
        out[6] = 0.0
        out[7] = seg
        return
    out[2] = lo[0]
    out[3] = hi[0] - lo[0]
    mm = np.inf
    for k in range(1, n - 1):
        if hi[k] - lo[k] < mm:
            mm = hi[k] - lo[k]
    gap = 0.0
    for k in range(n - 1):
        if lo[k + 1] - hi[k] > gap:
            gap = lo[k + 1] - hi[k]
    out[4] = mm
    out[5] = gap
    out[6] = hi[n - 1] - lo[n - 1]
    out[7] = seg - hi[n - 1]


@njit(cache=True)
def apply_profile(p, in_cover, c, run, d_max, m_r, pad_ok):
    """:func:`step_state` from a :func:`step_profile` row ``p``:
    ``(ok, in_cover, c, run, pad)``.

    With ``pad_ok``, a connected stretch through A that would end too short is lengthened
    by ``pad`` metres at A (a detour inside the disk covering A) instead of failing; the
    caller adds ``pad`` to the length. Stretches that start inside the step cannot be padded.
    """
    seg = p[0]
    n = int(p[1])
    pad = 0.0
    if n == 0:
        if in_cover:
            if c < m_r:
                if not pad_ok:
                    return False, in_cover, c, run, pad
                pad = m_r - c
            run = seg
        else:
            run += seg
        return run <= d_max, False, 0.0, run, pad
    pre = p[2]
    through = False
    if pre > 0.0 or not in_cover:
        if in_cover:
            if c < m_r:
                if not pad_ok:
                    return False, in_cover, c, run, pad
                pad = m_r - c
            r0 = pre
        else:
            r0 = run + pre
        if r0 > d_max:
            return False, in_cover, c, run, pad
        cf = p[3]
    else:
        cf = c + p[3]
        through = True
    if n >= 2:
        if p[5] > d_max or p[4] < m_r:
            return False, in_cover, c, run, pad
        if cf < m_r:
            if not (through and pad_ok):
                return False, in_cover, c, run, pad
            pad = m_r - cf
        cf = p[6]
        through = False
    if p[7] > 0.0:
        if p[7] > d_max:
            return False, in_cover, c, run, pad
        if cf < m_r:
            if not (through and pad_ok):
                return False, in_cover, c, run, pad
            pad = m_r - cf
        return True, False, 0.0, p[7], pad
    return True, True, min(cf, m_r), 0.0, pad


@njit(cache=True)
def step_run(i_in, step, pre, gap, suf, anyc, d_max):
    """Outage run carried out of a grid step entered with ``i_in`` metres uncovered, or -1
    when the step would make some run exceed ``d_max`` (metres, with 1e-6 m slack).
    ``(pre, gap, suf, anyc)``: the step's profile (see :class:`planning.grid.Grid`)."""
    tol = 1e-6
    if anyc == 0.0:
        out = i_in + step
        return out if out <= d_max + tol else -1.0
    if i_in + pre > d_max + tol or gap > d_max + tol or suf > d_max + tol:
        return -1.0
    return suf
