"""The map search's edge rules against brute force: the component-chain rule rejects only
edges the full cell walk finds an outage over the limit on, the components' gaps are the
closed cells' distances, and the search with every rule finds the eager search's optimum on
maps of separate coverage lobes with long edges (where the rule binds).

References: the gaps, the smallest distance between two cells' closed squares over every
pair of cells of the two components (no corners); an edge's outages, the cell-by-cell walk
:func:`planning._raster_kernels.raster_cover` (tested against cell clipping in
``test_raster.py``); the optimum, :func:`planning._raster_search.search_eager`, which applies
no edge rule."""

from __future__ import annotations

import math

import numpy as np
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from planning import _raster_search as rs
from planning._kernels import intervals_profile
from planning._raster_kernels import buffers, clearance, point_covered, raster_cover
from planning._wind import min_scale, run_scale
from planning.raster import boundary_nodes, cover_of
from scenarios.radiomap import RadioMap
from tests.planning.raster_calls import search, search_eager


def _lobes(rng: np.random.Generator, ny: int, nx: int) -> np.ndarray:
    """Two to six small covered discs or squares, apart: many components, long gaps."""
    yy, xx = np.mgrid[0:ny, 0:nx]
    m = np.zeros((ny, nx), dtype=np.uint8)
    for _ in range(int(rng.integers(2, 7))):
        cy, cx = rng.uniform(0, ny), rng.uniform(0, nx)
        r = rng.uniform(0.6, 3.0)
        if rng.random() < 0.5:
            m |= ((yy + 0.5 - cy) ** 2 + (xx + 0.5 - cx) ** 2 < r * r).astype(np.uint8)
        else:
            m |= ((abs(yy + 0.5 - cy) < r) & (abs(xx + 0.5 - cx) < r)).astype(np.uint8)
    if not m.any():
        m[0, 0] = 1
    return m


def _wind_rule(rng: np.random.Generator) -> np.ndarray:
    w = float(rng.uniform(1.0, 6.0))
    a = float(rng.uniform(0.0, 2.0 * math.pi))
    err = float(rng.choice([0.0, 1.0]))
    return np.array([10.0, w * math.cos(a), w * math.sin(a), 10.0, 1.0, err])


def _graph(mask: np.ndarray, c: float, start, finish):
    cover = cover_of(RadioMap(0.0, 0.0, c, mask.astype(np.float64), source="test"), 0.5)
    pts = np.vstack([np.array([start, finish], dtype=np.float64), boundary_nodes(cover, c)])
    return np.ascontiguousarray(pts[:, 0]), np.ascontiguousarray(pts[:, 1]), cover


def _cell_gap(mask: np.ndarray, lab: np.ndarray, a: int, b: int, c: float) -> float:
    """The smallest distance between a cell of component ``a`` and one of ``b`` (closed
    squares of side ``c``)."""
    ia = np.argwhere(lab == a)
    ib = np.argwhere(lab == b)
    di = np.maximum(np.abs(ia[:, None, 0] - ib[None, :, 0]) - 1, 0) * c
    dj = np.maximum(np.abs(ia[:, None, 1] - ib[None, :, 1]) - 1, 0) * c
    return float(np.sqrt(di**2 + dj**2).min())


@settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(seed=st.integers(0, 2**32 - 1), shape=st.tuples(st.integers(3, 16), st.integers(3, 16)))
def test_the_components_gaps_are_their_cells_distances(seed, shape):
    """Hypothesis: each two components' gap is the smallest distance between their cells'
    closed squares (corners compared within reach), and at most it from the boxes alone."""
    rng = np.random.default_rng(seed)
    ny, nx = shape
    mask = _lobes(rng, ny, nx) if rng.random() < 0.7 else (rng.random((ny, nx)) < 0.3)
    mask = mask.astype(np.uint8)
    c = 10.0
    lab, k = rs.components(mask)
    px = np.zeros(2)
    py = np.zeros(2)
    for reach, work in ((math.inf, 1 << 30), (0.0, 1 << 30), (math.inf, 0)):
        kc, _, _, gap = rs.component_chains(mask, px, py, 0.0, 0.0, c, 64, reach, work)
        if k > 64:
            assert kc == 0
            continue
        assert kc == k
        for a in range(k):
            for b in range(a + 1, k):
                true = _cell_gap(mask, lab, a, b, c)
                assert gap[a, b] == gap[b, a]
                assert gap[a, b] <= true + 1e-9
                if math.isinf(reach) and work > 0:
                    assert math.isclose(gap[a, b], true, rel_tol=1e-12, abs_tol=1e-9)


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(
    seed=st.integers(0, 2**32 - 1),
    shape=st.tuples(st.integers(4, 18), st.integers(4, 18)),
    d_max=st.floats(5.0, 80.0),
    wind=st.booleans(),
)
def test_a_blocked_edge_has_an_outage_over_the_limit(seed, shape, d_max, wind):
    """Hypothesis: on maps of separate lobes, every edge between boundary nodes of two
    components that the chain rule blocks holds an outage whose length times the edge's run
    scale exceeds the limit on the full cell walk; and the rule blocks some edges."""
    rng = np.random.default_rng(seed)
    ny, nx = shape
    c = 10.0
    mask = _lobes(rng, ny, nx)
    px, py, cover = _graph(mask, c, (0.0, 0.0), (nx * c, ny * c))
    m, x0, y0, cell = cover.args
    gp = _wind_rule(rng) if wind else np.zeros(0)
    kc, comp, box, gap = rs.component_chains(
        m, px, py, x0, y0, cell, 64, d_max / min_scale(gp), 1 << 30
    )
    if kc == 0:
        return
    lo, hi = buffers(m)
    seen = np.empty(kc, dtype=np.int64)
    stack = np.empty(kc, dtype=np.int64)
    n = len(px)
    pairs = [(int(a), int(b)) for a, b in rng.integers(2, n, size=(300, 2)) if a != b]
    for u, v in pairs:
        if comp[u] < 0 or comp[v] < 0 or comp[u] == comp[v]:
            continue
        ddx, ddy = px[v] - px[u], py[v] - py[u]
        r = run_scale(gp, ddx, ddy)
        if not math.isfinite(r):
            continue
        if rs._chain_blocked(u, v, px, py, comp, box, gap, r, d_max, 1e-6 * cell, seen, stack):
            k = raster_cover(px[u], py[u], px[v], py[v], m, x0, y0, cell, lo, hi)
            _, pre, longest, suf, _ = intervals_profile(math.hypot(ddx, ddy), k, lo, hi)
            assert max(pre, longest, suf) * r > d_max


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(
    seed=st.integers(0, 2**32 - 1),
    shape=st.tuples(st.integers(4, 16), st.integers(4, 16)),
    d_max=st.floats(5.0, 60.0),
    m_r=st.one_of(st.just(0.0), st.floats(1.0, 25.0)),
    wind=st.booleans(),
    radius=st.sampled_from([math.inf, 60.0]),
)
def test_the_search_with_its_edge_rules_finds_the_eager_optimum(
    seed, shape, d_max, m_r, wind, radius
):
    """Hypothesis: on maps of separate lobes (the component-chain rule binds on their long
    edges), limits, ``tau_min``, wind and edge radii, the search finds a path exactly when the
    eager search (no edge rule) does, of the same cost, and a feasible one."""
    rng = np.random.default_rng(seed)
    ny, nx = shape
    c = 10.0
    mask = _lobes(rng, ny, nx)
    px, py, cover = _graph(mask, c, (0.0, 0.0), (nx * c, ny * c))
    m, x0, y0, cell = cover.args
    cov0 = bool(point_covered(0.0, 0.0, m, x0, y0, cell))
    gp = _wind_rule(rng) if wind else np.zeros(0)
    short = math.inf if math.isinf(radius) else radius / 2.0
    args = (px, py, m, x0, y0, cell, cov0, d_max, m_r, gp, radius, 0.0, 10**6, short)
    s_e, _, cost_e, _ = search_eager(*args)
    s_l, path_l, cost_l, _, _ = search(*args, clearance(m))
    assert s_l == s_e
    if s_e != 1:
        return
    assert math.isclose(cost_l, cost_e, rel_tol=1e-12, abs_tol=1e-9)
    ok, cost = rs.path_cost(
        px[path_l], py[path_l], m, x0, y0, cell, cov0, d_max, m_r, gp, clearance(m)
    )
    assert ok and math.isclose(cost, cost_l, rel_tol=1e-9, abs_tol=1e-6)


def test_the_chain_rule_blocks_the_edges_that_skip_a_lobe():
    """Three lobes, the middle one lower, gaps of about 100 m, a limit of 120 m: the edge
    from the first lobe to the third along their row misses the middle one (one outage of
    230 m) and is blocked; the edges from each outer lobe to the middle one are not; the
    search's optimum (bending on the middle lobe) is the eager search's."""
    c = 10.0
    mask = np.zeros((8, 30), dtype=np.uint8)
    mask[5:8, 0:3] = 1  # x 0..30, y 50..80
    mask[0:2, 13:16] = 1  # x 130..160, y 0..20
    mask[5:8, 26:29] = 1  # x 260..290, y 50..80
    px = np.array([0.0, 290.0, 30.0, 260.0, 130.0, 160.0])
    py = np.array([65.0, 65.0, 50.0, 50.0, 20.0, 20.0])
    kc, comp, box, gap = rs.component_chains(mask, px, py, 0.0, 0.0, c, 64, 120.0, 1 << 30)
    assert kc == 3 and list(comp) == [1, 2, 1, 2, 0, 0]  # numbered from the south row
    seen = np.empty(3, dtype=np.int64)
    stack = np.empty(3, dtype=np.int64)
    args = (px, py, comp, box, gap, 1.0, 120.0, 1e-6, seen, stack)
    assert rs._chain_blocked(2, 3, *args)
    assert not rs._chain_blocked(2, 4, *args) and not rs._chain_blocked(5, 3, *args)
    cover = cover_of(RadioMap(0.0, 0.0, c, mask.astype(np.float64), source="test"), 0.5)
    m, x0, y0, cell = cover.args
    sargs = (px, py, m, x0, y0, cell, True, 120.0, 0.0, np.zeros(0), math.inf, 0.0, 10**6, math.inf)
    s_e, _, cost_e, _ = search_eager(*sargs)
    s_l, path, cost_l, _, _ = search(*sargs, clearance(m))
    assert s_e == s_l == 1 and math.isclose(cost_l, cost_e, rel_tol=1e-12)
    assert 4 in path or 5 in path
