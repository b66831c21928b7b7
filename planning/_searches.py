"""The label-setting searches of the exact planners (numba kernels, no state kept).

Built on the heap (:mod:`planning._heap`), the label store (:mod:`planning._labels`) and the
step logic (:mod:`planning._steps`):

* :func:`graph_search`: A* over a set of points, pairs within a radius (or a corridor of
  layers) the candidate edges, labels Pareto-optimal per point (``exact`` with ``tau_min``);
* :func:`shortest_path`: the same without ``tau_min``, one distance per point (``exact``'s
  graph and its polish);
* :func:`all_distances`: Dijkstra from one point without ``tau_min`` (the A* heuristic of the
  searches with ``tau_min``);
* :func:`grid_search_start` and :func:`grid_search_steps`: A* over the paper's grid and
  stencil (``grid-exact``), in budgets of labels so that the caller sees Ctrl-C.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from planning._disk_index import gather
from planning._heap import heap_pop, heap_push, new_heap
from planning._labels import add_label, any_shorter, new_labels, path_of, relax
from planning._steps import apply_profile, point_covered, step_profile, step_run
from planning._wind import leg_scale, min_scale, run_scale, scale_profile, timed_step_state
from scenarios.coverage import COVER_TOL_M


@njit(cache=True, inline="always")
def _near(index, ax, ay, bx, by):
    """The disks near segment A->B (a superset of those it meets): ``(cx, cy, r)`` views."""
    n = gather(index, ax, ay, bx, by)
    return index.gx[:n], index.gy[:n], index.gr[:n]


@njit(cache=True)
def _point_grid(px, py, cell):
    """Points filed by cell of ``cell`` metres: ``(x0, y0, cell, nx, ny, start, items)``."""
    n = px.shape[0]
    x0 = px.min()
    y0 = py.min()
    nx = int((px.max() - x0) / cell) + 1
    ny = int((py.max() - y0) / cell) + 1
    start = np.zeros(nx * ny + 1, dtype=np.int64)
    for v in range(n):
        start[int((py[v] - y0) / cell) * nx + int((px[v] - x0) / cell) + 1] += 1
    for c in range(nx * ny):
        start[c + 1] += start[c]
    fill = start[:-1].copy()
    items = np.empty(n, dtype=np.int64)
    for v in range(n):
        c = int((py[v] - y0) / cell) * nx + int((px[v] - x0) / cell)
        items[fill[c]] = v
        fill[c] += 1
    return x0, y0, cell, nx, ny, start, items


@njit(cache=True, inline="always")
def _candidates(u, px, py, layer, lstart, max_skip, radius, grid, out):
    """The candidate ends of edges from ``u`` into ``out``; returns their number. A corridor
    (``layer[u] >= 0``: the points of the next ``max_skip`` layers), the points within
    ``radius`` (finite), or every point, in index order except for the radius."""
    n = px.shape[0]
    m = 0
    if layer[u] >= 0:
        lo_ = lstart[min(layer[u] + 1, lstart.shape[0] - 1)]
        hi_ = lstart[min(layer[u] + max_skip + 1, lstart.shape[0] - 1)]
        for v in range(lo_, hi_):
            out[m] = v
            m += 1
        return m
    if radius == np.inf:
        for v in range(n):
            out[m] = v
            m += 1
        return m
    x0, y0, cell, nx, ny, start, items = grid
    iu = int((px[u] - x0) / cell)
    ju = int((py[u] - y0) / cell)
    r2 = radius * radius
    for j in range(max(ju - 1, 0), min(ju + 2, ny)):
        for i in range(max(iu - 1, 0), min(iu + 2, nx)):
            c = j * nx + i
            for q in range(start[c], start[c + 1]):
                v = items[q]
                if (px[v] - px[u]) ** 2 + (py[v] - py[u]) ** 2 <= r2:
                    out[m] = v
                    m += 1
    return m


@njit(cache=True, inline="always")
def _open_from(nxt, q):
    """The first point numbered ``q`` or more that is not settled (``nxt``: a forest of
    skips, ``nxt[v] == v`` for a point not settled, ``nxt[v] > v`` for a settled one, and
    ``nxt[n] == n``), compressing the skips walked on the way."""
    root = q
    while nxt[root] != root:
        root = nxt[root]
    while nxt[q] != root:
        k = nxt[q]
        nxt[q] = root
        q = k
    return root


@njit(cache=True, inline="always")
def _open_candidates(u, px, py, radius, grid, nxt, out):
    """:func:`_candidates` within a finite ``radius`` on points numbered in the order of the
    ``grid``'s cells (:func:`_cell_order`: each cell a run of consecutive numbers), leaving
    out the settled points (:func:`_open_from`'s skips): the same candidates in the same
    order but the settled ones, whose edges the search never evaluates."""
    x0, y0, cell, nx, ny, start, items = grid
    iu = int((px[u] - x0) / cell)
    ju = int((py[u] - y0) / cell)
    r2 = radius * radius
    m = 0
    for j in range(max(ju - 1, 0), min(ju + 2, ny)):
        for i in range(max(iu - 1, 0), min(iu + 2, nx)):
            c = j * nx + i
            end = start[c + 1]
            v = _open_from(nxt, start[c])
            while v < end:
                if (px[v] - px[u]) ** 2 + (py[v] - py[u]) ** 2 <= r2:
                    out[m] = v
                    m += 1
                v = _open_from(nxt, v + 1)
    return m


@njit(cache=True, inline="always")
def _layer_starts(layer):
    """``lstart[L]``: the first index whose layer is at least ``L`` (layers sorted; empty
    when there are no layers)."""
    n = layer.shape[0]
    if n == 0 or layer[0] < 0:
        return np.zeros(1, dtype=np.int64)
    top = layer[n - 1]
    lstart = np.full(top + 2, n, dtype=np.int64)
    for v in range(n - 1, -1, -1):
        lstart[layer[v]] = v
    for q in range(top, -1, -1):
        lstart[q] = min(lstart[q], lstart[q + 1])
    return lstart


@njit(cache=True, inline="always")
def _holds(cx, cy, r, x, y):
    """Whether disk ``(cx, cy, r)`` holds the point with room to spare for rounding (half the
    coverage tolerance): the coverage kernel then covers any segment between two such points
    from end to end."""
    rr = r + 0.5 * COVER_TOL_M
    return r > 0.0 and (x - cx) ** 2 + (y - cy) ** 2 <= rr * rr


@njit(cache=True, inline="always")
def _exit(cx, cy, r, x, y, ux, uy):
    """How far the ray from ``(x, y)`` along the unit ``(ux, uy)`` stays in the disk ``(cx,
    cy, r + COVER_TOL_M / 2)`` that holds the point (:func:`_holds`): ``0`` when it leaves at
    once."""
    rr = r + 0.5 * COVER_TOL_M
    px = x - cx
    py = y - cy
    b = px * ux + py * uy
    disc = b * b - (px * px + py * py - rr * rr)
    if disc <= 0.0:
        return 0.0
    return max(-b + math.sqrt(disc), 0.0)


@njit(cache=True, inline="always")
def _homes_bridge(home, u, v, px, py, geo, reach):
    """Whether the disks holding ``u`` and ``v`` (:func:`_points`' ``home``) cover segment
    u->v but for at most ``reach`` metres less a micrometre: its stretch from ``u`` inside
    ``u``'s disk and its stretch to ``v`` inside ``v``'s (each a single interval, the disks
    being convex) leave at most that much uncovered, so no outage run along it is longer,
    whatever other disks cover. Both disks lie inside the coverage kernel's (a radius larger
    by half its tolerance), and the micrometre's margin over its rounding makes the kernel
    accept every segment this accepts; ``v`` is then covered with no open run."""
    if home[u, 2] < 0.0 or home[v, 2] < 0.0 or geo <= 0.0:
        return False
    ux = (px[v] - px[u]) / geo
    uy = (py[v] - py[u]) / geo
    tu = _exit(home[u, 0], home[u, 1], home[u, 2], px[u], py[u], ux, uy)
    tv = _exit(home[v, 0], home[v, 1], home[v, 2], px[v], py[v], -ux, -uy)
    return geo - tu - tv <= reach - 1e-6


@njit(cache=True, inline="always")
def _quick_cost_ok(gp):
    """Whether :func:`_surely_longer` applies to the time rule ``gp``: in the wind with ``V``
    the airspeed and the wind at most 0.9 of it (a ground speed of at least a tenth of ``V``,
    so the two formulas of a leg's cost agree far within their margin)."""
    return (
        gp.shape[0] > 0
        and gp[4] != 0.0
        and gp[5] <= 0.0
        and (math.hypot(gp[1], gp[2]) <= 0.9 * gp[3])
    )


@njit(cache=True, inline="always")
def _surely_longer(gp, dx, dy, du, hv, best_v, bound):
    """Whether the leg ``(dx, dy)`` from a point at ``du`` surely fails the search's test
    ``du + cost + hv > bound or best_v <= du + cost``, its cost in metres at V from the wind
    triangle in one square root and one division, ``V |d|^2 / (w.d + sqrt(V^2 |d|^2 -
    (w x d)^2))`` (:func:`_quick_cost_ok`), lowered by a relative ``1e-9`` (far above the
    rounding of either formula): where this says so, :func:`planning._wind.leg_scale`'s cost
    fails the test too, so skipping the leg changes nothing the search decides."""
    g2 = dx * dx + dy * dy
    cr = gp[1] * dy - gp[2] * dx
    disc = gp[3] * gp[3] * g2 - cr * cr
    if not disc > 0.0:
        return False
    den = gp[1] * dx + gp[2] * dy + math.sqrt(disc)
    if not den > 0.0:
        return False
    low = du + gp[0] * g2 / den * (1.0 - 1e-9)
    return best_v <= low or low + hv > bound


#: Direction bins of :func:`_gap_table` (each 360 / FIRST_GAP_BINS degrees).
FIRST_GAP_BINS = 128
#: :func:`_gap_table` looks at most this many index cells either side of the point (a
#: longer reach, as with a limit of hours, builds no table: the kernel decides every edge).
FIRST_GAP_CELLS = 4
#: A settled point's gap table is built once this many of its edges needed the kernel
#: (a table costs about as much as a dozen kernel calls; most points need only a few).
FIRST_GAP_AFTER = 8
#: How many disks may hold a point for :func:`_gap_table` to describe it (more: no table).
FIRST_GAP_HOLDERS = 4


@njit(cache=True, inline="always")
def _bin_of(dx, dy):
    """The direction bin of ``(dx, dy)`` (:data:`FIRST_GAP_BINS` bins over ``[-pi, pi]``)."""
    b = int((math.atan2(dy, dx) + math.pi) * (FIRST_GAP_BINS / (2.0 * math.pi)))
    return min(max(b, 0), FIRST_GAP_BINS - 1)


@njit(cache=True)
def _gap_table(index, x, y, reach, lb, holders):
    """What a ray from ``(x, y)`` can meet within ``reach`` metres, for refusing edges without
    the coverage kernel: the disks holding the point (at most :data:`FIRST_GAP_HOLDERS`, their
    ``(cx, cy, r)`` into ``holders``, shape ``(FIRST_GAP_HOLDERS, 3)``) and, per direction
    bin, a lower bound ``lb`` (shape ``(FIRST_GAP_BINS,)``) on how far along any ray in it
    another disk begins (each disk's angular extent seen from the point, widened for
    rounding; ``reach`` where none is nearer). The coverage kernel's radius
    (``r + COVER_TOL_M``) is used throughout, and each bound lowered by a millimetre, so the
    kernel covers nothing the table does not. Returns the number of holders, ``-1`` when
    there are more (no table)."""
    cx, cy, r, x0, y0, cell, nx, ny, start, items, stamp, gx, gy, gr = index
    if not reach <= FIRST_GAP_CELLS * cell:
        return -1
    for b in range(FIRST_GAP_BINS):
        lb[b] = reach - 1e-3
    # clamped as floats first: a point far outside the index's cells must not overflow
    i0 = int(math.floor(min(max((x - reach - x0) / cell, 0.0), nx - 1.0)))
    i1 = int(math.floor(min(max((x + reach - x0) / cell, 0.0), nx - 1.0)))
    j0 = int(math.floor(min(max((y - reach - y0) / cell, 0.0), ny - 1.0)))
    j1 = int(math.floor(min(max((y + reach - y0) / cell, 0.0), ny - 1.0)))
    kq = stamp.shape[0] - 1
    stamp[kq] += 1
    qid = stamp[kq]
    nh = 0
    scale = FIRST_GAP_BINS / (2.0 * math.pi)
    for j in range(j0, j1 + 1):
        for i in range(i0, i1 + 1):
            c = j * nx + i
            for q in range(start[c], start[c + 1]):
                d = items[q]
                if stamp[d] == qid or r[d] <= 0.0:
                    continue
                stamp[d] = qid
                rr = r[d] + COVER_TOL_M
                ox = cx[d] - x
                oy = cy[d] - y
                dist = math.hypot(ox, oy)
                if dist <= rr + 1e-6:  # holds the point (or nearly: see _first_gap_refuses)
                    if nh == FIRST_GAP_HOLDERS:
                        return -1
                    holders[nh, 0] = cx[d]
                    holders[nh, 1] = cy[d]
                    holders[nh, 2] = r[d]
                    nh += 1
                    continue
                near = dist - rr - 1e-3
                if near >= reach:
                    continue
                phi = math.atan2(oy, ox)
                half = math.asin(rr / dist) + 1e-7
                b0 = int(math.floor((phi - half + math.pi) * scale))
                b1 = int(math.floor((phi + half + math.pi) * scale))
                for b in range(b0, b1 + 1):
                    k = b % FIRST_GAP_BINS
                    if near < lb[k]:
                        lb[k] = near
    return nh


@njit(cache=True, inline="always")
def _first_gap_refuses(lb, holders, nh, ax, ay, dx, dy, geo, reach):
    """Whether segment A->(A + (dx, dy)) (length ``geo``) has an uncovered stretch longer
    than ``reach`` (plus a micrometre) right after the disks holding A: from where the last
    of them ends along it (:func:`_exit`, at the kernel's radius) to where
    :func:`_gap_table`'s bound says any other disk can begin (or the segment's end). Such a
    segment is one the coverage kernel refuses, whatever the state it starts in."""
    if not geo > 0.0:
        return False
    ux = dx / geo
    uy = dy / geo
    t0 = 0.0
    for k in range(nh):
        # a disk 10 um larger: holds every touch of the kernel's disk near the point
        t0 = max(t0, _exit(holders[k, 0], holders[k, 1], holders[k, 2] + 1e-5, ax, ay, ux, uy))
    far = min(lb[_bin_of(dx, dy)], geo)
    return far - t0 > reach + 1e-6


@njit(cache=True, inline="always")
def _points(px, py, finish, index, h_in):
    """Per point: the A* heuristic (``h_in`` when it has a value a point, else the
    straight-line distance to ``finish``), whether it is covered, and a disk holding it
    (``(x, y, r)``, ``r < 0``: none; a segment whose ends lie in one disk is covered all along,
    the disk being convex); with the coverage kernel's scratch buffers:
    ``(h, cov, home, lo, hi)``."""
    n = px.shape[0]
    kk = index.cx.shape[0]
    lo = np.empty(max(kk, 1))
    hi = np.empty(max(kk, 1))
    h = np.empty(n)
    cov = np.zeros(n, dtype=np.bool_)
    home = np.full((n, 3), -1.0)
    for v in range(n):
        if h_in.shape[0] == n:
            h[v] = h_in[v]
        else:
            h[v] = math.sqrt((px[v] - px[finish]) ** 2 + (py[v] - py[finish]) ** 2)
        cx, cy, r = _near(index, px[v], py[v], px[v], py[v])
        cov[v] = point_covered(px[v], py[v], cx, cy, r, lo, hi)
        for k in range(cx.shape[0]):
            if _holds(cx[k], cy[k], r[k], px[v], py[v]):
                home[v, 0] = cx[k]
                home[v, 1] = cy[k]
                home[v, 2] = r[k]
                break
    return h, cov, home, lo, hi


@njit(cache=True, inline="always")
def _wind_heuristic(px, py, finish, gp, h):
    """In the wind (``gp`` not empty): replace the straight-line distances ``h`` to
    ``finish`` with that line's own cost in metres at V, a consistent lower bound on any
    path's (the cost of the straight leg is a norm of its displacement, so it obeys the
    triangle inequality). In still air ``h`` is left as it is."""
    if gp.shape[0] == 0:
        return
    for v in range(px.shape[0]):
        dx = px[finish] - px[v]
        dy = py[finish] - py[v]
        h[v] = h[v] * leg_scale(gp, dx, dy)


@njit(cache=True, nogil=True)
def graph_search(
    px,
    py,
    layer,
    max_skip,
    start,
    finish,
    index,
    radius,
    d_max,
    m_r,
    pad_ok,
    eps,
    max_labels,
    h_in,
    bound,
    gp,
):
    """Shortest feasible polyline from ``start`` to ``finish`` through points ``(px, py)``.

    Candidate edges (:func:`_candidates`): every pair within ``radius`` metres of each other
    (``inf``: every pair) when ``layer[u] < 0``, or only pairs with ``1 <= layer[v] - layer[u]
    <= max_skip`` (a corridor; layers sorted by index). Coverage comes from the disks of the
    spatial ``index`` (:mod:`planning._disk_index`) near each segment. A* with the heuristic
    ``h_in`` (shape ``(N,)``, a consistent lower bound on the distance to the finish, ``inf``
    where the finish cannot be reached) or, when ``h_in`` has another length, the
    straight-line distance. Labels are Pareto-optimal ``(D, c, run)`` per point. Labels whose
    length plus heuristic exceeds ``bound`` (m) are not kept: a path is returned only when
    one is no longer than ``bound`` (``inf``: any). ``gp``: the time rule
    (:mod:`planning._wind`); in the wind every length (costs, runs, stretches, ``bound``,
    the heuristic) is in metres at V.

    * ``m_r = 0``: intermediate points are covered, so one label per point survives and the
      search is Dijkstra's; edges are evaluated lazily, once, from the settled end.
    * ``m_r > 0``: a point's outgoing edges are profiled (:func:`step_profile`) the first
      time one of its labels leaves the heap, and kept for its later labels. With ``pad_ok``
      a too-short connected stretch may be padded at a point (see :func:`apply_profile`).
      ``eps > 0`` (m) prunes labels within ``eps`` of an existing one (epsilon-dominance):
      the result is then within about ``eps`` per point of the optimum on the graph.

    Returns ``(path, pads, length, labels, edges)``: the point indices of the path (empty
    when there is none, or when more than ``max_labels`` labels were needed), the padding
    (m) to insert at each path point before leaving it, the length (m, padding included),
    the number of labels created and of edges evaluated.
    """
    n = px.shape[0]
    h, cov, _, lo, hi = _points(px, py, finish, index, h_in)
    if h_in.shape[0] != n:
        _wind_heuristic(px, py, finish, gp, h)
    lstart = _layer_starts(layer)
    grid = _point_grid(px, py, radius if radius < np.inf else 1.0 + px.max() - px.min())
    cand = np.empty(n, dtype=np.int64)
    lab = new_labels(4 * n + 16)
    head = np.full(n, -1, dtype=np.int64)
    settled = np.zeros(n, dtype=np.bool_)
    slack = m_r if pad_ok and m_r > 0.0 else -1.0
    hk, hv = new_heap(4 * n + 16)
    single = m_r <= 0.0
    # edge cache (m_r > 0)
    e_first = np.full(n, -1, dtype=np.int64)
    e_count = np.zeros(n, dtype=np.int64)
    e_to = np.empty(16, dtype=np.int64)
    e_p = np.empty((16, 8))
    ne = 0
    prof = np.empty(8)
    # int64, not the literals 0 and -1 (numba would compile add_label apart for them)
    zero, no_prev = np.int64(0), np.int64(-1)
    lab, nl = add_label(lab, head, zero, start, no_prev, 0.0, cov[start], m_r, 0.0, 0.0)
    hk, hv, hn = heap_push(hk, hv, 0, h[start], 0)
    edges = 0
    while hn > 0:
        _, li, hn = heap_pop(hk, hv, hn)
        if not lab[li].alive:
            continue
        u = lab[li].node
        if u == finish:
            path, pads = path_of(lab, li)
            return path, pads, lab[li].d, nl, edges
        if single:
            if settled[u]:
                continue
            settled[u] = True
        du = lab[li].d
        ucov = lab[li].cov
        uc = lab[li].c
        urun = lab[li].run
        nc_ = _candidates(u, px, py, layer, lstart, max_skip, radius, grid, cand)
        if not single and e_first[u] < 0:
            # profile u's edges once
            if ne + nc_ >= e_to.shape[0]:
                m = 2 * (ne + nc_)
                et2 = np.empty(m, dtype=np.int64)
                et2[:ne] = e_to[:ne]
                e_to = et2
                ep2 = np.empty((m, 8))
                ep2[:ne] = e_p[:ne]
                e_p = ep2
            e_first[u] = ne
            for q in range(nc_):
                v = cand[q]
                if v in (u, start):
                    continue
                edges += 1
                sc = leg_scale(gp, px[v] - px[u], py[v] - py[u])
                rs = run_scale(gp, px[v] - px[u], py[v] - py[u])
                if rs == np.inf:
                    continue
                cx, cy, r = _near(index, px[u], py[u], px[v], py[v])
                step_profile(px[u], py[u], px[v], py[v], cx, cy, r, lo, hi, prof)
                scale_profile(prof, sc, rs)
                if prof[2] > d_max or prof[5] > d_max or prof[7] > d_max or prof[4] < m_r:
                    continue
                e_to[ne] = v
                e_p[ne] = prof
                ne += 1
            e_count[u] = ne - e_first[u]
        if not single:
            for q in range(e_first[u], e_first[u] + e_count[u]):
                v = e_to[q]
                nd = du + e_p[q, 0]
                ok, ncov, nc, nrun, npad = apply_profile(e_p[q], ucov, uc, urun, d_max, m_r, pad_ok)
                if not ok or h[v] == np.inf:
                    continue
                nd += npad
                if nd + h[v] > bound:
                    continue
                lab, nl, ins = relax(lab, head, nl, v, nd, ncov, nc, nrun, npad, li, slack, eps)
                if ins:
                    hk, hv, hn = heap_push(hk, hv, hn, nd + h[v], nl - 1)
            if nl >= max_labels:
                return np.empty(0, dtype=np.int64), np.zeros(0), np.inf, nl, edges
            continue
        for q in range(nc_):
            v = cand[q]
            if v in (u, start) or settled[v]:
                continue
            sc = leg_scale(gp, px[v] - px[u], py[v] - py[u])
            if sc == np.inf:
                continue
            geo = math.sqrt((px[v] - px[u]) ** 2 + (py[v] - py[u]) ** 2)
            dist = geo * sc
            nd = du + dist
            if nd + h[v] > bound or any_shorter(lab, head, v, nd):
                continue
            edges += 1
            rs = (
                sc
                if gp.shape[0] == 0 or gp[5] <= 0.0
                else run_scale(gp, px[v] - px[u], py[v] - py[u])
            )
            if rs == np.inf:
                continue
            if geo * rs <= d_max and (ucov or urun == 0.0) and (cov[v] or v == finish):
                ok, ncov, nc, nrun = True, cov[v], 0.0, 0.0
            else:
                cx, cy, r = _near(index, px[u], py[u], px[v], py[v])
                ok, ncov, nc, nrun, _ = timed_step_state(
                    px[u], py[u], px[v], py[v], cx, cy, r, lo, hi, ucov, uc, urun, d_max, m_r, rs
                )
            if not ok:
                continue
            lab, nl, ins = relax(lab, head, nl, v, nd, ncov, nc, nrun, 0.0, li, slack, 0.0)
            if ins:
                hk, hv, hn = heap_push(hk, hv, hn, nd + h[v], nl - 1)
        if nl >= max_labels:
            return np.empty(0, dtype=np.int64), np.zeros(0), np.inf, nl, edges
    return np.empty(0, dtype=np.int64), np.zeros(0), np.inf, nl, edges


@njit(cache=True, nogil=True)
def shortest_path(px, py, layer, max_skip, start, finish, index, radius, d_max, bound, gp):
    """:func:`graph_search` without ``tau_min`` (``m_r = 0``), where one label per point is
    exact: A* on the straight-line distance to ``finish`` with a distance and a predecessor
    per point (a kernel of its own, so commands that never plan with ``tau_min`` never compile
    the label store). Same candidate edges, coverage, ``bound``, time rule ``gp`` and
    visiting order as :func:`graph_search`. Returns ``(path, length, labels, edges)``
    (``labels``: how often a point's distance was set).

    With a finite ``radius`` and no layers the points are searched renumbered in the order
    of the candidate grid's cells (:func:`_cell_order`), so that the candidates of a point,
    and their coordinates, heuristic and distances, lie side by side in memory; the
    renumbering keeps every point's order within its cell, so the candidates are tried in
    the same order and the search decides exactly what it decides on the points as given."""
    grid = _point_grid(px, py, radius if radius < np.inf else 1.0 + px.max() - px.min())
    # one boolean (not a constant per call: numba would compile a kernel for each literal)
    renumber = not (radius == np.inf or np.any(layer >= 0))
    if not renumber:  # candidates in index order: as numbered
        return _shortest_path(
            px, py, layer, max_skip, start, finish, index, radius, d_max, bound, gp, grid, renumber
        )
    order, grid_q = _cell_order(grid)
    pos = np.empty(order.shape[0], dtype=np.int64)
    pos[order] = np.arange(order.shape[0])
    path, length, labels, edges = _shortest_path(
        px[order],
        py[order],
        layer,
        max_skip,
        pos[start],
        pos[finish],
        index,
        radius,
        d_max,
        bound,
        gp,
        grid_q,
        renumber,
    )
    return order[path], length, labels, edges


@njit(cache=True, inline="always")
def _cell_order(grid):
    """The points in the order of :func:`_point_grid`'s cells (within a cell, their own
    order) and the grid of the points renumbered so: ``(order, grid)``, ``order[q]`` the
    point numbered ``q``; each cell then holds a run of consecutive numbers."""
    x0, y0, cell, nx, ny, start, items = grid
    return items, (x0, y0, cell, nx, ny, start, np.arange(items.shape[0]))


@njit(cache=True, nogil=True)
def _shortest_path(
    px, py, layer, max_skip, start, finish, index, radius, d_max, bound, gp, grid, skip=False
):
    """:func:`shortest_path` on the points as numbered, with their candidate ``grid``
    (:func:`_point_grid`). ``skip``: the points are numbered in the grid's cell order
    (:func:`_cell_order`) and the candidate scan skips the settled ones
    (:func:`_open_candidates`), deciding exactly what the plain scan decides."""
    n = px.shape[0]
    h, cov, home, lo, hi = _points(px, py, finish, index, np.zeros(0))
    _wind_heuristic(px, py, finish, gp, h)
    lstart = _layer_starts(layer)
    cand = np.empty(n, dtype=np.int64)
    best = np.full(n, np.inf)
    prev = np.full(n, -1, dtype=np.int64)
    at_cov = cov.copy()
    at_run = np.zeros(n)
    settled = np.zeros(n, dtype=np.bool_)
    nxt = np.arange(n + 1)  # the skips over settled points (used with ``skip``)
    hk, hv = new_heap(4 * n + 16)
    best[start] = 0.0
    hk, hv, hn = heap_push(hk, hv, 0, h[start], start)
    labels = 1
    edges = 0
    quick = _quick_cost_ok(gp)
    # per settled point, what rays from it meet (refusing edges without the coverage kernel)
    g_reach = d_max / min_scale(gp) + index.cell
    g_lb = np.empty(FIRST_GAP_BINS)
    g_hold = np.empty((FIRST_GAP_HOLDERS, 3))
    while hn > 0:
        key, u, hn = heap_pop(hk, hv, hn)
        if settled[u] or key != best[u] + h[u]:
            continue  # settled, or a stale entry (the point's distance fell since)
        if u == finish:
            cnt = 0
            k = u
            while k >= 0:
                cnt += 1
                k = prev[k]
            path = np.empty(cnt, dtype=np.int64)
            k = u
            for q in range(cnt - 1, -1, -1):
                path[q] = k
                k = prev[k]
            return path, best[u], labels, edges
        settled[u] = True
        du = best[u]
        ucov = at_cov[u]
        urun = at_run[u]
        g_n = -2  # the point's gap table: not built yet
        g_k = 0  # the point's edges that needed more than the shortcuts
        if skip:
            nxt[u] = u + 1
            m = _open_candidates(u, px, py, radius, grid, nxt, cand)
        else:
            m = _candidates(u, px, py, layer, lstart, max_skip, radius, grid, cand)
        for q in range(m):
            v = cand[q]
            if v in (u, start) or settled[v]:
                continue
            if quick and _surely_longer(gp, px[v] - px[u], py[v] - py[u], du, h[v], best[v], bound):
                continue
            sc = leg_scale(gp, px[v] - px[u], py[v] - py[u])
            if sc == np.inf:
                continue
            geo = math.sqrt((px[v] - px[u]) ** 2 + (py[v] - py[u]) ** 2)
            dist = geo * sc
            nd = du + dist
            if nd + h[v] > bound or best[v] <= nd:
                continue
            edges += 1
            rs = (
                sc
                if gp.shape[0] == 0 or gp[5] <= 0.0
                else run_scale(gp, px[v] - px[u], py[v] - py[u])
            )
            if rs == np.inf:
                continue
            if geo * rs <= d_max and (ucov or urun == 0.0) and (cov[v] or v == finish):
                ok, ncov, nrun = True, cov[v], 0.0
            elif (
                home[u, 2] >= 0.0 and _holds(home[u, 0], home[u, 1], home[u, 2], px[v], py[v])
            ) or (ucov and _homes_bridge(home, u, v, px, py, geo, d_max / rs)):
                ok, ncov, nrun = True, True, 0.0
            else:
                g_k += 1
                if g_n == -2 and g_k > FIRST_GAP_AFTER:
                    g_n = _gap_table(index, px[u], py[u], g_reach, g_lb, g_hold)
                if g_n >= 0 and _first_gap_refuses(
                    g_lb, g_hold, g_n, px[u], py[u], px[v] - px[u], py[v] - py[u], geo, d_max / rs
                ):
                    continue
                cx, cy, r = _near(index, px[u], py[u], px[v], py[v])
                ok, ncov, _, nrun, _ = timed_step_state(
                    px[u], py[u], px[v], py[v], cx, cy, r, lo, hi, ucov, 0.0, urun, d_max, 0.0, rs
                )
            if not ok:
                continue
            best[v] = nd
            prev[v] = u
            at_cov[v] = ncov
            at_run[v] = nrun
            labels += 1
            hk, hv, hn = heap_push(hk, hv, hn, nd + h[v], v)
    return np.empty(0, dtype=np.int64), np.inf, labels, edges


@njit(cache=True, nogil=True)
def all_distances(px, py, source, index, radius, d_max, gp):
    """Shortest feasible distance (m) from ``source`` to every point without ``tau_min``, over
    the edges :func:`graph_search` considers with ``radius`` (Dijkstra, edges evaluated
    lazily; ``inf`` where unreachable). Segments are feasible in both directions alike, so
    this is also the distance *to* ``source``: a consistent A* heuristic for searches with
    ``tau_min`` on the same edges, which only add constraints and padding. In the wind
    (``gp``) each edge is costed in metres at V in the direction flown towards ``source``."""
    n = px.shape[0]
    kk = index.cx.shape[0]
    lo = np.empty(max(kk, 1))
    hi = np.empty(max(kk, 1))
    dist = np.full(n, np.inf)
    done = np.zeros(n, dtype=np.bool_)
    dist[source] = 0.0
    cx, cy, r = _near(index, px[source], py[source], px[source], py[source])
    cov_src = point_covered(px[source], py[source], cx, cy, r, lo, hi)
    layer = np.full(n, -1, dtype=np.int64)
    lstart = np.zeros(1, dtype=np.int64)
    grid = _point_grid(px, py, radius if radius < np.inf else 1.0 + px.max() - px.min())
    cand = np.empty(n, dtype=np.int64)
    hk, hv = new_heap(n + 16)
    hk, hv, hn = heap_push(hk, hv, 0, 0.0, source)
    while hn > 0:
        best, u, hn = heap_pop(hk, hv, hn)
        if done[u]:
            continue
        done[u] = True
        cu = True if u != source else cov_src
        m = _candidates(u, px, py, layer, lstart, 0, radius, grid, cand)
        for q in range(m):
            v = cand[q]
            if done[v]:
                continue
            sc = leg_scale(gp, px[u] - px[v], py[u] - py[v])
            if sc == np.inf:
                continue
            geo = math.sqrt((px[v] - px[u]) ** 2 + (py[v] - py[u]) ** 2)
            dd = geo * sc
            if best + dd >= dist[v]:
                continue
            rs = (
                sc
                if gp.shape[0] == 0 or gp[5] <= 0.0
                else run_scale(gp, px[u] - px[v], py[u] - py[v])
            )
            if rs == np.inf:
                continue
            if geo * rs > d_max:
                cx, cy, r = _near(index, px[u], py[u], px[v], py[v])
                ok, _, _, _, _ = timed_step_state(
                    px[u], py[u], px[v], py[v], cx, cy, r, lo, hi, cu, 0.0, 0.0, d_max, 0.0, rs
                )
                if not ok:
                    continue
            dist[v] = best + dd
            hk, hv, hn = heap_push(hk, hv, hn, dist[v], v)
    return dist


@njit(cache=True)
def grid_search_start(nx, cell, n, gs, gf, init_cov, init_c, init_run):
    """The state of a :func:`grid_search_steps` search of ``n`` nodes before its first step:
    the start label at ``gs`` (state ``init_*``) on the heap. ``(lab, head, count, hk, hv,
    hn, nl)``; ``count[v]``: the labels ever made at node ``v`` (the length of its list)."""
    lab = new_labels(4 * n + 16)
    head = np.full(n, -1, dtype=np.int64)
    count = np.zeros(n, dtype=np.int64)
    hk, hv = new_heap(4 * n + 16)
    # int64, not the literals 0 and -1 (numba would compile add_label apart for them)
    zero, no_prev = np.int64(0), np.int64(-1)
    lab, nl = add_label(lab, head, zero, gs, no_prev, 0.0, init_cov, init_c, init_run, 0.0)
    count[gs] = 1
    h0 = cell * math.sqrt((gs % nx - gf % nx) ** 2 + (gs // nx - gf // nx) ** 2)
    hk, hv, hn = heap_push(hk, hv, 0, h0, 0)
    return lab, head, count, hk, hv, hn, nl


@njit(cache=True)
def grid_search_steps(
    nx,
    cell,
    offsets,
    step,
    profile,
    gf,
    fx,
    fy,
    cx,
    cy,
    r,
    d_max,
    m_r,
    max_labels,
    state,
    max_pops,
    max_work,
    gp,
):
    """At most ``max_pops`` steps of the exact shortest walk on the grid to node ``gf`` then
    to ``(fx, fy)``, from the state :func:`grid_search_start` made (or the last call left):
    the search returns to its caller every ``max_pops`` labels, or once it made ``max_work``
    label comparisons, so that a long one can be interrupted (Ctrl-C, SIGTERM are seen
    between calls) and resumed where it was, and a work budget holds exactly: where the
    search stops does not depend on how the calls were sized.

    Labels are Pareto-optimal per node. With ``m_r = 0`` a label is ``(D, I)`` and steps use
    the grid's precomputed ``profile`` with the paper-dp step rule (:func:`step_run`), so any
    walk paper-dp accepts is a walk this search considers. With ``m_r > 0`` a label is
    ``(D, cov, c, run)`` carried with :func:`step_state`. A* on the distance to ``gf``.

    The attachment from ``gf`` to the finish point is checked when a label leaves the heap at
    ``gf``. ``gp``: the time rule (:mod:`planning._wind`): in the wind each move's length
    and profile are times its direction's scale (metres at V), and the heuristic is the
    distance to ``gf`` times the smallest scale. Returns ``(status, nodes, length_to_gf,
    pops, work, state)``, ``state`` (the search to resume: ``(lab, head, count, hk, hv,
    hn, nl)``) as :func:`grid_search_start` returns it; ``pops``: the labels taken off the
    heap in this call, ``work`` the label comparisons its dominance tests made (each walks
    the node's list: ``count[v]`` per test, the measure of the search's time). ``status``: 1 found
    (``nodes`` the walk), 0 no walk, -1 over ``max_labels``, 2 not done yet (call again with
    the state returned; ``nodes`` empty unless found).
    """
    lab, head, count, hk, hv, hn, nl = state
    n = profile.shape[0]
    ny = n // nx
    n_off = offsets.shape[0]
    lo = np.empty(max(cx.shape[0], 1))
    hi = np.empty(max(cx.shape[0], 1))
    gfi = gf % nx
    gfj = gf // nx
    tau = m_r > 0.0
    none = np.empty(0, dtype=np.int64)
    o_sc = np.ones(n_off)
    o_rs = np.ones(n_off)
    for o in range(n_off):
        o_sc[o] = leg_scale(gp, offsets[o, 0], offsets[o, 1])
        o_rs[o] = run_scale(gp, offsets[o, 0], offsets[o, 1])
    h_sc = min_scale(gp)
    pops = 0
    work = 0
    while hn > 0:
        if pops == max_pops or work >= max_work:
            return 2, none, np.inf, pops, work, (lab, head, count, hk, hv, hn, nl)
        pops += 1
        _, li, hn = heap_pop(hk, hv, hn)
        if not lab[li].alive:
            continue
        u = lab[li].node
        ui = u % nx
        uj = u // nx
        ucov = lab[li].cov
        uc = lab[li].c
        urun = lab[li].run
        if u == gf:
            sf = run_scale(gp, fx - ui * cell, fy - uj * cell)
            ok, _, _, _, _ = timed_step_state(
                ui * cell, uj * cell, fx, fy, cx, cy, r, lo, hi, ucov, uc, urun, d_max, m_r, sf
            )
            ok = ok and sf < np.inf
            if ok:
                path, _ = path_of(lab, li)
                return 1, path, lab[li].d, pops, work, (lab, head, count, hk, hv, hn, nl)
        du = lab[li].d
        for o in range(n_off):
            vi = ui + offsets[o, 0]
            vj = uj + offsets[o, 1]
            if vi < 0 or vi >= nx or vj < 0 or vj >= ny:
                continue
            v = vj * nx + vi
            sc = o_sc[o]
            rs = o_rs[o]
            if rs == np.inf:
                continue
            nd = du + step[o] * sc
            if tau:
                ok, ncov, nc, nrun, _ = timed_step_state(
                    ui * cell,
                    uj * cell,
                    vi * cell,
                    vj * cell,
                    cx,
                    cy,
                    r,
                    lo,
                    hi,
                    ucov,
                    uc,
                    urun,
                    d_max,
                    m_r,
                    rs,
                )
                if not ok:
                    continue
            else:
                p = profile[u, o]
                nrun = step_run(urun, step[o] * rs, p[0] * rs, p[1] * rs, p[2] * rs, p[3], d_max)
                if nrun < 0.0:
                    continue
                ncov = nrun == 0.0
                nc = 0.0
            work += count[v] + 1
            lab, nl, ins = relax(lab, head, nl, v, nd, ncov, nc, nrun, 0.0, li, -1.0, 0.0)
            if not ins:
                continue
            count[v] += 1
            if nl > max_labels:
                return -1, none, np.inf, pops, work, (lab, head, count, hk, hv, hn, nl - 1)
            h = cell * math.sqrt((vi - gfi) ** 2 + (vj - gfj) ** 2) * h_sc
            hk, hv, hn = heap_push(hk, hv, hn, nd + h, nl - 1)
    return 0, none, np.inf, pops, work, (lab, head, count, hk, hv, hn, nl)
