"""``exact`` on a radio map: the shortest (fastest, in the wind) path bending on the covered
region's boundary.

Why the boundary (``docs/problem.md``, "Planning on a radio map"): a bend strictly inside
coverage, or strictly inside an outage, can be straightened locally without lengthening any
outage run, so an optimal path bends only on the boundary of the covered region, here a union
of closed raster cells whose boundary is made of cell edges. The planner:

1. **Graph.** Nodes: the start, the finish and every corner of a boundary cell edge (plus
   samples :data:`EDGE_SAMPLES` per edge), all covered; in still air without ``tau_min`` not
   the reflex vertices (:mod:`planning._raster_nodes`). On a small map every node pair is a
   candidate edge; on a larger one (or, without the reflex vertices, a wide one: see
   :data:`LOCAL_WHEN_WIDE`) only pairs within the *edge radius* (an outage's longest
   possible ground length, :func:`edge_radius_m`) are, and covered cell corners on a lattice
   a third of that radius apart join the nodes so that a path can cross a wide covered region.
   An edge's coverage is walked exactly on the raster
   (:func:`planning._raster_kernels.raster_cover`), its outage state carried with the disk
   planners' step rule, and timed in the forecast wind; A* with Pareto labels
   ``(cost, connected length)`` under ``tau_min`` (one label a node without it).
2. **Polish.** Bends are dropped where the path stays feasible, else slid along the axes (the
   boundary's edges) by steps halving from one cell down to :data:`POLISH_TOL_M`; every move
   kept is feasible and cheaper (:func:`planning._raster_polish.polish`).

The answer is an upper bound of the continuous optimum on the raster that converges as the
samples grow; the planner front end re-checks it on the same raster.
"""

from __future__ import annotations

import hashlib
import math
import weakref
from typing import Any

import numpy as np
from numpy.typing import NDArray

from planning import _raster_nodes, interrupt
from planning import _raster_polish as rp
from planning import _raster_search as rs
from planning._raster_kernels import point_covered
from planning._wind import min_scale
from planning.kept import keep
from planning.problem import Problem
from planning.raster import RasterCover, boundary_nodes
from scenarios.errors import PlanningError

#: Samples per boundary cell edge (1: its corners only; the polish slides the bends along
#: the edges: on Map 2 at 2 s, 2 samples gave a path 0.04% shorter in 3x the time).
EDGE_SAMPLES = 1
#: Up to this many nodes every pair is a candidate edge (no radius, no lattice).
COMPLETE_NODES = 1500
#: The polish's smallest slide (m).
POLISH_TOL_M = 0.01
#: Label budget of the search (memory: about 70 bytes a label; its queue holds at most one
#: entry per label).
MAX_LABELS = 20_000_000
#: Epsilon-dominance of the labels under ``tau_min`` (m).
LABEL_EPS_M = 0.5
#: The most graph nodes (boundary samples and lattice points) a map may make.
MAX_NODES = 400_000


#: The edge radius is at least this many cells (the lattice is a third of it apart).
MIN_RADIUS_CELLS = 24


def edge_radius_m(problem: Problem, cover: RasterCover) -> float:
    """The ground length of the longest outage the limit allows (in the fastest direction),
    plus two cells, and at least :data:`MIN_RADIUS_CELLS` cells: longer edges are only
    needed through coverage, which the lattice spans."""
    ms = float(min_scale(problem.time_rule))
    r = 1.05 * problem.max_disconnect_m / ms + 2.0 * cover.cell_m
    return max(r, MIN_RADIUS_CELLS * cover.cell_m)


def _lattice(cover: RasterCover, spacing_m: float) -> NDArray[np.float64]:
    """Covered cell corners about ``spacing_m`` apart: ``(N, 2)``."""
    ny, nx = cover.mask.shape
    k = max(2, int(spacing_m / cover.cell_m))
    jj, ii = np.meshgrid(np.arange(0, nx + 1, k), np.arange(0, ny + 1, k))
    xs = cover.x0_m + jj.ravel() * cover.cell_m
    ys = cover.y0_m + ii.ravel() * cover.cell_m
    pad = np.zeros((ny + 2, nx + 2), dtype=bool)
    pad[1:-1, 1:-1] = cover.mask.astype(bool)
    # corner (i, j) touches cells (i-1..i, j-1..j): pad rows i..i+1, columns j..j+1
    near = pad[:-1, :-1] | pad[1:, :-1] | pad[:-1, 1:] | pad[1:, 1:]  # (ny + 1, nx + 1)
    keep = near[ii.ravel(), jj.ravel()]
    return np.column_stack([xs[keep], ys[keep]]) if len(xs) else np.zeros((0, 2))


