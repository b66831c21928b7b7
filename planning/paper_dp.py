"""``paper-dp``: Bulut & Guvenc 2018, Algorithms 1 and 2, as published.

One ``(D, I)`` label per grid point: ``D`` the shortest distance found to the point, ``I`` the
outage distance accumulated on *that* path (0 at a covered point). Relaxation sweeps read the
previous sweep's labels (the paper's ``t - 1`` layer) and repeat until nothing changes; the
path is read back through the predecessor array ``Pi``.

Faithful, including its flaws, with two readings made explicit:

* lines 18-19 test the outage bound alone (the printed ``AND C[i][j] = 1`` would forbid ever
  entering an uncovered point; see ``docs/problem.md``);
* the "accurate uncovered distance" improvement is used in its exact form: each step's
  covered intervals are solved from the segment/disk geometry, the run entering the step is
  extended by its uncovered prefix, every gap inside the step must fit the limit, and the run
  leaving it is its uncovered suffix (``I + dd`` when the step is wholly uncovered).

Each sweep also carries the previous layer's labels forward (``D[t] <= D[t-1]``): the printed
layers restart at infinity, which would compute walks of exactly ``t`` steps.

The start and finish points are attached to their nearest grid nodes (the paper's ``L_S`` and
``L_F`` are grid points): the start node's ``I`` is the outage run the attachment from the
start carries into it (0 when the start's leg ends covered), and the finish node's label must
carry the leg to the finish within the limit, by the same step rule.

Being single-label, the DP can miss a feasible path (the shortest way into a point may carry
too much outage to continue) and its ``Pi`` readout can disagree with the labels it tested
(a predecessor relabelled later, with a shorter ``D`` and a longer ``I``, changes the path
behind every node it had set). :func:`replay` walks the read-out path through the same step
rule: when it breaks the limit the labels kept, the stats say so (``readout_breaks_limit``)
and the planner front end, which re-checks every returned path, marks the plan infeasible
with that cause. Measuring that behaviour is the point of keeping this method.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from planning import interrupt
from planning._kernels import buffers, segment_profile
from planning._raster_kernels import buffers as raster_buffers
from planning._raster_kernels import raster_profile
from planning._steps import step_run
from planning.grid import Grid, build_grid
from planning.problem import Problem


def iteration_bound(problem: Problem, grid: Grid, n_r: int) -> float:
    """The paper's eq. (6), ``X = N M / (4 R^2 n_r^2)`` in grid cells (R: the largest radius)."""
    r_max = float(problem.r.max()) if len(problem.r) else 0.0
    if r_max <= 0:
        return math.inf
    n, m = problem.width_m / grid.cell_m, problem.height_m / grid.cell_m
    return n * m / (4.0 * (r_max / grid.cell_m) ** 2 * n_r**2)


@njit(cache=True, nogil=True)
def _relax(nx, ny, offsets, step, profile, start, start_run, d_max, max_sweeps):
    n = nx * ny
    n_off = offsets.shape[0]
    d_prev = np.full(n, np.inf)
    i_prev = np.full(n, np.inf)
    pi = np.full(n, -1, dtype=np.int64)
    d_prev[start] = 0.0
    i_prev[start] = start_run
    d_cur = d_prev.copy()
    i_cur = i_prev.copy()
    sweeps = 0
    for _ in range(max_sweeps):
        changed = False
        for q in range(n):
            qi = q % nx
            qj = q // nx
            for o in range(n_off):
                pi_ = qi - offsets[o, 0]
                pj = qj - offsets[o, 1]
                if pi_ < 0 or pi_ >= nx or pj < 0 or pj >= ny:
                    continue
                p = pj * nx + pi_
                dp = d_prev[p]
                if dp == np.inf:
                    continue
                cand = dp + step[o]
                if cand < d_cur[q] - 1e-9:
                    run = step_run(
                        i_prev[p],
                        step[o],
                        profile[p, o, 0],
                        profile[p, o, 1],
                        profile[p, o, 2],
                        profile[p, o, 3],
                        d_max,
                    )
                    if run >= 0.0:
                        d_cur[q] = cand
                        i_cur[q] = run
                        pi[q] = p
                        changed = True
        sweeps += 1
        d_prev[:] = d_cur
        i_prev[:] = i_cur
        if not changed:
            break
    return d_cur, i_cur, pi, sweeps


def readout(pi: np.ndarray, start: int, finish: int) -> list[int] | None:
    """Algorithm 2: follow ``Pi`` from the finish back to the start (``None`` on a cycle)."""
    path = [finish]
    seen = {finish}
    cur = finish
    while cur != start:
        cur = int(pi[cur])
        if cur < 0 or cur in seen:
            return None
        seen.add(cur)
        path.append(cur)
    return path[::-1]


