"""``flyable``: rounded corners, margins honoured, the rounded path is the one checked."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from planning import exact, flyable
from planning.checker import SpeedModel, check_path
from planning.flyable import FlyableOptions, round_corners
from planning.problem import problem_from
from scenarios import library
from scenarios.errors import InputError


def test_right_angle_becomes_a_quarter_circle() -> None:
    pts = np.array([[0.0, 0.0], [1000.0, 0.0], [1000.0, 1000.0]])
    out, tight = round_corners(pts, 200.0, arc_step_deg=1.0)
    assert tight == 0
    assert out[0].tolist() == [0.0, 0.0] and out[-1].tolist() == [1000.0, 1000.0]
    # the arc runs from (800, 0) to (1000, 200) around (800, 200)
    arc = out[1:-1]
    assert arc[0] == pytest.approx([800.0, 0.0]) and arc[-1] == pytest.approx([1000.0, 200.0])
    assert np.hypot(arc[:, 0] - 800.0, arc[:, 1] - 200.0) == pytest.approx(200.0)
    # length: two straight 800 m legs and a quarter circle (chords shorten it a hair)
    length = check_path(out, np.zeros((0, 3))).length_m
    assert length == pytest.approx(1600.0 + math.pi * 200.0 / 2, rel=1e-4)


def test_short_legs_tighten_the_arc_and_say_so() -> None:
    pts = np.array([[0.0, 0.0], [100.0, 0.0], [100.0, 100.0], [200.0, 100.0]])
    out, tight = round_corners(pts, 441.0)
    assert tight == 2
    assert out[0].tolist() == [0.0, 0.0] and out[-1].tolist() == [200.0, 100.0]


coord = st.floats(0.0, 3000.0, allow_nan=False)


@settings(max_examples=60, deadline=None)
@given(st.lists(st.tuples(coord, coord), min_size=2, max_size=7), st.floats(0.0, 600.0))
def test_rounding_never_lengthens_and_stays_near_the_corners(pts: list, radius: float) -> None:
    p = np.array(pts)
    keep = np.concatenate([[True], np.hypot(*np.diff(p, axis=0).T) > 1.0])
    p = p[keep]
    out, _ = round_corners(p, radius)
    assert out[0].tolist() == p[0].tolist() and out[-1].tolist() == p[-1].tolist()
    none = np.zeros((0, 3))
    assert check_path(out, none).length_m <= check_path(p, none).length_m + 1e-6
    # rounded points lie inside the bounding box of the original path (convex combination)
    assert (out.min(axis=0) >= p.min(axis=0) - 1e-6).all()
    assert (out.max(axis=0) <= p.max(axis=0) + 1e-6).all()


@pytest.mark.parametrize(
    ("name", "tau"), [("paper/map2", 12.0), ("paper/map2", 7.0), ("paper/map1", 10.0)]
)
def test_rounded_plan_keeps_the_margins(name: str, tau: float) -> None:
    s = library.load(name).with_mission(max_disconnect_s=tau)
    pr = problem_from(s)
    opts = FlyableOptions(turn_radius_m=441.0, margin_m=15.0, min_contact_s=2.0)
    pts, stats, reason = flyable.solve(pr, opts, lambda p: exact.solve(p))
    assert pts is not None and reason == ""
    # checked independently here: disks 15 m smaller, the real limit, 2 s reconnections
    shrunk = pr.disks_m.copy()
    shrunk[:, 2] -= 15.0
    c = check_path(pts, shrunk, (pr.width_m, pr.height_m))
    assert c.feasible(pr.max_disconnect_m, 2.0 * pr.speed_mps)
    assert not c.grazing_m
    # the path is already rounded: rounding it again changes nothing but chords
    again, _ = round_corners(pts, 441.0)
    assert check_path(again, pr.disks_m).length_m == pytest.approx(c.length_m, rel=1e-3)


def test_margins_shrink_rather_than_refuse() -> None:
    """Map 2 at 3 s: 15 m margins and a 0.5 s reserve leave no path; the planner keeps the
    largest fraction that admits one, and the path keeps exactly those margins."""
    s = library.load("paper/map2").with_mission(max_disconnect_s=3.0)
    pr = problem_from(s)
    full = FlyableOptions(turn_radius_m=441.0, margin_m=15.0, reserve_s=0.5)
    refused = dataclasses.replace(full, min_scale=1.0, floor_scale=1.0)
    pts, stats, reason = flyable.solve(pr, refused, lambda p: exact.solve(p))
    assert pts is None and "margins at 100%" in reason
    pts, stats, reason = flyable.solve(pr, full, lambda p: exact.solve(p))
    assert pts is not None and reason == ""
    k = stats["margin_scale"]
    assert full.min_scale <= k < 1.0
    # the largest that admits one, to the bisection's precision: a scale tried above it, and
    # within one step of it, admits none
    above = stats["margin_scale_refused"]
    assert k < above <= k + (1.0 - full.min_scale) / 2**flyable.SCALE_STEPS + 1e-12
    at_above = dataclasses.replace(
        full, margin_m=15.0 * above, reserve_s=0.5 * above, min_scale=1.0, floor_scale=1.0
    )
    assert flyable.solve(pr, at_above, lambda p: exact.solve(p))[0] is None
    assert stats["margin_m"] == pytest.approx(15.0 * k) and stats["reserve_s"] == pytest.approx(
        0.5 * k
    )
    shrunk = pr.disks_m.copy()
    shrunk[:, 2] -= 15.0 * k
    c = check_path(pts, shrunk, (pr.width_m, pr.height_m))
    assert c.feasible(pr.max_disconnect_m - 0.5 * k * pr.speed_mps + 1e-6, 2.0 * pr.speed_mps)
    assert 0.0 < stats["predicted_pass_probability"] <= 1.0


def test_last_resort_margins_below_min_scale() -> None:
    """Map 2 at 2.1 s: no path at 25% of 15 m and 0.5 s (the smallest limit there is 2.18 s),
    one below it: the margins shrink to between ``floor_scale`` and ``min_scale`` before the
    planner refuses, and the path keeps the margins it reports."""
    s = library.load("paper/map2").with_mission(max_disconnect_s=2.1)
    pr = problem_from(s)
    full = FlyableOptions(turn_radius_m=441.0, margin_m=15.0, reserve_s=0.5)
    no_resort = dataclasses.replace(full, floor_scale=full.min_scale)
    pts, stats, reason = flyable.solve(pr, no_resort, lambda p: exact.solve(p))
    assert pts is None and "margins at 25%" in reason
    pts, stats, reason = flyable.solve(pr, full, lambda p: exact.solve(p))
    assert pts is not None and reason == ""
    k = stats["margin_scale"]
    assert full.floor_scale <= k < full.min_scale
    assert k < stats["margin_scale_refused"] <= full.min_scale
    shrunk = pr.disks_m.copy()
    shrunk[:, 2] -= 15.0 * k
    c = check_path(pts, shrunk, (pr.width_m, pr.height_m))
    assert c.feasible(pr.max_disconnect_m - 0.5 * k * pr.speed_mps + 1e-6, 0.0)
    # below the last resort's own smallest limit (2.02 s) it refuses and names that limit
    low = dataclasses.replace(pr, max_disconnect_m=1.9 * pr.speed_mps)
    pts, stats, reason = flyable.solve(low, full, lambda p: exact.solve(p))
    assert pts is None and "margins at 10%" in reason
    assert stats["smallest_flyable_disconnect_s"] < 2.18


def test_no_plan_names_the_smallest_limit_that_has_one() -> None:
    s = library.load("paper/map2").with_mission(max_disconnect_s=1.0)  # below 1.502 s
    pr = problem_from(s)
    opts = FlyableOptions(turn_radius_m=441.0, margin_m=15.0, reserve_s=0.5)
    pts, stats, reason = flyable.solve(pr, opts, lambda p: exact.solve(p))
    assert pts is None
    tau = stats["smallest_flyable_disconnect_s"]
    assert f"from tau_max = {tau:.2f} s" in reason and reason.count("\n") == 0
    assert tau > 1.502  # the mission's own smallest limit, with no margins at all
    at = dataclasses.replace(pr, max_disconnect_m=tau * pr.speed_mps)
    assert flyable.solve(at, opts, lambda p: exact.solve(p))[0] is not None
    # the bisection's 1% (and the rounding up to 0.01 s) below it, none even at 10%
    below = dataclasses.replace(pr, max_disconnect_m=0.98 * tau * pr.speed_mps)
    assert flyable.solve(below, opts, lambda p: exact.solve(p))[0] is None


def test_no_plan_in_a_wind_faster_than_the_airspeed_says_why() -> None:
    """Finish west of the start, a 60 m/s wind blowing east, a 50 m/s airspeed: no heading
    makes way west, and the one line says the wind is the cause."""
    s = library.load("paper/map2")
    pr = problem_from(s)
    pr = dataclasses.replace(pr, start_m=pr.finish_m, finish_m=pr.start_m)
    opts = FlyableOptions(turn_radius_m=441.0, margin_m=15.0, reserve_s=0.5)
    speed = SpeedModel(50.0, (60.0, 0.0), airspeed_hold=True)
    pts, stats, reason = flyable.solve(pr, opts, lambda p: exact.solve(p), speed)
    assert pts is None and reason.count("\n") == 0
    assert "60 m/s wind is as fast as the 50 m/s airspeed" in reason
    assert stats["smallest_flyable_disconnect_s"] is None


def test_pass_probability_by_hand() -> None:
    # two outages, 1 s and 2 s of room, excess N(0.5, 0.5): Phi(1) Phi(3)
    p = flyable.pass_probability((9.0, 8.0), 10.0, 0.5, 0.5)
    assert p == pytest.approx(0.8413447 * 0.9986501, rel=1e-6)
    assert flyable.pass_probability((), 10.0, 0.5, 0.5) == 1.0
    assert flyable.pass_probability((10.2,), 10.0, 0.0, 0.0) == 0.0


def test_options_are_validated() -> None:
    with pytest.raises(InputError, match="--margin-m"):
        FlyableOptions(turn_radius_m=100.0, margin_m=-1.0).validate()
    with pytest.raises(InputError, match="--turn-radius-m"):
        FlyableOptions(turn_radius_m=math.inf).validate()
