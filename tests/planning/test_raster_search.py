"""The map's ``exact`` search: the lean (one queue entry per label) lazy search against the
eager one, the bounded walk against the full walk, the striding walk against the cell-by-cell
one.

References: :func:`planning._raster_search.search_eager` walks every candidate edge of a node
on its first expansion (the search before edges were evaluated lazily); the full walk is
:func:`planning._raster_kernels.raster_cover`, itself tested against cell clipping in
``test_raster.py``."""

from __future__ import annotations

import math
from typing import Any

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from planning import _raster_search as rs
from planning._raster_kernels import (
    buffers,
    clearance,
    point_covered,
    raster_cover,
    raster_cover_clear,
    raster_cover_within,
    raster_cover_within_clear,
)
from planning.raster import boundary_nodes, cover_of
from scenarios.radiomap import RadioMap
from tests.planning.raster_calls import search, search_eager


def _random_mask(rng: np.random.Generator, ny: int, nx: int, p: float) -> np.ndarray:
    return (rng.random((ny, nx)) < p).astype(np.uint8)


def _blob_mask(
    rng: np.random.Generator, ny: int, nx: int, p_flip: float = 0.3, flip: float = 0.03
) -> np.ndarray:
    """A few covered discs; with probability ``p_flip`` a fraction ``flip`` of the cells
    flipped: wide uniform regions (where the striding walk strides) and ragged boundaries
    (holes, notches, specks)."""
    yy, xx = np.mgrid[0:ny, 0:nx]
    m = np.zeros((ny, nx), dtype=np.uint8)
    for _ in range(int(rng.integers(1, 5))):
        cy, cx = rng.uniform(0, ny), rng.uniform(0, nx)
        r = rng.uniform(1.0, max(ny, nx) / 2)
        m |= ((yy + 0.5 - cy) ** 2 + (xx + 0.5 - cx) ** 2 < r * r).astype(np.uint8)
    if rng.random() < p_flip:
        m ^= (rng.random((ny, nx)) < flip).astype(np.uint8)
    return m


def test_clearance_is_the_largest_uniform_block_inside_the_raster():
    """Against the definition, by brute force: the largest ``r`` such that every cell within
    Chebyshev distance ``r`` lies in the raster and has the cell's value."""
    rng = np.random.default_rng(3)
    for trial in range(60):
        ny, nx = (int(v) for v in rng.integers(1, 16, 2))
        m = _blob_mask(rng, ny, nx) if trial % 2 else _random_mask(rng, ny, nx, 0.2)
        got = clearance(m)
        for i in range(ny):
            for j in range(nx):
                r = 0
                while True:
                    a, b, c, d = i - r - 1, i + r + 2, j - r - 1, j + r + 2
                    if a < 0 or c < 0 or b > ny or d > nx or np.any(m[a:b, c:d] != m[i, j]):
                        break
                    r += 1
                assert got[i, j] == r, (trial, i, j)