#: Whether :func:`graph_nodes` leaves out the reflex vertices where
#: :func:`planning._raster_nodes.prunable` allows it (``False``: every boundary sample, the
#: reference ``benchmarks/planning_radiomap_nodes.py`` times beside it).
PRUNE_REFLEX = True
#: Where the reflex vertices are left out, the graph is local (edges within the edge radius,
#: and the lattice) on an area wider than :data:`WIDE_AREA_RADII` edge radii, however few
#: its nodes (``False``: local beyond :data:`COMPLETE_NODES` nodes only).
LOCAL_WHEN_WIDE = True
#: See :data:`LOCAL_WHEN_WIDE` (the area's diagonal over the edge radius).
WIDE_AREA_RADII = 2.0


def graph_nodes(problem: Problem, cover: RasterCover) -> tuple[NDArray[np.float64], float]:
    """The graph's nodes ``(N, 2)`` (start, finish, then the boundary and lattice points
    inside the area) and the edge radius (``inf``: every pair). The boundary's reflex
    vertices are left out where :func:`planning._raster_nodes.prunable` allows it, and the
    graph is then local on a wide area (:data:`LOCAL_WHEN_WIDE`)."""
    prune = PRUNE_REFLEX and _raster_nodes.prunable(
        problem.still, problem.min_reconnect_m, problem.max_disconnect_m, cover.cell_m
    )
    pts = _boundary(cover, prune)
    radius = math.inf
    w, h = problem.width_m, problem.height_m
    r = edge_radius_m(problem, cover)
    wide = prune and LOCAL_WHEN_WIDE and math.hypot(w, h) > WIDE_AREA_RADII * r
    if len(pts) > COMPLETE_NODES or wide:
        radius = r
        pts = _with_lattice(cover, prune)
    inside = (pts[:, 0] >= 0.0) & (pts[:, 0] <= w) & (pts[:, 1] >= 0.0) & (pts[:, 1] <= h)
    pts = pts[inside]
    if len(pts) > MAX_NODES:
        raise PlanningError(
            f"exact on the radio map: {len(pts)} graph nodes, over the limit of {MAX_NODES} "
            "(a coarser map: [plan] radio_map_cell_m)"
        )
    ends = np.array([problem.start_m, problem.finish_m], dtype=np.float64)
    return np.ascontiguousarray(np.vstack([ends, pts])), radius


#: Per cover, what its graph's nodes are made of (every attempt of ``flyable`` on the same
#: cover, at whatever limit, reuses them).
_NODES: weakref.WeakKeyDictionary[RasterCover, dict[str, NDArray[np.float64]]] = (
    weakref.WeakKeyDictionary()
)


def _boundary(cover: RasterCover, prune: bool = False) -> NDArray[np.float64]:
    """:func:`planning.raster.boundary_nodes` at :data:`EDGE_SAMPLES` (without the reflex
    vertices when ``prune``), remembered per cover."""
    known = _NODES.setdefault(cover, {})
    if "boundary" not in known:
        known["boundary"] = boundary_nodes(cover, cover.cell_m / EDGE_SAMPLES)
    if not prune:
        return known["boundary"]
    if "boundary-pruned" not in known:
        known["boundary-pruned"] = _raster_nodes.pruned(*cover.args, known["boundary"])
    return known["boundary-pruned"]


def _with_lattice(cover: RasterCover, prune: bool = False) -> NDArray[np.float64]:
    """The boundary nodes (as :func:`_boundary`) and the lattice, remembered per cover."""
    known = _NODES.setdefault(cover, {})
    key = "lattice-pruned" if prune else "lattice"
    if key not in known:
        lat = _lattice(cover, MIN_RADIUS_CELLS * cover.cell_m / 3.0)
        known[key] = np.vstack([_boundary(cover, prune), lat])
    return known[key]


def _cover(problem: Problem) -> RasterCover:
    if problem.raster is None:
        raise ValueError("raster_exact needs a problem on a radio map (problem.raster)")
    return problem.raster


