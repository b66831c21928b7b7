"""``exact``'s graph: its nodes on the coverage circles, and the searches over them.

Why these nodes suffice, and how they are chosen, is in :mod:`planning.exact`'s docstring
(stage 1). The searches are :func:`planning._searches.graph_search` (A*, labels Pareto-optimal
per node) and its heuristic under ``tau_min``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from planning import bottleneck, interrupt
from planning._disk_index import build_index, near_pairs
from planning._searches import all_distances, graph_search, shortest_path
from planning._wind import min_scale, polyline_cost
from planning.problem import Problem

#: Label budget of one search (a search that makes more gives up and says so).
MAX_LABELS = 20_000_000
EDGE_RUNS = 1.0
#: Samples on each short arc where outage chords to a neighbour are tight (see build_nodes).
TIGHT_SAMPLES = 24
#: ... without tau_min, where the tube pass samples densely near the path (stage 1 only has
#: to find the route).
TIGHT_SAMPLES_TUBE = 8
#: ... fewer per arc when there are many arcs (at least 6 each).
TIGHT_BUDGET = 2000
#: Area test slack (m), as in the checker.
AREA_TOL_M = 1e-7


@dataclass
class Nodes:
    """Graph nodes: coordinates and where each lies (circle index and angle, twice for an
    intersection point; -1 when the node cannot slide)."""

    x: list[float]
    y: list[float]
    ca: list[int]
    ta: list[float]
    cb: list[int]
    tb: list[float]

    def add(
        self, x: float, y: float, ca: int = -1, ta: float = 0.0, cb: int = -1, tb: float = 0.0
    ) -> None:
        self.x.append(float(x))
        self.y.append(float(y))
        self.ca.append(ca)
        self.ta.append(float(ta))
        self.cb.append(cb)
        self.tb.append(float(tb))

    def extend(
        self,
        x: NDArray[np.float64],
        y: NDArray[np.float64],
        ca: NDArray[np.int64],
        ta: NDArray[np.float64],
    ) -> None:
        """Add points that each lie on one circle (``ca``, at angle ``ta``)."""
        self.x += x.tolist()
        self.y += y.tolist()
        self.ca += ca.tolist()
        self.ta += ta.tolist()
        self.cb += [-1] * len(x)
        self.tb += [0.0] * len(x)

    def subset(self, keep: NDArray[np.int64]) -> Nodes:
        """The nodes at the indices ``keep``, in that order."""
        return Nodes(
            [self.x[i] for i in keep],
            [self.y[i] for i in keep],
            [self.ca[i] for i in keep],
            [self.ta[i] for i in keep],
            [self.cb[i] for i in keep],
            [self.tb[i] for i in keep],
        )


def inside(x: float, y: float, w: float, h: float) -> bool:
    """Whether ``(x, y)`` lies in the area ``[0, w] x [0, h]`` (with :data:`AREA_TOL_M`)."""
    return -AREA_TOL_M <= x <= w + AREA_TOL_M and -AREA_TOL_M <= y <= h + AREA_TOL_M


def inside_all(
    x: NDArray[np.float64], y: NDArray[np.float64], w: float, h: float
) -> NDArray[np.bool_]:
    """:func:`inside` for arrays of points."""
    return (x >= -AREA_TOL_M) & (x <= w + AREA_TOL_M) & (y >= -AREA_TOL_M) & (y <= h + AREA_TOL_M)


def build_nodes(
    problem: Problem,
    samples: int,
    bn: bottleneck.Bottleneck,
    tight: int = TIGHT_SAMPLES,
    near: NDArray[np.bool_] | None = None,
) -> Nodes:
    """Nodes of the stage-1 graph (index 0 the start, 1 the finish), with at most ``tight``
    samples on each short arc where outage chords are tight. ``near`` (a mask ``(K,)`` of
    the disks): only the nodes that lie on or in those disks (and the start and finish),
    each computed as in the whole graph (a node of two circles when both are near)."""
    w, h = problem.width_m, problem.height_m
    cx, cy, r = problem.cx, problem.cy, problem.r
    use = bottleneck.usable_disks(problem)
    mine = use if near is None else use & near
    nodes = Nodes([], [], [], [], [], [])
    nodes.add(*problem.start_m)
    nodes.add(*problem.finish_m)
    d_max = reach_m(problem)
    idx = np.flatnonzero(use)
    own = np.flatnonzero(mine)
    # samples on every usable circle, in the area
    t = 2.0 * math.pi * np.arange(samples) / samples
    sx = (cx[own][:, None] + r[own][:, None] * np.cos(t)[None, :]).ravel()
    sy = (cy[own][:, None] + r[own][:, None] * np.sin(t)[None, :]).ravel()
    sel = np.flatnonzero(inside_all(sx, sy, w, h))
    nodes.extend(sx[sel], sy[sel], np.repeat(own, samples)[sel], np.tile(t, len(own))[sel])
    # the scalar loops below on Python floats (the same IEEE arithmetic as numpy's scalars)
    lcx, lcy, lr = cx.tolist(), cy.tolist(), r.tolist()
    lmine = mine.tolist()
    for k in own.tolist():
        # circle-edge intersections
        for ex in (0.0, w):
            s2 = lr[k] ** 2 - (ex - lcx[k]) ** 2
            if s2 >= 0:
                for sg in (-1.0, 1.0):
                    y = lcy[k] + sg * math.sqrt(s2)
                    if -AREA_TOL_M <= y <= h + AREA_TOL_M:
                        nodes.add(ex, y, k, math.atan2(y - lcy[k], ex - lcx[k]))
        for ey in (0.0, h):
            s2 = lr[k] ** 2 - (ey - lcy[k]) ** 2
            if s2 >= 0:
                for sg in (-1.0, 1.0):
                    x = lcx[k] + sg * math.sqrt(s2)
                    if -AREA_TOL_M <= x <= w + AREA_TOL_M:
                        nodes.add(x, ey, k, math.atan2(ey - lcy[k], x - lcx[k]))
    # pairs of usable disks whose centres are within reach (a coarse filter, 1 m wide, from
    # the disks' grid: the tests below are the exact ones), in the order of nested loops
    ux, uy, ur = cx[idx], cy[idx], r[idx]
    pa_i, pb_i = near_pairs(ux, uy, ur, 1.0)
    # circle-circle intersections
    lidx = idx.tolist()
    for a_i, b_i in zip(pa_i.tolist(), pb_i.tolist(), strict=True):
        a, b = lidx[a_i], lidx[b_i]
        if not (lmine[a] and lmine[b]):
            continue
        dx, dy = lcx[b] - lcx[a], lcy[b] - lcy[a]
        dc = math.hypot(dx, dy)
        if dc == 0.0 or dc >= lr[a] + lr[b] or dc <= abs(lr[a] - lr[b]):
            continue
        along = (lr[a] ** 2 - lr[b] ** 2 + dc * dc) / (2.0 * dc)
        half = math.sqrt(max(lr[a] ** 2 - along * along, 0.0))
        mx, my = lcx[a] + along * dx / dc, lcy[a] + along * dy / dc
        for sg in (-1.0, 1.0):
            x, y = mx - sg * half * dy / dc, my + sg * half * dx / dc
            if inside(x, y, w, h):
                nodes.add(
                    x,
                    y,
                    a,
                    math.atan2(y - lcy[a], x - lcx[a]),
                    b,
                    math.atan2(y - lcy[b], x - lcx[b]),
                )
    # dense samples where outage chords are tight: on each circle, the arc whose points lie
    # within d_max of another disk (or of an uncovered start/finish) when that arc is short
    base = 2.0 * math.pi / samples
    targets = [(lcx[b], lcy[b], lr[b]) for b in lidx] + [
        (px, py, 0.0) for px, py in (problem.start_m, problem.finish_m)
    ]
    arcs: list[tuple[int, float, float]] = []
    ends = np.array([problem.start_m, problem.finish_m], dtype=np.float64).reshape(2, 2)
    dce = np.hypot(ends[None, :, 0] - ux[:, None], ends[None, :, 1] - uy[:, None])
    # (circle, target) pairs within d_max of each other, in the order of nested loops
    na_i, nb_i = near_pairs(ux, uy, ur, d_max + 1.0)
    ke_i, te_i = np.nonzero(dce <= ur[:, None] + d_max + 1.0)
    near_k = np.concatenate([na_i, nb_i, ke_i])
    near_t = np.concatenate([nb_i, na_i, len(idx) + te_i])
    order = np.lexsort((near_t, near_k))
    # with no more candidate pairs than the budget allows at ``tight`` samples an arc, every
    # arc gets ``tight`` whatever their number: the arcs of circles not in ``mine`` are not
    # needed then
    whole = near is None or len(order) > TIGHT_BUDGET // max(tight, 1)
    for k_i, t_i in zip(near_k[order].tolist(), near_t[order].tolist(), strict=True):
        k = lidx[k_i]
        if not (whole or lmine[k]):
            continue
        tx, ty, tr = targets[t_i]
        dc = math.hypot(tx - lcx[k], ty - lcy[k])
        if dc <= lr[k] + tr or dc - lr[k] - tr > d_max:
            continue
        cos_half = (lr[k] ** 2 + dc * dc - (tr + d_max) ** 2) / (2.0 * lr[k] * dc)
        if cos_half <= -1.0:
            continue
        arcs.append((k, math.atan2(ty - lcy[k], tx - lcx[k]), math.acos(min(cos_half, 1.0))))
    # at most about TIGHT_BUDGET such samples in all
    per_arc = min(tight, max(6, TIGHT_BUDGET // max(len(arcs), 1)))
    short = [(ka, mid, half) for ka, mid, half in arcs if 2.0 * half / per_arc < base and lmine[ka]]
    if short:
        ka_, mid_, half_ = (np.array(v) for v in zip(*short, strict=True))
        q = np.arange(per_arc + 1) / per_arc
        ta = ((mid_ - half_)[:, None] + (2.0 * half_)[:, None] * q[None, :]).ravel()
        kq = np.repeat(ka_.astype(np.int64), per_arc + 1)
        ax, ay = cx[kq] + r[kq] * np.cos(ta), cy[kq] + r[kq] * np.sin(ta)
        sel = np.flatnonzero(inside_all(ax, ay, w, h))
        nodes.extend(ax[sel], ay[sel], kq[sel], ta[sel])
    # nearest points of clipped disks within d_max (the bottleneck path's own points), in the
    # order of nested loops over the disks, the start and finish after the disks
    kk = len(r)
    if bn.edges is not None:  # in the wind: both ends of the fastest leg each way
        _add_wind_gaps(nodes, problem, bn, near)
        return nodes
    sd = bottleneck.set_distances(problem, d_max)
    close = np.flatnonzero(sd.d_m <= d_max)
    ends_e, ends_k = np.nonzero(sd.ends_m <= d_max)
    rows = np.concatenate([sd.a[close], ends_k])
    cols = np.concatenate([sd.b[close], kk + ends_e])
    # each entry: the points of the pair's two sets (the second for a disk only)
    first = np.concatenate([sd.pa_m[close], sd.ends_points_m[ends_e, ends_k]])
    second = np.concatenate([sd.pb_m[close], np.zeros((len(ends_k), 2))])
    dist = np.concatenate([sd.d_m[close], sd.ends_m[ends_e, ends_k]])
    for q in np.lexsort((cols, rows)).tolist():
        a, b = int(rows[q]), int(cols[q])
        if dist[q] == 0.0 and b < kk:
            # overlapping: only needed when their intersection points lie outside the area
            px, py = first[q]
            if near is None or lmine[a]:
                nodes.add(px, py)
            continue
        for i, (px, py) in ((a, first[q]), (b, second[q])):
            if i >= kk or (near is not None and not lmine[i]):
                continue
            if math.isclose(math.hypot(px - cx[i], py - cy[i]), r[i], abs_tol=1e-6):
                nodes.add(px, py, int(i), math.atan2(py - cy[i], px - cx[i]))
            else:
                nodes.add(px, py)
    return nodes


def _add_wind_gaps(
    nodes: Nodes,
    problem: Problem,
    bn: bottleneck.Bottleneck,
    near: NDArray[np.bool_] | None = None,
) -> None:
    """In the wind: the ends of the fastest leg from each set to each other set that fits
    ``d_max`` (metres at V), both directions (the bottleneck path's own points), in the order
    of nested loops over the sets (the start and finish after the disks), each end only when
    the disk it lies on is in ``near`` (a mask ``(K,)``; ``None``: every disk). A pair of
    disks that meet adds one point (their still-air nearest point, needed only when their
    intersection points lie outside the area); an end on its disk's circle can slide."""
    cx, cy, r = problem.cx, problem.cy, problem.r
    kk = len(r)
    d_max = problem.max_disconnect_m
    e = bottleneck.edges_within(problem, bn, d_max)
    sel = np.flatnonzero(e.cost_m <= d_max)
    sel = sel[np.lexsort((e.b[sel], e.a[sel]))]
    a, b, cost = e.a[sel], e.b[sel], e.cost_m[sel]
    meet = (cost == 0.0) & (a < kk) & (b < kk)
    # per selected edge: its leaving end (on a) then its arriving end (on b), in that order
    k = np.column_stack([a, b]).ravel()
    pts = np.stack([e.leave_m[sel], e.arrive_m[sel]], axis=1).reshape(-1, 2)
    keep = np.column_stack([(~meet & (a < kk)) | (meet & (a < b)), ~meet & (b < kk)]).ravel()
    keep &= np.repeat((a != b) & ((a < kk) | (b < kk)), 2)
    if near is not None:
        keep &= (k < kk) & near[np.where(k < kk, k, 0)]
    plain = np.repeat(meet, 2)[keep]
    k, pts = k[keep], pts[keep]
    kc = np.where(k < kk, k, 0)
    d = np.hypot(pts[:, 0] - cx[kc], pts[:, 1] - cy[kc])
    on = ~plain & (np.abs(d - r[kc]) <= np.maximum(1e-9 * np.maximum(d, r[kc]), 1e-6))
    ang = np.where(on, np.arctan2(pts[:, 1] - cy[kc], pts[:, 0] - cx[kc]), 0.0)
    nodes.x += pts[:, 0].tolist()
    nodes.y += pts[:, 1].tolist()
    nodes.ca += np.where(on, k, -1).tolist()
    nodes.ta += ang.tolist()
    nodes.cb += [-1] * len(k)
    nodes.tb += [0.0] * len(k)


def reach_m(problem: Problem) -> float:
    """The longest outage run (m of the ground) that fits ``d_max``: ``d_max`` in still air,
    in the wind ``d_max`` over the smallest scale (the fastest direction's run)."""
    if problem.still:
        return problem.max_disconnect_m
    return problem.max_disconnect_m / float(min_scale(problem.time_rule))


def cost_m(problem: Problem, pts: NDArray[np.float64]) -> float:
    """The time of the polyline ``pts`` ``(N, 2)`` in metres at V (its length in still air,
    summed as the checker sums it)."""
    if problem.still:
        return float(np.sum(np.hypot(*np.diff(pts, axis=0).T)))
    x = np.ascontiguousarray(pts[:, 0], dtype=np.float64)
    y = np.ascontiguousarray(pts[:, 1], dtype=np.float64)
    return float(polyline_cost(problem.time_rule, x, y))


def search(
    problem: Problem,
    x: NDArray[np.float64],
    y: NDArray[np.float64],
    layer: NDArray[np.int64],
    skip: int,
    finish: int,
    eps: float = 0.0,
    heuristic: NDArray[np.float64] | None = None,
    max_labels: int = MAX_LABELS,
    radius_m: float = math.inf,
    bound_m: float = math.inf,
) -> tuple[NDArray[np.int64], NDArray[np.float64], float, int, int]:
    """Shortest feasible path from node 0 to ``finish`` over the points ``(x, y)``, edges no
    longer than ``radius_m`` unless a corridor of layers, no longer than ``bound_m`` (see
    :func:`planning._searches.graph_search`): ``(path, pads, length_m, labels, edges)``."""
    index = disk_index(problem)
    if problem.min_reconnect_m <= 0.0:
        path, length, labels, edges = interrupt.call(
            shortest_path,
            x,
            y,
            layer,
            skip,
            0,
            finish,
            index,
            radius_m,
            problem.max_disconnect_m,
            bound_m,
            problem.time_rule,
        )
        pads = np.zeros(len(path))
        return path, pads, float(length), int(labels), int(edges)
    path, pads, length, labels, edges = interrupt.call(
        graph_search,
        x,
        y,
        layer,
        skip,
        0,
        finish,
        index,
        radius_m,
        problem.max_disconnect_m,
        problem.min_reconnect_m,
        True,
        eps,
        max_labels,
        np.zeros(0) if heuristic is None else heuristic,
        bound_m,
        problem.time_rule,
    )
    return path, pads, float(length), int(labels), int(edges)


def distances_to_finish(
    problem: Problem, x: NDArray[np.float64], y: NDArray[np.float64], radius_m: float
) -> NDArray[np.float64]:
    """Shortest distances (m) to the finish (node 1) without ``tau_min`` over edges no longer
    than ``radius_m``: the A* heuristic of the searches with ``tau_min`` on those edges."""
    d: NDArray[np.float64] = interrupt.call(
        all_distances,
        x,
        y,
        1,
        disk_index(problem),
        radius_m,
        problem.max_disconnect_m,
        problem.time_rule,
    )
    return d


def edge_radius_m(problem: Problem) -> float:
    """Longest edge of the stage-1 graph (m): an outage run, a chord across a disk and another
    run, ``2 d_max + 2 r_max``. At least ``d_max`` and a disk's diameter, so the bottleneck
    path's own hops (nearest points of two disks, and chords inside one) are all edges and the
    graph has a path whenever the mission has one; longer straight stretches are chains of
    edges, straightened again by the polish and the tube pass (whose graph is complete)."""
    r_max = float(problem.r.max()) if len(problem.r) else 0.0
    return EDGE_RUNS * reach_m(problem) + 2.0 * r_max


_INDEX_CACHE: dict[bytes, Any] = {}


def disk_index(problem: Problem) -> Any:
    """The spatial index of the problem's disks (:mod:`planning._disk_index`), built once per
    set of disks (cells of twice the largest radius)."""
    key = problem.disks_m.tobytes()
    got = _INDEX_CACHE.get(key)
    if got is None:
        r_max = float(problem.r.max()) if len(problem.r) else 0.0
        got = build_index(problem.cx, problem.cy, problem.r, max(2.0 * r_max, 1.0))
        if len(_INDEX_CACHE) >= 8:
            _INDEX_CACHE.clear()
        _INDEX_CACHE[key] = got
    return got
