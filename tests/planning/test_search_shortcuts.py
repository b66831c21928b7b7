"""The shortcuts of :func:`planning._searches.shortest_path` decide only what the coverage
kernel and the wind triangle decide.

``shortest_path`` settles some edges without the coverage kernel (a segment bridged by the
disks holding its ends is accepted; one whose first uncovered stretch is too long is refused
from a per-point table of the disks around it) and skips some candidates without the
wind triangle's usual formula (a leg whose cheaper-to-compute cost, lowered by a margin,
already fails the test). Each must agree with what it replaces, or the planners' answers
would change: here every acceptance is checked against the kernel's step
(:func:`planning._steps.step_state`), every refusal too (from a covered start and from an
uncovered one), and every skip against :func:`planning._wind.leg_scale`'s cost, on random
maps with tangent touches and near-holders built in, where each shortcut fires often.
"""

from __future__ import annotations

import math

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from planning._disk_index import build_index
from planning._searches import (
    FIRST_GAP_BINS,
    FIRST_GAP_HOLDERS,
    _first_gap_refuses,
    _gap_table,
    _homes_bridge,
    _quick_cost_ok,
    _surely_longer,
)
from planning._steps import step_state
from planning._wind import leg_scale
from planning.checker import SpeedModel
from planning.problem import time_rule
from scenarios.coverage import COVER_TOL_M