def test_the_striding_walk_gives_the_cell_walks_intervals_to_the_bit():
    """``raster_cover_clear`` and ``raster_cover_within_clear`` against the cell-by-cell
    walks: the same count and the same interval ends, bit for bit, on segments between
    random points, cell corners, along grid lines and off the raster; on maps with wide
    uniform blocks (the strides are exercised)."""
    rng = np.random.default_rng(11)
    wide = 0
    for _ in range(400):
        ny, nx = (int(v) for v in rng.integers(3, 50, 2))
        mask = _blob_mask(rng, ny, nx)
        clear = clearance(mask)
        wide += int(np.max(clear) >= 3)
        c = float(rng.choice([1.0, 10.0, 7.3]))
        x0, y0 = float(rng.choice([0.0, -13.7])), float(rng.choice([0.0, 5.1]))
        for _ in range(25):
            lo_xy = [x0 - 3 * c, y0 - 3 * c]
            pts = rng.uniform(lo_xy, [x0 + (nx + 3) * c, y0 + (ny + 3) * c], (2, 2))
            kind = rng.random()
            if kind < 0.5:  # cell corners, as the graph's nodes are
                pts = np.round((pts - [x0, y0]) / c) * c + [x0, y0]
            if kind < 0.2:  # along a grid line, or axis-parallel
                pts[1, 0 if kind < 0.1 else 1] = pts[0, 0 if kind < 0.1 else 1]
            (ax, ay), (bx, by) = pts
            lo, hi = buffers(mask)
            lo2, hi2 = buffers(mask)
            n = raster_cover(ax, ay, bx, by, mask, x0, y0, c, lo, hi)
            k = raster_cover_clear(ax, ay, bx, by, mask, clear, x0, y0, c, lo2, hi2)
            assert k == n
            np.testing.assert_array_equal(lo2[:k], lo[:n])
            np.testing.assert_array_equal(hi2[:k], hi[:n])
            scale, bound = float(rng.choice([1.0, 1.3])), float(rng.uniform(0.0, 20.0 * c))
            n = raster_cover_within(ax, ay, bx, by, mask, x0, y0, c, lo, hi, scale, bound)
            k = raster_cover_within_clear(
                ax, ay, bx, by, mask, clear, x0, y0, c, lo2, hi2, scale, bound
            )
            assert k == n
            np.testing.assert_array_equal(lo2[: max(k, 0)], lo[: max(n, 0)])
            np.testing.assert_array_equal(hi2[: max(k, 0)], hi[: max(n, 0)])
    assert wide >= 200


def test_the_bounded_walk_stops_only_on_a_gap_over_the_bound():
    """``raster_cover_within`` gives the full walk's intervals, or -1 only when B is covered
    and the full walk has an inner gap whose scaled length exceeds the bound; and it does
    stop on some segments (the bound is exercised)."""
    rng = np.random.default_rng(5)
    c = 10.0
    stopped = 0
    for _ in range(600):
        mask = _random_mask(rng, 8, 10, 0.4)
        ax, bx = rng.uniform(-5, 105, 2)
        ay, by = rng.uniform(-5, 85, 2)
        if rng.random() < 0.5:  # often from and to a cell corner, as the graph's nodes are
            ax, ay, bx, by = (float(np.round(v / c) * c) for v in (ax, ay, bx, by))
        scale = float(rng.choice([1.0, 1.4]))
        bound = float(rng.uniform(5.0, 40.0))
        lo, hi = buffers(mask)
        n = raster_cover(ax, ay, bx, by, mask, 0.0, 0.0, c, lo, hi)
        ref_lo, ref_hi = lo[:n].copy(), hi[:n].copy()
        lo2, hi2 = buffers(mask)
        k = raster_cover_within(ax, ay, bx, by, mask, 0.0, 0.0, c, lo2, hi2, scale, bound)
        if k < 0:
            stopped += 1
            assert point_covered(bx, by, mask, 0.0, 0.0, c)
            gaps = ref_lo[1:] - ref_hi[:-1]
            assert n >= 2 and float(np.max(gaps)) * scale > bound
        else:
            assert k == n
            np.testing.assert_array_equal(lo2[:k], ref_lo)
            np.testing.assert_array_equal(hi2[:k], ref_hi)
    assert stopped >= 20


def _graph(mask: np.ndarray, c: float, start, finish):
    cover = cover_of(RadioMap(0.0, 0.0, c, mask.astype(np.float64), source="test"), 0.5)
    pts = np.vstack([np.array([start, finish], dtype=np.float64), boundary_nodes(cover, c)])
    return np.ascontiguousarray(pts[:, 0]), np.ascontiguousarray(pts[:, 1]), cover


