"""``paper-dp`` against a literal re-implementation of Algorithm 1 and against brute force."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from planning import PlanOptions, plan
from planning.checker import check_path
from planning.grid import build_grid, stencil
from planning.paper_dp import _relax, solve
from planning.problem import Problem
from scenarios import library
from scenarios.errors import InputError, PlanningError
from scenarios.model import Scenario
from tests.planning.reference import brute_force_grid, paper_dp_literal
from tests.planning.scenario_factory import scenario as factory_scenario


def tiny_problem(
    nx: int,
    ny: int,
    cell: float,
    disks: np.ndarray,
    start: tuple[int, int],
    finish: tuple[int, int],
    d_max: float,
) -> Problem:
    return Problem(
        name="tiny",
        width_m=(nx - 1) * cell,
        height_m=(ny - 1) * cell,
        start_m=(start[0] * cell, start[1] * cell),
        finish_m=(finish[0] * cell, finish[1] * cell),
        disks_m=np.asarray(disks, dtype=np.float64).reshape(-1, 3),
        max_disconnect_m=d_max,
        min_reconnect_m=0.0,
        speed_mps=cell,
    )


def scenario(
    stations: list[tuple[float, float]],
    tau: float,
    *,
    start: tuple[float, float] = (100.0, 100.0),
    finish: tuple[float, float] = (900.0, 700.0),
    tau_min: float = 0.0,
) -> Scenario:
    """A 1000 m x 800 m scenario with the paper's link budget (80 dB: r = 494.0 m)."""
    return factory_scenario(
        stations, start, finish, width=1000.0, height=800.0, tau_max_s=tau, tau_min_s=tau_min,
        ref_snr_db=80.0, name="t",
    )  # fmt: skip


def test_stencil_is_the_papers_neighbourhood() -> None:
    assert len(stencil(1)) == 4
    assert len(stencil(3)) == 28  # all (di, dj) != 0 with di^2 + dj^2 <= 9
    assert len(stencil(6)) == 112
    offs = {tuple(o) for o in stencil(3).tolist()}
    assert (2, 2) in offs and (3, 0) in offs and (3, 1) not in offs and (0, 0) not in offs


tiny = st.tuples(
    st.integers(3, 5),  # nx
    st.integers(3, 4),  # ny
    st.integers(1, 2),  # n_r
    st.lists(st.tuples(st.floats(0, 4), st.floats(0, 3), st.floats(0.3, 1.6)), max_size=3),
    st.floats(0.0, 3.0),  # d_max in cells
    st.randoms(use_true_random=False),
)


@settings(max_examples=40, deadline=None)
@given(tiny)
def test_kernel_matches_the_literal_algorithm_and_brute_force(case) -> None:
    nx, ny, n_r, disks, d_max, rnd = case
    cell = 1.0
    start = (rnd.randrange(nx), rnd.randrange(ny))
    finish = (rnd.randrange(nx), rnd.randrange(ny))
    d = np.array(disks, dtype=np.float64).reshape(-1, 3)
    prob = tiny_problem(nx, ny, cell, d, start, finish, d_max)
    grid = build_grid(prob, cell, n_r)
    dk, _, pik, sweeps = _relax(
        grid.nx,
        grid.ny,
        grid.offsets,
        grid.step_m,
        grid.profile,
        grid.start,
        0.0,
        d_max,
        grid.nx * grid.ny + 1,
    )
    d_ref, pi_ref, sweeps_ref = paper_dp_literal(nx, ny, cell, n_r, d, start, finish, d_max)
    k_fin = finish[1] * nx + finish[0]
    assert dk[k_fin] == d_ref or (math.isinf(dk[k_fin]) and math.isinf(d_ref))
    assert sweeps == sweeps_ref
    for (i, j), (pi, pj) in pi_ref.items():
        assert pik[j * nx + i] == pj * nx + pi
    # brute force over simple grid paths: the DP never beats it, and ties it when the outage
    # limit cannot bind
    best = brute_force_grid(nx, ny, cell, n_r, d, start, finish, d_max)
    pts, _, _ = solve(prob, cell, n_r)
    if pts is not None:
        c = check_path(pts, d)
        if c.feasible(d_max):
            assert c.length_m >= best - 1e-9
    free = brute_force_grid(nx, ny, cell, n_r, d, start, finish, math.inf)
    pts_free, _, _ = solve(tiny_problem(nx, ny, cell, d, start, finish, 1e9), cell, n_r)
    assert pts_free is not None
    assert check_path(pts_free, d).length_m == pytest.approx(free)


