"""The smallest feasible outage limit: a bottleneck (minimax) path.

A path from ``L_S`` to ``L_F`` alternates connected stretches and outage runs. Inside the
area, each station's coverage is the convex set ``D_k ∩ R`` (disk clipped to the area
rectangle); a run that leaves one such set and next enters another is at least as long as the
distance between the two sets, and the straight chord between their nearest points achieves
it (crossing a third disk only shortens the run). Moving between two overlapping sets costs
no outage. So the smallest ``d_max`` for which any path exists is the minimax ("bottleneck")
path value in the complete graph on ``{L_S, L_F, D_1 ∩ R, ..., D_K ∩ R}`` whose edge weights
are the distances between those sets (``|L_S L_F|`` for the direct edge). That is exact: no
sampling is involved; set-to-set distances come from alternating projections (exact convex
projections onto disk ∩ rectangle), or in closed form when the nearest points of the full
disks lie inside the area.

Without ``tau_min`` this is the exact answer. With ``tau_min`` it is a lower bound (a path
that only grazes a disk is allowed by it); :mod:`planning.exact` raises it to the answer on
its own graph.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numba import njit
from numpy.typing import NDArray

from planning.problem import Problem

#: Alternating projections stop when a step moves the points less than this (metres).
AP_TOL_M = 1e-9
AP_MAX_ITER = 20_000


@njit(cache=True)
def _in_box(x, y, w, h):
    return 0.0 <= x <= w and 0.0 <= y <= h


@njit(cache=True)
def project_clipped(x, y, cx, cy, r, w, h):
    """Nearest point to ``(x, y)`` of the disk ``(cx, cy, r)`` clipped to ``[0, w] x [0, h]``
    (assumed non-empty). Exact: the candidates are the point itself, its projection on the
    disk, and its projections on the four edge chords ``edge ∩ disk``."""
    dx = x - cx
    dy = y - cy
    d = math.sqrt(dx * dx + dy * dy)
    if d <= r and _in_box(x, y, w, h):
        return x, y
    best = np.inf
    bx = x
    by = y
    if d > r:
        qx = cx + r * dx / d
        qy = cy + r * dy / d
    else:
        qx = x
        qy = y
    if _in_box(qx, qy, w, h):
        best = (qx - x) ** 2 + (qy - y) ** 2
        bx = qx
        by = qy
    # four edges: x = 0, x = w (vary y); y = 0, y = h (vary x)
    for e in range(4):
        if e < 2:
            ex = 0.0 if e == 0 else w
            t = r * r - (ex - cx) ** 2
            if t < 0.0:
                continue
            s = math.sqrt(t)
            a = max(cy - s, 0.0)
            b = min(cy + s, h)
            if a > b:
                continue
            py = min(max(y, a), b)
            px = ex
        else:
            ey = 0.0 if e == 2 else h
            t = r * r - (ey - cy) ** 2
            if t < 0.0:
                continue
            s = math.sqrt(t)
            a = max(cx - s, 0.0)
            b = min(cx + s, w)
            if a > b:
                continue
            px = min(max(x, a), b)
            py = ey
        dd = (px - x) ** 2 + (py - y) ** 2
        if dd < best:
            best = dd
            bx = px
            by = py
    return bx, by


@njit(cache=True)
def clipped_distance(ax, ay, ar, bx, by, br, w, h):
    """Distance between two clipped disks and a pair of nearest points
    ``(dist, px, py, qx, qy)``; ``p`` in the first set, ``q`` in the second."""
    dx = bx - ax
    dy = by - ay
    dc = math.sqrt(dx * dx + dy * dy)
    if dc > ar + br and dc > 0.0:
        ux = dx / dc
        uy = dy / dc
        px = ax + ar * ux
        py = ay + ar * uy
        qx = bx - br * ux
        qy = by - br * uy
        if _in_box(px, py, w, h) and _in_box(qx, qy, w, h):
            return dc - ar - br, px, py, qx, qy
    # alternating projections (converge to a nearest pair for two convex sets)
    px, py = project_clipped(bx, by, ax, ay, ar, w, h)
    qx, qy = project_clipped(px, py, bx, by, br, w, h)
    for _ in range(AP_MAX_ITER):
        npx, npy = project_clipped(qx, qy, ax, ay, ar, w, h)
        nqx, nqy = project_clipped(npx, npy, bx, by, br, w, h)
        moved = abs(npx - px) + abs(npy - py) + abs(nqx - qx) + abs(nqy - qy)
        px, py, qx, qy = npx, npy, nqx, nqy
        if moved < AP_TOL_M:
            break
    d = math.sqrt((px - qx) ** 2 + (py - qy) ** 2)
    if d < 1e-7:
        d = 0.0
    return d, px, py, qx, qy


@njit(cache=True)
def _weights(cx, cy, r, sx, sy, fx, fy, w, h):
    k = cx.shape[0]
    n = k + 2
    wt = np.full((n, n), np.inf)
    pts = np.zeros((n, n, 2))  # pts[i, j]: the point of set i nearest to set j
    for i in range(k):
        for j in range(i + 1, k):
            d, px, py, qx, qy = clipped_distance(cx[i], cy[i], r[i], cx[j], cy[j], r[j], w, h)
            wt[i, j] = d
            wt[j, i] = d
            pts[i, j, 0] = px
            pts[i, j, 1] = py
            pts[j, i, 0] = qx
            pts[j, i, 1] = qy
    for e in range(2):
        x = sx if e == 0 else fx
        y = sy if e == 0 else fy
        a = k + e
        for i in range(k):
            px, py = project_clipped(x, y, cx[i], cy[i], r[i], w, h)
            d = math.sqrt((px - x) ** 2 + (py - y) ** 2)
            if d <= 1e-7:
                d = 0.0
            wt[a, i] = d
            wt[i, a] = d
            pts[i, a, 0] = px
            pts[i, a, 1] = py
            pts[a, i, 0] = x
            pts[a, i, 1] = y
    d = math.sqrt((sx - fx) ** 2 + (sy - fy) ** 2)
    wt[k, k + 1] = d
    wt[k + 1, k] = d
    pts[k, k + 1, 0] = sx
    pts[k, k + 1, 1] = sy
    pts[k + 1, k, 0] = fx
    pts[k + 1, k, 1] = fy
    return wt, pts


@njit(cache=True)
def _minimax(wt, s, f):
    n = wt.shape[0]
    best = np.full(n, np.inf)
    prev = np.full(n, -1, dtype=np.int64)
    done = np.zeros(n, dtype=np.bool_)
    best[s] = 0.0
    for _ in range(n):
        u = -1
        bu = np.inf
        for v in range(n):
            if not done[v] and best[v] < bu:
                bu = best[v]
                u = v
        if u < 0:
            break
        done[u] = True
        if u == f:
            break
        for v in range(n):
            if done[v]:
                continue
            c = max(bu, wt[u, v])
            if c < best[v]:
                best[v] = c
                prev[v] = u
    return best[f], prev


@dataclass(frozen=True)
class Bottleneck:
    """The bottleneck answer.

    ``value_m``: the smallest feasible ``d_max`` (m) ignoring ``tau_min``. ``weights_m``:
    ``(K + 2, K + 2)`` set-to-set distances (indices ``0..K-1`` the disks given, ``K`` the
    start, ``K + 1`` the finish; ``inf`` for disks not in the area). ``points_m``:
    ``(K + 2, K + 2, 2)``, ``points_m[i, j]`` the point of set ``i`` nearest to set ``j``.
    ``sequence``: the sets the bottleneck path visits, start first.
    """

    value_m: float
    weights_m: NDArray[np.float64]
    points_m: NDArray[np.float64]
    sequence: tuple[int, ...]


def usable_disks(problem: Problem) -> NDArray[np.bool_]:
    """``(K,)`` mask of disks with a positive radius that reach into the area."""
    cx, cy, r = problem.cx, problem.cy, problem.r
    nx = np.clip(cx, 0.0, problem.width_m)
    ny = np.clip(cy, 0.0, problem.height_m)
    return np.asarray((r > 0.0) & (np.hypot(cx - nx, cy - ny) <= r), dtype=np.bool_)


def solve(problem: Problem) -> Bottleneck:
    """Smallest ``d_max`` (m) for which a path exists, ignoring ``tau_min``."""
    use = usable_disks(problem)
    cx = np.ascontiguousarray(problem.cx[use])
    cy = np.ascontiguousarray(problem.cy[use])
    r = np.ascontiguousarray(problem.r[use])
    k = len(r)
    sx, sy = problem.start_m
    fx, fy = problem.finish_m
    wt_u, pts_u = _weights(cx, cy, r, sx, sy, fx, fy, problem.width_m, problem.height_m)
    value, prev = _minimax(wt_u, k, k + 1)
    seq = [k + 1]
    while seq[-1] != k:
        seq.append(int(prev[seq[-1]]))
    # map back to the problem's disk indices
    idx = np.flatnonzero(use)
    kk = len(problem.r)
    full = np.concatenate([idx, [kk, kk + 1]])
    wt = np.full((kk + 2, kk + 2), np.inf)
    pts = np.zeros((kk + 2, kk + 2, 2))
    wt[np.ix_(full, full)] = wt_u
    pts[np.ix_(full, full)] = pts_u
    sequence = tuple(int(full[i]) for i in reversed(seq))
    return Bottleneck(float(value), wt, pts, sequence)
