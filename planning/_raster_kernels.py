"""Hot raster kernels (numba): covered intervals of a segment against a covered-cell mask.

The coverage of a radio map at confidence ``q`` is the union of the *closed* squares of the
cells with ``p_up >= q`` (``mask`` ``(ny, nx)`` uint8, row 0 the southernmost, cell ``(i, j)``
the square ``[x0 + j c, x0 + (j + 1) c] x [y0 + i c, y0 + (i + 1) c]``). A point on a cell
edge or corner is covered when any cell it touches is (to :data:`EDGE_EPS` of a cell).

:func:`raster_cover` walks the cells a segment crosses (Amanatides and Woo's traversal: the
crossings of the vertical and of the horizontal grid lines, merged in order), so a segment of
length ``L`` costs ``O(L / c)``: nothing is sampled, every covered interval ends exactly where
the segment crosses a grid line. Everything planning says about coverage on a radio map (the
planners and the checker) goes through it, so they agree to the last bit.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from planning._kernels import intervals_profile
from scenarios.coverage import MERGE_TOL_M

#: Tolerance (in cells) of "on a grid line": a point this close to a line touches the cells
#: on both sides (rounding of points computed along a segment, or of a bend on a cell edge).
EDGE_EPS = 1e-9


@njit(cache=True, inline="always")
def _covered_at(mask, fx, fy):
    """Whether the point at fractional cell coordinates ``(fx, fy)`` touches a covered cell."""
    ny, nx = mask.shape
    j0 = int(math.floor(fx - EDGE_EPS))
    j1 = int(math.floor(fx + EDGE_EPS))
    i0 = int(math.floor(fy - EDGE_EPS))
    i1 = int(math.floor(fy + EDGE_EPS))
    for i in range(i0, i1 + 1):
        if i < 0 or i >= ny:
            continue
        for j in range(j0, j1 + 1):
            if j < 0 or j >= nx:
                continue
            if mask[i, j]:
                return True
    return False


@njit(cache=True)
def point_covered(x, y, mask, x0, y0, cell):
    """True when the point ``(x, y)`` (m) lies in a covered closed cell."""
    return _covered_at(mask, (x - x0) / cell, (y - y0) / cell)


@njit(cache=True)
def raster_cover(ax, ay, bx, by, mask, x0, y0, cell, lo, hi):
    """Merged covered intervals of segment A->B on the mask, as distances from A (metres).

    ``lo, hi``: output buffers of at least ``nx + ny + 8`` entries (:func:`buffers`); returns
    the number ``n`` of disjoint sorted intervals written (zero-length ones are touches of a
    covered corner or edge). The segment's length is ``sqrt(dx**2 + dy**2)``, the disk
    kernel's formula, so an interval reaching B ends at exactly that length.
    """
    return _walk(ax, ay, bx, by, mask, _NO_CLEARANCE, x0, y0, cell, lo, hi, 1.0, np.inf)


@njit(cache=True)
def raster_cover_within(ax, ay, bx, by, mask, x0, y0, cell, lo, hi, rs, gap_max):
    """:func:`raster_cover`, or ``-1`` as soon as it is certain that some gap between two
    covered intervals times ``rs`` exceeds ``gap_max``: when B is covered, an outage that
    has grown past the bound since the last covered interval will end as such a gap, so the
    rest of the segment is not walked. Otherwise exactly :func:`raster_cover`'s intervals."""
    return _walk(ax, ay, bx, by, mask, _NO_CLEARANCE, x0, y0, cell, lo, hi, rs, gap_max)


@njit(cache=True)
def raster_cover_clear(ax, ay, bx, by, mask, clear, x0, y0, cell, lo, hi):
    """:func:`raster_cover`'s intervals, bit for bit, striding over uniform blocks of cells
    (``clear``: :func:`clearance` of ``mask``)."""
    return _walk(ax, ay, bx, by, mask, clear, x0, y0, cell, lo, hi, 1.0, np.inf)


@njit(cache=True)
def raster_cover_within_clear(ax, ay, bx, by, mask, clear, x0, y0, cell, lo, hi, rs, gap_max):
    """:func:`raster_cover_within`'s answer, bit for bit, striding over uniform blocks of
    cells (``clear``: :func:`clearance` of ``mask``)."""
    return _walk(ax, ay, bx, by, mask, clear, x0, y0, cell, lo, hi, rs, gap_max)


