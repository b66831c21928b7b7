"""Stage 2 of ``exact`` (see :mod:`planning.exact`): search a denser graph in a tube around
the graph path, and slide the bends of a path along their circles.

The bends being polished are arrays (see :func:`polish`): their points, and a row per
circle a bend may slide on, with its angle there and the window searched around it in the
next round.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray

from planning import bottleneck, interrupt
from planning._kernels import near_polyline
from planning._polish_kernels import (
    line_bound,
    polish_rounds,
    slide_rows,
    tube_arrays,
    tube_polish,
)
from planning.exact_graph import Nodes, cost_m, disk_index, edge_radius_m, inside_all, search
from planning.problem import Problem

#: Under tau_min, a search that makes more labels than this gives up (a polish round then
#: stops; stage 1 retries with a coarser epsilon-dominance, ``label_eps_m`` in the stats).
TAU_MIN_LABEL_BUDGET = 50_000
#: Stage 2 without tau_min: samples within TUBE_M (m) of the path (how many per circle:
#: :func:`planning.exact.tube_samples`).
TUBE_M = 30.0
#: ... tested first at every TUBE_STRIDE-th sample (and then only near those close enough).
TUBE_STRIDE = 8
#: ... searched for routes at most this many times the path's length.
TUBE_BOUND = 1.001
#: ... with edges up to this many times as long as stage 1's (their chains straighten in the
#: polish that follows).
TUBE_EDGE_RADII = 1.0
#: A tube of at most this many nodes is searched and polished on the calling thread, not
#: through :func:`planning.interrupt.call`: its search tries at most the square of this
#: many edges (well under a second, so Ctrl-C still answers at once), and handing it to a
#: worker thread costs more than such a search.
TUBE_DIRECT_NODES = 400
#: Bend samples on each side of the current position in a polish round.
POLISH_SIDE = 4
#: Polish stops when every window is below this arc length (m) and the last round shortened
#: the path by less than POLISH_GAIN_M (m): moving each bend by at most its window changes
#: the length by at most twice the window, so a path of ``n`` bends is then within about
#: ``2 n`` tolerances of the optimum of its route (a few millimetres at most; the tests ask
#: for 0.01%). Under tau_min, whose rounds prune labels within a tenth of the widest window,
#: the tolerances are TAU_MIN_POLISH_TOL_M.
POLISH_TOL_M = 1e-3
POLISH_GAIN_M = 1e-3
TAU_MIN_POLISH_TOL_M = 1e-7
#: Without tau_min, after this many rounds the corridor's edges only join consecutive
#: layers (a bend's two copies may still merge into one point, but no bend vanishes any
#: more: the tube pass hands over a path whose every skippable bend is dropped, see
#: :func:`pulled`), each bend has POLISH_FINE_SIDE samples a side, and windows shrink by
#: POLISH_FINE_SHRINK when their bend stays inside (by 2 in the first rounds); before, every
#: bend has POLISH_COARSE_SIDE samples a side. Under tau_min every round is as the first.
POLISH_COARSE_ROUNDS = 1
POLISH_FINE_SHRINK = 4.0
POLISH_FINE_SIDE = 4
POLISH_COARSE_SIDE = 4
POLISH_MAX_ROUNDS = 400
#: ... or when this many rounds in a row shortened the path by less than the gain.
POLISH_STALE_ROUNDS = 25
#: Without tau_min, stage 2 runs as one numba kernel (:mod:`planning._polish_kernels`,
#: bit for bit the Python rounds); ``False``: the Python rounds (the reference the tests
#: compare the kernel with, and the benchmark's old path).
KERNEL = True


def _kernel_constants() -> tuple[int, int, float, float, float, int, int]:
    """The polish's constants as :func:`planning._polish_kernels.polish_rounds` takes them."""
    return (
        POLISH_SIDE,
        POLISH_COARSE_ROUNDS,
        POLISH_FINE_SHRINK,
        POLISH_TOL_M,
        POLISH_GAIN_M,
        POLISH_MAX_ROUNDS,
        POLISH_STALE_ROUNDS,
    )


