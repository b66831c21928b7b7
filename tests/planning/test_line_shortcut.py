"""``exact``'s shortcut in the wind (``docs/wind.md``, "The small-map pipeline"): when the
straight line breaks the limit, the tube pass round the line within the tube's bound.

The reference is the whole pipeline (:data:`planning.exact.LINE_SHORTCUT` off): where the
shortcut fires its answer is as fast as the pipeline's to the polish's tolerance, on random
small maps; where the optimum leaves the tube (a detour wider than the tube, with a slower
feasible route inside it) the shortcut must not fire and the answer is the pipeline's own.
The tube's bound is checked against brute force on the tube's boundary, the tube's gap
against dense samples of the strip.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Iterator

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from planning import exact
from planning._polish_kernels import line_bound, line_gap
from planning.checker import Clock, SpeedModel, check_path, time_check
from planning.exact_graph import cost_m
from planning.polish import TUBE_M, tube_pass
from planning.problem import Problem, time_rule


def _problem(
    disks: list[tuple[float, float, float]],
    start: tuple[float, float],
    finish: tuple[float, float],
    d_max_m: float,
    wind: tuple[float, float],
    v: float = 20.0,
    size: tuple[float, float] = (2200.0, 1000.0),
) -> Problem:
    return Problem(
        "shortcut",
        size[0],
        size[1],
        start,
        finish,
        np.array(disks, dtype=np.float64).reshape(-1, 3),
        d_max_m,
        0.0,
        v,
        time_rule(SpeedModel(v, wind, True)),
    )


def _solve(problem: Problem, shortcut: bool) -> tuple[np.ndarray | None, dict]:
    old = exact.LINE_SHORTCUT
    exact.LINE_SHORTCUT = shortcut
    try:
        pts, stats, _ = exact.solve(problem)
    finally:
        exact.LINE_SHORTCUT = old
    return pts, stats


def _clock(problem: Problem, pts: np.ndarray) -> Clock:
    return Clock.along(pts, problem.speed)


def _feasible(problem: Problem, pts: np.ndarray) -> bool:
    """The checker's verdict on ``pts`` in the problem's wind."""
    chk = check_path(pts, problem.disks_m, (problem.width_m, problem.height_m))
    timing = time_check(chk, _clock(problem, pts))
    return not timing.violations(problem.max_disconnect_m / problem.speed_mps, 0.0)


def _line_outage_m(problem: Problem) -> float:
    """The straight line's longest outage in metres at V."""
    line = np.array([problem.start_m, problem.finish_m])
    chk = check_path(line, problem.disks_m, (problem.width_m, problem.height_m))
    timing = time_check(chk, _clock(problem, line))
    return float(timing.longest_outage_s) * problem.speed_mps


@st.composite
def near_straight_maps(draw: st.DrawFn) -> Problem:
    """Three to six disks strung along a 2 km line with small lateral offsets, a steady
    wind, and a limit a little below the straight line's longest outage in that wind (so
    the line fails and the optimum bends a little)."""
    n = draw(st.integers(3, 6))
    xs = np.linspace(100.0, 2100.0, n)
    disks = []
    for i, x in enumerate(xs):
        jitter = 0.0 if i in (0, n - 1) else draw(st.floats(-60.0, 60.0))
        off = draw(st.floats(-40.0, 40.0)) if 0 < i < n - 1 else 0.0
        r = draw(st.floats(120.0, 260.0))
        disks.append((float(x + jitter), 500.0 + off, r))
    speed = draw(st.floats(2.0, 8.0))
    ang = draw(st.floats(0.0, 2.0 * math.pi))
    wind = (speed * math.cos(ang), speed * math.sin(ang))
    p = _problem(disks, (100.0, 500.0), (2100.0, 500.0), 1e9, wind)
    worst = _line_outage_m(p)
    frac = draw(st.floats(0.995, 0.9999))
    return dataclasses.replace(p, max_disconnect_m=max(worst * frac, 1.0))


