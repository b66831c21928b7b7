"""The map search's edge lists: the sort of a node's edges against numpy's stable sort, and
the search with the edges it drops when a list is made and passes over before an entry goes
back in the queue, under heuristics that are admissible but far from consistent (where a
node's first label is not its best and a later, shorter one needs a list of its own).

References: ``np.argsort(kind="mergesort")`` (a stable sort); the optimum,
:func:`planning._raster_search.search_eager` (every candidate edge of a node walked on its
first expansion, nothing dropped); a path's feasibility and cost,
:func:`planning._raster_search.path_cost`."""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from planning import _raster_search as rs
from planning._raster_kernels import clearance, point_covered
from tests.planning.raster_calls import search_eager
from tests.planning.test_raster_search import _blob_mask, _graph, _random_mask, _wind_rule

#: the search with its aids given (a numba dispatcher: mypy sees no signature)
_aided: Any = rs.search_aided


@settings(max_examples=200, deadline=None)
@given(
    keys=st.lists(st.sampled_from([0.0, 0.5, 1.0, 1.5, 2.0, 7.25, -3.0, 1e9]), max_size=120),
    extra=st.integers(0, 5),
)
def test_the_edge_sort_is_numpys_stable_sort(keys, extra):
    """``_stable_order`` on keys with many ties, across the runs it sorts by insertion and
    the merges (lengths 0 to 120, arrays longer than the keys sorted): the permutation of
    ``np.argsort(kind="mergesort")``, equal keys in index order."""
    k = len(keys)
    key = np.array(keys + [-1.0] * extra, dtype=np.float64)
    out = np.empty(k + extra, dtype=np.int64)
    buf = np.empty(k + extra, dtype=np.int64)
    got = rs._stable_order(key, np.arange(k + extra), k, out, buf)
    want = np.argsort(key[:k], kind="mergesort")
    assert list(got[:k]) == list(want)


def _scrambled(rng: np.random.Generator, hh: np.ndarray) -> np.ndarray:
    """``hh`` times a factor in [0, 1] per node (0 at some): still at most the cost to the
    finish, no longer consistent (an edge's ends may differ by far more than its cost)."""
    f = np.asarray(rng.random(hh.shape[0]))
    f[rng.random(hh.shape[0]) < 0.2] = 0.0
    fin = np.isfinite(hh)  # a node no path leaves for the finish stays one
    return np.where(fin, np.where(fin, hh, 0.0) * f, np.inf)


def _case(seed: int, wind: bool) -> tuple[tuple, np.ndarray, np.random.Generator]:
    """A random search: raster (discs or scattered cells), ends at its corners, limit,
    ``tau_min`` (0 half the time), edge radius, and the wind when ``wind``."""
    rng = np.random.default_rng(seed)
    ny, nx = int(rng.integers(4, 13)), int(rng.integers(4, 15))
    c = 10.0
    mask = _blob_mask(rng, ny, nx) if rng.random() < 0.5 else _random_mask(rng, ny, nx, 0.5)
    px, py, cover = _graph(mask, c, (0.0, 0.0), (nx * c, ny * c))
    m, x0, y0, cell = cover.args
    cov0 = bool(point_covered(0.0, 0.0, m, x0, y0, cell))
    d_max = float(rng.uniform(5.0, 40.0))
    m_r = 0.0 if rng.random() < 0.5 else float(rng.uniform(1.0, 25.0))
    gp = np.zeros(0)
    radius = [math.inf, 35.0, 60.0][int(rng.integers(3))]
    if wind:
        gp = _wind_rule(rng)
    short = math.inf if math.isinf(radius) else radius / 2.0
    return (px, py, m, x0, y0, cell, cov0, d_max, m_r, gp, radius, 0.0, 10**6, short), m, rng


