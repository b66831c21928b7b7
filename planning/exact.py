"""``exact``: the continuous shortest path under the outage limit (no grid).

Why a finite graph is enough (``docs/problem.md``, "The continuous optimum"): inside
coverage and inside an outage a bend can be straightened without lengthening any outage run,
so an optimal path is a polyline whose bends lie on coverage circles (circle-circle
intersections included). Every bend is covered, so the outage counter resets at every node.

The planner works in three stages:

1. **Graph.** Nodes are ``L_S``, ``L_F``, ``M`` samples on every circle (inside the area),
   every circle-circle and circle-edge intersection in the area, the nearest points of every
   pair of clipped disks (and of ``L_S``/``L_F`` to every disk) that lie within ``d_max`` of
   each other (the bottleneck path's own points, :mod:`planning.bottleneck`, so the graph
   has a feasible path whenever one exists), and :data:`TIGHT_SAMPLES` extra samples on each
   short arc whose points lie within ``d_max`` of a neighbour (where outage chords are tight
   and a coarse sampling would pick the wrong route). An edge is any straight segment whose
   outage runs all fit ``d_max``, evaluated lazily with the checker's own coverage kernel.
   A* over this graph gives an upper bound on the optimum that converges from above as
   ``M`` grows.
2. **Polish.** Each bend slides along its circle: a corridor graph with ``2 m + 1`` samples
   per bend in a window around its current position (on both circles for an intersection
   point), every bend twice (so a touch can open into a chord), edges between consecutive
   layers or skipping up to two (so bends can vanish), searched exactly; each window halves
   unless its bend moved to the window's edge, until all are below a micrometre. Each round's
   path is feasible and no longer than the last. The polish finds the local optimum of the
   route the graph chose; that the route is the right one is what the convergence tests show.
   **2b.** Without ``tau_min``, a second graph search over the stage-1 nodes within
   :data:`TUBE_M` of the polished path plus samples :data:`TUBE_REFINE` times denser on
   every circle there, polished again and kept if shorter: it lets the route gain a bend on
   a circle it did not touch (Map 1 at small ``tau_max`` needs it to converge).
3. **Verify.** The result is checked with :func:`planning.checker.check_path`; if the polish
   ever produced something the checker refuses, the graph path is returned instead.

With ``tau_min`` the labels also carry the connected length ``c`` since the last outage
(Pareto-optimal per node). Bends stay on circles, and a connected stretch that would end too
short may be *padded*: an out-and-back detour inside the disk at a node (any stretch length
can be realised inside a disk, so the optimum is unchanged and the search needs far fewer
labels). The search uses the distances to the finish without ``tau_min`` as its A*
heuristic, epsilon-dominance (:data:`TAU_MIN_LABEL_EPS_M`, coarsened when a label budget is
spent) and fewer samples (:data:`TAU_MIN_SAMPLES`). Accuracy under ``tau_min`` is verified
by tests only on the paper maps and small random cases.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from planning import bottleneck
from planning._search_kernels import all_distances, graph_search
from planning.checker import check_path
from planning.problem import Problem

#: Label budget of one search (a search that makes more gives up and says so).
MAX_LABELS = 20_000_000
#: Under tau_min, a search that makes more labels than this is retried with a coarser
#: epsilon-dominance (recorded as ``label_eps_m`` in the stats).
TAU_MIN_LABEL_BUDGET = 50_000
#: Samples on each short arc where outage chords to a neighbour are tight (see build_nodes).
TIGHT_SAMPLES = 24
#: ... fewer per arc when there are many arcs (at least 6 each).
TIGHT_BUDGET = 2000
#: Stage 2b: samples this many times denser than stage 1, within TUBE_M (m) of the path.
TUBE_REFINE = 8
TUBE_M = 60.0
#: Bend samples on each side of the current position in a polish round.
POLISH_SIDE = 4
#: Polish stops when every window is below this arc length (m).
POLISH_TOL_M = 1e-7
POLISH_MAX_ROUNDS = 400
#: ... or when this many rounds in a row shortened the path by less than 1e-7 m.
POLISH_STALE_ROUNDS = 25
#: Default samples per circle under tau_min (and in its smallest-limit bisection).
TAU_MIN_SAMPLES = 32
#: Epsilon-dominance (m) of the stage-1 labels under tau_min (the polish is exact).
TAU_MIN_LABEL_EPS_M = 0.5
#: Area test slack (m), as in the checker.
AREA_TOL_M = 1e-7


def default_samples(n_disks: int, tau_min: bool = False) -> int:
    """Samples per circle when the caller does not choose: about 2000 graph nodes in all,
    between 16 and 64 per circle (at most :data:`TAU_MIN_SAMPLES` under ``tau_min``, where
    each node holds many labels)."""
    m = int(min(64, max(16, 2000 // max(n_disks, 1))))
    return min(m, TAU_MIN_SAMPLES) if tau_min else m


@dataclass
class _Nodes:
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


def _inside(x: float, y: float, w: float, h: float) -> bool:
    return -AREA_TOL_M <= x <= w + AREA_TOL_M and -AREA_TOL_M <= y <= h + AREA_TOL_M


def build_nodes(problem: Problem, samples: int, bn: bottleneck.Bottleneck) -> _Nodes:
    """Nodes of the stage-1 graph (index 0 the start, 1 the finish)."""
    w, h = problem.width_m, problem.height_m
    cx, cy, r = problem.cx, problem.cy, problem.r
    use = bottleneck.usable_disks(problem)
    nodes = _Nodes([], [], [], [], [], [])
    nodes.add(*problem.start_m)
    nodes.add(*problem.finish_m)
    d_max = problem.max_disconnect_m
    idx = np.flatnonzero(use)
    for k in idx:
        for q in range(samples):
            t = 2.0 * math.pi * q / samples
            x, y = cx[k] + r[k] * math.cos(t), cy[k] + r[k] * math.sin(t)
            if _inside(x, y, w, h):
                nodes.add(x, y, int(k), t)
        # circle-edge intersections
        for ex in (0.0, w):
            s2 = r[k] ** 2 - (ex - cx[k]) ** 2
            if s2 >= 0:
                for sg in (-1.0, 1.0):
                    y = cy[k] + sg * math.sqrt(s2)
                    if -AREA_TOL_M <= y <= h + AREA_TOL_M:
                        nodes.add(ex, y, int(k), math.atan2(y - cy[k], ex - cx[k]))
        for ey in (0.0, h):
            s2 = r[k] ** 2 - (ey - cy[k]) ** 2
            if s2 >= 0:
                for sg in (-1.0, 1.0):
                    x = cx[k] + sg * math.sqrt(s2)
                    if -AREA_TOL_M <= x <= w + AREA_TOL_M:
                        nodes.add(x, ey, int(k), math.atan2(ey - cy[k], x - cx[k]))
    # circle-circle intersections
    for a_i, a in enumerate(idx):
        for b in idx[a_i + 1 :]:
            dx, dy = cx[b] - cx[a], cy[b] - cy[a]
            dc = math.hypot(dx, dy)
            if dc == 0.0 or dc >= r[a] + r[b] or dc <= abs(r[a] - r[b]):
                continue
            along = (r[a] ** 2 - r[b] ** 2 + dc * dc) / (2.0 * dc)
            half = math.sqrt(max(r[a] ** 2 - along * along, 0.0))
            mx, my = cx[a] + along * dx / dc, cy[a] + along * dy / dc
            for sg in (-1.0, 1.0):
                x, y = mx - sg * half * dy / dc, my + sg * half * dx / dc
                if _inside(x, y, w, h):
                    nodes.add(
                        x,
                        y,
                        int(a),
                        math.atan2(y - cy[a], x - cx[a]),
                        int(b),
                        math.atan2(y - cy[b], x - cx[b]),
                    )
    # dense samples where outage chords are tight: on each circle, the arc whose points lie
    # within d_max of another disk (or of an uncovered start/finish) when that arc is short
    base = 2.0 * math.pi / samples
    targets = [(cx[b], cy[b], r[b]) for b in idx] + [
        (px, py, 0.0) for px, py in (problem.start_m, problem.finish_m)
    ]
    arcs: list[tuple[int, float, float]] = []
    for k in idx:
        for tx, ty, tr in targets:
            dc = math.hypot(tx - cx[k], ty - cy[k])
            if dc <= r[k] + tr or dc - r[k] - tr > d_max:
                continue
            cos_half = (r[k] ** 2 + dc * dc - (tr + d_max) ** 2) / (2.0 * r[k] * dc)
            if cos_half <= -1.0:
                continue
            arcs.append((int(k), math.atan2(ty - cy[k], tx - cx[k]), math.acos(min(cos_half, 1.0))))
    # at most about TIGHT_BUDGET such samples in all
    per_arc = min(TIGHT_SAMPLES, max(6, TIGHT_BUDGET // max(len(arcs), 1)))
    for ka, mid, half in arcs:
        if 2.0 * half / per_arc >= base:
            continue
        for q in range(per_arc + 1):
            t = mid - half + 2.0 * half * q / per_arc
            x, y = cx[ka] + r[ka] * math.cos(t), cy[ka] + r[ka] * math.sin(t)
            if _inside(x, y, w, h):
                nodes.add(x, y, ka, t)
    # nearest points of clipped disks within d_max (the bottleneck path's own points)
    kk = len(r)
    wt, pts = bn.weights_m, bn.points_m
    for a_i, a in enumerate(idx):
        for b in list(idx[a_i + 1 :]) + [kk, kk + 1]:
            if not wt[a, b] <= d_max:
                continue
            if wt[a, b] == 0.0 and b < kk:
                # overlapping: only needed when their intersection points lie outside the area
                px, py = pts[a, b]
                nodes.add(px, py)
                continue
            for i, j in ((a, b), (b, a)):
                if j >= kk and i >= kk:
                    continue
                if i >= kk:
                    continue
                px, py = pts[i, j]
                if math.isclose(math.hypot(px - cx[i], py - cy[i]), r[i], abs_tol=1e-6):
                    nodes.add(px, py, int(i), math.atan2(py - cy[i], px - cx[i]))
                else:
                    nodes.add(px, py)
    return nodes


def _search(
    problem: Problem,
    x: NDArray[np.float64],
    y: NDArray[np.float64],
    layer: NDArray[np.int64],
    skip: int,
    finish: int,
    eps: float = 0.0,
    heuristic: NDArray[np.float64] | None = None,
    max_labels: int = MAX_LABELS,
) -> tuple[NDArray[np.int64], NDArray[np.float64], float, int, int]:
    path, pads, length, labels, edges = graph_search(
        x,
        y,
        layer,
        skip,
        0,
        finish,
        problem.cx,
        problem.cy,
        problem.r,
        problem.max_disconnect_m,
        problem.min_reconnect_m,
        True,
        eps,
        max_labels,
        np.zeros(0) if heuristic is None else heuristic,
    )
    return path, pads, float(length), int(labels), int(edges)


def _distances_to_finish(
    problem: Problem, x: NDArray[np.float64], y: NDArray[np.float64]
) -> NDArray[np.float64]:
    """Shortest distances (m) to the finish (node 1) without ``tau_min``: the A* heuristic
    of the searches with ``tau_min``."""
    d: NDArray[np.float64] = all_distances(
        x, y, 1, problem.cx, problem.cy, problem.r, problem.max_disconnect_m
    )
    return d


def detour(problem: Problem, x: float, y: float, pad_m: float) -> list[tuple[float, float]]:
    """Waypoints of an out-and-back detour of total length ``pad_m`` (m) from the covered
    point ``(x, y)`` inside the disk that covers it most deeply (and inside the area), ending
    back at ``(x, y)``; the point itself is not included at the start."""
    if pad_m <= 0.0:
        return []
    cx, cy, r = problem.cx, problem.cy, problem.r
    depth = r - np.hypot(x - cx, y - cy)
    k = int(np.argmax(depth))
    w, h = problem.width_m, problem.height_m
    best: tuple[float, float, float] | None = None
    # try the direction to the centre first, then a fan of others
    base = math.atan2(cy[k] - y, cx[k] - x) if depth[k] < r[k] else 0.0
    for j in range(16):
        ang = base + (math.pi / 8.0) * ((j + 1) // 2) * (1 if j % 2 else -1)
        ux, uy = math.cos(ang), math.sin(ang)
        # inside the disk: |p + t u - c| <= r
        px, py = x - cx[k], y - cy[k]
        b = px * ux + py * uy
        disc = b * b - (px * px + py * py - r[k] ** 2)
        if disc <= 0.0:
            continue
        t = -b + math.sqrt(disc)
        for lim, comp, pos in ((w, ux, x), (h, uy, y)):
            if comp > 0:
                t = min(t, (lim - pos) / comp)
            elif comp < 0:
                t = min(t, -pos / comp)
        t *= 0.9
        if best is None or t > best[0]:
            best = (t, ux, uy)
        if t >= pad_m / 2.0:
            break
    if best is None or best[0] <= 0.0:
        return []
    t, ux, uy = best
    trips = max(1, math.ceil(pad_m / (2.0 * t)))
    leg = pad_m / (2.0 * trips)
    far = (x + leg * ux, y + leg * uy)
    out: list[tuple[float, float]] = []
    for _ in range(trips):
        out += [far, (x, y)]
    return out


def with_detours(
    problem: Problem, pts: NDArray[np.float64], pads: NDArray[np.float64]
) -> NDArray[np.float64]:
    """Insert the padding detours after each waypoint that has one."""
    out: list[tuple[float, float]] = []
    for (x, y), pad in zip(pts, pads, strict=True):
        out.append((float(x), float(y)))
        out += detour(problem, float(x), float(y), float(pad))
    return np.array(out, dtype=np.float64)


def _polish(
    problem: Problem, nodes: _Nodes, path: list[int], window0: float
) -> tuple[NDArray[np.float64], NDArray[np.float64], int]:
    """Stage 2: slide the bends along their circles. Returns waypoints and rounds used."""
    cx, cy, r = problem.cx, problem.cy, problem.r
    w, h = problem.width_m, problem.height_m
    # one record per bend: [x, y, ca, ta, cb, tb, window_a, window_b]
    bends = [
        [
            nodes.x[i],
            nodes.y[i],
            nodes.ca[i],
            nodes.ta[i],
            nodes.cb[i],
            nodes.tb[i],
            window0,
            window0,
        ]
        for i in path
    ]
    m = POLISH_SIDE
    rounds = 0
    best_len = math.inf
    pads = np.zeros(len(bends))
    widest = window0 * float(np.max(r)) if len(r) else 0.0
    stale = 0
    for rounds in range(1, POLISH_MAX_ROUNDS + 1):  # noqa: B007
        xs: list[float] = []
        ys: list[float] = []
        ls: list[int] = []
        src: list[tuple[int, int, int]] = []  # (bend, circle slot 0/1/-1, k)
        nb = len(bends)
        for li, b in enumerate(bends):
            # every interior bend twice (entry and exit copies), so a touch can open into a
            # chord; the corridor may skip either copy, or both (dropping the bend)
            ends = li == 0 or li == nb - 1
            copies = (0,) if li == 0 else (2 * nb - 3,) if li == nb - 1 else (2 * li - 1, 2 * li)
            for lay in copies:
                xs.append(b[0])
                ys.append(b[1])
                ls.append(lay)
                src.append((li, -1, 0))
                if ends:
                    continue
                for slot in (0, 1):
                    c = int(b[2 + 2 * slot])
                    if c < 0:
                        continue
                    t0 = b[3 + 2 * slot]
                    win = b[6 + slot]
                    for k in range(-m, m + 1):
                        if k == 0:
                            continue
                        t = t0 + win * k / m
                        px, py = cx[c] + r[c] * math.cos(t), cy[c] + r[c] * math.sin(t)
                        if _inside(px, py, w, h):
                            xs.append(px)
                            ys.append(py)
                            ls.append(lay)
                            src.append((li, slot, k))
        finish = len(xs) - 1
        # under tau_min the corridor's labels are pruned within a tenth of the widest window
        # (exact in the limit: the windows shrink to micrometres)
        eps = 0.1 * widest if problem.min_reconnect_m > 0.0 else 0.0
        p, pads_p, length, _, _ = _search(
            problem,
            np.array(xs),
            np.array(ys),
            np.array(ls, dtype=np.int64),
            3,
            finish,
            eps,
            None,
            TAU_MIN_LABEL_BUDGET,
        )
        if len(p) == 0:  # the current path is in the corridor: only a spent label budget
            break
        new: list[list[float]] = []
        new_pads: list[float] = []
        for q, pad in zip(p, pads_p, strict=True):
            li, slot, k = src[int(q)]
            b = list(bends[li])
            if slot >= 0:
                c = int(b[2 + 2 * slot])
                win = b[6 + slot]
                t = b[3 + 2 * slot] + win * k / m
                b = [xs[int(q)], ys[int(q)], c, t, -1, 0.0, win if abs(k) == m else win * 0.5, 0.0]
            else:
                b[6] *= 0.5
                b[7] *= 0.5
            if new and new[-1][0] == b[0] and new[-1][1] == b[1]:
                new_pads[-1] += float(pad)  # both copies at one point: one bend
                continue
            new.append(b)
            new_pads.append(float(pad))
        pads = np.array(new_pads)
        bends = new
        improved = length < best_len - 1e-7
        stale = 0 if improved else stale + 1
        best_len = min(best_len, length)
        widest = 0.0
        for b in bends[1:-1]:
            for slot in (0, 1):
                c = int(b[2 + 2 * slot])
                if c >= 0:
                    widest = max(widest, b[6 + slot] * r[c])
        if (widest < POLISH_TOL_M and not improved) or stale >= POLISH_STALE_ROUNDS:
            break
    return np.array([[b[0], b[1]] for b in bends], dtype=np.float64), pads, rounds


def _tube_pass(
    problem: Problem, nodes: _Nodes, pts: NDArray[np.float64], samples: int
) -> tuple[NDArray[np.float64] | None, float]:
    """Search the stage-1 nodes within :data:`TUBE_M` of the path ``pts`` plus samples
    :data:`TUBE_REFINE` times denser on every circle there, then polish the result. Returns
    the waypoints and their length (m), or ``(None, inf)``."""
    cx, cy, r = problem.cx, problem.cy, problem.r
    w, h = problem.width_m, problem.height_m
    fine = samples * TUBE_REFINE
    t = 2.0 * math.pi * np.arange(fine) / fine
    a, b = pts[:-1], pts[1:]
    ab = b - a
    ab2 = np.maximum(np.sum(ab * ab, axis=1), 1e-300)

    def near_path(q: NDArray[np.float64]) -> NDArray[np.bool_]:
        u = np.clip(((q[:, None, :] - a[None]) * ab[None]).sum(-1) / ab2[None], 0.0, 1.0)
        foot = a[None] + u[..., None] * ab[None]
        dist = np.min(np.hypot(*(q[:, None, :] - foot).transpose(2, 0, 1)), axis=1)
        return np.asarray(dist <= TUBE_M)

    # the stage-1 nodes in the tube (start and finish always), then the dense samples
    keep = near_path(np.column_stack([nodes.x, nodes.y]))
    keep[:2] = True
    tube = _Nodes([], [], [], [], [], [])
    for i in np.flatnonzero(keep):
        tube.add(nodes.x[i], nodes.y[i], nodes.ca[i], nodes.ta[i], nodes.cb[i], nodes.tb[i])
    for k in np.flatnonzero(bottleneck.usable_disks(problem)):
        px = cx[k] + r[k] * np.cos(t)
        py = cy[k] + r[k] * np.sin(t)
        for i in np.flatnonzero(near_path(np.column_stack([px, py]))):
            if _inside(px[i], py[i], w, h):
                tube.add(px[i], py[i], int(k), float(t[i]))
    x, y = np.array(tube.x), np.array(tube.y)
    path, _, _, _, _ = _search(problem, x, y, np.full(len(x), -1, dtype=np.int64), 0, 1)
    if len(path) == 0:
        return None, math.inf
    out, _, _ = _polish(problem, tube, [int(i) for i in path], 2.0 * math.pi / fine)
    return out, float(np.sum(np.hypot(*np.diff(out, axis=0).T)))


def solve(
    problem: Problem,
    samples_per_circle: int | None = None,
    polish: bool = True,
    label_eps_m: float | None = None,
) -> tuple[NDArray[np.float64] | None, dict[str, Any], str]:
    """The continuous shortest feasible path.

    Parameters
    ----------
    problem
        The planning problem (metres).
    samples_per_circle
        ``M``, samples on every coverage circle in the stage-1 graph (default:
        :func:`default_samples`).
    polish
        Run stage 2 (sliding the bends); without it the result is the stage-1 graph path.
    label_eps_m
        Epsilon-dominance (m) of the stage-1 labels under ``tau_min`` (default
        :data:`TAU_MIN_LABEL_EPS_M`; 0 for the exact graph optimum). Unused without
        ``tau_min``, where one label per node is exact.

    Returns
    -------
    waypoints, stats, reason
        Waypoints ``(N, 2)`` (m) or ``None`` when no path exists; statistics
        (``graph_nodes``, ``graph_edges``, ``labels``, ``graph_length_m``, ``polish_rounds``,
        ``bottleneck_m``); the reason when there is no path.
    """
    bn = bottleneck.solve(problem)
    use = bottleneck.usable_disks(problem)
    samples = (
        samples_per_circle
        if samples_per_circle is not None
        else default_samples(int(use.sum()), problem.min_reconnect_m > 0.0)
    )
    stats: dict[str, Any] = {"samples_per_circle": int(samples), "bottleneck_m": bn.value_m}
    d_max = problem.max_disconnect_m
    if bn.value_m > d_max:
        return (
            None,
            stats,
            (f"no path exists: some outage must last {bn.value_m:.1f} m > limit {d_max:.1f} m"),
        )
    label_eps = 0.0
    if problem.min_reconnect_m > 0.0:
        label_eps = TAU_MIN_LABEL_EPS_M if label_eps_m is None else label_eps_m
    nodes = build_nodes(problem, samples, bn)
    x, y = np.array(nodes.x), np.array(nodes.y)
    layer = np.full(len(x), -1, dtype=np.int64)
    heuristic = None
    if problem.min_reconnect_m > 0.0:
        heuristic = _distances_to_finish(problem, x, y)
    # under tau_min, coarsen the epsilon-dominance when a search exhausts its label budget:
    # with padding, a coarser epsilon never loses feasibility, only optimality on the graph
    eps_steps = [label_eps]
    if problem.min_reconnect_m > 0.0 and label_eps_m is None:
        eps_steps += [0.02 * problem.min_reconnect_m, 0.1 * problem.min_reconnect_m]
    for eps in eps_steps:
        budget = MAX_LABELS if eps == eps_steps[-1] else TAU_MIN_LABEL_BUDGET
        path, pads, length, labels, edges = _search(
            problem, x, y, layer, 0, 1, eps, heuristic, budget
        )
        stats.update(graph_nodes=len(x), graph_edges=edges, labels=labels, label_eps_m=eps)
        if len(path) or labels < budget:
            break
    if len(path) == 0:
        if labels >= MAX_LABELS:
            return None, stats, f"exact: gave up after {MAX_LABELS} labels"
        return None, stats, "exact: no feasible path in the graph"
    stats["graph_length_m"] = length
    coarse = with_detours(problem, np.column_stack([x[path], y[path]]), pads)
    if not polish:
        stats["polish_rounds"] = 0
        return coarse, stats, ""
    pts, pads, rounds = _polish(problem, nodes, [int(i) for i in path], 2.0 * math.pi / samples)
    stats["polish_rounds"] = rounds
    if problem.min_reconnect_m <= 0.0 and len(pts) > 2:
        # stage 2b: a dense graph in a tube around the polished path, on every circle
        # (lets the route gain a bend on a circle it did not touch), polished again; kept
        # if shorter. A feasible straight line is already optimal.
        pts2, length2 = _tube_pass(problem, nodes, pts, samples)
        if pts2 is not None and length2 < float(np.sum(np.hypot(*np.diff(pts, axis=0).T))):
            pts, pads = pts2, np.zeros(len(pts2))
            stats["tube_pass"] = True
    pts = with_detours(problem, pts, pads)
    area = (problem.width_m, problem.height_m)
    chk = check_path(pts, problem.disks_m, area)
    if chk.violations(d_max, problem.min_reconnect_m) or chk.length_m > length + 1e-6:
        stats["polish_fallback"] = True
        return coarse, stats, ""
    return pts, stats, ""


def min_feasible_disconnect_m(problem: Problem, samples_per_circle: int = TAU_MIN_SAMPLES) -> float:
    """Smallest ``d_max`` (m) for which the stage-1 graph has a feasible path, honouring
    ``tau_min``: bisection from the bottleneck value (a lower bound) to 0.1% or 0.01 s of
    flight. Without ``tau_min`` use :func:`planning.bottleneck.solve`, which is exact.
    ``inf`` when no limit up to four times the area's perimeter gives a path."""
    bn = bottleneck.solve(problem)

    def feasible(d_max_m: float) -> bool:
        p = dataclasses.replace(problem, max_disconnect_m=d_max_m)
        nodes = build_nodes(p, samples_per_circle, bn)
        x, y = np.array(nodes.x), np.array(nodes.y)
        layer = np.full(len(x), -1, dtype=np.int64)
        heuristic = _distances_to_finish(p, x, y)
        if not np.isfinite(heuristic[0]):
            return False
        # padding repairs any shortfall of connected length, so a coarse epsilon-dominance
        # keeps feasibility exact and the search cheap
        eps = max(TAU_MIN_LABEL_EPS_M, 0.05 * p.min_reconnect_m)
        path, *_ = _search(p, x, y, layer, 0, 1, eps, heuristic)
        return len(path) > 0

    lo = bn.value_m
    if feasible(lo):
        return lo
    cap = 8.0 * (problem.width_m + problem.height_m)
    hi = max(2.0 * lo, problem.speed_mps)
    while not feasible(hi):
        lo = hi
        hi *= 2.0
        if hi > cap:
            return math.inf
    tol = max(1e-3 * lo, 0.01 * problem.speed_mps) * 0.5
    while hi - lo > tol:
        mid = 0.5 * (lo + hi)
        if feasible(mid):
            hi = mid
        else:
            lo = mid
    return hi