def test_the_lazy_search_finds_the_eager_optimum_on_small_rasters():
    """On random rasters, limits and ``tau_min`` (exact dominance): the lean search finds a
    path exactly when the eager one does, of the same cost, and its path is feasible at that
    cost (:func:`planning._raster_search.path_cost`); with an edge radius too."""
    rng = np.random.default_rng(17)
    c = 10.0
    found = 0
    gp = np.zeros(0)
    for trial in range(60):
        mask = _random_mask(rng, 7, 9, 0.5) if trial < 40 else _blob_mask(rng, 14, 18)
        start, finish = (0.0, 0.0), (90.0, 70.0) if trial < 40 else (170.0, 130.0)
        px, py, cover = _graph(mask, c, start, finish)
        m, x0, y0, cell = cover.args
        cov0 = bool(point_covered(0.0, 0.0, m, x0, y0, cell))
        d_max = float(rng.uniform(8.0, 30.0))
        m_r = 0.0 if trial % 2 == 0 else float(rng.uniform(2.0, 15.0))
        radius, short = (math.inf, math.inf) if trial % 3 else (45.0, 25.0)
        args = (px, py, m, x0, y0, cell, cov0, d_max, m_r, gp, radius, 0.0, 10**6, short)
        s_e, path_e, cost_e, _ = search_eager(*args)
        s_l, path_l, cost_l, _, _ = search(*args, clearance(m))
        assert s_l == s_e
        if s_e != 1:
            continue
        found += 1
        assert math.isclose(cost_l, cost_e, rel_tol=1e-12, abs_tol=1e-9)
        assert path_l[0] == 0 and path_l[-1] == 1
        ok, cost = rs.path_cost(
            px[path_l], py[path_l], m, x0, y0, cell, cov0, d_max, m_r, gp, clearance(m)
        )
        assert ok and math.isclose(cost, cost_l, rel_tol=1e-12, abs_tol=1e-9)
    assert found >= 10


#: the random searches of the hypothesis tests: raster, limits, ``tau_min``, wind, edge radius
_SEARCHES = given(
    seed=st.integers(0, 2**32 - 1),
    shape=st.tuples(st.integers(3, 12), st.integers(3, 14)),
    blobs=st.booleans(),
    d_max=st.floats(5.0, 40.0),
    m_r=st.one_of(st.just(0.0), st.floats(1.0, 25.0)),
    wind=st.booleans(),
    radius=st.sampled_from([math.inf, 35.0, 60.0]),
)


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@_SEARCHES
def test_the_lean_queue_finds_the_eager_optimum(seed, shape, blobs, d_max, m_r, wind, radius):
    """Hypothesis: on random rasters, limits, ``tau_min`` (exact and epsilon dominance),
    wind and edge radii, the one-entry-per-label search finds a path exactly when the eager
    reference does, of the same cost, a path feasible at that cost; and its queue never
    held more entries than it made labels."""
    rng = np.random.default_rng(seed)
    ny, nx = shape
    c = 10.0
    mask = _blob_mask(rng, ny, nx) if blobs else _random_mask(rng, ny, nx, 0.5)
    start, finish = (0.0, 0.0), (nx * c, ny * c)
    px, py, cover = _graph(mask, c, start, finish)
    m, x0, y0, cell = cover.args
    cov0 = bool(point_covered(0.0, 0.0, m, x0, y0, cell))
    gp = _wind_rule(rng) if wind else np.zeros(0)
    eps = 0.0 if m_r == 0.0 or rng.random() < 0.5 else 0.5
    short = math.inf if math.isinf(radius) else radius / 2.0
    args = (px, py, m, x0, y0, cell, cov0, d_max, m_r, gp, radius, eps, 10**6, short)
    s_e, _, cost_e, _ = search_eager(*args)
    s_l, path_l, cost_l, labels, peak = search(*args, clearance(m))
    assert s_l == s_e
    assert peak <= labels
    if s_e != 1:
        return
    assert math.isclose(cost_l, cost_e, rel_tol=1e-12, abs_tol=1e-9)
    assert path_l[0] == 0 and path_l[-1] == 1
    ok, cost = rs.path_cost(
        px[path_l], py[path_l], m, x0, y0, cell, cov0, d_max, m_r, gp, clearance(m)
    )
    assert ok and math.isclose(cost, cost_l, rel_tol=1e-9, abs_tol=1e-6)


