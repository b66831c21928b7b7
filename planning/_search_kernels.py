"""Hot kernels (numba) of the exact planners: an array-backed heap, the outage/reconnect
transition of one straight step, and the label-setting searches built on them.

A *state* at a point of a path is ``(in_cover, c, run)``:

* ``in_cover``: the point is covered;
* ``c``: connected length (metres) of the current connected stretch, saturated at ``m_r``
  (``tau_min`` as a length). A stretch that does not follow an outage is exempt from
  ``tau_min`` and starts saturated. With ``m_r = 0`` every ``c`` is 0;
* ``run``: when uncovered, the length of the outage run so far (0 when covered).

All coverage comes from :func:`planning._kernels.segment_cover`, the checker's own kernel.
The tests here are strict (``run <= d_max``, ``c >= m_r`` with no slack) while the checker
allows ``1e-6`` m, so a path the planners accept always passes the checker.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from planning._kernels import segment_cover

# ---------------------------------------------------------------------------------------------
# an array-backed binary min-heap of (key, value)


@njit(cache=True)
def heap_push(keys, vals, n, key, val):
    """Push ``(key, val)`` onto the heap of size ``n`` (capacity must exceed ``n``); returns
    the new size."""
    i = n
    keys[i] = key
    vals[i] = val
    while i > 0:
        p = (i - 1) >> 1
        if keys[p] <= keys[i]:
            break
        keys[p], keys[i] = keys[i], keys[p]
        vals[p], vals[i] = vals[i], vals[p]
        i = p
    return n + 1


@njit(cache=True)
def heap_pop(keys, vals, n):
    """Pop the smallest key from a heap of size ``n >= 1``: ``(key, val, new_size)``."""
    key = keys[0]
    val = vals[0]
    n -= 1
    if n > 0:
        keys[0] = keys[n]
        vals[0] = vals[n]
        i = 0
        while True:
            a = 2 * i + 1
            if a >= n:
                break
            b = a + 1
            m = b if b < n and keys[b] < keys[a] else a
            if keys[m] >= keys[i]:
                break
            keys[m], keys[i] = keys[i], keys[m]
            vals[m], vals[i] = vals[i], vals[m]
            i = m
    return key, val, n


@njit(cache=True)
def grow_f(a, n):
    out = np.empty(n, dtype=a.dtype)
    out[: a.shape[0]] = a
    return out


@njit(cache=True)
def grow_i(a, n):
    out = np.empty(n, dtype=a.dtype)
    out[: a.shape[0]] = a
    return out


@njit(cache=True)
def grow_b(a, n):
    out = np.zeros(n, dtype=a.dtype)
    out[: a.shape[0]] = a
    return out


# ---------------------------------------------------------------------------------------------
# one straight step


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


@njit(cache=True)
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
    n = segment_cover(ax, ay, bx, by, cx, cy, r, lo, hi)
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


# ---------------------------------------------------------------------------------------------
# label setting over a set of points (the continuous planner's graph)


@njit(cache=True)
def _relax(
    v,
    nd,
    ncov,
    nc,
    nrun,
    npad,
    li,
    key,
    slack,
    eps,
    l_node,
    l_prev,
    l_next,
    l_d,
    l_c,
    l_run,
    l_cov,
    l_alive,
    l_pad,
    head,
    nl,
    hk,
    hv,
    hn,
):
    """Insert label ``(nd, ncov, nc, nrun)`` at ``v`` unless dominated; drop the labels it
    dominates. ``slack``: with padding, a covered label ``(D, c)`` also dominates every
    covered label longer than ``D + slack - c`` (``slack`` = ``m_r``; negative disables).
    ``eps`` (m) relaxes the test for the new label (epsilon-dominance; 0 for exact).
    Capacity for one more label and heap entry must be there. Returns ``(nl, hn)``."""
    k = head[v]
    while k >= 0:
        if (
            l_alive[k]
            and l_cov[k] == ncov
            and (
                (l_d[k] <= nd + eps and l_c[k] >= nc - eps and l_run[k] <= nrun + eps)
                or (ncov and slack >= 0.0 and l_d[k] + slack - l_c[k] <= nd + eps)
            )
        ):
            return nl, hn
        k = l_next[k]
    k = head[v]
    while k >= 0:
        if (
            l_alive[k]
            and l_cov[k] == ncov
            and (
                (nd <= l_d[k] and nc >= l_c[k] and nrun <= l_run[k])
                or (ncov and slack >= 0.0 and nd + slack - nc <= l_d[k])
            )
        ):
            l_alive[k] = False
        k = l_next[k]
    l_node[nl] = v
    l_prev[nl] = li
    l_next[nl] = head[v]
    head[v] = nl
    l_d[nl] = nd
    l_c[nl] = nc
    l_run[nl] = nrun
    l_cov[nl] = ncov
    l_alive[nl] = True
    l_pad[nl] = npad
    hn = heap_push(hk, hv, hn, key, nl)
    return nl + 1, hn


@njit(cache=True)
def graph_search(
    px, py, layer, max_skip, start, finish, cx, cy, r, d_max, m_r, pad_ok, eps, max_labels, h_in
):
    """Shortest feasible polyline from ``start`` to ``finish`` through points ``(px, py)``.

    Every pair of points is a candidate edge (``layer[u] < 0``), or only pairs with
    ``1 <= layer[v] - layer[u] <= max_skip`` (a corridor). A* with the heuristic ``h_in``
    (shape ``(N,)``, a consistent lower bound on the distance to the finish, ``inf`` where the
    finish cannot be reached) or, when ``h_in`` has another length, the straight-line
    distance. Labels are Pareto-optimal ``(D, c, run)`` per point.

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
    lo = np.empty(max(cx.shape[0], 1))
    hi = np.empty(max(cx.shape[0], 1))
    fx = px[finish]
    fy = py[finish]
    h = np.empty(n)
    cov = np.zeros(n, dtype=np.bool_)
    for v in range(n):
        if h_in.shape[0] == n:
            h[v] = h_in[v]
        else:
            h[v] = math.sqrt((px[v] - fx) ** 2 + (py[v] - fy) ** 2)
        cov[v] = point_covered(px[v], py[v], cx, cy, r, lo, hi)
    cap = 4 * n + 16
    l_node = np.empty(cap, dtype=np.int64)
    l_prev = np.empty(cap, dtype=np.int64)
    l_next = np.empty(cap, dtype=np.int64)
    l_d = np.empty(cap)
    l_c = np.empty(cap)
    l_run = np.empty(cap)
    l_cov = np.zeros(cap, dtype=np.bool_)
    l_alive = np.zeros(cap, dtype=np.bool_)
    l_pad = np.zeros(cap)
    head = np.full(n, -1, dtype=np.int64)
    settled = np.zeros(n, dtype=np.bool_)
    slack = m_r if pad_ok and m_r > 0.0 else -1.0
    hk = np.empty(cap)
    hv = np.empty(cap, dtype=np.int64)
    single = m_r <= 0.0
    # edge cache (m_r > 0)
    e_first = np.full(n, -1, dtype=np.int64)
    e_count = np.zeros(n, dtype=np.int64)
    e_to = np.empty(16 if single else 8 * n + 16, dtype=np.int64)
    e_p = np.empty((e_to.shape[0], 8))
    ne = 0
    prof = np.empty(8)
    hn = 0
    nl = 1
    l_node[0] = start
    l_prev[0] = -1
    l_next[0] = -1
    l_d[0] = 0.0
    l_c[0] = m_r
    l_run[0] = 0.0
    l_cov[0] = cov[start]
    l_alive[0] = True
    head[start] = 0
    hn = heap_push(hk, hv, hn, h[start], 0)
    edges = 0
    while hn > 0:
        _, li, hn = heap_pop(hk, hv, hn)
        if not l_alive[li]:
            continue
        u = l_node[li]
        if u == finish:
            cnt = 0
            k = li
            while k >= 0:
                cnt += 1
                k = l_prev[k]
            path = np.empty(cnt, dtype=np.int64)
            pads = np.zeros(cnt)
            k = li
            for q in range(cnt - 1, -1, -1):
                path[q] = l_node[k]
                if q > 0:
                    pads[q - 1] = l_pad[k]
                k = l_prev[k]
            return path, pads, l_d[li], nl, edges
        if single:
            if settled[u]:
                continue
            settled[u] = True
        # room for one new label per point
        if nl + n >= l_node.shape[0]:
            m = 2 * (nl + n)
            l_node = grow_i(l_node, m)
            l_prev = grow_i(l_prev, m)
            l_next = grow_i(l_next, m)
            l_d = grow_f(l_d, m)
            l_c = grow_f(l_c, m)
            l_run = grow_f(l_run, m)
            l_cov = grow_b(l_cov, m)
            l_alive = grow_b(l_alive, m)
            l_pad = grow_f(l_pad, m)
        if hn + n >= hk.shape[0]:
            hk = grow_f(hk, 2 * (hn + n))
            hv = grow_i(hv, 2 * (hn + n))
        du = l_d[li]
        if not single and e_first[u] < 0:
            # profile u's edges once
            if ne + n >= e_to.shape[0]:
                m = 2 * (ne + n)
                e_to = grow_i(e_to, m)
                ep2 = np.empty((m, 8))
                ep2[:ne] = e_p[:ne]
                e_p = ep2
            e_first[u] = ne
            for v in range(n):
                if v in (u, start):
                    continue
                if layer[u] >= 0:
                    dl = layer[v] - layer[u]
                    if dl < 1 or dl > max_skip:
                        continue
                edges += 1
                step_profile(px[u], py[u], px[v], py[v], cx, cy, r, lo, hi, prof)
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
                ok, ncov, nc, nrun, npad = apply_profile(
                    e_p[q], l_cov[li], l_c[li], l_run[li], d_max, m_r, pad_ok
                )
                if not ok or h[v] == np.inf:
                    continue
                nd += npad
                nl, hn = _relax(
                    v,
                    nd,
                    ncov,
                    nc,
                    nrun,
                    npad,
                    li,
                    nd + h[v],
                    slack,
                    eps,
                    l_node,
                    l_prev,
                    l_next,
                    l_d,
                    l_c,
                    l_run,
                    l_cov,
                    l_alive,
                    l_pad,
                    head,
                    nl,
                    hk,
                    hv,
                    hn,
                )
            if nl >= max_labels:
                return np.empty(0, dtype=np.int64), np.zeros(0), np.inf, nl, edges
            continue
        for v in range(n):
            if v in (u, start) or settled[v]:
                continue
            if layer[u] >= 0:
                dl = layer[v] - layer[u]
                if dl < 1 or dl > max_skip:
                    continue
            dist = math.sqrt((px[v] - px[u]) ** 2 + (py[v] - py[u]) ** 2)
            nd = du + dist
            k = head[v]
            skip = False
            while k >= 0:
                if l_alive[k] and l_d[k] <= nd:
                    skip = True
                    break
                k = l_next[k]
            if skip:
                continue
            edges += 1
            if dist <= d_max and (l_cov[li] or l_run[li] == 0.0) and (cov[v] or v == finish):
                ok, ncov, nc, nrun = True, cov[v], 0.0, 0.0
            else:
                ok, ncov, nc, nrun, _ = step_state(
                    px[u],
                    py[u],
                    px[v],
                    py[v],
                    cx,
                    cy,
                    r,
                    lo,
                    hi,
                    l_cov[li],
                    l_c[li],
                    l_run[li],
                    d_max,
                    m_r,
                )
            if not ok:
                continue
            nl, hn = _relax(
                v,
                nd,
                ncov,
                nc,
                nrun,
                0.0,
                li,
                nd + h[v],
                slack,
                0.0,
                l_node,
                l_prev,
                l_next,
                l_d,
                l_c,
                l_run,
                l_cov,
                l_alive,
                l_pad,
                head,
                nl,
                hk,
                hv,
                hn,
            )
        if nl >= max_labels:
            return np.empty(0, dtype=np.int64), np.zeros(0), np.inf, nl, edges
    return np.empty(0, dtype=np.int64), np.zeros(0), np.inf, nl, edges


