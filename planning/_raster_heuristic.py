"""A lower bound of the cost to the finish on a radio map (numba kernels, no state kept):
the A* heuristic of :func:`planning._raster_search.search`.

Every point of a feasible path lies in the region ``R``: within ``G / 2`` of a covered point
(an outage run is at most ``G`` long on the ground and has a covered point at both ends),
or within ``G`` of the start or the finish (a run from an uncovered start, or to an uncovered
finish), ``G = d_max / min_scale`` the longest run on the ground. Cut the nodes' bounding box
(which holds every path between nodes) into square blocks of ``s`` metres; a block is *open*
when it may meet ``R`` (a covered cell, the start or the finish within those distances of
the block: box distances, so a superset of the blocks that meet ``R``).

The bound: points of a path taken ``s`` apart along it lie in blocks that are neighbours
(8-connected: their coordinates differ by at most ``s``, their block indices by at most 1)
and open, so a path of ground length ``L`` from a point of block ``b`` to the finish makes a
chain of at most ``ceil(L / s)`` steps through open blocks: ``L > s (B(b) - 1)``, ``B`` the
breadth-first hop count from the finish's block. ``hops_heuristic`` returns, per node,
``max(|v f|, s (B - 1)) * min_scale`` (``inf`` when no chain of open blocks reaches the
finish: no path does), at most the cost of any feasible path from the node to the finish.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from planning._wind import min_scale

#: The most blocks the heuristic's grid may have (larger maps get coarser blocks).
MAX_BLOCKS = 1 << 20
#: The blocks are the raster's cells, or whole numbers of them about this fraction of the
#: longest outage run on the ground when that is larger.
BLOCK_RUNS = 0.125


@njit(cache=True)
def block_cells(cell, d_max, gp):
    """The heuristic's block, in cells: 1, or about :data:`BLOCK_RUNS` of the longest run on
    the ground."""
    return max(1, int(BLOCK_RUNS * d_max / min_scale(gp) / cell))


@njit(cache=True)
def _block_of(v, lo, s, n):
    """The block index of coordinate ``v`` (its floor, clamped to ``0..n-1``)."""
    k = int(math.floor((v - lo) / s))
    if k < 0:
        return 0
    if k > n - 1:
        return n - 1
    return k


@njit(cache=True)
def hops_heuristic(px, py, mask, x0, y0, cell, d_max, gp, k):
    """Per node ``(N,)``: a lower bound of the cost (metres at V) of any feasible path from
    it to node 1 (the finish) on the mask, with blocks of ``k`` cells (more if there would be
    over :data:`MAX_BLOCKS`) aligned with the raster (see the module's docstring); ``inf``
    where none can reach the finish."""
    n = px.shape[0]
    ms = min_scale(gp)
    fx = px[1]
    fy = py[1]
    out = np.empty(n)
    for v in range(n):
        out[v] = math.hypot(fx - px[v], fy - py[v]) * ms
    g = d_max / ms  # the longest outage run on the ground (m)
    if not (g < np.inf) or n < 2:
        return out
    xmin = px.min()
    ymin = py.min()
    ny, nx = mask.shape
    while True:
        s = k * cell
        # the blocks' origin on the raster's grid lines, south-west of every node
        oj = int(math.floor((xmin - x0) / s)) * k  # the raster column of block column 0
        oi = int(math.floor((ymin - y0) / s)) * k
        bx0 = x0 + oj * cell
        by0 = y0 + oi * cell
        nbx = int(math.floor((px.max() - bx0) / s)) + 1
        nby = int(math.floor((py.max() - by0) / s)) + 1
        if nbx * nby <= MAX_BLOCKS:
            break
        k *= 2
    half = 0.5 * g
    reach = int(math.floor(half / s)) + 1  # blocks within g / 2 of another: this many apart
    # blocks holding a covered cell; a cell off the blocks marks the block its nearest
    # point of the blocks' box lies in (that point is no farther from any point of the box)
    has = np.zeros((nby, nbx), dtype=np.bool_)
    for i in range(ny):
        a = (i - oi) // k if i >= oi else -1 - (oi - i - 1) // k
        if a < -reach or a > nby - 1 + reach:
            continue
        a = min(max(a, 0), nby - 1)
        for j in range(nx):
            if not mask[i, j]:
                continue
            b = (j - oj) // k if j >= oj else -1 - (oj - j - 1) // k
            if b < -reach or b > nbx - 1 + reach:
                continue
            has[a, min(max(b, 0), nbx - 1)] = True
    # open: within g / 2 of a block holding coverage (box distances), or within g of an end
    opn = has.copy()
    for a in range(nby):
        for b in range(nbx):
            if not has[a, b]:
                continue
            inner = 0 < a < nby - 1 and 0 < b < nbx - 1
            if inner:
                for da in range(-1, 2):
                    for db in range(-1, 2):
                        if not has[a + da, b + db]:
                            inner = False
            if inner:
                continue  # its neighbours hold coverage too: they stamp farther than it would
            for da in range(-reach, reach + 1):
                ga = max(abs(da) - 1, 0) * s
                for db in range(-reach, reach + 1):
                    gb = max(abs(db) - 1, 0) * s
                    if ga * ga + gb * gb > half * half:
                        continue
                    aa = a + da
                    bb = b + db
                    if 0 <= aa < nby and 0 <= bb < nbx:
                        opn[aa, bb] = True
    for e in range(2):
        ex = px[e]
        ey = py[e]
        for a in range(nby):
            dy = max(by0 + a * s - ey, ey - (by0 + (a + 1) * s), 0.0)
            if dy > g:
                continue
            for b in range(nbx):
                dx = max(bx0 + b * s - ex, ex - (bx0 + (b + 1) * s), 0.0)
                if dx * dx + dy * dy <= g * g:
                    opn[a, b] = True
    # breadth-first hops over the open blocks from the finish's block
    hop = np.full((nby, nbx), -1, dtype=np.int64)
    queue = np.empty(nby * nbx, dtype=np.int64)
    fa = _block_of(fy, by0, s, nby)
    fb = _block_of(fx, bx0, s, nbx)
    hop[fa, fb] = 0
    queue[0] = fa * nbx + fb
    qh = 0
    qt = 1
    while qh < qt:
        c = queue[qh]
        qh += 1
        a = c // nbx
        b = c % nbx
        for da in range(-1, 2):
            for db in range(-1, 2):
                aa = a + da
                bb = b + db
                if 0 <= aa < nby and 0 <= bb < nbx and opn[aa, bb] and hop[aa, bb] < 0:
                    hop[aa, bb] = hop[a, b] + 1
                    queue[qt] = aa * nbx + bb
                    qt += 1
    for v in range(n):
        h = hop[_block_of(py[v], by0, s, nby), _block_of(px[v], bx0, s, nbx)]
        if h < 0:
            out[v] = np.inf
        elif h > 1:
            out[v] = max(out[v], (h - 1) * s * ms)
    return out