@settings(max_examples=40, deadline=None)
@given(near_straight_maps())
def test_where_the_shortcut_fires_it_is_as_fast_as_the_whole_pipeline(problem: Problem) -> None:
    new, stats = _solve(problem, True)
    old, old_stats = _solve(problem, False)
    if not stats.get("line_shortcut"):
        # not fired: the whole pipeline ran, on the same nodes, so the very same answer
        assert (new is None) == (old is None)
        if new is not None:
            np.testing.assert_array_equal(new, old)
        return
    assert new is not None and old is not None
    assert _feasible(problem, new)
    t_new, t_old = cost_m(problem, new), cost_m(problem, old)
    # the shortcut's graph optimum is no slower than the pipeline's tube path; both are
    # then polished to within a few millimetres of their route's optimum
    assert t_new <= t_old + 1e-2
    assert t_new == pytest.approx(t_old, abs=1e-2)
    # and the answer lies where the bound says every faster path lies
    line = np.array([problem.start_m, problem.finish_m])
    assert t_new > cost_m(problem, line)


def _zigzag_map() -> Problem:
    """The line from (100, 500) to (2100, 500) crosses a 1600 m gap. Inside the tube, two
    small disks 29 m below the line (at x = 700 and 1500) bridge it in runs of 400, 800 and
    400 m; outside it, one disk whose edge is 35 m above the line (at x = 1100) bridges it
    in two runs of 800 m: one gentler bend, the faster route."""
    disks = [
        (100.0, 500.0, 200.0),
        (2100.0, 500.0, 200.0),
        (700.0, 471.0 - 100.0, 100.0),
        (1500.0, 471.0 - 100.0, 100.0),
        (1100.0, 535.0 + 150.0, 150.0),
    ]
    return _problem(disks, (100.0, 500.0), (2100.0, 500.0), 820.0, (0.0, 0.5))


def test_where_the_optimum_leaves_the_tube_the_shortcut_does_not_fire() -> None:
    p = _zigzag_map()
    (sx, sy), (fx, fy) = p.start_m, p.finish_m
    bound = line_bound(sx, sy, fx, fy, TUBE_M, p.time_rule)
    line = np.array([p.start_m, p.finish_m])
    # the tube holds a feasible route (the zigzag), slower than the tube's bound allows
    bn = exact.bottleneck.solve(p)
    nodes = exact.build_nodes(p, 16, bn, exact.TIGHT_SAMPLES_TUBE)
    fine = exact.tube_samples(5, 16)
    inside, _, _ = tube_pass(p, nodes, line, fine, bound_m=math.inf)
    assert inside is not None and _feasible(p, inside)
    assert cost_m(p, inside) > bound
    assert float(np.max(np.abs(inside[:, 1] - 500.0))) <= TUBE_M
    new, stats = _solve(p, True)
    old, _ = _solve(p, False)
    assert not stats.get("line_shortcut")
    assert new is not None and old is not None
    np.testing.assert_array_equal(new, old)
    # the pipeline went round the outside disk, faster than anything inside the tube
    assert float(np.max(new[:, 1])) > 500.0 + TUBE_M
    assert cost_m(p, new) < cost_m(p, inside) - 0.1


def _tube_boundary(sx: float, sy: float, fx: float, fy: float, rho: float) -> Iterator[tuple]:
    d = np.array([fx - sx, fy - sy])
    ln = float(np.hypot(*d))
    u = d / ln
    n = np.array([-u[1], u[0]])
    s = np.linspace(0.0, ln, 4001)
    for side in (-1.0, 1.0):
        yield (sx + s * u[0] + side * rho * n[0], sy + s * u[1] + side * rho * n[1])
    a = np.linspace(0.0, math.pi, 2001)
    base = math.atan2(n[1], n[0])
    yield (sx + rho * np.cos(base + a), sy + rho * np.sin(base + a))
    yield (fx + rho * np.cos(base + math.pi + a), fy + rho * np.sin(base + math.pi + a))