def solve(
    problem: Problem, polish: bool = True, reconnect_eps_m: float = 0.0
) -> tuple[NDArray[np.float64] | None, dict[str, Any], str]:
    """The shortest feasible path on the raster: waypoints ``(N, 2)`` or ``None``, stats,
    and the reason when there is none. ``reconnect_eps_m``: under ``tau_min``, the labels'
    dominance slack on the connected length carried (0: exact; a path found is feasible
    whatever it is, but may be longer than the graph's shortest, or missed)."""
    cover = _cover(problem)
    mask, x0, y0, cell = cover.args
    sx, sy = problem.start_m
    cov0 = bool(point_covered(sx, sy, mask, x0, y0, cell))
    gp = problem.time_rule
    d_max, m_r = problem.max_disconnect_m, problem.min_reconnect_m
    stats: dict[str, Any] = {"radio_map_cell_m": cell, "coverage_confidence": cover.confidence}
    line = np.array([problem.start_m, problem.finish_m], dtype=np.float64)
    clear = cover.clearance
    ok, cost = rs.path_cost(
        line[:, 0].copy(), line[:, 1].copy(), *cover.args, cov0, d_max, m_r, gp, clear
    )
    if ok:
        stats.update(graph_nodes=0, graph_edges=0, labels=0, polish_rounds=0, straight=True)
        return line, stats, ""
    bn = min_feasible_disconnect_m(problem)
    stats["bottleneck_m"] = bn
    if bn > d_max:
        v = problem.speed_mps
        return (
            None,
            stats,
            f"no path exists on the radio map: some outage must last {bn / v:.2f} s > limit "
            f"{d_max / v:.2f} s" + ("" if problem.still else " in the forecast wind"),
        )
    nodes, radius = graph_nodes(problem, cover)
    px, py = np.ascontiguousarray(nodes[:, 0]), np.ascontiguousarray(nodes[:, 1])
    eps = LABEL_EPS_M if m_r > 0.0 else 0.0
    short = math.inf if math.isinf(radius) else MIN_RADIUS_CELLS * cell
    tally = np.zeros(4, dtype=np.int64)
    eps_c = reconnect_eps_m if m_r > 0.0 else 0.0
    aids = _search_aids(cover, px, py, d_max, gp)
    status, path, length, labels, peak = interrupt.call(
        rs.search_aided,
        px, py, mask, x0, y0, cell, cov0, d_max, m_r, gp, radius, eps, MAX_LABELS, short, clear,
        rs.QUEUE_ENTRIES, rs.EDGE_POPS, rs.WORK_STEPS, tally, eps_c, *aids,
    )  # fmt: skip
    stats.update(
        graph_nodes=len(px),
        edge_radius_m=None if math.isinf(radius) else radius,
        labels=int(labels),
        queue_peak=int(peak),
        search_work=int(tally.sum()),
        labels_walked=int(tally[1]),
    )
    if status < 0:
        grew = {
            -1: f"{MAX_LABELS} labels",
            -2: f"{rs.QUEUE_ENTRIES} queue entries",
            -3: f"{rs.EDGE_POPS} evaluated edges",
            -4: f"{rs.WORK_STEPS} steps of work ({int(tally[1])} label comparisons)",
        }[int(status)]
        raise PlanningError(
            f"exact on the radio map: the search grew to {grew} and was stopped "
            "(a smaller --min-reconnect-s, or a coarser map)"
        )
    if status == 0:
        return None, stats, "exact: no feasible path on the radio map's boundary graph"
    stats["graph_length_m"] = float(length)
    pts = np.column_stack([px[path], py[path]])
    if not polish or len(pts) <= 2:
        stats["polish_rounds"] = 0
        return pts, stats, ""
    x, y, best, rounds = interrupt.call(
        rp.polish,
        np.ascontiguousarray(pts[:, 0]),
        np.ascontiguousarray(pts[:, 1]),
        mask,
        x0,
        y0,
        cell,
        cov0,
        d_max,
        m_r,
        gp,
        problem.width_m,
        problem.height_m,
        POLISH_TOL_M,
        clear,
    )
    stats["polish_rounds"] = int(rounds)
    if not math.isfinite(best) or best > length + 1e-6:
        stats["polish_fallback"] = True
        return pts, stats, ""
    return np.column_stack([x, y]), stats, ""


#: :func:`planning._raster_search.search_aids`'s answers, per cover and (nodes, limit, time
#: rule): a plan again on the same map, ends and limit (a sweep's missions, a benchmark's
#: repeats) reuses its heuristic and component chains. At most :data:`AIDS_KEPT` per cover.
_AIDS: weakref.WeakKeyDictionary[RasterCover, dict[tuple[Any, ...], tuple[Any, ...]]] = (
    weakref.WeakKeyDictionary()
)
#: How many :func:`_search_aids` answers a cover keeps (the oldest goes first).
AIDS_KEPT = 8