#: What the plain walks pass for ``clear``: no clearance, every cell walked.
_NO_CLEARANCE = np.zeros((0, 0), dtype=np.int32)
#: How far (in cells) a stride stays inside its uniform block: much more than
#: :data:`EDGE_EPS` and the rounding of points along a segment, so that every breakpoint it
#: skips touches only the block's cells.
STRIDE_MARGIN = 1e-6


@njit(cache=True)
def clearance(mask):
    """``(ny, nx)`` int32: per cell, the largest ``r`` such that every cell within Chebyshev
    distance ``r`` of it lies in the raster and has its value (0: a neighbour differs, or it
    is on the border). Exact chessboard distance transform, two passes over the 8-neighbours."""
    ny, nx = mask.shape
    big = ny + nx + 2
    d = np.empty((ny, nx), dtype=np.int32)
    for i in range(ny):
        for j in range(nx):
            v = mask[i, j] != 0
            edge = i == 0 or j == 0 or i == ny - 1 or j == nx - 1
            if not edge:
                for di in range(-1, 2):
                    for dj in range(-1, 2):
                        if (mask[i + di, j + dj] != 0) != v:
                            edge = True
            d[i, j] = 1 if edge else big
    for i in range(ny):
        for j in range(nx):
            best = d[i, j]
            if i > 0:
                best = min(best, d[i - 1, j] + 1)
                if j > 0:
                    best = min(best, d[i - 1, j - 1] + 1)
                if j < nx - 1:
                    best = min(best, d[i - 1, j + 1] + 1)
            if j > 0:
                best = min(best, d[i, j - 1] + 1)
            d[i, j] = best
    for i in range(ny - 1, -1, -1):
        for j in range(nx - 1, -1, -1):
            best = d[i, j]
            if i < ny - 1:
                best = min(best, d[i + 1, j] + 1)
                if j > 0:
                    best = min(best, d[i + 1, j - 1] + 1)
                if j < nx - 1:
                    best = min(best, d[i + 1, j + 1] + 1)
            if j < nx - 1:
                best = min(best, d[i, j + 1] + 1)
            d[i, j] = best
    for i in range(ny):
        for j in range(nx):
            d[i, j] -= 1
    return d


