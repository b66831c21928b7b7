"""``flyable``'s refusals on a radio map: the limit it names plans, the step below does not.

The maps are small (cells of 20 m, 3 x 1.2 km): the named limit is checked by planning the
mission again at it (as printed) and one printed step (0.01 s) below, the way a user would."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from planning import flyable
from planning.api import FlyableOptions, PlanOptions, min_feasible_disconnect_s, plan
from planning.checker import SpeedModel
from planning.raster import cover_of
from scenarios.radiomap import RadioMap
from tests.planning.scenario_factory import scenario

CELL_M = 20.0


def _map(sc, cell: float, weak: tuple[float, float, float] | None = None) -> RadioMap:
    """The scenario's disks rasterised (a cell covered when its centre is), ``p_up = 1``
    there, and ``0.97`` (covered at 0.95, not at flyable's 0.99) within ``weak``
    ``(x, y, r)``."""
    from scenarios.coverage import coverage_disks

    nx = math.ceil(sc.area.width_m / cell)
    ny = math.ceil(sc.area.height_m / cell)
    gx, gy = np.meshgrid((np.arange(nx) + 0.5) * cell, (np.arange(ny) + 0.5) * cell)
    p = np.zeros((ny, nx))
    for cx, cy, r in coverage_disks(sc):
        p[np.hypot(gx - cx, gy - cy) <= r] = 1.0
    if weak is not None:
        x, y, r = weak
        p[(np.hypot(gx - x, gy - y) <= r) & (p > 0.0)] = 0.97
    return RadioMap(0.0, 0.0, cell, p, source="test")


def _row(tau_s: float):
    """Three stations in a row, 900 m apart on disks of 360 m: two gaps of 180 m, the
    second of them offset so that the path bends at the middle station."""
    return scenario(
        [(500.0, 600.0), (1400.0, 520.0), (2300.0, 700.0)],
        (300.0, 600.0),
        (2600.0, 700.0),
        width=3000.0,
        height=1200.0,
        tau_max_s=tau_s,
        speed_mps=50.0,
        radius_m=360.0,
    )


def _plan(tau_s: float, radius_m: float, weak: bool):
    sc = _row(tau_s)
    rm = _map(sc, CELL_M, (1400.0, 520.0, 200.0) if weak else None)
    opts = PlanOptions(flyable=FlyableOptions(turn_radius_m=radius_m, margin_m=20.0, reserve_s=0.4))
    return plan(sc, "flyable", opts, radio_map=rm), sc, rm


@pytest.mark.parametrize(
    ("radius_m", "weak"), [(0.0, False), (0.0, True), (250.0, False), (400.0, True)]
)
def test_the_named_limit_plans_and_the_step_below_is_refused(radius_m, weak):
    p, sc, rm = _plan(1.0, radius_m, weak)
    assert not p.feasible
    tau = p.stats["smallest_flyable_disconnect_s"]
    assert tau is not None and f"from tau_max = {tau:.2f} s" in p.reason
    assert p.reason.count("\n") == 0
    at, _, _ = _plan(tau, radius_m, weak)
    assert at.feasible, at.reason
    below, _, _ = _plan(round(tau - 0.01, 2), radius_m, weak)
    assert not below.feasible
    # never below what the map allows with no margins at all
    assert tau >= min_feasible_disconnect_s(dataclasses.replace(_problem(sc, rm)))


def _problem(sc, rm):
    from planning.api import on_radio_map
    from planning.problem import problem_from

    return on_radio_map(problem_from(sc), cover_of(rm, 0.95))


def test_sharp_corners_name_the_bottleneck_on_the_shrunk_cover_plus_the_reserve():
    """Flown sharp, the smallest limit is the bound itself: the bottleneck of the covered
    cells at 0.95 shrunk by the last resort's fraction (``floor_scale``) of the 20 m margin,
    plus that fraction of the 0.4 s reserve, rounded up to 0.01 s. The gap between the 360 m
    disks' rasters is a chord between cell corners, computed here by brute force over the
    cells' corners."""
    p, sc, rm = _plan(1.0, 0.0, False)
    k = FlyableOptions().floor_scale
    cover = cover_of(rm, 0.95).shrunk(k * 20.0)
    mask = cover.mask.astype(bool)
    # components by x: the three disks' cells, left to right
    cols = np.nonzero(mask.any(axis=0))[0]
    breaks = np.nonzero(np.diff(cols) > 1)[0]
    groups = np.split(cols, breaks + 1)
    assert len(groups) == 3

    def corners(g: np.ndarray) -> np.ndarray:
        ii, jj = np.nonzero(mask[:, g[0] : g[-1] + 1])
        jj = jj + g[0]
        c = [(jj + a) * CELL_M for a in (0, 1)]
        r = [(ii + b) * CELL_M for b in (0, 1)]
        return np.array([(x, y) for cx in c for cy in r for x, y in zip(cx, cy, strict=True)])

    pts = [corners(g) for g in groups]

    def gap(a: np.ndarray, b: np.ndarray) -> float:
        d = np.hypot(a[:, None, 0] - b[None, :, 0], a[:, None, 1] - b[None, :, 1])
        return float(d.min())

    bottleneck_s = max(gap(pts[0], pts[1]), gap(pts[1], pts[2])) / 50.0
    want = math.ceil((bottleneck_s + k * 0.4) * 100.0 - 1e-6) / 100.0
    assert p.stats["smallest_flyable_disconnect_s"] == pytest.approx(want, abs=1e-9)


def test_the_search_from_the_bound_agrees_with_the_search_from_the_refused_limit():
    """On the disks (no map), with corners that cost more than the bound: the bound only
    moves where the search starts: both name a limit that plans, with the step below it
    refused."""
    from planning import exact
    from planning.problem import problem_from
    from scenarios import library

    s = library.load("paper/map2").with_mission(max_disconnect_s=1.0)
    pr = problem_from(s)
    opts = FlyableOptions(turn_radius_m=441.0, margin_m=15.0, reserve_s=0.5)

    def base(p):
        return exact.solve(p)

    speed = SpeedModel(pr.speed_mps)

    def cover(_db):  # the disks do not move with a dB margin here
        return pr.cover

    def bound(p):
        return min_feasible_disconnect_s(dataclasses.replace(p, min_reconnect_m=0.0))

    # the margins a refusal names its limit at: the last resort's
    full = dataclasses.replace(opts.resolved(), min_scale=opts.floor_scale)
    with_bound = flyable.smallest_limit_s(pr, full, base, speed, cover, lower_bound=bound)
    without = flyable.smallest_limit_s(pr, full, base, speed, cover)
    for tau in (with_bound, without):
        ok = dataclasses.replace(pr, max_disconnect_m=tau * pr.speed_mps)
        assert flyable.solve(ok, opts, base)[0] is not None
        below = dataclasses.replace(pr, max_disconnect_m=(tau - 0.01) * pr.speed_mps)
        assert flyable.solve(below, opts, base)[0] is None