def _search_aids(
    cover: RasterCover,
    px: NDArray[np.float64],
    py: NDArray[np.float64],
    d_max: float,
    gp: NDArray[np.float64],
) -> tuple[Any, ...]:
    """:func:`planning._raster_search.search_aids` for these nodes ``(N,)``, limit (m) and
    time rule on ``cover``, remembered per cover (keyed by the nodes' bytes, so equal nodes
    give the same answer whatever array holds them)."""
    h = hashlib.blake2b(digest_size=16)
    for a in (px, py, np.asarray(gp, dtype=np.float64)):
        h.update(np.ascontiguousarray(a).tobytes())
    key = (h.digest(), len(px), float(d_max))
    known = _AIDS.setdefault(cover, {})
    if key not in known:
        mask, x0, y0, cell = cover.args
        aids = tuple(interrupt.call(rs.search_aids, px, py, mask, x0, y0, cell, d_max, gp))
        keep(known, key, aids, AIDS_KEPT)
    return known[key]


#: :func:`min_feasible_disconnect_m`'s answers, per cover (the planner and the plan's
#: limits ask it of the same map, ends and wind).
_BOTTLENECKS: weakref.WeakKeyDictionary[RasterCover, dict[tuple[Any, ...], float]] = (
    weakref.WeakKeyDictionary()
)


def min_feasible_disconnect_m(problem: Problem) -> float:
    """The smallest limit (metres at V) at which a path exists without ``tau_min``: the
    minimax, over chains of covered components (8-connected cells) from the start's to the
    finish's, of the chords between them, each the shortest between the two components'
    boundary samples (half a cell apart) timed in the wind. To within the sampling, the
    continuous value on the raster; under ``tau_min`` a lower bound. ``inf`` when none.
    Remembered per cover and (ends, area, time rule): it reads nothing else."""
    cover = _cover(problem)
    gp = np.asarray(problem.time_rule, dtype=np.float64)
    key = (
        tuple(map(float, problem.start_m)),
        tuple(map(float, problem.finish_m)),
        float(problem.width_m),
        float(problem.height_m),
        gp.tobytes(),
    )
    known = _BOTTLENECKS.setdefault(cover, {})
    if key not in known:
        known[key] = _min_feasible_disconnect_m(problem, cover)
    return known[key]


def _min_feasible_disconnect_m(problem: Problem, cover: RasterCover) -> float:
    mask, x0, y0, cell = cover.args
    lab, k = rs.components(mask)
    pts = _boundary(cover)
    ends = np.array([problem.start_m, problem.finish_m], dtype=np.float64)
    pts = np.ascontiguousarray(np.vstack([ends, pts]))
    px, py = np.ascontiguousarray(pts[:, 0]), np.ascontiguousarray(pts[:, 1])
    comp = np.array([rs.point_component(lab, x0, y0, cell, x, y) for x, y in pts[:2]])
    rest = boundary_components(lab, cover, pts[2:])
    comp = np.concatenate([comp, rest]).astype(np.int64)
    for e in (0, 1):  # an uncovered end is a component of its own
        if comp[e] < 0:
            comp[e] = k
            k += 1
    if comp[0] == comp[1]:
        return 0.0
    cap = 2.0 * math.hypot(problem.width_m, problem.height_m)
    reach = 8.0 * cell
    while True:
        b = float(
            interrupt.call(rs.component_bottleneck, px, py, comp, k, problem.time_rule, reach)
        )
        if b < math.inf and b <= reach * float(min_scale(problem.time_rule)):
            return b
        if reach > cap:
            return b
        reach *= 2.0


def boundary_components(lab: NDArray[np.int64], cover: RasterCover, pts: NDArray[np.float64]):
    """The component of each boundary point ``(N, 2)`` (every one touches a covered cell)."""
    ny, nx = lab.shape
    fx = (pts[:, 0] - cover.x0_m) / cover.cell_m
    fy = (pts[:, 1] - cover.y0_m) / cover.cell_m
    out = np.full(len(pts), -1, dtype=np.int64)
    for di in (-1e-9, 1e-9):
        for dj in (-1e-9, 1e-9):
            i = np.floor(fy + di).astype(np.int64)
            j = np.floor(fx + dj).astype(np.int64)
            ok = (i >= 0) & (i < ny) & (j >= 0) & (j < nx) & (out < 0)
            got = np.full(len(pts), -1, dtype=np.int64)
            got[ok] = lab[i[ok], j[ok]]
            out = np.where(out < 0, got, out)
    return out


def _with_limit(problem: Problem, d_max_m: float) -> Problem:
    import dataclasses

    return dataclasses.replace(problem, max_disconnect_m=d_max_m)