@njit(cache=True, inline="always")
def _walk(ax, ay, bx, by, mask, clear, x0, y0, cell, lo, hi, rs, gap_max):
    """The walk of :func:`raster_cover` (``gap_max`` ``inf``) and :func:`raster_cover_within`.

    With a clearance raster (``clear`` the mask's shape), where the piece ahead lies in a
    cell whose uniform block (its clearance ``r`` >= 1: the ``(2r + 1)`` squared cells
    around it, all of its value) the segment stays in for more than a crossing, the
    crossings inside the block (kept :data:`STRIDE_MARGIN` from its sides) are skipped in
    one step: the walk's state after them is the state the cell-by-cell walk reaches (the
    last skipped crossing's distance, computed by the same formula; a covered interval
    grown to it; the bound checked there), so the intervals are the same to the bit."""
    ny, nx = mask.shape
    use_clear = clear.shape[0] == ny and clear.shape[1] == nx and ny > 0
    dx = bx - ax
    dy = by - ay
    seg = math.sqrt(dx * dx + dy * dy)
    fax = (ax - x0) / cell
    fay = (ay - y0) / cell
    if seg == 0.0:
        if _covered_at(mask, fax, fay):
            lo[0] = 0.0
            hi[0] = 0.0
            return 1
        return 0
    fbx = (bx - x0) / cell
    fby = (by - y0) / cell
    # the grid lines crossed strictly between A and B, inside the raster, each way
    if dx > 0.0:
        kx = max(int(math.floor(fax)) + 1, 0)
        kx_end = min(int(math.ceil(fbx)) - 1, nx)
        sx = 1
    elif dx < 0.0:
        kx = min(int(math.ceil(fax)) - 1, nx)
        kx_end = max(int(math.floor(fbx)) + 1, 0)
        sx = -1
    else:
        kx, kx_end, sx = 0, -1, 1
    if dy > 0.0:
        ky = max(int(math.floor(fay)) + 1, 0)
        ky_end = min(int(math.ceil(fby)) - 1, ny)
        sy = 1
    elif dy < 0.0:
        ky = min(int(math.ceil(fay)) - 1, ny)
        ky_end = max(int(math.floor(fby)) + 1, 0)
        sy = -1
    else:
        ky, ky_end, sy = 0, -1, 1
    bound = gap_max < np.inf and _covered_at(mask, fbx, fby)
    n = 0
    prev = 0.0
    prev_cov = _covered_at(mask, fax, fay)
    if prev_cov:  # A itself: a zero-length interval, grown by the pieces after it
        lo[0] = 0.0
        hi[0] = 0.0
        n = 1
    dfx = fbx - fax
    dfy = fby - fay
    # the column (row) of a segment along no vertical (horizontal) line: fixed, or -1 when
    # it runs on a grid line
    cj_fix = int(math.floor(fax)) if abs(fax - round(fax)) > STRIDE_MARGIN else -1
    ci_fix = int(math.floor(fay)) if abs(fay - round(fay)) > STRIDE_MARGIN else -1
    while True:
        if use_clear:
            # the cell of the piece ahead
            cj = (kx - 1 if sx > 0 else kx) if dx != 0.0 else cj_fix
            ci = (ky - 1 if sy > 0 else ky) if dy != 0.0 else ci_fix
            r = clear[ci, cj] if 0 <= ci < ny and 0 <= cj < nx else 0
            if r >= 1:
                # where the segment comes within the margin of the block's sides
                t_safe = np.inf
                if dfx > 0.0:
                    t_safe = min(t_safe, (cj + r + 1 - STRIDE_MARGIN - fax) / dfx)
                elif dfx < 0.0:
                    t_safe = min(t_safe, (cj - r + STRIDE_MARGIN - fax) / dfx)
                if dfy > 0.0:
                    t_safe = min(t_safe, (ci + r + 1 - STRIDE_MARGIN - fay) / dfy)
                elif dfy < 0.0:
                    t_safe = min(t_safe, (ci - r + STRIDE_MARGIN - fay) / dfy)
                t_last = -1.0
                # the last vertical line crossed before then, by the walk's own formula
                if dx != 0.0 and sx * (kx_end - kx) >= 0:
                    if t_safe >= 1.0:
                        lx = kx_end
                    elif sx > 0:
                        lx = min(int(math.floor(fax + t_safe * dfx)), kx_end)
                    else:
                        lx = max(int(math.ceil(fax + t_safe * dfx)), kx_end)
                    while sx * (lx - kx) >= 0 and (x0 + lx * cell - ax) / dx >= 1.0:
                        lx -= sx
                    if sx * (lx - kx) >= 0:
                        t_last = max(t_last, (x0 + lx * cell - ax) / dx)
                        kx = lx + sx
                if dy != 0.0 and sy * (ky_end - ky) >= 0:
                    if t_safe >= 1.0:
                        ly = ky_end
                    elif sy > 0:
                        ly = min(int(math.floor(fay + t_safe * dfy)), ky_end)
                    else:
                        ly = max(int(math.ceil(fay + t_safe * dfy)), ky_end)
                    while sy * (ly - ky) >= 0 and (y0 + ly * cell - ay) / dy >= 1.0:
                        ly -= sy
                    if sy * (ly - ky) >= 0:
                        t_last = max(t_last, (y0 + ly * cell - ay) / dy)
                        ky = ly + sy
                if t_last >= 0.0:
                    s = t_last * seg
                    if s < prev:
                        s = prev
                    if mask[ci, cj]:
                        hi[n - 1] = s  # the piece ahead continues the open interval
                    elif bound and n > 0 and s > hi[n - 1] and (s - hi[n - 1]) * rs > gap_max:
                        return -1
                    prev = s
        # the next breakpoint: the nearer of the next vertical and horizontal line crossings
        tx = np.inf
        if sx * (kx_end - kx) >= 0 and dx != 0.0:
            tx = (x0 + kx * cell - ax) / dx
        ty = np.inf
        if sy * (ky_end - ky) >= 0 and dy != 0.0:
            ty = (y0 + ky * cell - ay) / dy
        t = min(tx, ty)
        if t >= 1.0 or t == np.inf:
            t = 1.0
            s = seg
        else:
            s = t * seg
        if t == tx:
            kx += sx
        if t == ty:
            ky += sy
        if s < prev:
            s = prev
        # the open piece (prev, s): its midpoint decides; then the breakpoint itself
        if s > prev:
            tm = 0.5 * (prev + s) / seg
            cov = _covered_at(mask, fax + tm * (fbx - fax), fay + tm * (fby - fay))
            if cov:
                if n > 0 and prev <= hi[n - 1] + MERGE_TOL_M:
                    hi[n - 1] = s
                else:
                    lo[n] = prev
                    hi[n] = s
                    n += 1
        tb = s / seg
        if t >= 1.0:
            bcov = _covered_at(mask, fbx, fby)
        else:
            bcov = _covered_at(mask, fax + tb * (fbx - fax), fay + tb * (fby - fay))
        if bcov and not (n > 0 and s <= hi[n - 1] + MERGE_TOL_M):
            lo[n] = s
            hi[n] = s
            n += 1
        if bound and n > 0 and s > hi[n - 1] and (s - hi[n - 1]) * rs > gap_max:
            return -1
        prev = s
        if t >= 1.0:
            break
    return n


