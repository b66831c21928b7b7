"""``grid-exact``: exact on the paper's grid. Against brute force over the grid's state
space, against paper-dp (never longer, finds paths paper-dp misses)."""

from __future__ import annotations

import heapq

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from planning import bottleneck, grid_exact, paper_dp, plan
from planning.api import PlanOptions
from planning.checker import check_path
from planning.grid import build_grid, step_run
from planning.problem import Problem, problem_from
from scenarios import library
from tests.planning.scenario_factory import random_scenario


def _checked_length(problem: Problem, pts: np.ndarray) -> float | None:
    chk = check_path(pts, problem.disks_m, (problem.width_m, problem.height_m))
    return None if chk.violations(problem.max_disconnect_m) else chk.length_m


def _brute_force_grid(problem: Problem, cell: float, n_r: int) -> float:
    """Dijkstra over every reachable ``(node, I)`` state, no dominance: the true shortest
    walk on the grid under the step rule (exponential in general; tiny grids only)."""
    g = build_grid(problem, cell, n_r)
    best: dict[tuple[int, float], float] = {(g.start, 0.0): 0.0}
    heap = [(0.0, g.start, 0.0)]
    while heap:
        d, u, run = heapq.heappop(heap)
        if d > best.get((u, run), np.inf):
            continue
        if u == g.finish:
            return d
        ui, uj = u % g.nx, u // g.nx
        for o, (di, dj) in enumerate(g.offsets):
            vi, vj = ui + di, uj + dj
            if not (0 <= vi < g.nx and 0 <= vj < g.ny):
                continue
            pre, gap, suf, anyc = g.profile[u, o]
            nrun = step_run(run, g.step_m[o], pre, gap, suf, anyc, problem.max_disconnect_m)
            if nrun < 0:
                continue
            key = (int(vj * g.nx + vi), round(float(nrun), 9))
            nd = d + float(g.step_m[o])
            if nd < best.get(key, np.inf) - 1e-12:
                best[key] = nd
                heapq.heappush(heap, (nd, key[0], key[1]))
    return np.inf


@pytest.mark.parametrize("seed", [1, 2, 5, 6])
def test_against_brute_force_on_a_small_grid(seed: int) -> None:
    sc = random_scenario(
        np.random.default_rng(seed), 5, width=2000.0, height=1500.0, radius=(150.0, 350.0)
    )
    # start and finish on grid nodes, so the walk's length is the whole path's
    snap = {
        k: tuple(round(v / 100.0) * 100.0 for v in getattr(sc.mission, k))
        for k in ("start_m", "finish_m")
    }
    sc = sc.with_mission(**snap)
    limit = bottleneck.solve(problem_from(sc)).value_m / 50.0
    pr = problem_from(sc.with_mission(max_disconnect_s=limit * 1.05 + 0.3))
    brute = _brute_force_grid(pr, 100.0, 2)
    pts, stats, why = grid_exact.solve(pr, 100.0, 2)
    if not np.isfinite(brute):
        assert pts is None
        return
    assert pts is not None, why
    assert stats["grid_length_m"] == pytest.approx(brute, abs=1e-6)


def test_finds_a_path_paper_dp_misses() -> None:
    # found by search: paper-dp's single label per node loses the only way through
    sc = random_scenario(
        np.random.default_rng(1), 5, width=2000.0, height=1500.0, radius=(150.0, 350.0)
    )
    limit = bottleneck.solve(problem_from(sc)).value_m / 50.0
    sc = sc.with_mission(max_disconnect_s=limit * 1.05 + 0.3)
    pr = problem_from(sc)
    dp_pts, _, _ = paper_dp.solve(pr, 50.0, 3)
    assert dp_pts is None
    pts, _, why = grid_exact.solve(pr, 50.0, 3)
    assert pts is not None, why
    assert _checked_length(pr, pts) is not None


@pytest.mark.parametrize("n_r", [3, 6])
@pytest.mark.parametrize("tau", [2.0, 4.0, 12.0])
def test_never_longer_than_paper_dp_on_map2(n_r: int, tau: float) -> None:
    sc = library.load("paper/map2").with_mission(max_disconnect_s=tau)
    opts = PlanOptions(neighbor_range=n_r)
    ge = plan(sc, "grid-exact", opts)
    dp = plan(sc, "paper-dp", opts)
    assert ge.feasible, ge.reason
    assert dp.feasible, dp.reason  # paper-dp finds Map 2's path at all these limits
    assert ge.length_m is not None and dp.length_m is not None
    assert ge.length_m <= dp.length_m + 1e-6


def test_never_longer_than_paper_dp_on_random_scenarios() -> None:
    compared = vacuous = 0

    @settings(max_examples=40, deadline=None)
    @given(seed=st.integers(0, 100_000), k=st.integers(1, 6), slack=st.floats(1.0, 2.5))
    def case(seed: int, k: int, slack: float) -> None:
        nonlocal compared, vacuous
        sc = random_scenario(np.random.default_rng(seed), k, width=2000.0, height=1500.0)
        limit = bottleneck.solve(problem_from(sc)).value_m / 50.0
        pr = problem_from(sc.with_mission(max_disconnect_s=limit * slack + 0.2))
        dp_pts, _, _ = paper_dp.solve(pr, 50.0, 3)
        ge_pts, _, _ = grid_exact.solve(pr, 50.0, 3)
        if ge_pts is not None:
            assert _checked_length(pr, ge_pts) is not None  # every answer passes the checker
        dp_len = None if dp_pts is None else _checked_length(pr, dp_pts)
        if dp_len is None:
            vacuous += 1  # paper-dp found nothing: no length to compare with
        else:
            compared += 1
            assert ge_pts is not None
            ge_len = _checked_length(pr, ge_pts)
            assert ge_len is not None and ge_len <= dp_len + 1e-6

    case()
    # paper-dp misses some paths (that is the point of grid-exact), but most examples must
    # compare two lengths, or the test says nothing
    assert vacuous < compared, (vacuous, compared)
