"""The searches of ``exact`` on a radio map (numba kernels, no state kept).

Nodes are points (``px, py``, node 0 the start, node 1 the finish, every other one covered);
an edge is any straight segment between two nodes within ``radius`` of each other, its
coverage walked on the mask (:func:`planning._raster_kernels.raster_cover`), its state carried
with the disk planners' own step rule (:func:`planning._steps.apply_profile`) and timed in the
forecast wind (:mod:`planning._wind`: a leg's cost and runs are its metres times its scales).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from planning._disk_index import clip_segment
from planning._heap import heap_pop, heap_push, heap_replace_top, new_heap
from planning._raster_heuristic import block_cells, hops_heuristic
from planning._raster_kernels import (
    _covered_at,
    raster_cover,
    raster_cover_clear,
    raster_cover_within_clear,
)
from planning._steps import NO_PAD, apply_profile, fill_step_profile
from planning._wind import leg_scale, min_scale, run_scale, scale_profile


@njit(cache=True)
def raster_step_profile(ax, ay, bx, by, mask, x0, y0, cell, lo, hi, out):
    """:func:`planning._steps.step_profile` of segment A->B on the mask (``out``: ``(8,)``)."""
    dx = bx - ax
    dy = by - ay
    seg = math.sqrt(dx * dx + dy * dy)
    fill_step_profile(seg, raster_cover(ax, ay, bx, by, mask, x0, y0, cell, lo, hi), lo, hi, out)


@njit(cache=True)
def _clear_step_profile(ax, ay, bx, by, mask, clear, x0, y0, cell, lo, hi, out):
    """:func:`raster_step_profile` by the striding walk (``clear``: the mask's clearance)."""
    dx = bx - ax
    dy = by - ay
    seg = math.sqrt(dx * dx + dy * dy)
    k = raster_cover_clear(ax, ay, bx, by, mask, clear, x0, y0, cell, lo, hi)
    fill_step_profile(seg, k, lo, hi, out)


@njit(cache=True)
def buckets(px, py, size):
    """A bucket grid of the points: ``(order, starts, nbx, nby, bx0, by0)``; bucket ``b`` holds
    ``order[starts[b]:starts[b + 1]]``."""
    n = px.shape[0]
    bx0 = px.min()
    by0 = py.min()
    nbx = int((px.max() - bx0) / size) + 1
    nby = int((py.max() - by0) / size) + 1
    key = np.empty(n, dtype=np.int64)
    for i in range(n):
        key[i] = int((py[i] - by0) / size) * nbx + int((px[i] - bx0) / size)
    order = np.argsort(key, kind="mergesort")
    starts = np.zeros(nbx * nby + 1, dtype=np.int64)
    for i in range(n):
        starts[key[i] + 1] += 1
    for b in range(nbx * nby):
        starts[b + 1] += starts[b]
    return order, starts, nbx, nby, bx0, by0


@njit(cache=True)
def _candidates(u, px, py, radius, order, starts, nbx, nby, bx0, by0, size, out):
    """The nodes within ``radius`` of node ``u`` (all nodes when ``radius`` is inf)."""
    n = px.shape[0]
    m = 0
    if radius == np.inf:
        for v in range(n):
            if v != u:
                out[m] = v
                m += 1
        return m
    r2 = radius * radius
    ix = int((px[u] - bx0) / size)
    iy = int((py[u] - by0) / size)
    reach = int(math.ceil(radius / size))
    for by in range(max(iy - reach, 0), min(iy + reach, nby - 1) + 1):
        for bx in range(max(ix - reach, 0), min(ix + reach, nbx - 1) + 1):
            b = by * nbx + bx
            for q in range(starts[b], starts[b + 1]):
                v = order[q]
                if v == u:
                    continue
                ddx = px[v] - px[u]
                ddy = py[v] - py[u]
                if ddx * ddx + ddy * ddy <= r2:
                    out[m] = v
                    m += 1
    return m


@njit(cache=True, inline="always")
def _leaves_uncovered(px, py, u, v, mask, x0, y0, cell):
    """Whether segment u->v leaves u into an uncovered cell and reaches v out of one (a
    hundredth of a cell from each end)."""
    dx = px[v] - px[u]
    dy = py[v] - py[u]
    n = math.sqrt(dx * dx + dy * dy)
    d = 0.01 * cell / n
    if _covered_at(mask, (px[u] + d * dx - x0) / cell, (py[u] + d * dy - y0) / cell):
        return False
    return not _covered_at(mask, (px[v] - d * dx - x0) / cell, (py[v] - d * dy - y0) / cell)


#: How near a grid corner (in cells, each axis) a node must be for :func:`corner_cells` to
#: read its four cells.
CORNER_TOL = 1e-7
#: :func:`_leaves_fast` reads the corner's cells for directions whose every component is
#: over this fraction of the length, squared (the point a hundredth of a cell along is then
#: a thousand times :data:`CORNER_TOL` off each grid line through the corner).
AXIS_FRAC2 = 1e-6


@njit(cache=True)
def corner_cells(px, py, mask, x0, y0, cell):
    """Per node ``(N,)`` int64: ``-1`` unless it lies within :data:`CORNER_TOL` cells of a
    grid corner, else its four cells' coverage as bits (bit ``a + 2 b`` the cell east of the
    corner when ``a`` is 1, west when 0, north when ``b`` is 1, south when 0; a cell off the
    raster uncovered)."""
    n = px.shape[0]
    ny, nx = mask.shape
    out = np.full(n, -1, dtype=np.int64)
    for w in range(n):
        fx = (px[w] - x0) / cell
        fy = (py[w] - y0) / cell
        jj = round(fx)
        ii = round(fy)
        if abs(fx - jj) > CORNER_TOL or abs(fy - ii) > CORNER_TOL:
            continue
        j = int(jj)
        i = int(ii)
        bits = 0
        for b in range(2):
            for a in range(2):
                ci = i - 1 + b
                cj = j - 1 + a
                if 0 <= ci < ny and 0 <= cj < nx and mask[ci, cj]:
                    bits |= 1 << (a + 2 * b)
        out[w] = bits
    return out


@njit(cache=True, inline="always")
def _leaves_fast(px, py, u, v, ddx, ddy, d2, quad, mask, x0, y0, cell):
    """:func:`_leaves_uncovered` of u->v (``ddx, ddy`` its components, ``d2`` its squared
    length), read off the ends' corner cells (``quad``: :func:`corner_cells`) where both
    ends are grid corners and the direction is off the axes (:data:`AXIS_FRAC2`): the point a
    hundredth of a cell from a corner lies strictly inside one of its four cells, the one
    the direction points into, so :func:`_covered_at` there reads that cell alone."""
    qu = quad[u]
    qv = quad[v]
    if qu >= 0 and qv >= 0 and ddx * ddx > AXIS_FRAC2 * d2 and ddy * ddy > AXIS_FRAC2 * d2:
        a = (1 if ddx > 0.0 else 0) + (2 if ddy > 0.0 else 0)
        return (qu >> a) & 1 == 0 and (qv >> (3 - a)) & 1 == 0
    return _leaves_uncovered(px, py, u, v, mask, x0, y0, cell)


#: The bucket size that makes :func:`buckets` one bucket (an infinite edge radius: every
#: pair is a candidate and the buckets are not read).
ONE_BUCKET = 1e300
#: The label store's first size (it doubles as labels are made, up to the label budget).
FIRST_LABELS = 1 << 12


@njit(cache=True)
def _new_labels(cap, n, m_r, cov0):
    """An empty label store with room for ``min(cap, FIRST_LABELS)`` labels on ``n`` nodes
    (:func:`_grow_labels` makes more), with label 0 at node 0 (the start: length 0, ``m_r``
    connected carried, covered ``cov0``): ``(l_node, l_d, l_c, l_run, l_cov, l_par,
    l_next, l_dead, head)``, ``head[v]`` the newest label at node ``v`` and ``l_next`` the
    older ones (``-1`` ends a list)."""
    cap = max(min(cap, FIRST_LABELS), 1)
    l_node = np.empty(cap, dtype=np.int64)
    l_d = np.empty(cap)
    l_c = np.empty(cap)
    l_run = np.empty(cap)
    l_cov = np.empty(cap, dtype=np.bool_)
    l_par = np.empty(cap, dtype=np.int64)
    l_next = np.empty(cap, dtype=np.int64)
    l_dead = np.zeros(cap, dtype=np.bool_)
    head = np.full(n, -1, dtype=np.int64)
    l_node[0] = 0
    l_d[0] = 0.0
    l_c[0] = m_r
    l_run[0] = 0.0
    l_cov[0] = cov0
    l_par[0] = -1
    l_next[0] = -1
    head[0] = 0
    return l_node, l_d, l_c, l_run, l_cov, l_par, l_next, l_dead, head


@njit(cache=True)
def _grow_f(a, size):
    """``a`` copied into a new float array of ``size`` entries."""
    b = np.empty(size, dtype=a.dtype)
    for i in range(a.shape[0]):
        b[i] = a[i]
    return b


@njit(cache=True)
def _grow_labels(cap, l_node, l_d, l_c, l_run, l_cov, l_par, l_next, l_dead, l_cur):
    """The label store (and the cursors) in arrays twice as large, at most ``cap``: the
    same labels, the new entries not yet labels (``l_dead`` False)."""
    size = min(2 * l_node.shape[0], cap)
    l_dead2 = np.zeros(size, dtype=np.bool_)
    for i in range(l_dead.shape[0]):
        l_dead2[i] = l_dead[i]
    return (
        _grow_f(l_node, size), _grow_f(l_d, size), _grow_f(l_c, size), _grow_f(l_run, size),
        _grow_f(l_cov, size), _grow_f(l_par, size), _grow_f(l_next, size), l_dead2,
        _grow_f(l_cur, size),
    )  # fmt: skip


#: The most covered components for which :func:`_search` applies the component-chain rule
#: (:func:`_chain_blocked`; its test walks the components, so it pays where they are few).
CHAIN_COMPONENTS = 64
#: The most corner pairs :func:`component_chains` compares (beyond, the boxes' distances).
CHAIN_WORK = 1 << 22


@njit(cache=True, inline="always")
def _corner_cells(lab, i, j):
    """Grid vertex ``(i, j)``'s covered cells among the four around it (``lab``: the
    components' labels, -1 uncovered) and the component of the last one: ``(count, c)``."""
    ny, nx = lab.shape
    cov = 0
    c = -1
    for a in range(i - 1, i + 1):
        for b in range(j - 1, j + 1):
            if 0 <= a < ny and 0 <= b < nx and lab[a, b] >= 0:
                cov += 1
                c = lab[a, b]
    return cov, c


@njit(cache=True)
def component_chains(mask, px, py, x0, y0, cell, max_k, reach, max_work):
    """What :func:`_chain_blocked` reads: ``(k, comp, box, gap)``, ``k`` the covered
    components (8-connected cells; 0 and empty arrays when over ``max_k``), ``comp`` ``(N,)``
    each node's component (-1 uncovered), ``box`` ``(k, 4)`` each component's cells' bounding
    box ``(x_lo, x_hi, y_lo, y_hi)`` (m) and ``gap`` ``(k, k)`` a lower bound of the distance
    between each two components' closed cells (m): their boxes' distance, or, for boxes
    within ``reach`` (m) of each other while the corner pairs compared stay within
    ``max_work``, the smallest over their boundary corners, which is the set distance (two
    unions of grid squares are nearest at a corner of one and a grid point of the other's
    edge, itself a corner)."""
    lab, k = components(mask)
    n = px.shape[0]
    if k > max_k:
        return 0, np.full(n, -1, dtype=np.int64), np.zeros((0, 4)), np.zeros((0, 0))
    comp = np.empty(n, dtype=np.int64)
    for v in range(n):
        comp[v] = point_component(lab, x0, y0, cell, px[v], py[v])
    ny, nx = lab.shape
    box = np.empty((k, 4))
    box[:, 0] = np.inf
    box[:, 1] = -np.inf
    box[:, 2] = np.inf
    box[:, 3] = -np.inf
    # boundary corners (touching a covered and an uncovered cell or the border), per component
    cnt = np.zeros(k, dtype=np.int64)
    for i in range(ny + 1):
        for j in range(nx + 1):
            cov, c = _corner_cells(lab, i, j)
            if 0 < cov < 4:
                cnt[c] += 1
    first = np.zeros(k + 1, dtype=np.int64)
    for c in range(k):
        first[c + 1] = first[c] + cnt[c]
    fill = first[:k].copy()
    cx = np.empty(first[k])
    cy = np.empty(first[k])
    for i in range(ny + 1):
        for j in range(nx + 1):
            cov, c = _corner_cells(lab, i, j)
            if 0 < cov < 4:
                x = x0 + j * cell
                y = y0 + i * cell
                cx[fill[c]] = x
                cy[fill[c]] = y
                fill[c] += 1
                box[c, 0] = min(box[c, 0], x)
                box[c, 1] = max(box[c, 1], x)
                box[c, 2] = min(box[c, 2], y)
                box[c, 3] = max(box[c, 3], y)
    # the boxes' distance, a lower bound; the corners' where the boxes are within ``reach``
    # and the pairs' corner products stay within ``max_work`` in all
    gap = np.zeros((k, k))
    work = 0
    for a in range(k):
        for b in range(a + 1, k):
            gx = max(box[b, 0] - box[a, 1], box[a, 0] - box[b, 1], 0.0)
            gy = max(box[b, 2] - box[a, 3], box[a, 2] - box[b, 3], 0.0)
            w = math.sqrt(gx * gx + gy * gy)
            pairs = (first[a + 1] - first[a]) * (first[b + 1] - first[b])
            if w <= reach and work + pairs <= max_work:
                work += pairs
                w2 = np.inf
                for q in range(first[a], first[a + 1]):
                    for r in range(first[b], first[b + 1]):
                        ddx = cx[q] - cx[r]
                        ddy = cy[q] - cy[r]
                        w2 = min(w2, ddx * ddx + ddy * ddy)
                w = max(w, math.sqrt(w2))
            gap[a, b] = w
            gap[b, a] = w
    return k, comp, box, gap


@njit(cache=True)
def _meets_box(ax, ay, bx, by, x_lo, x_hi, y_lo, y_hi):
    """Whether segment A->B meets the closed box."""
    t0, t1 = clip_segment(ax, ay, bx, by, x_lo, y_lo, x_hi, y_hi)
    return t0 <= t1


@njit(cache=True)
def _chain_blocked(u, v, px, py, comp, box, gap, rs, d_max, tol, seen, stack):
    """Whether edge u->v (both covered, in different components) is certain to hold an
    outage over ``d_max`` (times its run scale ``rs``) without walking it: its covered pieces
    lie in the components whose boxes it meets, two pieces of different components are
    apart by an uncovered stretch at least as long as their components' ``gap``, so a
    feasible edge has a chain of such components from u's to v's with every step's gap
    times ``rs`` at most ``d_max``; blocked when there is none (a search over the components
    the edge meets; ``tol`` (m) widens the boxes and shortens the gaps, ``seen`` and
    ``stack``: scratch ``(k,)``)."""
    k = box.shape[0]
    cu = comp[u]
    cv = comp[v]
    ax = px[u]
    ay = py[u]
    bx = px[v]
    by = py[v]
    for c in range(k):
        seen[c] = 1  # not met
        if _meets_box(ax, ay, bx, by, box[c, 0] - tol, box[c, 1] + tol, box[c, 2] - tol,
                      box[c, 3] + tol):  # fmt: skip
            seen[c] = 0  # met, not reached
    seen[cu] = 2
    stack[0] = cu
    top = 1
    lim = d_max + tol
    while top > 0:
        top -= 1
        a = stack[top]
        for b in range(k):
            if seen[b] == 0 and (gap[a, b] - tol) * rs <= lim:
                if b == cv:
                    return False
                seen[b] = 2
                stack[top] = b
                top += 1
    return True


@njit(cache=True)
def _edge_scales(px, py, u, v, mask, x0, y0, cell, gp, short):
    """Edge u->v's leg and run scales, or ``(inf, inf)`` when it is no edge of the graph:
    longer than ``short`` (m) without being an outage chord (see :func:`search`), or a leg
    the wind makes impossible."""
    ddx = px[v] - px[u]
    ddy = py[v] - py[u]
    long_edge = ddx * ddx + ddy * ddy > short * short and v != 1 and u != 0
    if long_edge and not _leaves_uncovered(px, py, u, v, mask, x0, y0, cell):
        return np.inf, np.inf
    sc = leg_scale(gp, ddx, ddy)
    rs = run_scale(gp, ddx, ddy)
    if sc == np.inf or rs == np.inf:
        return np.inf, np.inf
    return sc, rs


@njit(cache=True)
def _path(li, l_par, l_node):
    """The nodes from the first label to label ``li``, back through the parents."""
    k = 0
    j = li
    while j >= 0:
        k += 1
        j = l_par[j]
    path = np.empty(k, dtype=np.int64)
    j = li
    while j >= 0:
        k -= 1
        path[k] = l_node[j]
        j = l_par[j]
    return path


#: The most entries :func:`search`'s queue may hold (16 bytes each). The queue holds at most
#: one entry per label (its cursor's edge), so the label budget binds first; a caller may set
#: a smaller one.
QUEUE_ENTRIES = 1 << 26
#: The most steps :func:`search` may take in all its loops together (its work, see its
#: docstring): each popped entry, each label compared at a node, each candidate edge listed
#: and each grid line an edge's walk may cross counts one, so that whatever grows (labels at
#: a node, candidate edges, long walks) the search stops with a message.
WORK_STEPS = 1 << 29
#: The most queue entries :func:`search` may pop (each evaluates one edge). Every pop is also
#: a step of :data:`WORK_STEPS`, so by default this one never binds first; a caller may set
#: a smaller one.
EDGE_POPS = WORK_STEPS

#: what :func:`_add_label` says besides the new label's index
DOMINATED = -1
FULL = -2


@njit(cache=True)
def _add_label(
    v, nd, nc, nrun, ncov, parent, nl, cap, eps, eps_c,
    head, l_node, l_d, l_c, l_run, l_cov, l_par, l_next, l_dead,
):  # fmt: skip
    """Label ``nl`` at node ``v`` (length ``nd``, connected ``nc``, run ``nrun``, covered
    ``ncov``, from label ``parent``), unless a live label there dominates it to within
    ``eps`` of length and ``eps_c`` of connected length (``DOMINATED``) or the budget
    ``cap`` is spent (``FULL``); the labels it dominates exactly die and leave the
    node's list (``head``/``l_next`` link the live labels only, so a call walks the node's
    live labels, twice at most). ``(index or one of those two, labels walked)``."""
    walked = 0
    j = head[v]
    while j >= 0:
        walked += 1
        same = l_cov[j] == ncov and (ncov or l_run[j] <= nrun)
        if l_d[j] <= nd + eps and l_c[j] >= nc - eps_c - 1e-12 and same:
            return DOMINATED, walked
        j = l_next[j]
    prev = -1
    j = head[v]
    while j >= 0:
        walked += 1
        nxt = l_next[j]
        worse = ncov == l_cov[j] and (ncov or nrun <= l_run[j])
        if nd <= l_d[j] and nc >= l_c[j] and worse:
            l_dead[j] = True  # its queue entry is dropped when popped
            if prev < 0:
                head[v] = nxt
            else:
                l_next[prev] = nxt
        else:
            prev = j
        j = nxt
    if nl >= cap:
        return FULL, walked
    l_node[nl] = v
    l_d[nl] = nd
    l_c[nl] = nc
    l_run[nl] = nrun
    l_cov[nl] = ncov
    l_par[nl] = parent
    l_next[nl] = head[v]
    head[v] = nl
    return nl, walked


#: :func:`_stable_order` sorts runs of this many keys by insertion before merging them.
SORT_RUN = 16


@njit(cache=True)
def _stable_order(key, tie, k, out, buf):
    """The indices ``0..k-1`` in the order of ``(key, tie)`` (``key[:k]``, then ``tie[:k]``
    where the keys are equal; equal pairs in index order: with ``tie`` the indices, the
    order ``np.argsort(key[:k], kind="mergesort")`` gives): ``out[:k]`` (``buf``: scratch
    of ``k`` entries or more). Insertion sort of short runs, then merges, without
    allocating."""
    for i in range(k):
        out[i] = i
    for r0 in range(0, k, SORT_RUN):
        r1 = min(r0 + SORT_RUN, k)
        for i in range(r0 + 1, r1):
            a = out[i]
            ka = key[a]
            ta = tie[a]
            j = i - 1
            while j >= r0 and (key[out[j]] > ka or (key[out[j]] == ka and tie[out[j]] > ta)):
                out[j + 1] = out[j]
                j -= 1
            out[j + 1] = a
    src = out
    dst = buf
    w = SORT_RUN
    while w < k:
        for lo in range(0, k, 2 * w):
            mid = min(lo + w, k)
            hi = min(lo + 2 * w, k)
            i = lo
            j = mid
            o = lo
            while i < mid and j < hi:
                kj = key[src[j]]
                ki = key[src[i]]
                if kj < ki or (kj == ki and tie[src[j]] < tie[src[i]]):
                    dst[o] = src[j]
                    j += 1
                else:
                    dst[o] = src[i]
                    i += 1
                o += 1
            while i < mid:
                dst[o] = src[i]
                i += 1
                o += 1
            while j < hi:
                dst[o] = src[j]
                j += 1
                o += 1
        src, dst = dst, src
        w *= 2
    return src


@njit(cache=True)
def _walk_steps(ax, ay, bx, by, cell):
    """The most grid lines segment A->B crosses, plus two: a bound of its walk's steps."""
    return int(abs(bx - ax) / cell) + int(abs(by - ay) / cell) + 4


@njit(cache=True, inline="always")
def _dominated_at(v, nd, eps, best):
    """Whether a label at node ``v`` of cost about ``nd`` (its edge's cost known, its cells not
    walked) is dominated whatever the edge's profile: ``v`` is not the finish (so the new
    label is covered, or dropped), and a live covered label there has a saturated connected
    length (``m_r``: no new label carries more) and a cost within ``eps`` of ``nd``, by a
    margin above the rounding of ``nd`` (the label's cost is the same sum, formed after the
    walk): :func:`_add_label` would then return ``DOMINATED``. ``best``: per node, the least
    cost of such a label (:func:`_lower_best`)."""
    return v != 1 and best[v] <= nd + eps - 1e-9 * (1.0 + abs(nd))


#: The listing's buckets per edge radius (:func:`_list_grid`).
LIST_BUCKETS = 4


@njit(cache=True)
def _list_grid(px, py, radius):
    """The bucket size (m) and reach (buckets) of the search's listing: a quarter of the
    radius (:data:`LIST_BUCKETS`; a quarter of the nodes' span when every pair is a
    candidate), larger while there would be over ``4 N + 64`` buckets."""
    wx = px.max() - px.min()
    wy = py.max() - py.min()
    span = max(wx, wy, 1e-9)
    fs = (radius if radius < np.inf else span) / LIST_BUCKETS
    fs = max(fs, 1e-9)
    while (int(wx / fs) + 1) * (int(wy / fs) + 1) > 4 * px.shape[0] + 64:
        fs *= 2.0
    if radius < np.inf:
        return fs, int(math.ceil(radius / fs))
    return fs, int(wx / fs) + int(wy / fs) + 2


@njit(cache=True)
def _new_best(px, py, hh, f_starts, fnbx, fbx0, fby0, fs):
    """What :func:`_dominated_at` and the listing's bulk test read, before any label:
    ``(best, f_of, unl, bmax)``, ``best`` ``(N,)`` inf, ``f_of`` ``(N,)`` each node's
    bucket, ``unl`` per bucket its nodes that may be far nodes (not the start, a finite
    heuristic) and have no ``best`` yet, the finish counted for ever (never dominated), and
    ``bmax`` per bucket, once ``unl`` is 0, at least the largest ``best`` of those nodes."""
    n = px.shape[0]
    nb = f_starts.shape[0] - 1
    best = np.full(n, np.inf)
    f_of = np.empty(n, dtype=np.int64)
    unl = np.zeros(nb, dtype=np.int64)
    bmax = np.full(nb, -np.inf)
    for w in range(n):
        f_of[w] = int((py[w] - fby0) / fs) * fnbx + int((px[w] - fbx0) / fs)
        if w == 1 or (w != 0 and hh[w] < np.inf):
            unl[f_of[w]] += 1
    return best, f_of, unl, bmax


@njit(cache=True)
def _lower_best(v, nd, best, hh, f_of, unl, bmax, f_order, f_starts):
    """A saturated covered label of cost ``nd`` below ``best[v]`` made at ``v``: ``best[v]``
    becomes ``nd``; its bucket's ``unl`` counts it when it is the node's first, and the
    bucket's ``bmax`` is set when that was its last (later labels only lower ``best``, so
    ``bmax`` stays an upper bound). The start, the finish and the nodes of infinite
    heuristic are no far nodes: not counted."""
    first = best[v] == np.inf
    best[v] = nd
    if not first or v == 0 or v == 1 or hh[v] == np.inf:
        return
    b = f_of[v]
    unl[b] -= 1
    if unl[b] == 0:
        mx = -np.inf
        for q in range(f_starts[b], f_starts[b + 1]):
            w = f_order[q]
            if w != 0 and w != 1 and hh[w] < np.inf:
                mx = max(mx, best[w])
        bmax[b] = mx


@njit(cache=True)
def search_aids(px, py, mask, x0, y0, cell, d_max, gp):
    """What :func:`search` reads that the nodes ``(N,)``, the mask, the limit and the time
    rule fix, whatever the label budgets: ``(hh, k, comp, box, gap)``, ``hh`` ``(N,)``
    the A* heuristic (:func:`planning._raster_heuristic.hops_heuristic`) and the rest
    :func:`component_chains`'s. A caller planning again on the same nodes and limit may keep
    them (:func:`search_aided`)."""
    hh = hops_heuristic(px, py, mask, x0, y0, cell, d_max, gp, block_cells(cell, d_max, gp))
    # the bounds as int64, not two literals: the callers' type (one specialisation)
    max_k, max_work = np.int64(CHAIN_COMPONENTS), np.int64(CHAIN_WORK)
    kc, ncomp, cbox, cgap = component_chains(
        mask, px, py, x0, y0, cell, max_k, d_max / min_scale(gp), max_work
    )
    return hh, kc, ncomp, cbox, cgap


@njit(cache=True)
def search(
    px, py, mask, x0, y0, cell, cov0, d_max, m_r, gp, radius, eps, max_labels, short, clear,
    max_entries=QUEUE_ENTRIES, max_pops=EDGE_POPS, max_work=WORK_STEPS, tally=None, eps_c=0.0,
):  # fmt: skip
    """:func:`_search`'s ``(status, path, cost, labels, peak)``; ``tally``: ``None``, or an
    int64 array ``(4,)`` that receives its work's four counts (entries popped, labels
    walked, candidate edges listed, grid lines the walks may cross), whatever the status;
    ``eps_c``: the dominance slack on the connected length carried (m; 0: exact), besides
    ``eps`` on the length."""
    hh, kc, ncomp, cbox, cgap = search_aids(px, py, mask, x0, y0, cell, d_max, gp)
    return search_aided(
        px, py, mask, x0, y0, cell, cov0, d_max, m_r, gp, radius, eps, max_labels, short, clear,
        max_entries, max_pops, max_work, tally, eps_c, hh, kc, ncomp, cbox, cgap,
    )  # fmt: skip


@njit(cache=True)
def search_aided(
    px, py, mask, x0, y0, cell, cov0, d_max, m_r, gp, radius, eps, max_labels, short, clear,
    max_entries, max_pops, max_work, tally, eps_c, hh, kc, ncomp, cbox, cgap,
):  # fmt: skip
    """:func:`search` with :func:`search_aids`'s answers given (for the same nodes, mask,
    limit and time rule): the same answer, without their cost."""
    status, path, cost, nl, peak, pops, walked, listed, crossed = _search(
        px, py, mask, x0, y0, cell, cov0, d_max, m_r, gp, radius, eps, max_labels, short, clear,
        max_entries, max_pops, max_work, eps_c, hh, kc, ncomp, cbox, cgap,
    )  # fmt: skip
    if tally is not None:
        tally[0] = pops
        tally[1] = walked
        tally[2] = listed
        tally[3] = crossed
    return status, path, cost, nl, peak


@njit(cache=True)
def _search(
    px, py, mask, x0, y0, cell, cov0, d_max, m_r, gp, radius, eps, max_labels, short, clear,
    max_entries, max_pops, max_work, eps_c, hh, kc, ncomp, cbox, cgap,
):  # fmt: skip
    """Label-setting A* from node 0 to node 1, edges evaluated lazily from one queue entry
    per label: ``(status, path, cost, labels, peak)``, ``peak`` the most entries the queue
    held; the cells walked by the striding walk (``clear``: the mask's
    :func:`planning._raster_kernels.clearance`, the same intervals to the bit).

    An edge's cost is its metres times its leg scale, known without walking its cells, so a
    node's candidate edges are listed and sorted once, when a label of length ``D0`` first
    expands it, by the A* key a label there would give the edge's far node, ``cost + h(far)``;
    an edge into a node whose label already dominates any label the edge could make from a
    label of length ``D0`` or more (:func:`_dominated_at`) is left out. A later label
    at the node of length ``D0`` or more reads the same list; a shorter one (``h`` is not
    consistent, so a node's first label need not be its shortest) gets a list of its own,
    made at its length. Each label holds one queue entry, a cursor into its list keyed
    ``D + cost + h`` of the edge it points at; popping it evaluates that edge and moves the
    cursor on past the edges that make no label whatever the search does next (known
    useless, or dominated now: a dominated edge stays dominated), the entry going back keyed
    by the next edge (never smaller). Evaluating an edge walks its cells (once, cached for the
    other labels reading the list) and makes the new label, unless a label at the far node
    already dominates any label the edge could make (its cells are then not walked). Labels
    are created in key order, as :func:`search_eager` pops them (entries of equal key may come
    in another order), and the queue never holds more entries than labels.

    ``h`` is :func:`planning._raster_heuristic.hops_heuristic`: the straight line to the
    finish, or the hops through the blocks a path's points may lie in when that is longer
    (the way round a gap no run crosses); a node it finds cut off from the finish is no
    edge's far node.

    Edges longer than ``short`` (m) are outage chords only: they must leave their first node
    into an uncovered cell and reach the second out of one (a longer edge through coverage is
    the lattice's business; a bend inside coverage is never needed).

    Labels ``(D, c)`` per node, Pareto-optimal (``D`` the cost in metres at V, ``c`` the
    connected length carried, saturated at ``m_r``; one label per node when ``m_r`` is 0),
    ``eps`` the dominance slack (m). ``status``: 1 found, 0 no path, -1 label budget spent,
    -2 queue budget spent (more than ``max_entries`` entries waiting, 16 bytes each), -3
    edge budget spent (more than ``max_pops`` entries popped), -4 work budget spent (more
    than ``max_work`` steps in all).

    A list's candidates are read from buckets a quarter of the radius wide
    (:func:`_list_grid`), those beyond the radius not read, nor those whose every node has a
    label dominating any edge into it (``bmax`` within the margin of ``D0`` plus the box's
    distance at the fastest scale); the sort breaks equal keys by a candidate's place in
    the radius-wide buckets (``rank``), the order a scan of those buckets lists them in.

    The work counts every loop: one step per entry popped or edge passed over, per label
    walked at a node when a label is added (:func:`_add_label`: the node's live labels; a
    dominance test reads the node's best label, :func:`_dominated_at`), per candidate edge
    within the radius listed from the buckets read when a list is made and per grid line an
    edge's walk may cross
    (:func:`_walk_steps`); returned besides the answer: ``(status, path, cost, labels, peak,
    pops, walked, listed, crossed)``.
    """
    n = px.shape[0]
    size = radius if radius < np.inf else ONE_BUCKET
    order, starts, nbx, nby, bx0, by0 = buckets(px, py, max(size, 1e-9))
    c_seen = np.empty(kc, dtype=np.int64)
    c_stack = np.empty(kc, dtype=np.int64)
    c_tol = 1e-6 * cell
    quad = corner_cells(px, py, mask, x0, y0, cell)
    short2 = short * short
    rad2 = radius * radius
    # the candidates' order: their place in the buckets above (the tie-break of the sort)
    rank = np.empty(n, dtype=np.int64)
    for q in range(n):
        rank[order[q]] = q
    fs, freach = _list_grid(px, py, radius)
    f_order, f_starts, fnbx, fnby, fbx0, fby0 = buckets(px, py, fs)
    f_tol = 1e-9 * (fs + abs(fbx0) + abs(fby0) + (px.max() - fbx0) + (py.max() - fby0))
    r_tol = radius + f_tol
    ms_lo = min_scale(gp) * (1.0 - 1e-9)
    best, f_of, unl, bmax = _new_best(px, py, hh, f_starts, fnbx, fbx0, fby0, fs)
    cap = max_labels
    l_node, l_d, l_c, l_run, l_cov, l_par, l_next, l_dead, head = _new_labels(cap, n, m_r, cov0)
    # each label's cursor into the edge list it reads, and that list's end (indices into
    # the ``e_*`` arrays)
    l_cur = np.empty(l_node.shape[0], dtype=np.int64)
    l_end = np.empty(l_node.shape[0], dtype=np.int64)
    keys, vals = new_heap(1024)
    hn = 0
    peak = 0
    pops = 0
    walked = 0  # labels walked at a node
    none = np.empty(0, dtype=np.int64)
    listed = 0  # candidate edges listed
    crossed = 0  # grid lines the edges' walks may cross
    t_v = np.empty(n, dtype=np.int64)
    t_cost = np.empty(n)
    t_key = np.empty(n)
    t_tie = np.empty(n, dtype=np.int64)
    kb = mask.shape[0] + mask.shape[1] + 8
    lo = np.empty(kb)
    hi = np.empty(kb)
    prof = np.empty(8)
    # each node's newest list of candidate edges (``e_first``, ``e_count``): the far node,
    # the cost, the sort key (cost + h(far)) and the profile's slot (-1 not walked yet, -2
    # useless whatever the state); ``e_d``: the length of the label the list was made for
    # (it holds every edge a label of that length or more may need: see the docstring)
    e_first = np.full(n, -1, dtype=np.int64)
    e_count = np.zeros(n, dtype=np.int64)
    e_d = np.full(n, np.inf)
    s_ord = np.empty(n, dtype=np.int64)  # scratch of the sort of a node's edges
    s_buf = np.empty(n, dtype=np.int64)
    e_v = np.empty(1024, dtype=np.int64)
    e_cost = np.empty(1024)
    e_key = np.empty(1024)
    e_slot = np.empty(1024, dtype=np.int64)
    ne = 0
    p_rows = np.empty((1024, 8))
    npr = 0
    # int64 from the start (not the literal 1): numba types a call in the loop with the
    # first value it sees too, and would compile _add_label apart for Literal[int](1)
    nl = np.int64(1)
    li = np.int64(0)  # label 0 at the start, expanded at once (int64: see nl)
    while True:
        # a new label li: its node's list (made now when none holds every edge li may need),
        # and its first edge queued
        u = l_node[li]
        if l_d[li] < e_d[u]:
            ux = px[u]
            uy = py[u]
            d0 = l_d[li]
            m = 0
            k = 0
            iu = int((uy - fby0) / fs)
            ju = int((ux - fbx0) / fs)
            for by in range(max(iu - freach, 0), min(iu + freach, fnby - 1) + 1):
                ylo = fby0 + by * fs
                gy = max(ylo - uy, uy - (ylo + fs), 0.0)
                if gy > r_tol:
                    continue
                for bx in range(max(ju - freach, 0), min(ju + freach, fnbx - 1) + 1):
                    b = by * fnbx + bx
                    if f_starts[b] == f_starts[b + 1]:
                        continue
                    xlo = fbx0 + bx * fs
                    gx = max(xlo - ux, ux - (xlo + fs), 0.0)
                    g2 = gx * gx + gy * gy
                    if g2 > r_tol * r_tol:
                        continue  # the bucket lies beyond the radius
                    if unl[b] == 0:
                        # every node there that may be a far node has a saturated covered
                        # label of at most ``bmax``; no edge there costs under ``nd_lo``
                        g = max(math.sqrt(g2) - f_tol, 0.0) * (1.0 - 1e-9)
                        nd_lo = d0 + g * ms_lo
                        lim = nd_lo + eps - 1e-9 * (1.0 + nd_lo) - 1e-12 * (1.0 + nd_lo)
                        if bmax[b] <= lim:
                            continue  # every edge into the bucket is dominated
                    for q in range(f_starts[b], f_starts[b + 1]):
                        v = f_order[q]
                        if v == u:
                            continue
                        ddx = px[v] - ux
                        ddy = py[v] - uy
                        d2 = ddx * ddx + ddy * ddy
                        if d2 > rad2:
                            continue
                        m += 1
                        if v == 0 or hh[v] == np.inf:
                            continue  # the start, or a node no path leaves for the finish
                        if (
                            d2 > short2 and v != 1 and u != 0
                            and not _leaves_fast(px, py, u, v, ddx, ddy, d2, quad, mask, x0,
                                                 y0, cell)
                        ):  # fmt: skip
                            continue  # long, and no outage chord
                        sc = leg_scale(gp, ddx, ddy)
                        if sc == np.inf:
                            continue
                        cost = math.sqrt(d2) * sc
                        if _dominated_at(v, d0 + cost, eps, best):
                            continue  # a label there dominates whatever this node's labels bring
                        rs = run_scale(gp, ddx, ddy)
                        if rs == np.inf:
                            continue
                        if (
                            kc > 0 and ncomp[u] >= 0 and ncomp[v] >= 0 and ncomp[u] != ncomp[v]
                            and d2 * rs * rs > d_max * d_max
                            and cgap[ncomp[u], ncomp[v]] * rs > d_max
                        ):  # fmt: skip
                            crossed += kc  # the components' boxes the test reads
                            if _chain_blocked(
                                u, v, px, py, ncomp, cbox, cgap, rs, d_max, c_tol, c_seen,
                                c_stack,
                            ):  # fmt: skip
                                continue  # an outage over the limit whatever the state
                        t_v[k] = v
                        t_cost[k] = cost
                        t_key[k] = cost + hh[v]
                        t_tie[k] = rank[v]
                        k += 1
            listed += m
            if pops + walked + listed + crossed > max_work:
                return -4, none, np.inf, nl, peak, pops, walked, listed, crossed
            if ne + k > e_v.shape[0]:
                grow = max(2 * e_v.shape[0], ne + k)
                v2 = np.empty(grow, dtype=np.int64)
                c2 = np.empty(grow)
                k2 = np.empty(grow)
                s2 = np.empty(grow, dtype=np.int64)
                for q in range(ne):
                    v2[q] = e_v[q]
                    c2[q] = e_cost[q]
                    k2[q] = e_key[q]
                    s2[q] = e_slot[q]
                e_v = v2
                e_cost = c2
                e_key = k2
                e_slot = s2
            # int64: k's first value is the literal 0, a type of its own (as nl's above)
            srt = _stable_order(t_key, t_tie, np.int64(k), s_ord, s_buf)
            e_first[u] = ne
            e_d[u] = l_d[li]
            for q in range(k):
                a = srt[q]
                e_v[ne] = t_v[a]
                e_cost[ne] = t_cost[a]
                e_key[ne] = t_key[a]
                e_slot[ne] = -1
                ne += 1
            e_count[u] = k
        if e_count[u] > 0:
            if hn + 1 > max_entries:
                return -2, none, np.inf, nl, peak, pops, walked, listed, crossed
            l_cur[li] = e_first[u]
            l_end[li] = e_first[u] + e_count[u]
            keys, vals, hn = heap_push(keys, vals, hn, l_d[li] + e_key[e_first[u]], li)
            peak = max(peak, hn)
        # the next label: from the smallest entry whose edge is usable and whose label lives
        found = False
        while hn > 0:
            pops += 1
            if pops > max_pops:
                return -3, none, np.inf, nl, peak, pops, walked, listed, crossed
            if pops + walked + listed + crossed > max_work:
                return -4, none, np.inf, nl, peak, pops, walked, listed, crossed
            pl = vals[0]
            if l_dead[pl]:
                _, _, hn = heap_pop(keys, vals, hn)
                continue
            u = l_node[pl]
            e = l_cur[pl]
            # the label's edges after this one that make no label, whatever the search does
            # next (known useless, or dominated by a label at their far node now: it stays
            # dominated), passed over before the entry goes back keyed by the next edge
            f = e + 1
            while f < l_end[pl]:
                if e_slot[f] != -2 and not _dominated_at(e_v[f], l_d[pl] + e_cost[f], eps, best):
                    break
                f += 1
                pops += 1
                if pops > max_pops:
                    return -3, none, np.inf, nl, peak, pops, walked, listed, crossed
                if pops + walked + listed + crossed > max_work:
                    return -4, none, np.inf, nl, peak, pops, walked, listed, crossed
            if f < l_end[pl]:  # the label's next edge goes back in its place
                l_cur[pl] = f
                heap_replace_top(keys, vals, hn, l_d[pl] + e_key[f], pl)
            else:
                _, _, hn = heap_pop(keys, vals, hn)
            v = e_v[e]
            if e_slot[e] == -1 and _dominated_at(v, l_d[pl] + e_cost[e], eps, best):
                continue  # whatever its cells, its label would be dominated: not walked
            if e_slot[e] == -1:
                ddx = px[v] - px[u]
                ddy = py[v] - py[u]
                crossed += _walk_steps(px[u], py[u], px[v], py[v], cell)
                rs = run_scale(gp, ddx, ddy)
                k = raster_cover_within_clear(
                    px[u], py[u], px[v], py[v], mask, clear, x0, y0, cell, lo, hi, rs, d_max
                )
                if k >= 0:
                    fill_step_profile(math.sqrt(ddx * ddx + ddy * ddy), k, lo, hi, prof)
                    scale_profile(prof, leg_scale(gp, ddx, ddy), rs)
                if k < 0 or prof[5] > d_max or (prof[1] >= 2 and prof[4] < m_r):
                    e_slot[e] = -2  # a gap or an inner stretch breaks the limits whatever the state
                else:
                    if npr == p_rows.shape[0]:
                        r2 = np.empty((2 * npr, 8))
                        for a in range(npr):
                            for b in range(8):
                                r2[a, b] = p_rows[a, b]
                        p_rows = r2
                    for b in range(8):
                        p_rows[npr, b] = prof[b]
                    e_slot[e] = npr
                    npr += 1
            if e_slot[e] == -2:
                continue
            row = p_rows[e_slot[e]]
            ok, ncov, nc, nrun, _ = apply_profile(
                row, l_cov[pl], l_c[pl], l_run[pl], d_max, m_r, NO_PAD
            )
            if not ok:
                continue
            if v != 1 and not ncov:
                continue  # a bend off coverage: never needed (every node but the finish is covered)
            nd = l_d[pl] + row[0]
            if nl == l_node.shape[0] and nl < cap:
                l_node, l_d, l_c, l_run, l_cov, l_par, l_next, l_dead, l_cur = _grow_labels(
                    cap, l_node, l_d, l_c, l_run, l_cov, l_par, l_next, l_dead, l_cur
                )
                l_end = _grow_f(l_end, l_cur.shape[0])
            got, steps = _add_label(
                v, nd, nc, nrun, ncov, pl, nl, cap, eps, eps_c,
                head, l_node, l_d, l_c, l_run, l_cov, l_par, l_next, l_dead,
            )  # fmt: skip
            walked += steps
            if got == DOMINATED:
                continue
            if got == FULL:
                return -1, none, np.inf, nl, peak, pops, walked, listed, crossed
            li = nl
            nl += 1
            if ncov and nc >= m_r and nd < best[v]:
                _lower_best(v, nd, best, hh, f_of, unl, bmax, f_order, f_starts)
            found = True
            break
        if not found:
            return 0, none, np.inf, nl, peak, pops, walked, listed, crossed
        if l_node[li] == 1:
            return 1, _path(li, l_par, l_node), l_d[li], nl, peak, pops, walked, listed, crossed


@njit(cache=True)
def search_eager(
    px, py, mask, x0, y0, cell, cov0, d_max, m_r, gp, radius, eps, max_labels, short, hops=True
):  # fmt: skip
    """:func:`search` with every edge of a node profiled on its first expansion (the
    reference the lazy search is tested against): ``(status, path, cost, labels)``. Its A*
    heuristic: :func:`search`'s (``hops``, so that both make their labels in the same
    order), or the straight line to the finish at the fastest scale (an independent
    reference for that heuristic).

    Edges longer than ``short`` (m) are outage chords only: they must leave their first node
    into an uncovered cell and reach the second out of one (a longer edge through coverage is
    the lattice's business; a bend inside coverage is never needed).

    Labels ``(D, c)`` per node, Pareto-optimal (``D`` the cost in metres at V, ``c`` the
    connected length carried, saturated at ``m_r``; one label per node when ``m_r`` is 0),
    ``eps`` the dominance slack (m). ``status``: 1 found, 0 no path, -1 label budget spent.
    """
    n = px.shape[0]
    size = radius if radius < np.inf else ONE_BUCKET
    order, starts, nbx, nby, bx0, by0 = buckets(px, py, max(size, 1e-9))
    if hops:
        hh = hops_heuristic(px, py, mask, x0, y0, cell, d_max, gp, block_cells(cell, d_max, gp))
    else:
        ms = min_scale(gp)
        hh = np.empty(n)
        for v in range(n):
            hh[v] = math.hypot(px[1] - px[v], py[1] - py[v]) * ms
    cap = max_labels
    l_node, l_d, l_c, l_run, l_cov, l_par, l_next, l_dead, head = _new_labels(cap, n, m_r, cov0)
    keys, vals = new_heap(1024)
    hn = 0
    nl = np.int64(1)  # int64, not Literal[int](1), for _add_label (as in _search)
    keys, vals, hn = heap_push(keys, vals, hn, hh[0], 0)
    cand = np.empty(n, dtype=np.int64)
    kb = mask.shape[0] + mask.shape[1] + 8
    lo = np.empty(kb)
    hi = np.empty(kb)
    prof = np.empty(8)
    # each node's edges, profiled (and timed) on its first expansion, kept for its other labels
    e_first = np.full(n, -1, dtype=np.int64)
    e_count = np.zeros(n, dtype=np.int64)
    e_v = np.empty(1024, dtype=np.int64)
    e_p = np.empty((1024, 8))
    ne = 0
    while hn > 0:
        _, li, hn = heap_pop(keys, vals, hn)
        if l_dead[li]:
            continue
        u = l_node[li]
        if u == 1:
            return 1, _path(li, l_par, l_node), l_d[li], nl
        if e_first[u] < 0:
            m = _candidates(u, px, py, radius, order, starts, nbx, nby, bx0, by0, size, cand)
            if ne + m > e_v.shape[0]:
                grow = max(2 * e_v.shape[0], ne + m)
                v2 = np.empty(grow, dtype=np.int64)
                p2 = np.empty((grow, 8))
                v2[:ne] = e_v[:ne]
                p2[:ne] = e_p[:ne]
                e_v = v2
                e_p = p2
            e_first[u] = ne
            for q in range(m):
                v = cand[q]
                if v == 0 or hh[v] == np.inf:
                    continue
                sc, rs = _edge_scales(px, py, u, v, mask, x0, y0, cell, gp, short)
                if sc == np.inf:
                    continue
                raster_step_profile(px[u], py[u], px[v], py[v], mask, x0, y0, cell, lo, hi, prof)
                scale_profile(prof, sc, rs)
                if prof[5] > d_max or (prof[1] >= 2 and prof[4] < m_r):
                    continue  # a gap or an inner stretch breaks the limits whatever the state
                e_v[ne] = v
                e_p[ne] = prof
                ne += 1
            e_count[u] = ne - e_first[u]
        for q in range(e_first[u], e_first[u] + e_count[u]):
            v = e_v[q]
            row = e_p[q]  # not ``prof``: the scratch row the next first expansion writes
            ok, ncov, nc, nrun, _ = apply_profile(
                row, l_cov[li], l_c[li], l_run[li], d_max, m_r, NO_PAD
            )
            if not ok:
                continue
            if v != 1 and not ncov:
                continue  # a bend off coverage: never needed (every node but the finish is covered)
            nd = l_d[li] + row[0]
            if nl == l_node.shape[0] and nl < cap:
                l_node, l_d, l_c, l_run, l_cov, l_par, l_next, l_dead, _ = _grow_labels(
                    cap, l_node, l_d, l_c, l_run, l_cov, l_par, l_next, l_dead, l_par
                )
            got, _ = _add_label(
                v, nd, nc, nrun, ncov, li, nl, cap, eps, 0.0,
                head, l_node, l_d, l_c, l_run, l_cov, l_par, l_next, l_dead,
            )  # fmt: skip
            if got == DOMINATED:
                continue
            if got == FULL:
                return -1, np.empty(0, dtype=np.int64), np.inf, nl
            key = nd + hh[v]
            keys, vals, hn = heap_push(keys, vals, hn, key, nl)
            nl += 1
    return 0, np.empty(0, dtype=np.int64), np.inf, nl


@njit(cache=True)
def path_cost(px, py, mask, x0, y0, cell, cov0, d_max, m_r, gp, clear):
    """``(ok, cost)`` of the polyline ``(px, py)`` on the mask: whether every outage run fits
    ``d_max`` and every reconnection ``m_r`` (the stretch at the finish exempt), and its cost
    in metres at V (``clear``: the mask's clearance, for the striding walk)."""
    kb = mask.shape[0] + mask.shape[1] + 8
    lo = np.empty(kb)
    hi = np.empty(kb)
    prof = np.empty(8)
    cov = cov0
    c = m_r
    run = 0.0
    cost = 0.0
    for i in range(px.shape[0] - 1):
        ddx = px[i + 1] - px[i]
        ddy = py[i + 1] - py[i]
        sc = leg_scale(gp, ddx, ddy)
        rs = run_scale(gp, ddx, ddy)
        if sc == np.inf or rs == np.inf:
            return False, np.inf
        _clear_step_profile(
            px[i], py[i], px[i + 1], py[i + 1], mask, clear, x0, y0, cell, lo, hi, prof
        )
        scale_profile(prof, sc, rs)
        ok, cov, c, run, _ = apply_profile(prof, cov, c, run, d_max, m_r, NO_PAD)
        if not ok:
            return False, np.inf
        cost += prof[0]
    return True, cost


@njit(cache=True)
def components(mask):
    """8-connected components of the covered cells: ``(labels (ny, nx) int64, -1 where
    uncovered; count)`` (closed cells touching at a corner are connected)."""
    ny, nx = mask.shape
    lab = np.full((ny, nx), -1, dtype=np.int64)
    stack = np.empty(ny * nx, dtype=np.int64)
    k = 0
    for i0 in range(ny):
        for j0 in range(nx):
            if not mask[i0, j0] or lab[i0, j0] >= 0:
                continue
            lab[i0, j0] = k
            top = 0
            stack[top] = i0 * nx + j0
            top += 1
            while top > 0:
                top -= 1
                c = stack[top]
                i = c // nx
                j = c % nx
                for di in range(-1, 2):
                    for dj in range(-1, 2):
                        a = i + di
                        b = j + dj
                        if 0 <= a < ny and 0 <= b < nx and mask[a, b] and lab[a, b] < 0:
                            lab[a, b] = k
                            stack[top] = a * nx + b
                            top += 1
            k += 1
    return lab, k


@njit(cache=True)
def point_component(lab, x0, y0, cell, x, y):
    """The component of a covered cell the point touches, -1 if none."""
    ny, nx = lab.shape
    fx = (x - x0) / cell
    fy = (y - y0) / cell
    for i in range(int(math.floor(fy - 1e-9)), int(math.floor(fy + 1e-9)) + 1):
        for j in range(int(math.floor(fx - 1e-9)), int(math.floor(fx + 1e-9)) + 1):
            if 0 <= i < ny and 0 <= j < nx and lab[i, j] >= 0:
                return lab[i, j]
    return -1


@njit(cache=True)
def component_bottleneck(px, py, comp, k, gp, reach):
    """The smallest largest outage (metres at V) over chains of components from node 0's to
    node 1's (``comp``: each node's component, ``k`` of them; an uncovered start or finish its
    own), chords between nodes within ``reach`` of each other timed with the run scale;
    minimax Dijkstra over the components. ``inf`` when the chords within ``reach`` join none."""
    n = px.shape[0]
    w = np.full((k, k), np.inf)
    order, starts, nbx, nby, bx0, by0 = buckets(px, py, reach)
    cand = np.empty(n, dtype=np.int64)
    for u in range(n):
        m = _candidates(u, px, py, reach, order, starts, nbx, nby, bx0, by0, reach, cand)
        cu = comp[u]
        for q in range(m):
            v = cand[q]
            cv = comp[v]
            if cv == cu:
                continue
            ddx = px[v] - px[u]
            ddy = py[v] - py[u]
            d = math.sqrt(ddx * ddx + ddy * ddy) * run_scale(gp, ddx, ddy)
            if d < w[cu, cv]:
                w[cu, cv] = d
    best = np.full(k, np.inf)
    done = np.zeros(k, dtype=np.bool_)
    s = comp[0]
    f = comp[1]
    best[s] = 0.0
    for _ in range(k):
        u = -1
        bu = np.inf
        for c in range(k):
            if not done[c] and best[c] < bu:
                bu = best[c]
                u = c
        if u < 0:
            break
        if u == f:
            return bu
        done[u] = True
        for v in range(k):
            if not done[v] and w[u, v] < np.inf:
                nb = max(bu, w[u, v])
                if nb < best[v]:
                    best[v] = nb
    return best[f]
