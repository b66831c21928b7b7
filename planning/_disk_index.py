"""A uniform-grid spatial index over the coverage disks (numba kernels, no state kept).

A segment meets only the disks near it; testing those alone gives the same covered
intervals as testing every disk (:func:`planning._kernels.segment_cover` skips a disk the
segment misses, and the merged intervals do not depend on the order of the disks).

The index is a :class:`DiskIndex` (a named tuple, which numba's nopython mode and its cache
take as they take a tuple): the disks ``cx, cy, r``, the grid's origin ``x0, y0`` and cell
size ``cell`` (m) and shape ``nx, ny``, the disks of cell ``k`` (index ``j * nx + i``) as
``items[start[k]:start[k + 1]]``, and scratch buffers (``stamp``: the last query that saw
each disk, its last slot the query counter; ``gx, gy, gr``: the gathered disks). A disk is
filed under every cell that its bounding box, grown by :data:`MARGIN_M`, overlaps, so every
point of a segment within a disk lies in a cell the segment's walk visits, rounding included.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np
from numba import njit
from numpy.typing import NDArray


class DiskIndex(NamedTuple):
    """The spatial index of the coverage disks (see the module's docstring); arrays ``(K,)``
    but ``start`` ``(nx * ny + 1,)``, ``items`` ``(F,)`` (a disk per cell it is filed under)
    and ``stamp`` ``(K + 1,)``."""

    cx: NDArray[np.float64]
    cy: NDArray[np.float64]
    r: NDArray[np.float64]
    x0: float
    y0: float
    cell: float
    nx: int
    ny: int
    start: NDArray[np.int64]
    items: NDArray[np.int64]
    stamp: NDArray[np.int64]
    gx: NDArray[np.float64]
    gy: NDArray[np.float64]
    gr: NDArray[np.float64]


#: Growth of each disk's bounding box when filing it (m): far above any rounding of the walk.
MARGIN_M = 1.0


@njit(cache=True, inline="always")
def _cells(x, y, r, x0, y0, cell, nx, ny):
    """The cell range ``(i0, i1, j0, j1)`` under the disk's bounding box grown by MARGIN_M."""
    i0 = max(0, int((x - r - MARGIN_M - x0) / cell))
    i1 = min(nx - 1, int((x + r + MARGIN_M - x0) / cell))
    j0 = max(0, int((y - r - MARGIN_M - y0) / cell))
    j1 = min(ny - 1, int((y + r + MARGIN_M - y0) / cell))
    return i0, i1, j0, j1


@njit(cache=True)
def build_index(cx, cy, r, cell):
    """The index of disks ``(cx, cy, r)`` (disks with ``r <= 0`` left out) on cells of
    ``cell`` metres."""
    k = cx.shape[0]
    x0 = np.inf
    y0 = np.inf
    x1 = -np.inf
    y1 = -np.inf
    for q in range(k):
        if r[q] > 0.0:
            x0 = min(x0, cx[q] - r[q] - MARGIN_M)
            y0 = min(y0, cy[q] - r[q] - MARGIN_M)
            x1 = max(x1, cx[q] + r[q] + MARGIN_M)
            y1 = max(y1, cy[q] + r[q] + MARGIN_M)
    if x0 == np.inf:
        x0 = y0 = 0.0
        x1 = y1 = cell
    nx = max(1, int(math.ceil((x1 - x0) / cell)))
    ny = max(1, int(math.ceil((y1 - y0) / cell)))
    count = np.zeros(nx * ny + 1, dtype=np.int64)
    for q in range(k):
        if r[q] > 0.0:
            i0, i1, j0, j1 = _cells(cx[q], cy[q], r[q], x0, y0, cell, nx, ny)
            for j in range(j0, j1 + 1):
                for i in range(i0, i1 + 1):
                    count[j * nx + i + 1] += 1
    for c in range(nx * ny):
        count[c + 1] += count[c]
    items = np.empty(count[nx * ny], dtype=np.int64)
    fill = count[:-1].copy()
    for q in range(k):
        if r[q] > 0.0:
            i0, i1, j0, j1 = _cells(cx[q], cy[q], r[q], x0, y0, cell, nx, ny)
            for j in range(j0, j1 + 1):
                for i in range(i0, i1 + 1):
                    items[fill[j * nx + i]] = q
                    fill[j * nx + i] += 1
    stamp = np.zeros(k + 1, dtype=np.int64)
    m = max(k, 1)
    return DiskIndex(
        cx,
        cy,
        r,
        x0,
        y0,
        cell,
        nx,
        ny,
        count,
        items,
        stamp,
        np.empty(m),
        np.empty(m),
        np.empty(m),
    )


@njit(cache=True, inline="always")
def clip_segment(ax, ay, bx, by, x0, y0, x1, y1):
    """The parameter range ``[t0, t1]`` of A->B inside the closed rectangle (Liang and
    Barsky's clipping; t0 > t1: none)."""
    t0 = 0.0
    t1 = 1.0
    dx = bx - ax
    dy = by - ay
    for p, q in ((-dx, ax - x0), (dx, x1 - ax), (-dy, ay - y0), (dy, y1 - ay)):
        if p == 0.0:
            if q < 0.0:
                return 1.0, 0.0
        else:
            t = q / p
            if p < 0.0:
                t0 = max(t0, t)
            else:
                t1 = min(t1, t)
    return t0, t1


@njit(cache=True)
def gather(index, ax, ay, bx, by):
    """The disks filed under the cells segment A->B passes through, each once: copied into
    the index's ``gx, gy, gr`` buffers; returns their number ``n``. They include every disk
    the segment meets (a point segment ``A = B`` included)."""
    cx, cy, r, x0, y0, cell, nx, ny, start, items, stamp, gx, gy, gr = index
    kq = stamp.shape[0] - 1
    stamp[kq] += 1
    qid = stamp[kq]
    t0, t1 = clip_segment(ax, ay, bx, by, x0, y0, x0 + nx * cell, y0 + ny * cell)
    if t0 > t1:
        return 0
    dx = bx - ax
    dy = by - ay
    # walk the cells from the clipped start to the clipped end (Amanatides & Woo)
    sx = (ax + t0 * dx - x0) / cell
    sy = (ay + t0 * dy - y0) / cell
    ex = (ax + t1 * dx - x0) / cell
    ey = (ay + t1 * dy - y0) / cell
    i = min(max(int(math.floor(sx)), 0), nx - 1)
    j = min(max(int(math.floor(sy)), 0), ny - 1)
    ie = min(max(int(math.floor(ex)), 0), nx - 1)
    je = min(max(int(math.floor(ey)), 0), ny - 1)
    gdx = ex - sx
    gdy = ey - sy
    si = 1 if gdx > 0.0 else -1
    sj = 1 if gdy > 0.0 else -1
    if gdx != 0.0:
        tdx = 1.0 / abs(gdx)
        tmx = ((i + (1 if si > 0 else 0)) - sx) / gdx
    else:
        tdx = np.inf
        tmx = np.inf
    if gdy != 0.0:
        tdy = 1.0 / abs(gdy)
        tmy = ((j + (1 if sj > 0 else 0)) - sy) / gdy
    else:
        tdy = np.inf
        tmy = np.inf
    n = 0
    steps = abs(ie - i) + abs(je - j) + 1
    for _ in range(steps):
        c = j * nx + i
        for q in range(start[c], start[c + 1]):
            d = items[q]
            if stamp[d] != qid:
                stamp[d] = qid
                gx[n] = cx[d]
                gy[n] = cy[d]
                gr[n] = r[d]
                n += 1
        if i == ie and j == je:
            break
        if tmx < tmy:
            if i == ie:
                tmy += tdy
                j += sj
            else:
                tmx += tdx
                i += si
        else:
            if j == je:
                tmx += tdx
                i += si
            else:
                tmy += tdy
                j += sj
    return n


def index_of_no_disks(cell: float = 1.0) -> DiskIndex:
    """An index holding no disk, built in Python (compiling nothing), whose numba type is that
    of every :func:`build_index` result: a search compiled on it is compiled for real indexes
    (:mod:`planning.warm` uses it to compile the searches apart from :func:`build_index`)."""
    return DiskIndex(
        np.empty(0),
        np.empty(0),
        np.empty(0),
        0.0,
        0.0,
        float(cell),
        1,
        1,
        np.zeros(2, dtype=np.int64),
        np.empty(0, dtype=np.int64),
        np.zeros(1, dtype=np.int64),
        np.empty(1),
        np.empty(1),
        np.empty(1),
    )


@njit(cache=True)
def _centre_grid(cx, cy, r, reach):
    """The disks filed by centre on cells of at least ``reach + 2 r_max`` metres (no more
    cells than a few per disk): ``(nx, ny, start, items, home)``, ``home[q]`` disk ``q``'s
    cell; a pair whose gap is at most ``reach`` lies in the same or neighbouring cells."""
    k = cx.shape[0]
    r_max = max(r.max(), 0.0)
    cell = max(reach + 2.0 * r_max, 1.0)
    x0 = cx.min()
    y0 = cy.min()
    wx = cx.max() - x0
    wy = cy.max() - y0
    side = math.sqrt(4.0 * k + 16.0)  # at most this many cells a side (far stations too)
    cell = max(cell, wx / side, wy / side)
    nx = int(wx / cell) + 1
    ny = int(wy / cell) + 1
    start = np.zeros(nx * ny + 1, dtype=np.int64)
    home = np.empty(k, dtype=np.int64)
    for q in range(k):
        home[q] = int((cy[q] - y0) / cell) * nx + int((cx[q] - x0) / cell)
        start[home[q] + 1] += 1
    for c in range(nx * ny):
        start[c + 1] += start[c]
    fill = start[:-1].copy()
    items = np.empty(k, dtype=np.int64)
    for q in range(k):
        items[fill[home[q]]] = q
        fill[home[q]] += 1
    return nx, ny, start, items, home


@njit(cache=True)
def count_pairs(cx, cy, r, reach, cap):
    """The number of pairs :func:`near_pairs` would return, counted up to ``cap`` (then
    ``cap``): a work estimate that stores nothing and stops at the cap."""
    k = cx.shape[0]
    if k < 2:
        return 0
    nx, ny, start, items, home = _centre_grid(cx, cy, r, reach)
    m = 0
    for a in range(k):
        ia = home[a] % nx
        ja = home[a] // nx
        for j in range(max(ja - 1, 0), min(ja + 2, ny)):
            for i in range(max(ia - 1, 0), min(ia + 2, nx)):
                c = j * nx + i
                for q in range(start[c], start[c + 1]):
                    b = items[q]
                    if b > a:
                        dc = math.sqrt((cx[a] - cx[b]) ** 2 + (cy[a] - cy[b]) ** 2)
                        if dc - r[a] - r[b] <= reach:
                            m += 1
        if m >= cap:
            return cap
    return m


@njit(cache=True)
def near_pairs(cx, cy, r, reach):
    """Every pair ``(a, b)``, ``a < b``, of the disks ``(cx, cy, r)`` whose gap
    ``|c_a - c_b| - r_a - r_b`` is at most ``reach`` (m; a negative gap: they overlap), in the
    order of nested loops over ``a`` then ``b``: ``(a, b)``, arrays of ``int64``. The disks are
    filed by centre (:func:`_centre_grid`), so the work is the pairs found plus the disks, not
    the square of their number."""
    k = cx.shape[0]
    if k < 2:
        return np.empty(0, dtype=np.int64), np.empty(0, dtype=np.int64)
    nx, ny, start, items, home = _centre_grid(cx, cy, r, reach)
    out_a = np.empty(16, dtype=np.int64)
    out_b = np.empty(16, dtype=np.int64)
    m = 0
    for a in range(k):
        ia = home[a] % nx
        ja = home[a] // nx
        for j in range(max(ja - 1, 0), min(ja + 2, ny)):
            for i in range(max(ia - 1, 0), min(ia + 2, nx)):
                c = j * nx + i
                for q in range(start[c], start[c + 1]):
                    b = items[q]
                    if b <= a:
                        continue
                    dc = math.sqrt((cx[a] - cx[b]) ** 2 + (cy[a] - cy[b]) ** 2)
                    if dc - r[a] - r[b] <= reach:
                        if m == out_a.shape[0]:
                            grown_a = np.empty(2 * m, dtype=np.int64)
                            grown_b = np.empty(2 * m, dtype=np.int64)
                            grown_a[:m] = out_a
                            grown_b[:m] = out_b
                            out_a = grown_a
                            out_b = grown_b
                        out_a[m] = a
                        out_b[m] = b
                        m += 1
    a_s = out_a[:m]
    b_s = out_b[:m]
    order = np.argsort(a_s * k + b_s)
    return a_s[order].copy(), b_s[order].copy()