@njit(cache=True)
def all_distances(px, py, source, cx, cy, r, d_max):
    """Shortest feasible distance (m) from ``source`` to every point, without ``tau_min``
    (Dijkstra over the complete graph, edges evaluated lazily; ``inf`` where unreachable).
    Segments are feasible in both directions alike, so this is also the distance *to*
    ``source``: a consistent A* heuristic for searches with ``tau_min``, which only adds
    constraints and padding."""
    n = px.shape[0]
    lo = np.empty(max(cx.shape[0], 1))
    hi = np.empty(max(cx.shape[0], 1))
    dist = np.full(n, np.inf)
    done = np.zeros(n, dtype=np.bool_)
    dist[source] = 0.0
    cov_src = point_covered(px[source], py[source], cx, cy, r, lo, hi)
    for _ in range(n):
        u = -1
        best = np.inf
        for v in range(n):
            if not done[v] and dist[v] < best:
                best = dist[v]
                u = v
        if u < 0:
            break
        done[u] = True
        cu = True if u != source else cov_src
        for v in range(n):
            if done[v]:
                continue
            dd = math.sqrt((px[v] - px[u]) ** 2 + (py[v] - py[u]) ** 2)
            if best + dd >= dist[v]:
                continue
            if dd > d_max:
                ok, _, _, _, _ = step_state(
                    px[u], py[u], px[v], py[v], cx, cy, r, lo, hi, cu, 0.0, 0.0, d_max, 0.0
                )
                if not ok:
                    continue
            dist[v] = best + dd
    return dist