def pulled(
    problem: Problem, x: NDArray[np.float64], y: NDArray[np.float64], path: NDArray[np.int64]
) -> NDArray[np.int64]:
    """The shortest feasible path through a subsequence of ``path``'s points (a bend that a
    straight segment from an earlier point to a later one can skip is dropped)."""
    sub = np.asarray(path, dtype=np.int64)
    n = len(sub)
    keep, _, _, _, _ = search(
        problem,
        np.ascontiguousarray(x[sub]),
        np.ascontiguousarray(y[sub]),
        np.arange(n, dtype=np.int64),
        n,
        n - 1,
    )
    return sub[keep] if len(keep) else sub


def polish(
    problem: Problem, nodes: Nodes, path: list[int], window0: float
) -> tuple[NDArray[np.float64], NDArray[np.float64], int]:
    """Stage 2: slide the bends along their circles. Returns waypoints, the padding (m) at
    each and the rounds used.

    The bends are arrays: points ``bx, by`` and slide rows (``s_bend`` the bend, sorted;
    ``s_circ``, ``s_ang`` its circle and angle there, ``s_win`` the window either side), one
    row per circle a bend may slide on (none for the start, the finish and points that
    cannot slide; two for an intersection point). Without ``tau_min`` (and :data:`KERNEL`)
    the rounds run in :func:`planning._polish_kernels.polish_rounds`."""
    cx, cy, r = problem.cx, problem.cy, problem.r
    w, h = problem.width_m, problem.height_m
    idx = np.asarray(path, dtype=np.int64)
    if KERNEL and problem.min_reconnect_m <= 0.0:
        s_bend, s_circ, s_ang = slide_rows(
            np.array(nodes.ca, dtype=np.int64)[idx],
            np.array(nodes.ta, dtype=np.float64)[idx],
            np.array(nodes.cb, dtype=np.int64)[idx],
            np.array(nodes.tb, dtype=np.float64)[idx],
        )
        kx, ky, k_rounds = polish_rounds(
            np.array(nodes.x, dtype=np.float64)[idx],
            np.array(nodes.y, dtype=np.float64)[idx],
            s_bend,
            s_circ,
            s_ang,
            float(window0),
            cx,
            cy,
            r,
            float(w),
            float(h),
            disk_index(problem),
            float(problem.max_disconnect_m),
            problem.time_rule,
            *_kernel_constants(),
        )
        return np.column_stack([kx, ky]).astype(np.float64), np.zeros(len(kx)), int(k_rounds)
    bx = np.array(nodes.x)[idx]
    by = np.array(nodes.y)[idx]
    ca, ta = np.array(nodes.ca)[idx], np.array(nodes.ta)[idx]
    cb, tb = np.array(nodes.cb)[idx], np.array(nodes.tb)[idx]
    s_bend = np.concatenate([np.flatnonzero(ca >= 0), np.flatnonzero(cb >= 0)])
    s_circ = np.concatenate([ca[ca >= 0], cb[cb >= 0]])
    s_ang = np.concatenate([ta[ca >= 0], tb[cb >= 0]])
    o = np.argsort(s_bend, kind="stable")
    s_bend, s_circ, s_ang = s_bend[o], s_circ[o], s_ang[o]
    s_win = np.full(len(s_bend), window0)
    m = POLISH_SIDE
    ks = np.array([k for k in range(-m, m + 1) if k != 0], dtype=np.float64)
    tau_min = problem.min_reconnect_m > 0.0
    tol = TAU_MIN_POLISH_TOL_M if tau_min else POLISH_TOL_M
    gain = TAU_MIN_POLISH_TOL_M if tau_min else POLISH_GAIN_M
    rounds = 0
    best_len = math.inf
    pads = np.zeros(len(bx))
    best = (bx, by, pads)
    widest = window0 * float(np.max(r)) if len(r) else 0.0
    stale = 0
    for rounds in range(1, POLISH_MAX_ROUNDS + 1):
        fine = not tau_min and rounds > POLISH_COARSE_ROUNDS
        shrink = POLISH_FINE_SHRINK if fine else 2.0
        # every interior bend twice (entry and exit copies, layers 2 i - 1 and 2 i), so a
        # touch can open into a chord; the corridor may skip either copy, or both (dropping
        # the bend). Points: each copy's own, then its window's samples on each circle
        nb = len(bx)
        inner = np.arange(1, nb - 1)
        c_bend = np.concatenate([[0], np.repeat(inner, 2), [nb - 1]]).astype(np.int64)
        c_lay = np.concatenate([[0], np.arange(1, 2 * nb - 3), [2 * nb - 3]]).astype(np.int64)
        live = np.flatnonzero((s_bend > 0) & (s_bend < nb - 1))
        row = np.repeat(live, 2)  # slide row of each copy's samples
        r_lay = 2 * s_bend[row] - 1 + np.tile([0, 1], len(live))
        ang = s_ang[row][:, None] + s_win[row][:, None] * (ks / m)[None, :]
        circ = s_circ[row]
        px = cx[circ][:, None] + r[circ][:, None] * np.cos(ang)
        py = cy[circ][:, None] + r[circ][:, None] * np.sin(ang)
        rr, kk = np.nonzero(inside_all(px, py, w, h))
        lay_all = np.concatenate([c_lay, r_lay[rr]])
        # sorted by layer, a copy's own point first
        order = np.argsort(lay_all, kind="stable")
        xs = np.concatenate([bx[c_bend], px[rr, kk]])[order]
        ys = np.concatenate([by[c_bend], py[rr, kk]])[order]
        src_bend = np.concatenate([c_bend, s_bend[row[rr]]])[order]
        src_row = np.concatenate([np.full(len(c_bend), -1), row[rr]])[order]
        src_k = np.concatenate([np.zeros(len(c_bend), dtype=np.int64), kk])[order]
        src_ang = np.concatenate([np.zeros(len(c_bend)), ang[rr, kk]])[order]
        # under tau_min the corridor's labels are pruned within a tenth of the widest window
        # (exact in the limit: the windows shrink to micrometres)
        eps = 0.1 * widest if tau_min else 0.0
        p, pads_p, length, _, _ = search(
            problem,
            xs,
            ys,
            np.ascontiguousarray(lay_all[order]),
            1 if fine else 3,
            len(xs) - 1,
            eps,
            None,
            TAU_MIN_LABEL_BUDGET,
        )
        if len(p) == 0:  # the current path is in the corridor: only a spent label budget
            break
        # both copies of a bend at one point: one bend (the first copy's)
        first = np.ones(len(p), dtype=np.bool_)
        first[1:] = (xs[p[1:]] != xs[p[:-1]]) | (ys[p[1:]] != ys[p[:-1]])
        group = np.cumsum(first) - 1
        pads = np.zeros(int(group[-1]) + 1)
        np.add.at(pads, group, pads_p)
        q = p[first]
        # a bend that moved keeps the one circle it moved on, its window halved (quartered
        # in the fine rounds) unless it moved to the window's edge; a bend that stayed keeps
        # its circles, every window narrowed
        moved = src_row[q] >= 0
        j = src_row[q[moved]]
        edge = np.abs(ks[src_k[q[moved]]]) == m
        m_bend = np.flatnonzero(moved)
        m_circ, m_ang = s_circ[j], src_ang[q[moved]]
        m_win = np.where(edge, s_win[j], s_win[j] / shrink)
        stay = np.flatnonzero(~moved)
        s_first = np.searchsorted(s_bend, src_bend[q[stay]], side="left")
        s_last = np.searchsorted(s_bend, src_bend[q[stay]], side="right")
        cnt = s_last - s_first
        offs = np.arange(int(cnt.sum())) - np.repeat(np.cumsum(cnt) - cnt, cnt)
        k_rows = np.repeat(s_first, cnt) + offs
        new_bend = np.concatenate([m_bend, np.repeat(stay, cnt)])
        o = np.argsort(new_bend, kind="stable")
        s_bend = new_bend[o]
        s_circ = np.concatenate([m_circ, s_circ[k_rows]])[o]
        s_ang = np.concatenate([m_ang, s_ang[k_rows]])[o]
        s_win = np.concatenate([m_win, s_win[k_rows] / shrink])[o]
        bx, by = xs[q], ys[q]
        improved = length < best_len - gain
        if length < best_len:
            # under tau_min a round's search is approximate (epsilon-dominance): keep the best
            best = (bx, by, pads)
        stale = 0 if improved else stale + 1
        best_len = min(best_len, length)
        inside_rows = (s_bend > 0) & (s_bend < len(bx) - 1)
        widest = float(np.max(s_win[inside_rows] * r[s_circ[inside_rows]], initial=0.0))
        if (widest < tol and not improved) or stale >= POLISH_STALE_ROUNDS:
            break
    bx, by, pads = best
    return np.column_stack([bx, by]).astype(np.float64), pads, rounds