def test_the_lists_keep_the_optimum_under_an_inconsistent_heuristic():
    """On 300 seeded random searches in still air and 100 in the wind, with the hops
    heuristic scaled down at random per node (admissible, not consistent, so that a node's
    first label is often not its shortest): the search finds a path exactly when the eager
    reference does, of the same cost, a path feasible at that cost. (A node's second, shorter
    label reading the list made for its first, whose dropped edges it may need, loses the
    optimum on 4 of these still-air cases.)"""
    found = 0
    for seed, wind in [(s, False) for s in range(300)] + [(s, True) for s in range(100)]:
        args, m, rng = _case(seed, wind)
        px, py, _, x0, y0, cell, cov0, d_max, m_r, gp = args[:10]
        s_e, _, cost_e, _ = search_eager(*args)
        hh, kc, comp, box, gap = rs.search_aids(px, py, m, x0, y0, cell, d_max, gp)
        tally = np.zeros(4, dtype=np.int64)
        s_l, path_l, cost_l, labels, peak = _aided(
            *args, clearance(m), rs.QUEUE_ENTRIES, rs.EDGE_POPS, rs.WORK_STEPS, tally, 0.0,
            _scrambled(rng, hh), kc, comp, box, gap,
        )  # fmt: skip
        assert s_l == s_e, seed
        assert peak <= labels
        if s_e != 1:
            continue
        found += 1
        assert math.isclose(cost_l, cost_e, rel_tol=1e-12, abs_tol=1e-9), seed
        ok, cost = rs.path_cost(
            px[path_l], py[path_l], m, x0, y0, cell, cov0, d_max, m_r, gp, clearance(m)
        )
        assert ok and math.isclose(cost, cost_l, rel_tol=1e-9, abs_tol=1e-6), seed
    assert found >= 150


@settings(max_examples=100, deadline=None)
@given(
    keys=st.lists(st.sampled_from([0.0, 0.5, 1.0, 7.25, -3.0]), max_size=90),
    seed=st.integers(0, 2**16),
)
def test_the_edge_sort_breaks_ties_by_the_tie_key(keys, seed):
    """``_stable_order`` with distinct tie keys in random order (the candidates' places in
    the radius buckets): the permutation of ``np.lexsort`` by key, then tie key."""
    k = len(keys)
    key = np.array(keys, dtype=np.float64)
    tie = np.random.default_rng(seed).permutation(k).astype(np.int64)
    got = rs._stable_order(key, tie, k, np.empty(k, np.int64), np.empty(k, np.int64))
    assert list(got[:k]) == list(np.lexsort((tie, key)))


def test_the_long_edge_test_off_the_corner_cells_is_the_walked_one():
    """``_leaves_fast`` (read off the ends' corner cells, :func:`corner_cells`) against
    ``_leaves_uncovered`` (the two points a hundredth of a cell from the ends) on every pair
    of nodes of random rasters: grid corners, points on a grid line between corners, points
    inside cells, pairs along the axes and a hair off them, the raster's origin off zero."""
    rng = np.random.default_rng(5)
    fast_read = 0
    for _ in range(12):
        ny, nx = int(rng.integers(3, 9)), int(rng.integers(3, 9))
        mask = (rng.random((ny, nx)) < 0.5).astype(np.uint8)
        cell = float(rng.choice([1.0, 2.5, 10.0]))
        x0, y0 = float(rng.uniform(-50, 50)), float(rng.uniform(-50, 50))
        jj, ii = np.meshgrid(np.arange(-1, nx + 2), np.arange(-1, ny + 2))
        pts = [np.column_stack([x0 + jj.ravel() * cell, y0 + ii.ravel() * cell])]
        pts.append(np.column_stack([x0 + rng.integers(0, nx, 8) * cell,
                                    y0 + rng.uniform(0, ny, 8) * cell]))  # fmt: skip
        pts.append(np.column_stack([x0 + rng.uniform(0, nx, 8) * cell,
                                    y0 + rng.uniform(0, ny, 8) * cell]))  # fmt: skip
        p = np.vstack(pts)
        p = np.vstack([p, p[:6] + [1e-7 * cell, 0.0], p[:6] + [0.0, 1e-9 * cell]])
        px, py = np.ascontiguousarray(p[:, 0]), np.ascontiguousarray(p[:, 1])
        quad = rs.corner_cells(px, py, mask, x0, y0, cell)
        for u in range(len(px)):
            for v in range(len(px)):
                if u == v:
                    continue
                ddx, ddy = px[v] - px[u], py[v] - py[u]
                d2 = ddx * ddx + ddy * ddy
                want = rs._leaves_uncovered(px, py, u, v, mask, x0, y0, cell)
                got = rs._leaves_fast(px, py, u, v, ddx, ddy, d2, quad, mask, x0, y0, cell)
                assert got == want, (u, v)
                fast_read += int(
                    quad[u] >= 0 and quad[v] >= 0 and min(ddx * ddx, ddy * ddy) > 1e-6 * d2
                )
    assert fast_read > 10_000