def _wind_rule(rng: np.random.Generator) -> np.ndarray:
    """A forecast wind's time rule (:mod:`planning._wind`'s ``gp``): V = airspeed = 10 m/s,
    a wind of 1-6 m/s, a forecast error of 0 or 1 m/s."""
    w = float(rng.uniform(1.0, 6.0))
    a = float(rng.uniform(0.0, 2.0 * math.pi))
    err = float(rng.choice([0.0, 1.0]))
    return np.array([10.0, w * math.cos(a), w * math.sin(a), 10.0, 1.0, err])


def test_the_queue_holds_one_entry_per_label_where_one_per_edge_outgrew_it():
    """On a map where every node sees every other one, the search that queued one entry per
    candidate edge queued ``n - 1`` on its first expansion, so a budget of ``n - 3`` stopped
    it (status -2); the lean queue holds one entry per label, so under that budget it finds
    the unbudgeted optimum (``tau_min`` on, Pareto labels), its peak (counted, not timed)
    within its label count; and a budget under its peak still stops it."""
    rng = np.random.default_rng(8)
    c = 10.0
    mask = _blob_mask(rng, 14, 18)
    px, py, cover = _graph(mask, c, (0.0, 0.0), (170.0, 130.0))
    m, x0, y0, cell = cover.args
    cov0 = bool(point_covered(0.0, 0.0, m, x0, y0, cell))
    args = (px, py, m, x0, y0, cell, cov0, 40.0, 10.0, np.zeros(0), math.inf, 0.0, 10**6, math.inf)
    s_full, _, cost_full, labels, peak_full = search(*args, clearance(m))
    assert s_full == 1 and peak_full <= labels
    assert labels > 20  # not the straight line: the search expands labels
    budget = len(px) - 3
    s_small, _, cost_small, _, peak = search(*args, clearance(m), budget)
    assert s_small == 1 and cost_small == cost_full and peak <= budget
    s_tiny, *_ = search(*args, clearance(m), peak_full - 1)
    assert s_tiny == -2