def test_straight_line_when_unconstrained_and_grid_aligned() -> None:
    s = scenario([], 1e6, start=(100.0, 100.0), finish=(900.0, 100.0))
    p = plan(s, "paper-dp")
    assert p.feasible and p.length_m == pytest.approx(800.0)
    assert p.waypoints_m[0].tolist() == [100.0, 100.0]
    assert p.waypoints_m[-1].tolist() == [900.0, 100.0]


def test_no_stations_needs_a_limit_longer_than_the_flight() -> None:
    s = scenario([], 10.0)  # 500 m allowed, the flight is 1000 m
    p = plan(s, "paper-dp")
    assert not p.feasible and p.check is None and "no path" in p.reason


def test_zero_limit_with_uncovered_start_is_infeasible() -> None:
    s = scenario([(900.0, 700.0)], 0.0)
    p = plan(s, "paper-dp")
    assert not p.feasible


def test_zero_limit_inside_one_disk() -> None:
    s = scenario([(500.0, 400.0)], 0.0, start=(300.0, 300.0), finish=(700.0, 500.0))
    p = plan(s, "paper-dp")
    assert p.feasible and p.check is not None and p.check.outages == ()


def test_all_covered_area_gives_the_grid_shortest_path() -> None:
    # four stations with 494 m disks cover the 1000 x 800 area completely
    s = scenario([(250.0, 200.0), (750.0, 200.0), (250.0, 600.0), (750.0, 600.0)], 0.0)
    p = plan(s, "paper-dp")
    assert p.feasible and p.check is not None and p.check.longest_outage_m == 0.0
    free = plan(s.with_mission(max_disconnect_s=1e6), "paper-dp")
    assert p.length_m == pytest.approx(free.length_m)


def test_finish_uncovered_run_counts() -> None:
    # the finish lies 100 m outside the only disk (edge at x = 306 + 494 = 800 m): feasible at
    # 2.01 s (100.5 m), not at 1.9 s
    s = scenario([(306.0, 400.0)], 2.01, start=(300.0, 400.0), finish=(900.0, 400.0))
    assert plan(s, "paper-dp").feasible
    assert not plan(s.with_mission(max_disconnect_s=1.9), "paper-dp").feasible


def test_off_grid_endpoints_are_joined_exactly() -> None:
    s = scenario([], 1e6, start=(110.0, 120.0), finish=(905.0, 697.0))
    p = plan(s, "paper-dp")
    assert p.waypoints_m[0].tolist() == [110.0, 120.0]
    assert p.waypoints_m[-1].tolist() == [905.0, 697.0]


def test_options_are_validated() -> None:
    s = scenario([], 1e6)
    with pytest.raises(InputError, match="--cell-m"):
        plan(s, "paper-dp", PlanOptions(cell_m=0.0))
    with pytest.raises(InputError, match="--neighbor-range"):
        plan(s, "paper-dp", PlanOptions(neighbor_range=0))
    with pytest.raises(InputError, match="--method"):
        plan(s, "magic")
    with pytest.raises(PlanningError, match="min_reconnect_s"):
        plan(scenario([], 10.0, tau_min=2.0), "paper-dp")


def test_reports_sweeps_beside_the_papers_bound() -> None:
    s = library.load("paper/map2")
    p = plan(s, "paper-dp")
    # eq. (6) gives X = 80 * 60 / (4 * 9.88^2 * 9) = 1.37 sweeps; the DP needs far more
    assert p.stats["iteration_bound_X"] == pytest.approx(
        80 * 60 / (4 * (494.0 / 50) ** 2 * 9), rel=1e-3
    )
    assert p.stats["sweeps"] > 10 * p.stats["iteration_bound_X"]


def test_single_label_flaw_is_reported_not_hidden() -> None:
    """On Map 2 at 3 units, the DP's readout breaks the limit although the 2-unit path fits.

    The readout goes through ``Pi``, but a predecessor relabelled after its successor was set
    changes the way into it, and with it the outage carried. The front end re-checks.
    """
    s = library.load("paper/map2").with_mission(max_disconnect_s=3.0)
    p = plan(s, "paper-dp")
    assert not p.feasible
    assert p.check is not None and p.check.longest_outage_m > 150.0
    assert "breaks the mission" in p.reason
    # the cause named: the readout, replayed through the DP's own step rule, breaks the limit
    assert p.stats["readout_breaks_limit"] and "readout" in p.reason
    assert p.stats["readout_length_m"] != pytest.approx(p.stats["dp_length_m"])
    two = plan(s.with_mission(max_disconnect_s=2.0), "paper-dp")
    assert two.feasible and two.check is not None
    assert not two.stats["readout_breaks_limit"]
    assert two.stats["readout_length_m"] == pytest.approx(two.stats["dp_length_m"])
    assert two.check.feasible(150.0)  # a feasible path at 3 units exists


