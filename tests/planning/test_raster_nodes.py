"""``exact`` on a radio map without the boundary's reflex vertices
(:mod:`planning._raster_nodes`), against a brute-force search over every boundary sample.

References, not the code under test: the four cells around a vertex read one by one
(:func:`planning._raster_kernels.point_covered` a quarter cell into each); the eager search
(:func:`planning._raster_search.search_eager`, every candidate edge walked) over the
complete graph of every boundary sample, then the polish, as the optimum the pruned planner
must find (to the issue's 0.5%, and a path wherever it finds one)."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from planning import _raster_nodes as rn
from planning import _raster_search as rs
from planning import raster_exact
from planning._raster_kernels import clearance, point_covered
from planning._raster_polish import polish
from planning.api import on_radio_map
from planning.problem import Problem, problem_from
from planning.raster import boundary_nodes, cover_of
from scenarios.radiomap import RadioMap
from tests.planning.raster_calls import search_eager
from tests.planning.scenario_factory import scenario
from tests.planning.test_raster import lattice_reference
from tests.planning.test_raster_search import _blob_mask as _discs
from tests.planning.test_raster_search import _random_mask

C = 10.0  # the cell (m)
V = 10.0  # the speed (m/s): limits in metres are 10 x seconds


def _blob_mask(rng: np.random.Generator, ny: int, nx: int) -> np.ndarray:
    """:func:`tests.planning.test_raster_search._blob_mask` with more flipped cells (holes,
    notches, specks: more reflex vertices)."""
    return _discs(rng, ny, nx, 0.5, 0.05)


def _problem(mask: np.ndarray, tau_max_s: float, tau_min_s: float = 0.0) -> Problem:
    """A still-air problem on ``mask`` from its south-west to its north-east corner."""
    ny, nx = mask.shape
    sc = scenario(
        [(nx * C / 2.0, ny * C / 2.0)],
        (0.0, 0.0),
        (nx * C, ny * C),
        width=nx * C,
        height=ny * C,
        tau_max_s=tau_max_s,
        tau_min_s=tau_min_s,
        speed_mps=V,
        radius_m=1.0,
    )
    rm = RadioMap(0.0, 0.0, C, mask.astype(np.float64), source="test")
    return on_radio_map(problem_from(sc), cover_of(rm, 0.5))


def _reference(problem: Problem) -> float:
    """The length of the shortest path over every boundary sample: the straight line when it
    is feasible, else the eager search on the complete graph, polished (``inf``: none)."""
    cover = problem.raster
    assert cover is not None
    m, x0, y0, cell = cover.args
    clear = clearance(m)
    sx, sy = problem.start_m
    cov0 = bool(point_covered(sx, sy, m, x0, y0, cell))
    d, mr, gp = problem.max_disconnect_m, problem.min_reconnect_m, problem.time_rule
    line = np.array([problem.start_m, problem.finish_m], dtype=np.float64)
    ok, cost = rs.path_cost(
        line[:, 0].copy(), line[:, 1].copy(), m, x0, y0, cell, cov0, d, mr, gp, clear
    )
    if ok:
        return float(cost)
    pts = np.vstack([line, boundary_nodes(cover, cell)])
    px, py = np.ascontiguousarray(pts[:, 0]), np.ascontiguousarray(pts[:, 1])
    status, path, cost, _ = search_eager(
        px, py, m, x0, y0, cell, cov0, d, mr, gp, math.inf, 0.0, 10**6, math.inf
    )
    if status != 1:
        return math.inf
    _, _, best, _ = polish(
        np.ascontiguousarray(px[path]), np.ascontiguousarray(py[path]), m, x0, y0, cell,
        cov0, d, mr, gp, problem.width_m, problem.height_m, raster_exact.POLISH_TOL_M, clear,
    )  # fmt: skip
    return float(min(best, cost))


def _length(pts: np.ndarray) -> float:
    return float(np.sum(np.hypot(*np.diff(pts, axis=0).T)))


def _assert_as_good(problem: Problem, mask: np.ndarray, pts: np.ndarray | None, ref: float) -> None:
    """``pts``, the planner's answer, against ``ref``, the reference's polished optimum (inf:
    none): a path exactly when the reference has one, feasible on the raster, at most 0.5%
    longer or else no longer than the shortest walk on a 2.5 m lattice."""
    if not math.isfinite(ref):
        assert pts is None
        return
    assert pts is not None, f"no path where every sample finds one of {ref:.1f} m"
    cover = problem.raster
    assert cover is not None
    m, x0, y0, cell = cover.args
    ny, nx = mask.shape
    cov0 = bool(point_covered(0.0, 0.0, m, x0, y0, cell))
    ok, _ = rs.path_cost(
        np.ascontiguousarray(pts[:, 0]), np.ascontiguousarray(pts[:, 1]), m, x0, y0, cell,
        cov0, problem.max_disconnect_m, 0.0, problem.time_rule, clearance(m),
    )  # fmt: skip
    assert ok
    got = _length(pts)
    if got > ref * 1.005 + 1e-6:
        lattice = lattice_reference(
            mask, C, (0.0, 0.0), (nx * C, ny * C), problem.max_disconnect_m - 1e-6, 2.5
        )
        assert got <= lattice + 1e-6, (got, ref, lattice)


def test_reflex_vertices_are_those_with_three_covered_cells_around():
    """Each boundary sample's class against its four cells read one by one (a point a
    quarter cell into each quadrant; off the raster is uncovered)."""
    rng = np.random.default_rng(5)
    seen = 0
    for trial in range(40):
        ny, nx = (int(v) for v in rng.integers(2, 12, 2))
        mask = _blob_mask(rng, ny, nx) if trial % 2 else _random_mask(rng, ny, nx, 0.6)
        cover = cover_of(RadioMap(0.0, 0.0, C, mask.astype(np.float64), source="t"), 0.5)
        pts = boundary_nodes(cover, C)
        got = rn.reflex(mask, 0.0, 0.0, C, pts)
        for (x, y), g in zip(pts, got, strict=True):
            n = sum(
                bool(point_covered(x + sx * C / 4, y + sy * C / 4, mask, 0.0, 0.0, C))
                for sx in (-1, 1)
                for sy in (-1, 1)
            )
            assert g == (n == 3)
            seen += n == 3
    assert seen > 50


def test_pruning_applies_only_in_still_air_without_tau_min_and_at_a_limit_of_three_cells():
    """A hole's four outer corners leave the graph at 4 s (40 m, four cells); under
    ``tau_min``, in the wind and at 2.9 s (29 m) every sample stays."""
    mask = np.ones((6, 8), dtype=np.uint8)
    mask[2:4, 3:5] = 0  # a hole: its four outer corners are reflex
    mask[:, 6] = 0  # and a gap
    base = _problem(mask, 4.0)
    cover = base.raster
    assert cover is not None
    full = len(boundary_nodes(cover, C)) + 2

    def nodes(p: Problem) -> int:
        return len(raster_exact.graph_nodes(p, cover)[0])

    assert nodes(base) == full - 4
    windy = dataclasses.replace(base, time_rule=np.array([10.0, 1.0, 0.0, 10.0, 1.0, 0.0]))
    for p in (_problem(mask, 4.0, tau_min_s=0.5), _problem(mask, 2.9), windy):
        assert nodes(p) == full


@settings(max_examples=80, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(
    seed=st.integers(0, 2**32 - 1),
    shape=st.tuples(st.integers(4, 16), st.integers(4, 18)),
    blobs=st.booleans(),
    density=st.floats(0.1, 0.55),
    tau_max_s=st.floats(3.0, 6.0),
)
def test_the_pruned_graph_finds_the_full_graphs_optimum(seed, shape, blobs, density, tau_max_s):
    """Hypothesis: on random rasters and limits (in still air, no ``tau_min``: where the
    pruning applies), ``exact`` without the reflex vertices finds a path exactly when the
    brute-force search over every boundary sample does, feasible on the raster, and at most
    0.5% longer than that search's polished optimum or else no longer than the shortest walk
    on a lattice of 2.5 m (the issue's accuracy: within 0.5% of a fine grid's optimum)."""
    rng = np.random.default_rng(seed)
    ny, nx = shape
    mask = _blob_mask(rng, ny, nx) if blobs else _random_mask(rng, ny, nx, density)
    problem = _problem(mask, tau_max_s)
    ref = _reference(problem)
    pts, _, _ = raster_exact.solve(problem)
    _assert_as_good(problem, mask, pts, ref)


def _islands_mask(rng: np.random.Generator, ny: int, nx: int) -> np.ndarray:
    """Discs and scattered covered cells (stepping stones) on a mostly uncovered raster."""
    m = _blob_mask(rng, ny, nx) if rng.random() < 0.7 else np.zeros((ny, nx), dtype=np.uint8)
    return m | (rng.random((ny, nx)) < rng.uniform(0.02, 0.12)).astype(np.uint8)


@settings(max_examples=25, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(
    seed=st.integers(0, 2**32 - 1),
    shape=st.tuples(st.integers(36, 44), st.integers(36, 48)),
    tau_max_s=st.floats(3.0, 6.0),
)
def test_the_local_graph_on_a_wide_area_finds_the_complete_graphs_optimum(seed, shape, tau_max_s):
    """Hypothesis: on rasters more than two edge radii across (where the pruned graph is
    local: edges within the radius, the lattice through coverage), ``exact`` finds a path
    exactly when the eager search over the complete graph of every boundary sample does,
    feasible, at most 0.5% longer than its polished optimum or no longer than a 2.5 m
    lattice walk."""
    rng = np.random.default_rng(seed)
    ny, nx = shape
    mask = _islands_mask(rng, ny, nx)
    problem = _problem(mask, tau_max_s)
    cover = problem.raster
    assert cover is not None
    _, radius = raster_exact.graph_nodes(problem, cover)
    assert math.isfinite(radius)  # the local graph
    ref = _reference(problem)
    pts, _, _ = raster_exact.solve(problem)
    _assert_as_good(problem, mask, pts, ref)
