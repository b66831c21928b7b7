"""The exact path checker against hand-computed cases and dense sampling."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st

from planning.checker import check_path
from scenarios.coverage import GRAZE_M, coverage_radius_m, free_space_snr_db, max_range_m

UNIT = np.array([[0.0, 0.0, 1.0]])


def test_coverage_radius_matches_the_paper() -> None:
    r = coverage_radius_m(80.0, 26.02, 90.0, 12.5)
    assert r == pytest.approx(math.sqrt(10 ** (53.98 / 10) - 77.5**2))
    assert 493.9 < r < 494.1  # the paper's "10 units = 500 m" is this, rounded
    # at the radius the SNR is exactly S_min
    d = math.hypot(r, 90.0 - 12.5)
    assert float(free_space_snr_db(80.0, d)) == pytest.approx(26.02)
    assert max_range_m(80.0, 26.02) == pytest.approx(10 ** (53.98 / 20))
    # too high to reach: no coverage
    assert coverage_radius_m(80.0, 26.02, 90.0 + 600.0, 12.5) == 0.0


def test_segment_through_a_disk() -> None:
    c = check_path([[-2.0, 0.0], [2.0, 0.0]], UNIT)
    assert c.length_m == pytest.approx(4.0)
    assert [(o.start_m, o.length_m) for o in c.outages] == [
        pytest.approx((0.0, 1.0)),
        pytest.approx((3.0, 1.0)),
    ]
    assert c.outages[0].at_start and c.outages[1].at_finish
    assert len(c.connected) == 1
    assert c.connected[0].start_m == pytest.approx(1.0)
    assert c.connected[0].length_m == pytest.approx(2.0)
    assert c.longest_outage_m == pytest.approx(1.0)
    assert c.feasible(1.0) and not c.feasible(0.99)


def test_run_is_carried_across_vertices() -> None:
    # start inside, leave, turn twice outside, come back in
    pts = [[0.0, 0.0], [3.0, 0.0], [3.0, 4.0], [0.0, 4.0], [0.0, 0.5]]
    c = check_path(pts, UNIT)
    assert len(c.outages) == 1
    assert c.outages[0].start_m == pytest.approx(1.0)
    # 2 + 4 + 3 + (4 - 1): leaves at x = 1, re-enters at y = 1
    assert c.outages[0].length_m == pytest.approx(2.0 + 4.0 + 3.0 + 3.0)
    assert not c.outages[0].at_finish
    assert c.connected[-1].at_finish and c.connected[-1].after_outage


def test_coverage_continues_across_a_covered_vertex() -> None:
    c = check_path([[-0.5, 0.0], [0.0, 0.5], [0.5, 0.0]], UNIT)
    assert c.outages == ()
    assert len(c.connected) == 1 and c.connected[0].length_m == pytest.approx(c.length_m)


def test_tangent_touch_is_a_grazing_contact_that_splits_the_run() -> None:
    disks = np.array([[0.0, 1.0, 1.0]])
    c = check_path([[-3.0, 0.0], [3.0, 0.0]], disks)
    assert len(c.outages) == 2
    assert c.outages[0].length_m == pytest.approx(3.0, abs=1e-3)
    assert len(c.grazing_m) == 1 and c.grazing_m[0] == pytest.approx(3.0, abs=1e-3)
    assert c.connected[0].length_m < GRAZE_M


def test_touch_at_a_vertex_is_a_grazing_contact() -> None:
    # the path bends on the circle x^2 + y^2 = 1 at (0, -1), from outside to outside
    disks = np.array([[0.0, 0.0, 1.0]])
    c = check_path([[-3.0, -2.0], [0.0, -1.0], [3.0, -2.0]], disks)
    assert len(c.outages) == 2 and len(c.grazing_m) == 1
    assert c.grazing_m[0] == pytest.approx(math.hypot(3.0, 1.0), abs=1e-3)


def test_no_disks_and_single_point() -> None:
    c = check_path([[0.0, 0.0], [3.0, 4.0]], np.zeros((0, 3)))
    assert len(c.outages) == 1 and c.outages[0].length_m == pytest.approx(5.0)
    assert c.outages[0].at_start and c.outages[0].at_finish
    p = check_path([[0.0, 0.0]], UNIT)
    assert p.length_m == 0.0 and p.outages == () and len(p.connected) == 1


def test_disks_with_zero_radius_cover_nothing() -> None:
    c = check_path([[-2.0, 0.0], [2.0, 0.0]], np.array([[0.0, 0.0, 0.0]]))
    assert c.longest_outage_m == pytest.approx(4.0)


def test_short_reconnects_follow_the_tau_min_rule() -> None:
    disks = np.array([[2.0, 0.0, 0.5], [6.0, 0.0, 1.0], [10.0, 0.0, 1.0]])
    c = check_path([[0.0, 0.0], [10.0, 0.0]], disks)
    # stretches: [1.5, 2.5] after an outage (1.0 long), [5, 7] (2.0), [9, 10] at the finish
    assert [round(s.length_m, 6) for s in c.connected] == [1.0, 2.0, 1.0]
    assert c.connected[-1].at_finish
    assert [s.start_m for s in c.short_reconnects(1.5)] == [pytest.approx(1.5)]
    assert len(c.short_reconnects(2.5)) == 2  # the finish stretch is exempt
    assert c.violations(10.0, 1.5) and not c.violations(10.0, 1.0)


def test_area_check() -> None:
    assert check_path([[0.0, 0.0], [5.0, 5.0]], UNIT, (5.0, 5.0)).inside_area
    c = check_path([[0.0, 0.0], [5.0, 5.1]], UNIT, (5.0, 5.0))
    assert not c.inside_area and "leaves the area" in c.violations(100.0)[0]


def test_rejects_malformed_waypoints() -> None:
    with pytest.raises(ValueError, match="shape"):
        check_path(np.zeros((0, 2)), UNIT)
    with pytest.raises(ValueError, match="finite"):
        check_path([[0.0, 0.0], [math.nan, 1.0]], UNIT)


def _sampled(pts: np.ndarray, disks: np.ndarray, step: float) -> tuple[float, float]:
    """Covered length and longest uncovered run by dense sampling (the independent oracle)."""
    seg = np.hypot(*np.diff(pts, axis=0).T)
    cum = np.concatenate([[0.0], np.cumsum(seg)])
    s = np.arange(0.0, cum[-1], step) + step / 2
    i = np.clip(np.searchsorted(cum, s, side="right") - 1, 0, len(seg) - 1)
    f = (s - cum[i]) / seg[i]
    xy = pts[i] + (pts[i + 1] - pts[i]) * f[:, None]
    d = np.hypot(xy[:, None, 0] - disks[None, :, 0], xy[:, None, 1] - disks[None, :, 1])
    cov = (d <= disks[None, :, 2]).any(axis=1)
    longest = run = 0
    for c in cov:
        run = 0 if c else run + 1
        longest = max(longest, run)
    return float(cov.sum() * step), float(longest * step)


coord = st.floats(0.0, 100.0, allow_nan=False)


@settings(max_examples=60, deadline=None)
@given(
    pts=st.lists(st.tuples(coord, coord), min_size=2, max_size=6),
    disks=st.lists(st.tuples(coord, coord, st.floats(1.0, 40.0)), min_size=0, max_size=6),
)
def test_checker_agrees_with_dense_sampling(pts: list, disks: list) -> None:
    p = np.array(pts)
    seg = np.hypot(*np.diff(p, axis=0).T)
    p = p[np.concatenate([[True], seg > 1e-3])]
    assume(len(p) >= 2)
    d = np.array(disks, dtype=np.float64).reshape(-1, 3)
    c = check_path(p, d)
    step = 0.01
    covered, longest = _sampled(p, d, step)
    exact_cov = sum(s.length_m for s in c.connected)
    assert exact_cov == pytest.approx(covered, abs=step * (2 * len(c.connected) + 2))
    # grazing contacts split runs exactly but sampling cannot see them
    if not c.grazing_m:
        assert c.longest_outage_m == pytest.approx(longest, abs=3 * step)
    # runs and stretches tile the path
    total = exact_cov + sum(o.length_m for o in c.outages)
    assert total == pytest.approx(c.length_m, abs=1e-9)


def test_no_rounding_sized_runs_at_vertices_on_circles() -> None:
    # vertices placed on the circle by trigonometry land a few ulps on either side of it
    disks = np.array([[0.0, 0.0, 494.0]])
    rng = np.random.default_rng(3)
    for _ in range(200):
        a = rng.uniform(0, 2 * np.pi, 3)
        on = np.column_stack([494.0 * np.cos(a), 494.0 * np.sin(a)])
        c = check_path(on, disks)  # chords of one disk: covered all along
        assert c.outages == () and len(c.connected) == 1
        assert c.connected[0].at_finish
    # a single chord ending on the circle: no phantom run at the finish
    end = [494.0 * np.cos(0.3), 494.0 * np.sin(0.3)]
    c = check_path([[0.0, 0.0], end], disks)
    assert c.outages == ()
