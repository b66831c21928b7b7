"""``grid-exact``: the paper's grid and stencil, searched exactly.

Same nodes, neighbour stencil and per-step outage profiles as ``paper-dp``
(:func:`planning.grid.build_grid`), but a resource-constrained shortest path instead of the
single-label DP: every node keeps its Pareto-optimal labels ``(D, I)`` (length so far, outage
run carried into the node), settled in order of ``D`` plus the straight-line distance to the
finish node (label setting, A*). Hence

* it never returns a longer path than ``paper-dp`` on the same grid (every walk paper-dp can
  accept uses the same step rule, :func:`planning._steps.step_run`), and
* it finds a path whenever the grid has one.

With ``tau_min`` (``min_reconnect_m > 0``) labels also carry the connected length since the
last outage and steps are carried exactly along their segment
(:func:`planning._steps.step_state`).

The start and finish points are attached to their nearest grid nodes, as in ``paper-dp``; the
attachment segments are part of the checked path.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import NDArray

from planning._kernels import buffers
from planning._searches import grid_search
from planning._steps import point_covered, step_state
from planning.grid import build_grid
from planning.problem import Problem

#: Label budget: a search that makes more labels than this gives up (reported, not silent).
MAX_LABELS = 50_000_000


def solve(
    problem: Problem, cell_m: float, n_r: int
) -> tuple[NDArray[np.float64] | None, dict[str, Any], str]:
    """Shortest feasible grid walk.

    Parameters
    ----------
    problem
        The planning problem (metres).
    cell_m
        Grid spacing (m).
    n_r
        Neighbour range (cells).

    Returns
    -------
    waypoints, stats, reason
        Waypoints ``(N, 2)`` in metres (or ``None`` when the grid has no feasible walk),
        method statistics, and the reason when there is no path.
    """
    grid = build_grid(problem, cell_m, n_r)
    cx, cy, r = problem.cx, problem.cy, problem.r
    lo, hi = buffers(len(r))
    sx, sy = problem.start_m
    fx, fy = problem.finish_m
    gsx, gsy = grid.xy(grid.start)
    d_max = problem.max_disconnect_m
    m_r = problem.min_reconnect_m
    cov0 = bool(point_covered(sx, sy, cx, cy, r, lo, hi))
    ok, cov, c, run, attach = step_state(
        sx, sy, gsx, gsy, cx, cy, r, lo, hi, cov0, m_r, 0.0, d_max, m_r
    )
    stats: dict[str, Any] = {
        "grid_nodes": grid.nx * grid.ny,
        "neighbors": len(grid.offsets),
        "cell_m": grid.cell_m,
        "neighbor_range": n_r,
        "labels": 0,
    }
    if not ok:
        return None, stats, "grid-exact: the start's attachment to the grid breaks the limit"
    if m_r <= 0.0:
        c = 0.0
    nodes, d, labels = grid_search(
        grid.nx,
        grid.cell_m,
        grid.offsets,
        grid.step_m,
        grid.profile,
        grid.start,
        grid.finish,
        fx,
        fy,
        cov,
        c,
        run,
        cx,
        cy,
        r,
        d_max,
        m_r,
        MAX_LABELS,
    )
    stats["labels"] = int(labels)
    if len(nodes) == 0:
        if labels >= MAX_LABELS:
            return None, stats, f"grid-exact: gave up after {MAX_LABELS} labels"
        return None, stats, "grid-exact: no feasible path on the grid"
    stats["grid_length_m"] = float(d) + float(attach)
    pts = [grid.xy(int(k)) for k in nodes]
    if pts[0] != (sx, sy):
        pts.insert(0, (sx, sy))
    if pts[-1] != (fx, fy):
        pts.append((fx, fy))
    return np.array(pts, dtype=np.float64), stats, ""