def tube_nodes(
    problem: Problem,
    nodes: Nodes,
    pts: NDArray[np.float64],
    fine: int,
    stride: int = TUBE_STRIDE,
) -> Nodes:
    """The stage-1 nodes within :data:`TUBE_M` of the path ``pts`` (the start and finish
    always), then the samples of ``fine`` per circle there, circle by circle. ``stride``:
    test every ``stride``-th sample first (1: test every sample)."""
    cx, cy, r = problem.cx, problem.cy, problem.r
    w, h = problem.width_m, problem.height_m
    t = 2.0 * math.pi * np.arange(fine) / fine
    vx = np.ascontiguousarray(pts[:, 0])
    vy = np.ascontiguousarray(pts[:, 1])

    def near_path(
        qx: NDArray[np.float64], qy: NDArray[np.float64], tol: float | NDArray[np.float64] = TUBE_M
    ) -> NDArray[np.bool_]:
        # a writable copy (a broadcast view is read-only, another numba type): the
        # tolerances' type is the stage-2 kernel's, so near_polyline compiles once
        tols = np.array(np.broadcast_to(np.asarray(tol, dtype=np.float64), qx.shape))
        return np.asarray(near_polyline(qx, qy, vx, vy, tols))

    keep = near_path(np.array(nodes.x), np.array(nodes.y))
    keep[:2] = True
    tube = nodes.subset(np.flatnonzero(keep))
    # only circles that come within TUBE_M of the path can have samples in the tube
    use = bottleneck.usable_disks(problem)
    use &= near_path(cx, cy, r + TUBE_M)
    ks = np.flatnonzero(use)
    # first every stride-th sample, with room for the arc to its neighbours: a sample within
    # TUBE_M of the path is at most r pi stride / fine (an arc) from the nearest of them,
    # which is then within TUBE_M plus that of the path
    stride = stride if fine % stride == 0 else 1
    tc = t[::stride]
    qx = (cx[ks][:, None] + r[ks][:, None] * np.cos(tc)[None, :]).ravel()
    qy = (cy[ks][:, None] + r[ks][:, None] * np.sin(tc)[None, :]).ravel()
    slack = np.repeat(r[ks] * math.pi * stride / fine, len(tc))
    near_c = near_path(qx, qy, TUBE_M + slack).reshape(len(ks), len(tc))
    # fine sample j's nearest coarse sample is round(j / stride), cyclically
    nearest = ((np.arange(fine) + stride // 2) // stride) % len(tc)
    row, col = np.nonzero(near_c[:, nearest])
    kk = ks[row]
    px = cx[kk] + r[kk] * np.cos(t[col])
    py = cy[kk] + r[kk] * np.sin(t[col])
    sel = np.flatnonzero(near_path(px, py) & inside_all(px, py, w, h))
    tube.extend(px[sel], py[sel], kk[sel], t[col][sel])
    return tube


def tube_pass(
    problem: Problem,
    nodes: Nodes,
    pts: NDArray[np.float64],
    fine: int,
    complete_graph: bool = False,
    bound_m: float | None = None,
) -> tuple[NDArray[np.float64] | None, float, int]:
    """Search :func:`tube_nodes` round the path ``pts``, drop the bends a straight segment can
    skip (:func:`pulled`), then polish. Returns the waypoints, their length (m) and the
    polish rounds, or ``(None, inf, 0)``. The search keeps routes within
    :data:`TUBE_BOUND` of the path's length (or within ``bound_m``, metres at V, when
    given) over edges up to :data:`TUBE_EDGE_RADII` stage-1 radii long, or
    (``complete_graph``) over every pair (and without a bound unless ``bound_m``). Without
    ``tau_min`` (and :data:`KERNEL`) all of it runs in :mod:`planning._polish_kernels`, on
    the calling thread for a tube of at most :data:`TUBE_DIRECT_NODES` nodes."""
    radius = TUBE_EDGE_RADII * edge_radius_m(problem)
    if bound_m is not None:
        bound = bound_m
    elif problem.still:
        # only a route near the path's length can polish into a shorter one
        bound = TUBE_BOUND * float(np.sum(np.hypot(*np.diff(pts, axis=0).T)))
    else:  # the search counts in metres at V
        bound = TUBE_BOUND * cost_m(problem, pts)
    if complete_graph:
        radius = math.inf
        if bound_m is None:
            bound = math.inf
    if KERNEL and problem.min_reconnect_m <= 0.0:
        tube_xy = tube_arrays(
            np.array(nodes.x, dtype=np.float64),
            np.array(nodes.y, dtype=np.float64),
            np.array(nodes.ca, dtype=np.int64),
            np.array(nodes.ta, dtype=np.float64),
            np.array(nodes.cb, dtype=np.int64),
            np.array(nodes.tb, dtype=np.float64),
            np.ascontiguousarray(pts[:, 0], dtype=np.float64),
            np.ascontiguousarray(pts[:, 1], dtype=np.float64),
            bottleneck.usable_disks(problem),
            problem.cx,
            problem.cy,
            problem.r,
            float(problem.width_m),
            float(problem.height_m),
            int(fine),
            TUBE_STRIDE,
            TUBE_M,
        )
        args = (
            *tube_xy,
            float(radius),
            float(bound),
            2.0 * math.pi / fine,
            problem.cx,
            problem.cy,
            problem.r,
            float(problem.width_m),
            float(problem.height_m),
            disk_index(problem),
            float(problem.max_disconnect_m),
            problem.time_rule,
            *_kernel_constants(),
        )
        if len(tube_xy[0]) <= TUBE_DIRECT_NODES:
            found, kx, ky, k_rounds = tube_polish(*args)
        else:
            found, kx, ky, k_rounds = interrupt.call(tube_polish, *args)
        if not found:
            return None, math.inf, 0
        out = np.column_stack([kx, ky]).astype(np.float64)
        return out, float(np.sum(np.hypot(*np.diff(out, axis=0).T))), int(k_rounds)
    tube = tube_nodes(problem, nodes, pts, fine)
    x, y = np.array(tube.x), np.array(tube.y)
    no_layers = np.full(len(x), -1, dtype=np.int64)
    path, _, _, _, _ = search(problem, x, y, no_layers, 0, 1, radius_m=radius, bound_m=bound)
    if len(path) == 0:
        return None, math.inf, 0
    path = pulled(problem, x, y, path)
    out, _, rounds = polish(problem, tube, [int(i) for i in path], 2.0 * math.pi / fine)
    return out, float(np.sum(np.hypot(*np.diff(out, axis=0).T))), rounds


def line_pass(
    problem: Problem, nodes: Nodes, fine: int, complete_graph: bool = False
) -> tuple[NDArray[np.float64] | None, float, int]:
    """The tube pass seeded by the straight line from the start to the finish, searched
    within the line's tube bound (:func:`planning._polish_kernels.line_bound`, metres at V):
    every path no slower than that bound lies within :data:`TUBE_M` of the line, so a path
    found is the optimum of the dense graph (``nodes`` and ``fine`` samples per circle, every
    one of them in the area), polished (``docs/wind.md``, "The small-map pipeline").
    Returns the waypoints, the bound and the polish rounds, or ``(None, bound, 0)`` when no
    path of the dense graph is within the bound."""
    (sx, sy), (fx, fy) = problem.start_m, problem.finish_m
    bound = float(line_bound(float(sx), float(sy), float(fx), float(fy), TUBE_M, problem.time_rule))
    # less a margin for the rounding of its own arithmetic
    bound -= 1e-9 * abs(bound) + 1e-9
    line = np.array([problem.start_m, problem.finish_m], dtype=np.float64)
    if not bound > cost_m(problem, line):
        return None, bound, 0
    out, _, rounds = tube_pass(problem, nodes, line, fine, complete_graph, bound_m=bound)
    return out, bound, rounds