def _map(seed: int) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Random disks over 6 km x 6 km and points on their circles, inside them and between
    them, with a disk tangent to the segment between two of the points and a disk a hair's
    breadth from holding a point: ``(cx, cy, r, px, py)``."""
    rng = np.random.default_rng(seed)
    k = 40
    cx = rng.uniform(0.0, 6000.0, k)
    cy = rng.uniform(0.0, 6000.0, k)
    r = rng.uniform(250.0, 600.0, k)
    pts = []
    for i in range(k):
        for a in rng.uniform(-math.pi, math.pi, 6):
            pts.append((cx[i] + r[i] * math.cos(a), cy[i] + r[i] * math.sin(a)))
        pts.append((cx[i] + 0.3 * r[i], cy[i]))
    pts += list(map(tuple, rng.uniform(0.0, 6000.0, (40, 2))))
    # a disk tangent to the segment between points 0 and 7 (two circles' points)
    (ax, ay), (bx, by) = pts[0], pts[7]
    mx, my = 0.5 * (ax + bx), 0.5 * (ay + by)
    n = math.hypot(bx - ax, by - ay)
    nx_, ny_ = -(by - ay) / n, (bx - ax) / n
    cx = np.append(cx, [mx + 200.0 * nx_, pts[14][0] + 300.0 + 5e-7])
    cy = np.append(cy, [my + 200.0 * ny_, pts[14][1]])
    r = np.append(r, [200.0, 300.0])  # the second nearly holds point 14
    p = np.array(pts)
    return cx, cy, r, p[:, 0].copy(), p[:, 1].copy()


def _homes(cx: np.ndarray, cy: np.ndarray, r: np.ndarray, px: np.ndarray, py: np.ndarray):
    """Per point a disk holding it (``_points``' rule, half the tolerance), else ``-1``."""
    home = np.full((len(px), 3), -1.0)
    for v in range(len(px)):
        rr = r + 0.5 * COVER_TOL_M
        hit = np.flatnonzero((px[v] - cx) ** 2 + (py[v] - cy) ** 2 <= rr * rr)
        if len(hit):
            home[v] = (cx[hit[0]], cy[hit[0]], r[hit[0]])
    return home


def test_shortcuts_agree_with_the_coverage_kernel() -> None:
    lo = np.empty(64)
    hi = np.empty(64)
    lb = np.empty(FIRST_GAP_BINS)
    hold = np.empty((FIRST_GAP_HOLDERS, 3))
    refused = bridged = kernel_refusals = 0
    for seed in range(3):
        cx, cy, r, px, py = _map(seed)
        index = build_index(cx, cy, r, 2.0 * float(r.max()))
        home = _homes(cx, cy, r, px, py)
        rng = np.random.default_rng(100 + seed)
        for u in range(len(px)):
            reach_max = 1400.0
            nh = _gap_table(index, px[u], py[u], reach_max + index.cell, lb, hold)
            for v in range(len(px)):
                dx, dy = px[v] - px[u], py[v] - py[u]
                geo = math.hypot(dx, dy)
                if v == u or geo > 3000.0:
                    continue
                reach = float(rng.uniform(300.0, reach_max))
                ok_cov, ncov, _, nrun, _ = step_state(
                    px[u], py[u], px[v], py[v], cx, cy, r, lo, hi, True, 0.0, 0.0, reach, 0.0
                )
                ok_out = step_state(
                    px[u], py[u], px[v], py[v], cx, cy, r, lo, hi, False, 0.0, 1.0, reach, 0.0
                )[0]
                kernel_refusals += not ok_cov
                if nh >= 0 and _first_gap_refuses(lb, hold, nh, px[u], py[u], dx, dy, geo, reach):
                    refused += 1
                    assert not ok_cov and not ok_out, (seed, u, v)
                if home[u, 2] >= 0.0 and _homes_bridge(home, u, v, px, py, geo, reach):
                    bridged += 1
                    assert ok_cov and ncov and nrun == 0.0, (seed, u, v)
    # each shortcut decides a good share of the kernel's answers (else this proves nothing)
    assert refused > 0.3 * kernel_refusals
    assert bridged > 1000


def test_the_tangent_disk_is_a_touch_the_table_respects() -> None:
    """The built-in tangent disk splits the gap between points 0 and 7's circles: the kernel
    sees its touch, and the table must not refuse past it."""
    cx, cy, r, px, py = _map(0)
    index = build_index(cx, cy, r, 2.0 * float(r.max()))
    lb = np.empty(FIRST_GAP_BINS)
    hold = np.empty((FIRST_GAP_HOLDERS, 3))
    nh = _gap_table(index, px[0], py[0], 3000.0, lb, hold)
    dx, dy = px[7] - px[0], py[7] - py[0]
    geo = math.hypot(dx, dy)
    lo = np.empty(64)
    hi = np.empty(64)
    # two graph points on one spot: a leg of no length, refused by nothing (no division)
    assert not _first_gap_refuses(lb, hold, nh, px[0], py[0], 0.0, 0.0, 0.0, 1.0)
    for reach in np.linspace(0.5 * geo, geo, 40):
        ok = step_state(px[0], py[0], px[7], py[7], cx, cy, r, lo, hi, True, 0.0, 0.0, reach, 0.0)
        if nh >= 0 and _first_gap_refuses(lb, hold, nh, px[0], py[0], dx, dy, geo, reach):
            assert not ok[0]


@settings(max_examples=300, deadline=None)
@given(
    v=st.floats(13.0, 55.0),
    w_frac=st.floats(0.01, 0.9),
    w_dir=st.floats(-math.pi, math.pi),
    dx=st.floats(-3000.0, 3000.0),
    dy=st.floats(-3000.0, 3000.0),
    du=st.floats(0.0, 1e5),
    hv=st.floats(0.0, 1e5),
    best_rel=st.sampled_from([-1e-6, -1e-12, 0.0, 1e-15, 1e-12, 1e-9, 1e-6, math.inf]),
    bound_rel=st.sampled_from([-1e-9, 0.0, 1e-12, 1e-9, math.inf]),
)
def test_a_skipped_leg_fails_the_search_test(
    v: float,
    w_frac: float,
    w_dir: float,
    dx: float,
    dy: float,
    du: float,
    hv: float,
    best_rel: float,
    bound_rel: float,
) -> None:
    """Wherever ``_surely_longer`` skips a leg, the cost the search computes fails its test:
    the best distance and the bound placed within rounding of that cost on both sides."""
    w = w_frac * v
    gp = time_rule(SpeedModel(v, (w * math.cos(w_dir), w * math.sin(w_dir)), True))
    assert _quick_cost_ok(gp)
    geo = math.sqrt(dx * dx + dy * dy)
    if geo == 0.0:
        return
    nd = du + geo * leg_scale(gp, dx, dy)
    best_v = math.inf if best_rel == math.inf else nd * (1.0 + best_rel)
    bound = math.inf if bound_rel == math.inf else (nd + hv) * (1.0 + bound_rel)
    for b in (best_v, np.nextafter(nd, math.inf), np.nextafter(nd, -math.inf)):
        if _surely_longer(gp, dx, dy, du, hv, b, bound):
            assert nd + hv > bound or b <= nd
    # and it does skip what is clearly longer
    assert _surely_longer(gp, dx, dy, du, hv, nd * (1.0 - 1e-6) - 1e-6, math.inf)


def test_the_quick_cost_is_off_where_its_margin_could_fail() -> None:
    """Still air, ``V`` over the ground, a forecast error or a wind near the airspeed: no
    quick skip (``leg_scale`` decides)."""
    assert not _quick_cost_ok(np.zeros(0))
    assert not _quick_cost_ok(time_rule(SpeedModel(20.0, (19.0, 0.0), True)))
    assert not _quick_cost_ok(time_rule(SpeedModel(20.0, (5.0, 0.0), False)))
    assert not _quick_cost_ok(time_rule(SpeedModel(20.0, (5.0, 0.0), True), 2.0))
    assert _quick_cost_ok(time_rule(SpeedModel(20.0, (5.0, 0.0), True)))
