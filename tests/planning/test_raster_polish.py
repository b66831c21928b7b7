"""The radio-map polish (:func:`planning._raster_polish.polish`, each trial walking only the
legs it changes) against a plain reference polish that evaluates every trial path whole with
:func:`planning._raster_search.path_cost`: the same moves in the same order, so the same
waypoints, cost and rounds, bit for bit.

Reference, not the code under test: :func:`reference_polish` below (the polish as it was
before it kept its walk's state; ``benchmarks/planning_radiomap_polish.py`` times the two
side by side)."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from numba import njit

from planning import _raster_search as rs
from planning import raster_exact
from planning._raster_kernels import clearance, point_covered
from planning._raster_polish import polish
from planning.api import on_radio_map
from planning.checker import SpeedModel
from planning.problem import problem_from, time_rule
from planning.raster import cover_of
from scenarios.radiomap import RadioMap
from tests.planning.scenario_factory import scenario
from tests.planning.test_raster_search import _blob_mask, _random_mask

C = 10.0  # the cell (m)


@njit(cache=True)
def reference_polish(px, py, mask, x0, y0, cell, cov0, d_max, m_r, gp, w, h, tol, clear):
    """:func:`planning._raster_polish.polish`'s moves with every trial path evaluated whole
    by :func:`planning._raster_search.path_cost`: ``(x, y, cost, rounds)``."""
    x = px.copy()
    y = py.copy()
    ok, best = rs.path_cost(x, y, mask, x0, y0, cell, cov0, d_max, m_r, gp, clear)
    if not ok:
        return x, y, np.inf, 0
    rounds = 0
    step = cell
    while step >= tol:
        improved = True
        while improved:
            improved = False
            rounds += 1
            i = 1
            while i < x.shape[0] - 1:
                xd = np.concatenate((x[:i], x[i + 1 :]))
                yd = np.concatenate((y[:i], y[i + 1 :]))
                ok, cst = rs.path_cost(xd, yd, mask, x0, y0, cell, cov0, d_max, m_r, gp, clear)
                if ok and cst <= best + 1e-12:
                    x, y, best = xd, yd, cst
                    improved = True
                    continue
                for mv in range(4):
                    ox = x[i]
                    oy = y[i]
                    if mv == 0:
                        x[i] = min(ox + step, w)
                    elif mv == 1:
                        x[i] = max(ox - step, 0.0)
                    elif mv == 2:
                        y[i] = min(oy + step, h)
                    else:
                        y[i] = max(oy - step, 0.0)
                    ok, cst = rs.path_cost(x, y, mask, x0, y0, cell, cov0, d_max, m_r, gp, clear)
                    if ok and cst < best - 1e-9:
                        best = cst
                        improved = True
                    else:
                        x[i] = ox
                        y[i] = oy
                i += 1
            if rounds > 10000:
                break
        step *= 0.5
    return x, y, best, rounds


def _feasible(px, py, mask, cov0, d, mr, gp, clear):
    return bool(rs.path_cost(px, py, mask, 0.0, 0.0, C, cov0, d, mr, gp, clear)[0])


def _limits(px, py, mask, cov0, gp, clear, rng):
    """Limits ``(d_max, m_r)`` under which the polyline is feasible and tight: ``m_r`` a
    random fraction of the largest it allows (0 with probability a half), ``d_max`` the
    smallest it then allows (bisection) times ``1 + u``, ``u`` in ``[0, 0.3)``; ``None`` when
    no limit makes it feasible."""
    big = 1e7
    if not _feasible(px, py, mask, cov0, big, 0.0, gp, clear):
        return None
    mr = 0.0
    if rng.random() < 0.5:
        lo, hi = 0.0, 2000.0
        for _ in range(40):
            mid = 0.5 * (lo + hi)
            lo, hi = (mid, hi) if _feasible(px, py, mask, cov0, big, mid, gp, clear) else (lo, mid)
        mr = lo * float(rng.uniform(0.3, 1.0))
    lo, hi = 0.0, big
    for _ in range(60):
        mid = 0.5 * (lo + hi)
        lo, hi = (lo, mid) if _feasible(px, py, mask, cov0, mid, mr, gp, clear) else (mid, hi)
    return hi * (1.0 + float(rng.uniform(0.0, 0.3))), mr


def _case(seed: int, wind: bool, graph: bool):
    """A small raster and a feasible polyline on it: ``graph``, the radio-map search's
    unpolished path between two corners at a limit a little above the smallest; else a
    random polyline (3-9 waypoints, on cell corners or anywhere) under limits that make it
    feasible and tight. ``None`` when the draw has no such path."""
    rng = np.random.default_rng(seed)
    ny, nx = (int(v) for v in rng.integers(4, 15, 2))
    mask = _blob_mask(rng, ny, nx) if rng.random() < 0.6 else _random_mask(rng, ny, nx, 0.5)
    mask = np.ascontiguousarray(mask)
    w, h = nx * C, ny * C
    gp = np.zeros(0)
    if wind:
        ang = float(rng.uniform(0.0, 2.0 * math.pi))
        ws = float(rng.uniform(1.0, 7.0))
        hold = bool(rng.random() < 0.5)  # airspeed held, or V over the ground up to 12 m/s
        speed = SpeedModel(10.0, (ws * math.cos(ang), ws * math.sin(ang)), hold, 12.0)
        gp = time_rule(speed, float(rng.choice([0.0, 1.0])))
    clear = clearance(mask)
    if graph:
        tau_min = float(rng.choice([0.0, 0.0, 1.0, 3.0]))
        sc = scenario(
            [(w / 2.0, h / 2.0)], (0.0, 0.0), (w, h), width=w, height=h,
            tau_max_s=100.0, tau_min_s=tau_min, speed_mps=10.0, radius_m=1.0,
        )  # fmt: skip
        rm = RadioMap(0.0, 0.0, C, mask.astype(np.float64), source="test")
        base = on_radio_map(problem_from(sc), cover_of(rm, 0.5))
        base = dataclasses.replace(base, time_rule=gp)
        bn = raster_exact.min_feasible_disconnect_m(base)
        if not math.isfinite(bn):
            return None
        d = bn * float(rng.uniform(1.02, 1.6)) + 1.0
        prob = dataclasses.replace(base, max_disconnect_m=d)
        pts, _, _ = raster_exact.solve(prob, polish=False)
        if pts is None or len(pts) <= 2:
            return None
        px, py = np.ascontiguousarray(pts[:, 0]), np.ascontiguousarray(pts[:, 1])
        cov0 = bool(point_covered(0.0, 0.0, mask, 0.0, 0.0, C))
        return px, py, mask, cov0, d, prob.min_reconnect_m, gp, w, h, clear
    k = int(rng.integers(3, 10))
    if rng.random() < 0.5:
        rx, ry = rng.integers(0, nx + 1, k) * C, rng.integers(0, ny + 1, k) * C
    else:
        rx, ry = rng.uniform(0.0, w, k), rng.uniform(0.0, h, k)
    px = np.ascontiguousarray(rx, dtype=np.float64)
    py = np.ascontiguousarray(ry, dtype=np.float64)
    cov0 = bool(point_covered(px[0], py[0], mask, 0.0, 0.0, C))
    lim = _limits(px, py, mask, cov0, gp, clear, rng)
    if lim is None:
        return None
    return px, py, mask, cov0, lim[0], lim[1], gp, w, h, clear


def _both(case, tol: float):
    px, py, mask, cov0, d, mr, gp, w, h, clear = case
    args = (mask, 0.0, 0.0, C, cov0, d, mr, gp, w, h, tol, clear)
    return polish(px, py, *args), reference_polish(px, py, *args)


def _assert_same(got, ref) -> None:
    gx, gy, gc, gr = got
    rx, ry, rc, rr = ref
    assert np.array_equal(gx, rx) and np.array_equal(gy, ry), (gx, gy, rx, ry)
    assert gc == rc or (math.isinf(gc) and math.isinf(rc)), (gc, rc)
    assert gr == rr


@settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(
    st.integers(0, 2**31 - 1),
    st.booleans(),
    st.booleans(),
    st.sampled_from([0.01, 0.3, C / 4.0]),
)
def test_polish_takes_the_reference_polishs_moves(seed, wind, graph, tol):
    """On random small rasters (discs with notches, or scattered cells), in still air and in
    the wind (with and without a forecast error), ``tau_min`` 0 and > 0, from the search's
    graph paths and from random polylines under tight limits: the same waypoints, cost and
    rounds as the whole-path reference, bit for bit."""
    case = _case(seed, wind, graph)
    if case is None:
        return
    _assert_same(*_both(case, tol))


def test_the_cases_polish_under_tight_limits():
    """The draws above are not vacuous: over fixed seeds, in still air and the wind, the
    polish drops and slides bends (paths change, costs fall) with ``tau_min`` 0 and > 0, and
    rejects moves the limits forbid (the unconstrained polish of the same path goes
    further); each answer the reference's."""
    moved = {False: 0, True: 0}
    bound = 0
    for seed in range(60):
        for wind in (False, True):
            case = _case(seed, wind, seed % 2 == 0)
            if case is None:
                continue
            got, ref = _both(case, 0.3)
            _assert_same(got, ref)
            px, py, mask, cov0, d, mr, gp, w, h, clear = case
            if got[2] < rs.path_cost(px, py, mask, 0.0, 0.0, C, cov0, d, mr, gp, clear)[1] - 1e-6:
                moved[mr > 0.0] += 1
            free = polish(px, py, mask, 0.0, 0.0, C, cov0, 1e7, 0.0, gp, w, h, 0.3, clear)
            bound += free[2] < got[2] - 1e-6
    assert moved[False] >= 10 and moved[True] >= 5, moved
    assert bound >= 10, bound


def test_a_path_infeasible_from_the_start_is_returned_as_it_is():
    mask = np.zeros((4, 4), dtype=np.uint8)
    px = np.array([0.0, 20.0, 40.0])
    py = np.array([0.0, 20.0, 40.0])
    got = polish(
        px, py, mask, 0.0, 0.0, C, False, 5.0, 0.0, np.zeros(0), 40.0, 40.0, 0.01, clearance(mask)
    )
    assert math.isinf(got[2]) and got[3] == 0
    assert np.array_equal(got[0], px) and np.array_equal(got[1], py)
