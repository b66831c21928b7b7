"""``exact``: the continuous shortest path under the outage limit (no grid).

Why a finite graph is enough (``docs/problem.md``, "The continuous optimum"): inside
coverage and inside an outage a bend can be straightened without lengthening any outage run,
so an optimal path is a polyline whose bends lie on coverage circles (circle-circle
intersections included). Every bend is covered, so the outage counter resets at every node.

The planner works in three stages (the graph in :mod:`planning.exact_graph`, the polish in
:mod:`planning.polish`):

1. **Graph.** Nodes are ``L_S``, ``L_F``, ``M`` samples on every circle (inside the area),
   every circle-circle and circle-edge intersection in the area, the nearest points of every
   pair of clipped disks (and of ``L_S``/``L_F`` to every disk) that lie within ``d_max`` of
   each other (the bottleneck path's own points, :mod:`planning.bottleneck`, so the graph
   has a feasible path whenever one exists), and
   :data:`planning.exact_graph.TIGHT_SAMPLES` extra samples on each
   short arc whose points lie within ``d_max`` of a neighbour (where outage chords are tight
   and a coarse sampling would pick the wrong route; without ``tau_min``, where stage 2a
   samples densely near the path, :data:`planning.exact_graph.TIGHT_SAMPLES_TUBE`). An edge
   is any straight segment whose outage runs all fit ``d_max``, evaluated lazily with the
   checker's own coverage kernel. A* over this graph gives an upper bound on the optimum
   that converges from above as ``M`` grows.
2. **Tube and polish.** **2a.** Without ``tau_min``, a second graph search over the
   stage-1 nodes within :data:`planning.polish.TUBE_M` of the graph path plus
   :func:`tube_samples` samples per circle there (512 on the paper's maps): it lets the
   route gain a bend on a circle it did not touch, and starts the polish from a path whose
   bends are already within a few metres of their places. **2b.** The polish: each bend
   slides along its circle, a corridor graph with ``2 m + 1`` samples per bend in a window
   around its current position (on both circles for an intersection point), every bend
   twice (so a touch can open into a chord), edges between consecutive layers or skipping
   up to two (so bends can vanish), searched exactly; each window halves unless its bend
   moved to the window's edge. Once every window is under a metre (without ``tau_min``),
   edges join consecutive layers only and windows shrink fourfold, until all are below
   :data:`planning.polish.POLISH_TOL_M` (0.1 mm; a micrometre's tenth under ``tau_min``).
   Each round's path is feasible and no longer than the last. The polish finds the local
   optimum of the route the graph chose; that the route is the right one is what the
   convergence tests show (and ``tests/planning/test_exact_before.py`` that the answers
   are those the fixture ``tests/fixtures/planning/exact_before.json`` records).
3. **Verify.** The result is checked with :func:`planning.checker.check_path`; if the polish
   ever produced something the checker refuses, the graph path is returned instead.

In the forecast wind (``problem.time_rule``, ``V`` the airspeed) every stage counts in
metres at V: a leg costs its length times ``V`` over its ground speed (the wind triangle),
and every outage run along it is stretched by the same factor (:mod:`planning._wind`). The
time of a straight leg is a norm of its displacement (not symmetric), so the argument above
holds word for word (``docs/problem.md``, "The optimum in the wind"); the bottleneck is
directed and its points are the ends of the fastest chord each way between two sets. With a
forecast error the runs are timed in the slowest wind within it, the costs in the forecast.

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
from typing import Any

import numpy as np
from numpy.typing import NDArray

from planning import bottleneck
from planning._kernels import near_polyline
from planning._polish_kernels import line_gap
from planning._wind import leg_scale, min_scale
from planning.budget import MAX_STAGE1_NODES, MAX_STAGE1_WORK, graph_work
from planning.checker import Clock, PathCheck, check_path, time_check
from planning.exact_graph import (
    MAX_LABELS,
    TIGHT_SAMPLES,
    TIGHT_SAMPLES_TUBE,
    build_nodes,
    cost_m,
    distances_to_finish,
    edge_radius_m,
    search,
)
from planning.polish import TAU_MIN_LABEL_BUDGET, TUBE_M, line_pass, tube_pass
from planning.polish import polish as polish_path
from planning.problem import Problem
from scenarios.errors import PlanningError

#: Default samples per circle under tau_min (and in its smallest-limit bisection).
TAU_MIN_SAMPLES = 32
#: Default samples per circle under tau_min: about DEFAULT_NODES graph nodes in all, between
#: MIN_SAMPLES and TAU_MIN_SAMPLES per circle.
DEFAULT_NODES = 2000
MIN_SAMPLES = 16
#: Default samples per circle without tau_min, where stage 1 only has to find the route
#: (the tube pass samples densely near it).
SAMPLES = 16
#: The tube pass samples TUBE_REFINE times as densely as stage 1, and at least as densely as
#: TUBE_REFINE times a stage 1 of up to TUBE_BASE_SAMPLES per circle (on a small map the
#: tube pass takes at least 8 x 64 = 512 samples per circle).
TUBE_REFINE = 8
TUBE_BASE_SAMPLES = 64
#: Epsilon-dominance (m) of the stage-1 labels under tau_min (the polish is exact).
TAU_MIN_LABEL_EPS_M = 0.5
#: In the wind without ``tau_min``, when the straight line breaks the limit, first try the
#: tube pass round the line itself within its tube's bound (:func:`planning.polish.line_pass`:
#: when it finds a path, that path is the dense graph's optimum and stage 1 is not needed);
#: ``False``: always the whole pipeline (the reference the tests compare it with), and the
#: straight line judged by the clock alone (:func:`_line_feasible`).
LINE_SHORTCUT = True


def default_samples(n_disks: int, tau_min: bool = False) -> int:
    """Samples per circle when the caller does not choose: :data:`SAMPLES` without
    ``tau_min``; under it about 2000 graph nodes in all, between :data:`MIN_SAMPLES` and
    :data:`TAU_MIN_SAMPLES` per circle (each node holds many labels and no tube pass
    follows)."""
    if not tau_min:
        return SAMPLES
    return int(min(TAU_MIN_SAMPLES, max(MIN_SAMPLES, DEFAULT_NODES // max(n_disks, 1))))


def tube_samples(n_disks: int, samples: int) -> int:
    """Samples per circle of the tube pass after a stage 1 of ``samples`` per circle."""
    base = min(TUBE_BASE_SAMPLES, max(MIN_SAMPLES, DEFAULT_NODES // max(n_disks, 1)))
    return TUBE_REFINE * max(samples, base)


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


def refuse_unbounded_graph(problem: Problem, samples: int) -> None:
    """Refuse, in one line and before building anything, a stage-1 graph whose work is out of
    reach (:func:`planning.budget.graph_work`): the pairs of stations within the limit's reach
    each add nodes, and each node's candidate edges are the nodes within the edge radius."""
    nodes, work = graph_work(problem, samples, edge_radius_m(problem))
    if nodes > MAX_STAGE1_NODES or work > MAX_STAGE1_WORK:
        raise PlanningError(
            f"exact: a graph of about {nodes:.3g} nodes and {work:.3g} candidate edges "
            f"(tau_max = {problem.max_disconnect_m / problem.speed_mps:g} s on "
            f"{int(np.count_nonzero(problem.r > 0))} stations) is over the limit of "
            f"{MAX_STAGE1_NODES:.3g} nodes and {MAX_STAGE1_WORK:.3g} candidate edges "
            "(a smaller --max-disconnect-s or --samples-per-circle)"
        )