def test_a_search_over_its_work_budget_stops_and_says_so(monkeypatch):
    """Each pop evaluates one edge: a search allowed fewer pops than it needs stops with
    status -3 (one that fits is untouched), and the planner turns the stop into a one-line
    :class:`~scenarios.errors.PlanningError` naming the evaluated edges."""
    import planning.raster_exact as rx
    from planning.api import plan
    from scenarios.errors import PlanningError
    from tests.planning.test_raster import _scenario_on

    rng = np.random.default_rng(8)
    mask = _blob_mask(rng, 14, 18)
    px, py, cover = _graph(mask, 10.0, (0.0, 0.0), (170.0, 130.0))
    m, x0, y0, cell = cover.args
    cov0 = bool(point_covered(0.0, 0.0, m, x0, y0, cell))
    args = (px, py, m, x0, y0, cell, cov0, 40.0, 10.0, np.zeros(0), math.inf, 0.0, 10**6, math.inf)
    s_full, _, cost_full, labels, _ = search(*args, clearance(m))
    assert s_full == 1 and labels > 20
    s_few, *_ = search(*args, clearance(m), rs.QUEUE_ENTRIES, labels // 2)
    assert s_few == -3
    s_fits, _, cost_fits, _, _ = search(*args, clearance(m), rs.QUEUE_ENTRIES, 10**7)
    assert s_fits == 1 and cost_fits == cost_full

    mask = _blob_mask(np.random.default_rng(11), 14, 18)
    sc, rm = _scenario_on(mask, 10.0, (0.0, 0.0), (170.0, 130.0), 4.5)
    assert plan(sc, "exact", radio_map=rm).feasible
    real: Any = rs.search_aided

    def few(*a: Any) -> Any:  # the problem's 15 arguments, the budgets, then the rest
        return real(*a[:15], rs.QUEUE_ENTRIES, 3, *a[17:])

    monkeypatch.setattr(rx.rs, "search_aided", few)
    with pytest.raises(PlanningError, match="evaluated edges"):
        plan(sc, "exact", radio_map=rm)


def test_the_planner_names_the_queue_when_its_search_stops(monkeypatch):
    """``exact`` on a map whose search outgrows a (shrunk) queue budget: one
    :class:`~scenarios.errors.PlanningError` line that names the queue, not a memory error."""
    import planning.raster_exact as rx
    from planning.api import plan
    from scenarios.errors import PlanningError
    from tests.planning.test_raster import _scenario_on

    rng = np.random.default_rng(11)
    mask = _blob_mask(rng, 14, 18)
    sc, rm = _scenario_on(mask, 10.0, (0.0, 0.0), (170.0, 130.0), 4.5)
    assert plan(sc, "exact", radio_map=rm).feasible  # the map plans with the real budget
    real: Any = rs.search_aided  # a numba dispatcher: argument 16 is the queue budget

    def tiny(*args: Any) -> Any:  # the problem's 15 arguments, the budgets, then the rest
        return real(*args[:15], 4, *args[16:])

    monkeypatch.setattr(rx.rs, "search_aided", tiny)
    with pytest.raises(PlanningError, match="queue entries"):
        plan(sc, "exact", radio_map=rm)


def _hops(px, py, cover, d_max, gp):
    from planning._raster_heuristic import block_cells, hops_heuristic

    m, x0, y0, cell = cover.args
    return hops_heuristic(px, py, m, x0, y0, cell, d_max, gp, block_cells(cell, d_max, gp))


def _from_node(px, py, v):
    """The nodes with node ``v`` first (the start), the finish second, every other after."""
    rest = [i for i in range(len(px)) if i not in (v, 1)]
    order = np.array([v, 1, *rest], dtype=np.int64)
    return np.ascontiguousarray(px[order]), np.ascontiguousarray(py[order])


@settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(
    seed=st.integers(0, 2**32 - 1),
    shape=st.tuples(st.integers(3, 10), st.integers(3, 12)),
    blobs=st.booleans(),
    d_max=st.floats(5.0, 60.0),
    wind=st.booleans(),
)
def test_the_hops_heuristic_is_at_most_the_cost_to_the_finish(seed, shape, blobs, d_max, wind):
    """Hypothesis: on random rasters, limits and winds, each node's heuristic is at most the
    cost of the best path from it to the finish (the eager search from that node over the
    complete graph of boundary samples a quarter cell apart, straight-line heuristic), and
    ``inf`` only where that search finds no path."""
    rng = np.random.default_rng(seed)
    ny, nx = shape
    c = 10.0
    mask = _blob_mask(rng, ny, nx) if blobs else _random_mask(rng, ny, nx, 0.5)
    cover = cover_of(RadioMap(0.0, 0.0, c, mask.astype(np.float64), source="test"), 0.5)
    ends = np.array([(0.0, 0.0), (nx * c, ny * c)], dtype=np.float64)
    pts = np.vstack([ends, boundary_nodes(cover, c / 4.0)])
    px, py = np.ascontiguousarray(pts[:, 0]), np.ascontiguousarray(pts[:, 1])
    m, x0, y0, cell = cover.args
    gp = _wind_rule(rng) if wind else np.zeros(0)
    hh = _hops(px, py, cover, d_max, gp)
    assert hh[1] == 0.0
    for v in [0, *rng.choice(np.arange(2, len(px)), size=min(6, len(px) - 2), replace=False)]:
        qx, qy = _from_node(px, py, int(v))
        cov0 = bool(point_covered(qx[0], qy[0], m, x0, y0, cell))
        args = (qx, qy, m, x0, y0, cell, cov0, d_max, 0.0, gp, math.inf, 0.0, 10**6, math.inf)
        status, _, cost, _ = rs.search_eager(*args, False)
        if status == 1:
            assert hh[v] <= cost + 1e-9
        if hh[v] == math.inf:
            assert status == 0


def test_the_hops_heuristic_sees_the_detour_round_a_gap():
    """A U of coverage, the finish across a gap wider than a run from the start: the way
    round is about three times the straight line, and the heuristic is over twice it (the
    straight line is all the old heuristic knew), still no more than the best path's cost."""
    c = 10.0
    mask = np.zeros((30, 30), dtype=np.uint8)
    mask[0:4, :] = 1  # the bottom of the U
    mask[:, 0:4] = 1  # its left arm
    mask[:, 26:30] = 1  # its right arm
    cover = cover_of(RadioMap(0.0, 0.0, c, mask.astype(np.float64), source="test"), 0.5)
    ends = np.array([(20.0, 290.0), (280.0, 290.0)], dtype=np.float64)
    pts = np.vstack([ends, boundary_nodes(cover, c)])
    px, py = np.ascontiguousarray(pts[:, 0]), np.ascontiguousarray(pts[:, 1])
    m, x0, y0, cell = cover.args
    d_max = 60.0
    hh = _hops(px, py, cover, d_max, np.zeros(0))
    args = (px, py, m, x0, y0, cell, True, d_max, 0.0, np.zeros(0), math.inf, 0.0, 10**6, math.inf)
    status, _, cost, _ = rs.search_eager(*args, False)
    assert status == 1 and cost > 2.5 * 260.0
    assert 2.0 * 260.0 < hh[0] <= cost


@settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@_SEARCHES
def test_the_search_finds_the_straight_line_heuristics_optimum(
    seed, shape, blobs, d_max, m_r, wind, radius
):
    """Hypothesis: with exact dominance (``eps`` 0), the lean search (the hops heuristic,
    unwalked dominated edges skipped) finds a path exactly when the eager search with the
    straight-line heuristic does, of the same cost."""
    rng = np.random.default_rng(seed)
    ny, nx = shape
    c = 10.0
    mask = _blob_mask(rng, ny, nx) if blobs else _random_mask(rng, ny, nx, 0.5)
    px, py, cover = _graph(mask, c, (0.0, 0.0), (nx * c, ny * c))
    m, x0, y0, cell = cover.args
    cov0 = bool(point_covered(0.0, 0.0, m, x0, y0, cell))
    gp = _wind_rule(rng) if wind else np.zeros(0)
    short = math.inf if math.isinf(radius) else radius / 2.0
    args = (px, py, m, x0, y0, cell, cov0, d_max, m_r, gp, radius, 0.0, 10**6, short)
    s_e, _, cost_e, _ = rs.search_eager(*args, False)
    s_l, _, cost_l, _, _ = search(*args, clearance(m))
    assert s_l == s_e
    if s_e == 1:
        assert math.isclose(cost_l, cost_e, rel_tol=1e-12, abs_tol=1e-9)


def test_the_hops_heuristic_lets_a_path_cross_a_gap_a_run_can_cross():
    """Two covered bands 50 m apart: at a limit of 52 m a path crosses, and the heuristic
    stays finite (at most its cost) everywhere the search reaches; at 48 m no path does."""
    c = 10.0
    mask = np.zeros((20, 25), dtype=np.uint8)
    mask[:, 0:10] = 1
    mask[:, 15:25] = 1
    cover = cover_of(RadioMap(0.0, 0.0, c, mask.astype(np.float64), source="test"), 0.5)
    ends = np.array([(10.0, 100.0), (240.0, 100.0)], dtype=np.float64)
    pts = np.vstack([ends, boundary_nodes(cover, c)])
    px, py = np.ascontiguousarray(pts[:, 0]), np.ascontiguousarray(pts[:, 1])
    m, x0, y0, cell = cover.args
    for d_max, found in ((52.0, True), (48.0, False)):
        args = (px, py, m, x0, y0, cell, True, d_max, 0.0, np.zeros(0), math.inf, 0.0, 10**6)
        status, _, cost, _ = rs.search_eager(*args, math.inf, False)
        assert (status == 1) == found
        hh = _hops(px, py, cover, d_max, np.zeros(0))
        if found:
            assert np.all(np.isfinite(hh)) and hh[0] <= cost