def _raster_step(run: float, a, b, mask: np.ndarray, c: float, d_max: float) -> float | None:
    """The outage run carried out of the straight leg a->b entered with ``run`` metres
    uncovered, or ``None`` when some run on it exceeds ``d_max``: from every covered cell's
    square clipped against the leg (``tests.planning.test_raster.clip_intervals``)."""
    from tests.planning.test_raster import clip_intervals

    seg = math.hypot(b[0] - a[0], b[1] - a[1])
    pos = 0.0
    for lo, hi in clip_intervals(a[0], a[1], b[0], b[1], mask, 0.0, 0.0, c):
        if run + (lo - pos) > d_max + 1e-6:
            return None
        run, pos = 0.0, hi
    run += seg - pos
    return None if run > d_max + 1e-6 else run


def _brute_force_raster(mask, c, n_r, start, finish, d_max) -> float:
    """The shortest walk start -> grid node ... grid node -> finish (the grid of ``c``, the
    nodes nearest the ends attached) within ``d_max``, by depth-first search over every
    simple walk of the stencil (branch and bound on length)."""
    ny, nx = mask.shape[0] + 1, mask.shape[1] + 1
    near = lambda p: (min(max(round(p[0] / c), 0), nx - 1), min(max(round(p[1] / c), 0), ny - 1))  # noqa: E731
    gs, gf = near(start), near(finish)
    offs = [tuple(o) for o in stencil(n_r).tolist()]
    best = math.inf
    run0 = _raster_step(0.0, start, (gs[0] * c, gs[1] * c), mask, c, d_max)
    if run0 is None:
        return best
    lead = math.hypot(gs[0] * c - start[0], gs[1] * c - start[1])

    def walk(node, length, run, seen) -> None:
        nonlocal best
        xy = (node[0] * c, node[1] * c)
        if length + math.dist(xy, finish) >= best - 1e-9:
            return
        if node == gf and _raster_step(run, xy, finish, mask, c, d_max) is not None:
            best = length + math.dist(xy, finish)
        for di, dj in offs:
            q = (node[0] + di, node[1] + dj)
            if not (0 <= q[0] < nx and 0 <= q[1] < ny) or q in seen:
                continue
            r = _raster_step(run, xy, (q[0] * c, q[1] * c), mask, c, d_max)
            if r is not None:
                seen.add(q)
                walk(q, length + math.hypot(di, dj) * c, r, seen)
                seen.remove(q)

    walk(gs, lead, run0, {gs})
    return best


def test_on_a_raster_the_start_leg_s_outage_is_carried_into_the_dp() -> None:
    """The start (15.6, 26) is off the 10 m grid and uncovered: its leg to the nearest node
    is 6.3 m of outage the DP must carry (the limit is 17 m). Carried, paper-dp's plan keeps
    the limit and is no shorter than the brute-force shortest walk; from I = 0 at the node its
    path leaves with a 20 m outage."""
    from tests.planning.test_raster import _scenario_on

    mask = np.array([[0, 1, 1, 0, 1, 1], [1, 1, 1, 1, 1, 0], [0, 0, 0, 0, 0, 0]], dtype=np.uint8)
    start, finish, tau = (15.6, 26.0), (59.8, 2.3), 1.7
    sc, rm = _scenario_on(mask, 10.0, start, finish, tau)
    p = plan(sc, "paper-dp", PlanOptions(neighbor_range=2), radio_map=rm)
    assert p.feasible, p.reason
    assert not p.stats["readout_breaks_limit"]
    pts = p.waypoints_m
    run: float | None = 0.0
    for a, b in zip(pts[:-1], pts[1:], strict=True):  # independently within the limit
        assert run is not None
        run = _raster_step(run, tuple(a), tuple(b), mask, 10.0, 17.0)
    assert run is not None
    best = _brute_force_raster(mask, 10.0, 2, start, finish, 17.0)
    assert math.isfinite(best)
    assert p.check is not None and p.check.length_m >= best - 1e-6


def test_tau_min_is_refused_as_the_paper_s_algorithm_and_names_what_plans_it() -> None:
    """Algorithm 1 has no tau_min: refused on the disks and on a radio map, the line naming
    the methods that take it there (on a radio map only ``exact``)."""
    from tests.planning.test_raster import _scenario_on

    mask = np.ones((3, 6), dtype=np.uint8)
    sc, rm = _scenario_on(mask, 10.0, (5.0, 5.0), (55.0, 25.0), 2.0)
    sc = sc.with_mission(min_reconnect_s=1.0)
    with pytest.raises(PlanningError, match="Algorithm 1 has none; use --method exact or grid"):
        plan(sc, "paper-dp")
    with pytest.raises(PlanningError, match="Algorithm 1 has none; use --method exact$"):
        plan(sc, "paper-dp", radio_map=rm)
    assert plan(sc, "exact", radio_map=rm).feasible
