"""The label-setting searches of the exact planners (numba kernels, no state kept).

Built on the heap (:mod:`planning._heap`), the label store (:mod:`planning._labels`) and the
step logic (:mod:`planning._steps`):

* :func:`graph_search`: A* over a set of points, every pair (or a corridor of layers) a
  candidate edge (``exact``'s graph and its polish);
* :func:`all_distances`: Dijkstra from one point without ``tau_min`` (the A* heuristic of the
  searches with ``tau_min``);
* :func:`grid_search`: A* over the paper's grid and stencil (``grid-exact``).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from planning._heap import heap_pop, heap_push, new_heap
from planning._labels import add_label, any_shorter, new_labels, path_of, relax
from planning._steps import apply_profile, point_covered, step_profile, step_run, step_state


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
    lab = new_labels(4 * n + 16)
    head = np.full(n, -1, dtype=np.int64)
    settled = np.zeros(n, dtype=np.bool_)
    slack = m_r if pad_ok and m_r > 0.0 else -1.0
    hk, hv = new_heap(4 * n + 16)
    single = m_r <= 0.0
    # edge cache (m_r > 0)
    e_first = np.full(n, -1, dtype=np.int64)
    e_count = np.zeros(n, dtype=np.int64)
    e_to = np.empty(16 if single else 8 * n + 16, dtype=np.int64)
    e_p = np.empty((e_to.shape[0], 8))
    ne = 0
    prof = np.empty(8)
    lab, nl = add_label(lab, head, 0, start, -1, 0.0, cov[start], m_r, 0.0, 0.0)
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
        if not single and e_first[u] < 0:
            # profile u's edges once
            if ne + n >= e_to.shape[0]:
                m = 2 * (ne + n)
                et2 = np.empty(m, dtype=np.int64)
                et2[:ne] = e_to[:ne]
                e_to = et2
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
                ok, ncov, nc, nrun, npad = apply_profile(e_p[q], ucov, uc, urun, d_max, m_r, pad_ok)
                if not ok or h[v] == np.inf:
                    continue
                nd += npad
                lab, nl, ins = relax(lab, head, nl, v, nd, ncov, nc, nrun, npad, li, slack, eps)
                if ins:
                    hk, hv, hn = heap_push(hk, hv, hn, nd + h[v], nl - 1)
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
            if any_shorter(lab, head, v, nd):
                continue
            edges += 1
            if dist <= d_max and (ucov or urun == 0.0) and (cov[v] or v == finish):
                ok, ncov, nc, nrun = True, cov[v], 0.0, 0.0
            else:
                ok, ncov, nc, nrun, _ = step_state(
                    px[u], py[u], px[v], py[v], cx, cy, r, lo, hi, ucov, uc, urun, d_max, m_r
                )
            if not ok:
                continue
            lab, nl, ins = relax(lab, head, nl, v, nd, ncov, nc, nrun, 0.0, li, slack, 0.0)
            if ins:
                hk, hv, hn = heap_push(hk, hv, hn, nd + h[v], nl - 1)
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
    the grid's precomputed ``profile`` with the paper-dp step rule (:func:`step_run`), so any
    walk paper-dp accepts is a walk this search considers. With ``m_r > 0`` a label is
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
    lab = new_labels(4 * n + 16)
    head = np.full(n, -1, dtype=np.int64)
    hk, hv = new_heap(4 * n + 16)
    lab, nl = add_label(lab, head, 0, gs, -1, 0.0, init_cov, init_c, init_run, 0.0)
    h0 = cell * math.sqrt((gs % nx - gfi) ** 2 + (gs // nx - gfj) ** 2)
    hk, hv, hn = heap_push(hk, hv, 0, h0, 0)
    while hn > 0:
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
            ok, _, _, _, _ = step_state(
                ui * cell, uj * cell, fx, fy, cx, cy, r, lo, hi, ucov, uc, urun, d_max, m_r
            )
            if ok:
                path, _ = path_of(lab, li)
                return path, lab[li].d, nl
        du = lab[li].d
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
                    ucov,
                    uc,
                    urun,
                    d_max,
                    m_r,
                )
                if not ok:
                    continue
            else:
                p = profile[u, o]
                nrun = step_run(urun, step[o], p[0], p[1], p[2], p[3], d_max)
                if nrun < 0.0:
                    continue
                ncov = nrun == 0.0
                nc = 0.0
            lab, nl, ins = relax(lab, head, nl, v, nd, ncov, nc, nrun, 0.0, li, -1.0, 0.0)
            if not ins:
                continue
            if nl > max_labels:
                return np.empty(0, dtype=np.int64), np.inf, nl - 1
            h = cell * math.sqrt((vi - gfi) ** 2 + (vj - gfj) ** 2)
            hk, hv, hn = heap_push(hk, hv, hn, nd + h, nl - 1)
    return np.empty(0, dtype=np.int64), np.inf, nl