def leg_profile(problem: Problem, a: tuple[float, float], b: tuple[float, float]) -> tuple:
    """``(length, prefix, max_gap, suffix, any_cover)`` of the straight leg ``a -> b`` on the
    problem's coverage (the raster's cells on a radio map, else the disks), as the grid's
    step profiles are computed."""
    if problem.raster is not None:
        mask = problem.raster.mask
        lo, hi = raster_buffers(mask)
        return tuple(raster_profile(a[0], a[1], b[0], b[1], *problem.raster.args, lo, hi))
    lo, hi = buffers(len(problem.r))
    return tuple(segment_profile(a[0], a[1], b[0], b[1], problem.cx, problem.cy, problem.r, lo, hi))


def leg_run(problem: Problem, i_in: float, a: tuple[float, float], b: tuple[float, float]) -> float:
    """The outage run carried out of leg ``a -> b`` entered with ``i_in`` metres uncovered, or
    -1 when the leg makes some run exceed the limit (:func:`planning._steps.step_run`)."""
    seg, pre, gap, suf, anyc = leg_profile(problem, a, b)
    return float(step_run(i_in, seg, pre, gap, suf, 1.0 if anyc else 0.0, problem.max_disconnect_m))


def replay(
    grid: Grid, nodes: list[int], start_run: float, d_max: float
) -> tuple[float, int, float]:
    """The read-out walk ``nodes`` through the DP's own step rule from ``start_run``:
    ``(length_m, k, run_m)``, ``k`` the index of the first step that breaks ``d_max`` (-1:
    none), ``run_m`` the outage run carried into the last node."""
    index = {(int(o[0]), int(o[1])): k for k, o in enumerate(grid.offsets)}
    run, length, broke = start_run, 0.0, -1
    for k, (a, b) in enumerate(zip(nodes[:-1], nodes[1:], strict=False)):
        o = index[(b % grid.nx - a % grid.nx, b // grid.nx - a // grid.nx)]
        pre, gap, suf, anyc = grid.profile[a, o]
        length += float(grid.step_m[o])
        nxt = float(step_run(run, grid.step_m[o], pre, gap, suf, anyc, d_max))
        if nxt < 0.0 and broke < 0:
            broke = k
        run = nxt if nxt >= 0.0 else run + float(grid.step_m[o])
    return length, broke, run


def solve(problem: Problem, cell_m: float, n_r: int) -> tuple[np.ndarray | None, dict, str]:
    """Waypoints (or ``None``), stats and a reason when there is no path."""
    grid = build_grid(problem, cell_m, n_r)
    max_sweeps = grid.nx * grid.ny + 1
    start_node, finish_node = grid.xy(grid.start), grid.xy(grid.finish)
    start_run = leg_run(problem, 0.0, problem.start_m, start_node)
    stats: dict = {
        "grid_nodes": grid.nx * grid.ny,
        "neighbors": len(grid.offsets),
        "cell_m": grid.cell_m,
        "neighbor_range": n_r,
        "iteration_bound_X": iteration_bound(problem, grid, n_r),
    }
    if start_run < 0.0:
        return None, stats, "paper-dp: the start's leg to its grid node breaks the limit"
    d, i, pi, sweeps = interrupt.call(
        _relax,
        grid.nx,
        grid.ny,
        grid.offsets,
        grid.step_m,
        grid.profile,
        grid.start,
        start_run,
        problem.max_disconnect_m,
        max_sweeps,
    )
    stats.update(sweeps=int(sweeps), dp_length_m=float(d[grid.finish]))
    if not np.isfinite(d[grid.finish]):
        return None, stats, "paper-dp found no path on its grid (single-label DP)"
    if leg_run(problem, float(i[grid.finish]), finish_node, problem.finish_m) < 0.0:
        return (
            None,
            stats,
            (
                "paper-dp: its label at the finish's grid node carries "
                f"{float(i[grid.finish]):.1f} m of outage, and the leg on to the finish breaks the "
                "limit (single-label DP)"
            ),
        )
    nodes = readout(pi, grid.start, grid.finish)
    if nodes is None:
        return None, stats, "paper-dp's predecessor array does not lead back to the start"
    length, broke, run = replay(grid, nodes, start_run, problem.max_disconnect_m)
    if broke < 0 and leg_run(problem, run, finish_node, problem.finish_m) < 0.0:
        broke = len(nodes) - 1  # the leg on to the finish
    stats["readout_length_m"] = length
    stats["readout_breaks_limit"] = broke >= 0
    if broke >= 0:
        stats["readout_first_bad_step"] = broke
    pts = [grid.xy(k) for k in nodes]
    if pts[0] != problem.start_m:
        pts.insert(0, problem.start_m)
    if pts[-1] != problem.finish_m:
        pts.append(problem.finish_m)
    return np.array(pts, dtype=np.float64), stats, ""
