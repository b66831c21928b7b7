"""``exact``: the continuous optimum. Against a closed form, against an independent
visibility graph, against its own dense unpolished graph, against grid-exact on fine grids,
and its own convergence."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from planning import bottleneck, exact, grid_exact, plan
from planning.api import DEFAULT_METHOD, PlanOptions
from planning.checker import check_path
from planning.problem import Problem, problem_from
from scenarios import library
from scenarios.model import Scenario
from tests.planning.reference import (
    longest_uncovered_m,
    path_runs_m,
    reference_disks,
    reference_shortest_m,
)
from tests.planning.scenario_factory import random_scenario, scenario


def _length(problem: Problem, pts: np.ndarray | None) -> float:
    assert pts is not None
    chk = check_path(pts, problem.disks_m, (problem.width_m, problem.height_m))
    assert not chk.violations(problem.max_disconnect_m, problem.min_reconnect_m)
    return chk.length_m


def _exact_len(sc: Scenario, samples: int | None = None, polish: bool = True) -> float:
    pr = problem_from(sc)
    pts, _, why = exact.solve(pr, samples, polish)
    assert pts is not None, why
    return _length(pr, pts)


def test_exact_is_the_default_method() -> None:
    assert DEFAULT_METHOD == "exact"


def test_touch_one_disk_closed_form() -> None:
    # start and finish uncovered, 1600 m apart, a disk midway below the line; a limit of
    # 900 m forces one touch, and by symmetry the best touch point is the disk's top
    r = 494.0
    sc = scenario([(2000, 1000)], (1200, 1700), (2800, 1700), tau_max_s=18.0, radius_m=r)
    expected = 2 * math.hypot(800.0, 1700.0 - (1000.0 + r))
    assert expected / 2 <= 900.0 < 1600.0
    assert _exact_len(sc) == pytest.approx(expected, rel=1e-7)


def test_straight_line_when_it_is_feasible() -> None:
    sc = scenario([(2000, 1500)], (500, 1500), (3500, 1500), tau_max_s=21.0)
    assert _exact_len(sc) == pytest.approx(3000.0, rel=1e-12)


@pytest.mark.parametrize("seed", [1, 2, 3])
def test_no_longer_than_its_own_graph_at_720_samples(seed: int) -> None:
    """The same graph with 720 samples per circle and no polish is an upper bound that
    converges from above; ``exact`` must be within 0.1% of it, and polishing that graph's
    path must not lengthen it. (Not an independent check: it shares the node set and the edge
    test; see the next test for that.)"""
    rng = np.random.default_rng(seed)
    sc = random_scenario(rng, 3, width=2500.0, height=2000.0)
    limit = bottleneck.solve(problem_from(sc)).value_m / 50.0
    sc = sc.with_mission(max_disconnect_s=limit * 1.2 + 0.5)
    brute = _exact_len(sc, 720, polish=False)
    got = _exact_len(sc)
    assert got <= brute * (1 + 1e-3)
    assert _exact_len(sc, 720) <= brute + 1e-6


@pytest.mark.parametrize("seed", [1, 2, 5, 7])
def test_against_an_independent_visibility_graph(seed: int) -> None:
    """Against ``reference.visibility_shortest_m``, written from docs/problem.md with its own
    segment/disk geometry: its dense graph holds only feasible paths, so the optimum is no
    longer than it, and it converges from above (within 0.1% at 360 samples per circle). The
    path ``exact`` returns must keep every outage run within the limit by the reference's
    own measure. Seeds where the straight line is infeasible, so the path must bend."""
    sc = random_scenario(np.random.default_rng(seed), 3, width=2500.0, height=2000.0)
    limit = bottleneck.solve(problem_from(sc)).value_m / 50.0
    sc = sc.with_mission(max_disconnect_s=limit * 1.2 + 0.5)
    disks = reference_disks(sc)
    d_max = sc.max_disconnect_m
    ends = (np.array([sc.mission.start_m]), np.array([sc.mission.finish_m]))
    assert longest_uncovered_m(*ends, disks)[0] > d_max  # the straight line is not enough
    ref = reference_shortest_m(sc, 360)
    pts, _, why = exact.solve(problem_from(sc))
    assert pts is not None, why
    assert tuple(pts[0]) == sc.mission.start_m and tuple(pts[-1]) == sc.mission.finish_m
    assert np.all((pts >= -1e-6) & (pts <= np.array([sc.area.width_m, sc.area.height_m]) + 1e-6))
    assert max(path_runs_m(pts, disks)) <= d_max + 1e-6
    got = float(np.hypot(*np.diff(pts, axis=0).T).sum())
    assert got <= ref + 1e-6
    assert ref <= got * (1 + 1e-3)


def test_against_grid_exact_on_a_fine_grid() -> None:
    sc = scenario(
        [(500, 500), (1100, 900), (1500, 300)],
        (200, 200),
        (1700, 600),
        width=2000.0,
        height=1200.0,
        tau_max_s=3.0,
        radius_m=300.0,
    )
    pr = problem_from(sc)
    got = _exact_len(sc)
    lengths = []
    for cell, n_r in ((40.0, 4), (20.0, 6), (10.0, 8)):
        pts, _, why = grid_exact.solve(pr, cell, n_r)
        lengths.append(_length(pr, pts))
    # the continuous optimum is below every grid walk, and the fine grids close in on it
    assert all(got <= g + 1e-6 for g in lengths)
    assert (lengths[-1] - got) / got < 0.01
    assert lengths[-1] <= lengths[0] + 1e-6


@pytest.mark.parametrize(
    "name,tau",
    [("paper/map2", 2.0), ("paper/map2", 4.0), ("paper/map2", 12.0), ("paper/map1", 3.0)],
)
def test_converges_under_finer_sampling_on_the_paper_maps(name: str, tau: float) -> None:
    sc = library.load(name).with_mission(max_disconnect_s=tau)
    runs = [_exact_len(sc, m) for m in (64, 128, 256)]
    default = _exact_len(sc)
    ref = min(runs)
    assert abs(runs[2] - runs[1]) <= 1e-4 * ref  # the polished length has stopped moving
    assert runs[0] <= ref * (1 + 1e-3)
    assert default <= ref * (1 + 1e-3)


def test_converges_on_random_scenarios() -> None:
    rng = np.random.default_rng(11)
    for _ in range(4):
        sc = random_scenario(rng, 6)
        limit = bottleneck.solve(problem_from(sc)).value_m / 50.0
        sc = sc.with_mission(max_disconnect_s=limit * float(rng.uniform(1.05, 2.0)) + 0.1)
        coarse, fine = _exact_len(sc, 48), _exact_len(sc, 256)
        default = _exact_len(sc)
        assert fine <= coarse * (1 + 1e-3)
        assert default <= fine * (1 + 1e-3)


def test_beats_paper_dp_on_map2() -> None:
    sc = library.load("paper/map2").with_mission(max_disconnect_s=2.0)
    ex = plan(sc)
    dp = plan(sc, "paper-dp", PlanOptions(neighbor_range=6))
    assert ex.feasible and ex.length_m is not None
    assert dp.feasible and dp.length_m is not None, dp.reason
    assert ex.length_m < dp.length_m


def test_json_contract() -> None:
    p = plan(library.load("paper/map2").with_mission(max_disconnect_s=4.0))
    out = p.to_json()
    assert out["method"] == "exact" and out["feasible"] is True
    assert out["min_feasible_disconnect_s"] == pytest.approx(p.min_feasible_disconnect_s)
    assert out["outages"] and all(set(o) >= {"start_m", "length_m"} for o in out["outages"])
    assert max(o["length_m"] for o in out["outages"]) <= 200.0 + 1e-6


@settings(max_examples=30, deadline=None)
@given(seed=st.integers(0, 100_000), k=st.integers(1, 6), slack=st.floats(1.0, 3.0))
def test_random_scenarios_feasible_and_monotone_in_the_limit(
    seed: int, k: int, slack: float
) -> None:
    sc = random_scenario(np.random.default_rng(seed), k)
    limit = bottleneck.solve(problem_from(sc)).value_m / 50.0
    opts = PlanOptions(samples_per_circle=32)
    previous = math.inf
    for tau in (limit * slack + 0.05, limit * slack * 1.5 + 0.5, limit * slack * 3 + 2.0):
        p = plan(sc.with_mission(max_disconnect_s=tau), "exact", opts)
        assert p.feasible, p.reason
        assert p.length_m is not None
        assert p.length_m <= previous * (1 + 1e-3)  # within the method's accuracy
        previous = p.length_m


@pytest.mark.parametrize("method", ["exact", "grid-exact"])
def test_start_equal_to_finish(method: str) -> None:
    """The planners take the degenerate mission (the reader refuses it, as bad input: one
    answer for plan, run and fly, see tests/scenarios/test_bounds.py)."""
    sc = scenario(
        [(500.0, 500.0)],
        (100.0, 100.0),
        (100.0, 101.0),
        width=1000.0,
        height=1000.0,
        tau_max_s=0.0,
        radius_m=300.0,
    )
    # floats, as the reader gives them (integers would compile the kernels once more)
    finish = (100.0, 100.0)
    sc = dataclasses.replace(sc, mission=dataclasses.replace(sc.mission, finish_m=finish))
    p = plan(sc, method)
    assert p.feasible and p.length_m == 0.0