def buffers(mask: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Scratch buffers for :func:`raster_cover` on ``mask``."""
    k = int(mask.shape[0] + mask.shape[1] + 8)
    return np.empty(k), np.empty(k)


@njit(cache=True)
def raster_profile(ax, ay, bx, by, mask, x0, y0, cell, lo, hi):
    """Outage profile of segment A->B on the mask: ``(length, prefix, max_gap, suffix,
    any_cover)``, as :func:`planning._kernels.segment_profile` on disks."""
    dx = bx - ax
    dy = by - ay
    seg = math.sqrt(dx * dx + dy * dy)
    return intervals_profile(seg, raster_cover(ax, ay, bx, by, mask, x0, y0, cell, lo, hi), lo, hi)


@njit(cache=True, nogil=True)
def grid_profiles(nx, ny, cell, offsets, mask, x0, y0, rcell):
    """Every grid step's outage profile ``(nx * ny, O, 4)`` on the mask (the layout of
    :class:`planning.grid.Grid`): grid nodes at ``(i cell, j cell)``, the mask's cells of
    ``rcell`` metres from ``(x0, y0)``."""
    n_off = offsets.shape[0]
    out = np.empty((nx * ny, n_off, 4))
    k_buf = mask.shape[0] + mask.shape[1] + 8
    lo = np.empty(k_buf)
    hi = np.empty(k_buf)
    for j in range(ny):
        for i in range(nx):
            k = j * nx + i
            for o in range(n_off):
                i2 = i + offsets[o, 0]
                j2 = j + offsets[o, 1]
                if i2 < 0 or i2 >= nx or j2 < 0 or j2 >= ny:
                    out[k, o, 0] = -1.0
                    continue
                ax, ay, bx, by = i * cell, j * cell, i2 * cell, j2 * cell
                _, pre, gap, suf, anyc = raster_profile(ax, ay, bx, by, mask, x0, y0, rcell, lo, hi)
                out[k, o, 0] = pre
                out[k, o, 1] = gap
                out[k, o, 2] = suf
                out[k, o, 3] = 1.0 if anyc else 0.0
    return out


@njit(cache=True)
def erode(mask, by_cells):
    """The mask shrunk by ``by_cells`` cells: a cell stays covered when every cell whose
    centre lies within ``by_cells`` of its centre is covered (outside the raster counts as
    uncovered)."""
    ny, nx = mask.shape
    out = np.zeros_like(mask)
    rr = int(math.ceil(by_cells))
    lim = by_cells * by_cells
    for i in range(ny):
        for j in range(nx):
            if not mask[i, j]:
                continue
            keep = True
            for di in range(-rr, rr + 1):
                if not keep:
                    break
                for dj in range(-rr, rr + 1):
                    if di * di + dj * dj > lim:
                        continue
                    a = i + di
                    b = j + dj
                    if a < 0 or a >= ny or b < 0 or b >= nx or not mask[a, b]:
                        keep = False
                        break
            if keep:
                out[i, j] = 1
    return out