def solve(
    problem: Problem,
    samples_per_circle: int | None = None,
    polish: bool = True,
    label_eps_m: float | None = None,
    complete_graph: bool = False,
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
    complete_graph
        Every node pair a candidate edge in stage 1 and the tube pass (slower by far at
        regional scale; the tests' reference), instead of pairs within
        :func:`planning.exact_graph.edge_radius_m`.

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
        if not problem.still:
            v = problem.speed_mps
            return (
                None,
                stats,
                f"no path exists: in the forecast wind some outage must last "
                f"{bn.value_m / v:.2f} s > limit {d_max / v:.2f} s",
            )
        return (
            None,
            stats,
            (f"no path exists: some outage must last {bn.value_m:.1f} m > limit {d_max:.1f} m"),
        )
    line = np.array([problem.start_m, problem.finish_m], dtype=np.float64)
    line_check = check_path(line, problem.disks_m, (problem.width_m, problem.height_m))
    if _line_feasible(problem, line_check, d_max):
        # a feasible straight line is the shortest path there is (in the wind the fastest:
        # a leg's time is a norm of its displacement)
        stats.update(graph_nodes=0, graph_edges=0, labels=0, polish_rounds=0, straight=True)
        return line, stats, ""
    tight = TIGHT_SAMPLES if problem.min_reconnect_m > 0.0 else TIGHT_SAMPLES_TUBE
    if LINE_SHORTCUT and polish and not problem.still and problem.min_reconnect_m <= 0.0:
        got = _line_shortcut(problem, samples, bn, use, complete_graph)
        if got is not None:
            found = got.pop("waypoints")
            stats.update(got)
            return found, stats, ""
    refuse_unbounded_graph(problem, samples)
    label_eps = 0.0
    if problem.min_reconnect_m > 0.0:
        label_eps = TAU_MIN_LABEL_EPS_M if label_eps_m is None else label_eps_m
    nodes = build_nodes(problem, samples, bn, tight)
    x, y = np.array(nodes.x), np.array(nodes.y)
    layer = np.full(len(x), -1, dtype=np.int64)
    radius = math.inf if complete_graph else edge_radius_m(problem)
    heuristic = None
    if problem.min_reconnect_m > 0.0:
        heuristic = distances_to_finish(problem, x, y, radius)
    # under tau_min, coarsen the epsilon-dominance when a search exhausts its label budget:
    # with padding, a coarser epsilon never loses feasibility, only optimality on the graph
    eps_steps = [label_eps]
    if problem.min_reconnect_m > 0.0 and label_eps_m is None:
        eps_steps += [0.02 * problem.min_reconnect_m, 0.1 * problem.min_reconnect_m]
    for eps in eps_steps:
        budget = MAX_LABELS if eps == eps_steps[-1] else TAU_MIN_LABEL_BUDGET
        path, pads, length, labels, edges = search(
            problem, x, y, layer, 0, 1, eps, heuristic, budget, radius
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
    pts: NDArray[np.float64] | None = None
    if problem.min_reconnect_m <= 0.0 and len(path) > 2:
        # stage 2 without tau_min: a dense graph in a tube around the graph path, on every
        # circle (lets the route gain a bend on a circle it did not touch), then polished. A
        # feasible straight line is already optimal.
        gp = np.column_stack([x[path], y[path]])
        fine = tube_samples(int(use.sum()), samples)
        pts, _, rounds = tube_pass(problem, nodes, gp, fine, complete_graph)
        if pts is not None:
            pads = np.zeros(len(pts))
            stats["tube_pass"] = True
    if pts is None:
        pts, pads, rounds = polish_path(
            problem, nodes, [int(i) for i in path], 2.0 * math.pi / samples
        )
    stats["polish_rounds"] = rounds
    pts = with_detours(problem, pts, pads)
    if _refused(problem, pts, length):
        stats["polish_fallback"] = True
        return coarse, stats, ""
    return pts, stats, ""


def _line_shortcut(
    problem: Problem,
    samples: int,
    bn: bottleneck.Bottleneck,
    use: NDArray[np.bool_],
    complete_graph: bool,
) -> dict[str, Any] | None:
    """The tube pass round the straight line within its tube's bound
    (:func:`planning.polish.line_pass`) on the stage-1 nodes of the disks that come within
    :data:`planning.polish.TUBE_M` (and a metre) of the line: the stats and the waypoints
    (key ``waypoints``) when it finds a path the checker accepts within the bound, else
    ``None`` (the whole pipeline runs). Not tried when a stretch of the line's tube meets no
    disk over more than the limit (:func:`planning._polish_kernels.line_gap`): no path
    inside the tube is feasible."""
    (sx, sy), (fx, fy) = problem.start_m, problem.finish_m
    gap = line_gap(
        float(sx), float(sy), float(fx), float(fy), TUBE_M, problem.cx, problem.cy, problem.r
    )
    if gap * float(min_scale(problem.time_rule)) > problem.max_disconnect_m:
        return None  # no path within the tube fits the limit
    line = np.array([problem.start_m, problem.finish_m], dtype=np.float64)
    near = near_polyline(
        problem.cx,
        problem.cy,
        np.ascontiguousarray(line[:, 0]),
        np.ascontiguousarray(line[:, 1]),
        problem.r + (TUBE_M + 1.0),
    )
    nodes = build_nodes(problem, samples, bn, TIGHT_SAMPLES_TUBE, near)
    fine = tube_samples(int(use.sum()), samples)
    pts, bound, rounds = line_pass(problem, nodes, fine, complete_graph)
    if pts is None or _refused(problem, pts, bound):
        return None
    return dict(
        waypoints=pts,
        graph_nodes=len(nodes.x),
        graph_edges=0,
        labels=0,
        polish_rounds=rounds,
        tube_pass=True,
        line_shortcut=True,
    )


def _line_feasible(problem: Problem, line_check: PathCheck, d_max_m: float) -> bool:
    """Whether the straight line from the start to the finish (checked: ``line_check``) meets
    ``d_max_m`` and the problem's ``tau_min`` (metres at V): on lengths in still air, on
    durations in the wind."""
    if problem.still:
        return not line_check.violations(d_max_m, problem.min_reconnect_m)
    (sx, sy), (fx, fy) = problem.start_m, problem.finish_m
    gp = problem.time_rule
    if LINE_SHORTCUT and (len(gp) < 6 or gp[5] <= 0.0):
        # one leg: each outage lasts its length times the leg's scale (metres at V), so a
        # run clearly over the limit so scaled decides it without the clock
        scale = float(leg_scale(gp, float(fx - sx), float(fy - sy)))
        if line_check.longest_outage_m * scale > d_max_m * (1.0 + 1e-9) + 1e-9:
            return False
    v = problem.speed_mps
    line = np.array([problem.start_m, problem.finish_m], dtype=np.float64)
    timing = time_check(line_check, Clock.along(line, problem.speed))
    return not timing.violations(d_max_m / v, problem.min_reconnect_m / v)


def _refused(problem: Problem, pts: NDArray[np.float64], length: float) -> bool:
    """Whether the checker refuses the polished ``pts`` or finds them slower than the graph
    path's ``length`` (metres at V): in still air on lengths, in the wind on durations."""
    area = (problem.width_m, problem.height_m)
    chk = check_path(pts, problem.disks_m, area)
    if problem.still:
        return bool(
            chk.violations(problem.max_disconnect_m, problem.min_reconnect_m)
            or chk.length_m > length + 1e-6
        )
    v = problem.speed_mps
    timing = time_check(chk, Clock.along(pts, problem.speed))
    limits = (problem.max_disconnect_m / v, problem.min_reconnect_m / v)
    return bool(timing.violations(*limits) or cost_m(problem, pts) > length + 1e-6)


def min_feasible_disconnect_m(
    problem: Problem, samples_per_circle: int = TAU_MIN_SAMPLES, complete_graph: bool = False
) -> float:
    """Smallest ``d_max`` (m) for which the stage-1 graph has a feasible path, honouring
    ``tau_min``: bisection from the bottleneck value (a lower bound) to 0.1% or 0.01 s of
    flight. Without ``tau_min`` use :func:`planning.bottleneck.solve`, which is exact.
    ``inf`` when no limit up to four times the area's perimeter gives a path."""
    bn = bottleneck.solve(problem)

    line = np.array([problem.start_m, problem.finish_m], dtype=np.float64)
    line_check = check_path(line, problem.disks_m, (problem.width_m, problem.height_m))

    def feasible(d_max_m: float) -> bool:
        if _line_feasible(problem, line_check, d_max_m):
            return True
        p = dataclasses.replace(problem, max_disconnect_m=d_max_m)
        refuse_unbounded_graph(p, samples_per_circle)
        nodes = build_nodes(p, samples_per_circle, bn)
        x, y = np.array(nodes.x), np.array(nodes.y)
        layer = np.full(len(x), -1, dtype=np.int64)
        radius = math.inf if complete_graph else edge_radius_m(p)
        heuristic = distances_to_finish(p, x, y, radius)
        if not np.isfinite(heuristic[0]):
            return False
        # padding repairs any shortfall of connected length, so a coarse epsilon-dominance
        # keeps feasibility exact and the search cheap
        eps = max(TAU_MIN_LABEL_EPS_M, 0.05 * p.min_reconnect_m)
        path, *_ = search(p, x, y, layer, 0, 1, eps, heuristic, MAX_LABELS, radius)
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