@settings(max_examples=30, deadline=None)
@given(
    st.floats(50.0, 5000.0),
    st.floats(-math.pi, math.pi),
    st.floats(0.0, 15.0),
    st.floats(-math.pi, math.pi),
    st.sampled_from([5.0, 30.0, 100.0]),
)
def test_the_tube_bound_is_a_lower_bound_on_the_tube_boundary(
    length: float, heading: float, wind: float, wind_dir: float, rho: float
) -> None:
    sx, sy = 1000.0, 2000.0
    fx, fy = sx + length * math.cos(heading), sy + length * math.sin(heading)
    gp = time_rule(SpeedModel(20.0, (wind * math.cos(wind_dir), wind * math.sin(wind_dir)), True))
    p = _problem([(0.0, 0.0, 1.0)], (sx, sy), (fx, fy), 1.0, (0.0, 0.0))
    p = dataclasses.replace(p, time_rule=gp)
    bound = line_bound(sx, sy, fx, fy, rho, gp)
    best = math.inf
    for bx, by in _tube_boundary(sx, sy, fx, fy, rho):
        for x, y in zip(bx.tolist(), by.tolist(), strict=True):
            two = np.array([[sx, sy], [x, y], [fx, fy]])
            best = min(best, cost_m(p, two))
    assert bound <= best + 1e-9 * best
    # and not far below it (the sides' minimum is found to rounding; the caps, with their
    # Lipschitz margin, lie well above the sides on any line longer than the tube is wide)
    line = np.array([[sx, sy], [fx, fy]])
    assert bound > cost_m(p, line)
    if length > 10.0 * rho:
        assert bound == pytest.approx(best, rel=1e-6, abs=1e-3 * (best - cost_m(p, line)))


@settings(max_examples=40, deadline=None)
@given(
    st.lists(
        st.tuples(st.floats(-200.0, 2200.0), st.floats(300.0, 700.0), st.floats(10.0, 150.0)),
        min_size=1,
        max_size=8,
    ),
    st.sampled_from([10.0, 30.0]),
)
def test_the_tube_gap_against_dense_samples_of_the_strip(
    disks: list[tuple[float, float, float]], rho: float
) -> None:
    cx, cy, r = (np.array(v) for v in zip(*disks, strict=True))
    gap = line_gap(0.0, 500.0, 2000.0, 500.0, rho, cx, cy, r)
    # brute force: the covered columns of the strip, 0.25 m apart, 201 rows across it
    s = np.arange(0.0, 2000.0, 0.25)
    n = np.linspace(-rho, rho, 201)
    px, py = s[:, None] + 0.0 * n[None, :], 500.0 + n[None, :] + 0.0 * s[:, None]
    covered = np.zeros(len(s), dtype=bool)
    for x, y, rad in disks:
        covered |= np.any(np.hypot(px - x, py - y) <= rad, axis=1)
    hits = np.flatnonzero(covered)
    brute = 0.0
    if len(hits) >= 2:
        jumps = np.diff(s[hits])
        brute = float(np.max(jumps)) - 0.25 if np.max(jumps) > 0.25 else 0.0
    # the kernel's gap is never longer than the strip's (it must not rule out a path) and
    # within the sampling of it
    assert gap <= brute + 0.5 + 1e-9
    assert gap >= brute - 0.5 - 1e-9


@settings(max_examples=60, deadline=None)
@given(near_straight_maps(), st.floats(0.98, 1.02))
def test_the_lines_quick_refusal_agrees_with_the_clock(problem: Problem, frac: float) -> None:
    # the straight line judged with its outage times the leg's scale first, then by the
    # clock, against the clock alone, at limits within 2% of the line's own longest outage
    # (the quick test may only refuse what the clock refuses)
    worst = _line_outage_m(problem)
    p = dataclasses.replace(problem, max_disconnect_m=max(worst * frac, 1.0))
    line = np.array([p.start_m, p.finish_m])
    chk = check_path(line, p.disks_m, (p.width_m, p.height_m))
    old = exact.LINE_SHORTCUT
    try:
        exact.LINE_SHORTCUT = False
        by_clock = exact._line_feasible(p, chk, p.max_disconnect_m)
        exact.LINE_SHORTCUT = True
        quick = exact._line_feasible(p, chk, p.max_disconnect_m)
    finally:
        exact.LINE_SHORTCUT = old
    assert quick == by_clock == _feasible(p, line)