# ---------------------------------------------------------------------------------------------
# label setting on the paper's grid (grid-exact)


@njit(cache=True)
def _step_run(i_in, step, pre, gap, suf, anyc, d_max):
    # planning.grid.step_run, repeated here so this module does not import planning.grid
    tol = 1e-6
    if anyc == 0.0:
        out = i_in + step
        return out if out <= d_max + tol else -1.0
    if i_in + pre > d_max + tol or gap > d_max + tol or suf > d_max + tol:
        return -1.0
    return suf


@njit(cache=True)
def grid_search(
    nx,
    cell,
    offsets,
    step,
    profile,
    gs,
    gf,
    fx,
    fy,
    init_cov,
    init_c,
    init_run,
    cx,
    cy,
    r,
    d_max,
    m_r,
    max_labels,
):
    """Exact shortest walk on the grid from node ``gs`` to node ``gf`` then to ``(fx, fy)``.

    Labels are Pareto-optimal per node. With ``m_r = 0`` a label is ``(D, I)`` and steps use
    the grid's precomputed ``profile`` with the paper-dp step rule (``planning.grid.step_run``),
    so any walk paper-dp accepts is a walk this search considers. With ``m_r > 0`` a label is
    ``(D, cov, c, run)`` carried with :func:`step_state`. A* on the distance to ``gf``.

    ``init_*`` is the state after the attachment segment from the start point to ``gs``. The
    attachment from ``gf`` to the finish point is checked when a label leaves the heap at
    ``gf``. Returns ``(nodes, length_to_gf, labels)`` (``nodes`` empty when there is none).
    """
    n = profile.shape[0]
    ny = n // nx
    n_off = offsets.shape[0]
    lo = np.empty(max(cx.shape[0], 1))
    hi = np.empty(max(cx.shape[0], 1))
    gfi = gf % nx
    gfj = gf // nx
    tau = m_r > 0.0
    cap = 4 * n + 16
    l_node = np.empty(cap, dtype=np.int64)
    l_prev = np.empty(cap, dtype=np.int64)
    l_next = np.empty(cap, dtype=np.int64)
    l_d = np.empty(cap)
    l_c = np.empty(cap)
    l_run = np.empty(cap)
    l_cov = np.zeros(cap, dtype=np.bool_)
    l_alive = np.zeros(cap, dtype=np.bool_)
    head = np.full(n, -1, dtype=np.int64)
    hk = np.empty(cap)
    hv = np.empty(cap, dtype=np.int64)
    hn = 0
    l_node[0] = gs
    l_prev[0] = -1
    l_next[0] = -1
    l_d[0] = 0.0
    l_c[0] = init_c
    l_run[0] = init_run
    l_cov[0] = init_cov
    l_alive[0] = True
    head[gs] = 0
    nl = 1
    hn = heap_push(hk, hv, hn, cell * math.sqrt((gs % nx - gfi) ** 2 + (gs // nx - gfj) ** 2), 0)
    while hn > 0:
        _, li, hn = heap_pop(hk, hv, hn)
        if not l_alive[li]:
            continue
        u = l_node[li]
        ui = u % nx
        uj = u // nx
        if u == gf:
            ok, _, _, _, _ = step_state(
                ui * cell,
                uj * cell,
                fx,
                fy,
                cx,
                cy,
                r,
                lo,
                hi,
                l_cov[li],
                l_c[li],
                l_run[li],
                d_max,
                m_r,
            )
            if ok:
                cnt = 0
                k = li
                while k >= 0:
                    cnt += 1
                    k = l_prev[k]
                path = np.empty(cnt, dtype=np.int64)
                k = li
                for q in range(cnt - 1, -1, -1):
                    path[q] = l_node[k]
                    k = l_prev[k]
                return path, l_d[li], nl
        du = l_d[li]
        for o in range(n_off):
            vi = ui + offsets[o, 0]
            vj = uj + offsets[o, 1]
            if vi < 0 or vi >= nx or vj < 0 or vj >= ny:
                continue
            v = vj * nx + vi
            nd = du + step[o]
            if tau:
                ok, ncov, nc, nrun, _ = step_state(
                    ui * cell,
                    uj * cell,
                    vi * cell,
                    vj * cell,
                    cx,
                    cy,
                    r,
                    lo,
                    hi,
                    l_cov[li],
                    l_c[li],
                    l_run[li],
                    d_max,
                    m_r,
                )
                if not ok:
                    continue
            else:
                nrun = _step_run(
                    l_run[li],
                    step[o],
                    profile[u, o, 0],
                    profile[u, o, 1],
                    profile[u, o, 2],
                    profile[u, o, 3],
                    d_max,
                )
                if nrun < 0.0:
                    continue
                ncov = nrun == 0.0
                nc = 0.0
            dominated = False
            k = head[v]
            while k >= 0:
                if (
                    l_alive[k]
                    and l_cov[k] == ncov
                    and l_d[k] <= nd
                    and l_c[k] >= nc
                    and l_run[k] <= nrun
                ):
                    dominated = True
                    break
                k = l_next[k]
            if dominated:
                continue
            k = head[v]
            while k >= 0:
                if (
                    l_alive[k]
                    and l_cov[k] == ncov
                    and nd <= l_d[k]
                    and nc >= l_c[k]
                    and nrun <= l_run[k]
                ):
                    l_alive[k] = False
                k = l_next[k]
            if nl >= max_labels:
                return np.empty(0, dtype=np.int64), np.inf, nl
            if nl == l_node.shape[0]:
                m = 2 * nl
                l_node = grow_i(l_node, m)
                l_prev = grow_i(l_prev, m)
                l_next = grow_i(l_next, m)
                l_d = grow_f(l_d, m)
                l_c = grow_f(l_c, m)
                l_run = grow_f(l_run, m)
                l_cov = grow_b(l_cov, m)
                l_alive = grow_b(l_alive, m)
            l_node[nl] = v
            l_prev[nl] = li
            l_next[nl] = head[v]
            head[v] = nl
            l_d[nl] = nd
            l_c[nl] = nc
            l_run[nl] = nrun
            l_cov[nl] = ncov
            l_alive[nl] = True
            if hn == hk.shape[0]:
                hk = grow_f(hk, 2 * hn)
                hv = grow_i(hv, 2 * hn)
            hn = heap_push(hk, hv, hn, nd + cell * math.sqrt((vi - gfi) ** 2 + (vj - gfj) ** 2), nl)
            nl += 1
    return np.empty(0, dtype=np.int64), np.inf, nl
