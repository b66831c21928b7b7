"""Independent pure-Python references for the planning tests (no numba, no shared kernels)."""

from __future__ import annotations

import math
from collections.abc import Iterator

import numpy as np

from planning._kernels import COVER_TOL_M


def covered(
    ax: float, ay: float, bx: float, by: float, disks: np.ndarray
) -> list[tuple[float, float]]:
    """Merged covered intervals of segment A->B (distances from A), solved per disk."""
    seg = math.hypot(bx - ax, by - ay)
    out = []
    for cx, cy, r in disks:
        if r <= 0:
            continue
        rr = r + COVER_TOL_M
        # |A + t u - C|^2 = rr^2, u unit
        ux, uy = (bx - ax) / seg, (by - ay) / seg
        px, py = ax - cx, ay - cy
        b = px * ux + py * uy
        disc = b * b - (px * px + py * py - rr * rr)
        if disc < 0:
            continue
        t0, t1 = -b - math.sqrt(disc), -b + math.sqrt(disc)
        if t1 < 0 or t0 > seg:
            continue
        out.append((max(t0, 0.0), min(t1, seg)))
    out.sort()
    merged: list[list[float]] = []
    for a, z in out:
        if merged and a <= merged[-1][1]:
            merged[-1][1] = max(merged[-1][1], z)
        else:
            merged.append([a, z])
    return [(a, z) for a, z in merged]


def step_run(
    i_in: float, a: tuple[float, float], b: tuple[float, float], disks: np.ndarray, d_max: float
) -> float | None:
    """Outage run leaving the step A->B entered with ``i_in`` uncovered, or None if too long."""
    seg = math.hypot(b[0] - a[0], b[1] - a[1])
    cov = covered(a[0], a[1], b[0], b[1], disks)
    tol = 1e-6
    if not cov:
        return i_in + seg if i_in + seg <= d_max + tol else None
    runs = [i_in + cov[0][0]] + [cov[k + 1][0] - cov[k][1] for k in range(len(cov) - 1)]
    suffix = seg - cov[-1][1]
    if max(runs + [suffix]) > d_max + tol:
        return None
    return suffix


def neighbours(n_r: int) -> list[tuple[int, int]]:
    from planning.grid import stencil  # the neighbour *set* is the definition under test

    return [tuple(o) for o in stencil(n_r).tolist()]  # type: ignore[misc]


def paper_dp_literal(
    nx: int,
    ny: int,
    cell: float,
    n_r: int,
    disks: np.ndarray,
    start: tuple[int, int],
    finish: tuple[int, int],
    d_max: float,
) -> tuple[float, dict[tuple[int, int], tuple[int, int]], int]:
    """Algorithm 1 written out with its layers ``D[i][j][t]``, ``I[i][j][t]`` (carried forward)."""
    offs = neighbours(n_r)
    inf = math.inf
    D = [{(i, j): inf for i in range(nx) for j in range(ny)}]
    I_ = [{(i, j): inf for i in range(nx) for j in range(ny)}]
    D[0][start] = 0.0
    I_[0][start] = 0.0
    Pi: dict[tuple[int, int], tuple[int, int]] = {}
    t = 0
    while True:
        t += 1
        D.append(dict(D[t - 1]))
        I_.append(dict(I_[t - 1]))
        changed = False
        for j in range(ny):
            for i in range(nx):
                for di, dj in offs:
                    p = (i - di, j - dj)
                    if p not in D[t - 1] or D[t - 1][p] == inf:
                        continue
                    dd = math.hypot(di, dj) * cell
                    cand = D[t - 1][p] + dd
                    if cand < D[t][(i, j)] - 1e-9:
                        run = step_run(
                            I_[t - 1][p],
                            (p[0] * cell, p[1] * cell),
                            (i * cell, j * cell),
                            disks,
                            d_max,
                        )
                        if run is not None:
                            D[t][(i, j)] = cand
                            I_[t][(i, j)] = run
                            Pi[(i, j)] = p
                            changed = True
        if not changed:
            return D[t][finish], Pi, t


def brute_force_grid(
    nx: int,
    ny: int,
    cell: float,
    n_r: int,
    disks: np.ndarray,
    start: tuple[int, int],
    finish: tuple[int, int],
    d_max: float,
) -> float:
    """Shortest feasible grid path by exhaustive depth-first search over simple paths."""
    offs = neighbours(n_r)
    best = math.inf

    def walk(node: tuple[int, int], length: float, run: float, seen: set) -> None:
        nonlocal best
        if length >= best - 1e-9:
            return
        if node == finish:
            best = length
            return
        for di, dj in offs:
            q = (node[0] + di, node[1] + dj)
            if not (0 <= q[0] < nx and 0 <= q[1] < ny) or q in seen:
                continue
            r = step_run(
                run, (node[0] * cell, node[1] * cell), (q[0] * cell, q[1] * cell), disks, d_max
            )
            if r is None:
                continue
            seen.add(q)
            walk(q, length + math.hypot(di, dj) * cell, r, seen)
            seen.remove(q)

    walk(start, 0.0, 0.0, {start})
    return best


def grid_nodes(nx: int, ny: int) -> Iterator[tuple[int, int]]:
    for j in range(ny):
        for i in range(nx):
            yield i, j


def coverage_radius_m(
    ref_snr_db: float, min_snr_db: float, altitude_m: float, height_m: float
) -> float:
    """The free-space coverage radius at the flight altitude, from the link budget alone:
    ``ref - 20 log10(d) = min`` at 3-D distance ``d``, less the height difference."""
    d3 = 10.0 ** ((ref_snr_db - min_snr_db) / 20.0)
    return math.sqrt(max(d3 * d3 - (altitude_m - height_m) ** 2, 0.0))


def widest_forced_gap_m(
    centres: list[tuple[float, float]],
    radii: list[float],
    start: tuple[float, float],
    finish: tuple[float, float],
) -> float:
    """The smallest outage limit (m) any path from ``start`` to ``finish`` needs: the
    minimax path over start, finish and the disks, an edge costing the gap between them.

    Valid when every centre and both endpoints lie in the (convex) area, so the nearest
    points of two disks, on the segment between their centres, lie in it too.
    """
    nodes = len(centres) + 2  # 0 .. K-1 the disks, K the start, K + 1 the finish
    k = len(centres)

    def gap(i: int, j: int) -> float:
        pi = start if i == k else finish if i == k + 1 else centres[i]
        pj = start if j == k else finish if j == k + 1 else centres[j]
        ri = radii[i] if i < k else 0.0
        rj = radii[j] if j < k else 0.0
        return max(math.dist(pi, pj) - ri - rj, 0.0)

    # Dijkstra with max in place of +
    best = [math.inf] * nodes
    best[k] = 0.0
    done = [False] * nodes
    for _ in range(nodes):
        u = min((i for i in range(nodes) if not done[i]), key=lambda i: best[i])
        done[u] = True
        for v in range(nodes):
            if not done[v]:
                best[v] = min(best[v], max(best[u], gap(u, v)))
    return best[k + 1]
