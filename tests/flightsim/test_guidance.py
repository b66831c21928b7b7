"""Pure guidance geometry: signs, fillets, corner speeds (no JSBSim)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import assume, given
from hypothesis import strategies as st

from flightsim.guidance import (
    PathGeometry,
    anticipation_m,
    circle_lateral_accel,
    corner_speeds_mps,
    fillet,
    l1_lateral_accel,
    leg_frame,
    wrap_pi,
)

coord = st.floats(-5000, 5000, allow_nan=False)


def test_geometry_drops_repeated_points_and_keeps_plan_indices() -> None:
    geo = PathGeometry.from_waypoints(np.array([[0, 0], [0, 0], [100, 0], [100, 100], [100, 100]]))
    assert geo.n_legs == 2
    assert geo.length_m == pytest.approx((100.0, 100.0))
    assert geo.turn_rad[0] == pytest.approx(math.pi / 2)
    assert geo.index == (1, 2)  # plan legs 1 (point 1 -> 2) and 2 (2 -> 3)
    assert geo.heading_rad(0) == pytest.approx(math.pi / 2)  # east
    assert geo.heading_rad(1) == pytest.approx(0.0)  # north


def test_geometry_rejects_degenerate_paths() -> None:
    with pytest.raises(ValueError):
        PathGeometry.from_waypoints(np.array([[1.0, 1.0], [1.0, 1.0]]))
    with pytest.raises(ValueError):
        PathGeometry.from_waypoints(np.zeros((1, 2)))


@given(coord, coord, coord, coord, coord, coord)
def test_leg_frame_decomposes_the_offset(
    ax: float, ay: float, bx: float, by: float, px: float, py: float
) -> None:
    assume(math.hypot(bx - ax, by - ay) >= 1.0)
    geo = PathGeometry.from_waypoints(np.array([[ax, ay], [bx, by]]))
    along, cross = leg_frame(geo, 0, px, py)
    assert math.hypot(along, cross) == pytest.approx(math.hypot(px - ax, py - ay), abs=1e-6)
    # reconstruct the point: start + along * u + cross * (right normal)
    ux, uy = geo.unit[0]
    assert ax + along * ux + cross * uy == pytest.approx(px, abs=1e-6)
    assert ay + along * uy - cross * ux == pytest.approx(py, abs=1e-6)


def test_cross_track_is_positive_to_the_right() -> None:
    geo = PathGeometry.from_waypoints(np.array([[0.0, 0.0], [0.0, 100.0]]))  # north
    assert leg_frame(geo, 0, 10.0, 50.0)[1] == pytest.approx(10.0)  # east = right
    assert leg_frame(geo, 0, -10.0, 50.0)[1] == pytest.approx(-10.0)


def test_l1_steers_back_towards_the_leg_and_is_zero_on_it() -> None:
    # leg north; flying north 50 m/s
    on = l1_lateral_accel(0.0, 0.0, 1.0, 0.0, 50.0, 15.0, 0.75)
    right = l1_lateral_accel(20.0, 0.0, 1.0, 0.0, 50.0, 15.0, 0.75)
    left = l1_lateral_accel(-20.0, 0.0, 1.0, 0.0, 50.0, 15.0, 0.75)
    assert on == pytest.approx(0.0)
    assert right < 0.0 < left  # right of the leg: turn left
    assert right == pytest.approx(-left)
    # heading 30 deg to the right of the leg, on it: turn left
    v = 50.0
    assert l1_lateral_accel(0.0, 0.0, 1.0, v * math.sin(0.5), v * math.cos(0.5), 15, 0.75) < 0


def test_l1_wind_correction_uses_ground_velocity() -> None:
    # crabbing into a crosswind: ground track along the leg -> no command
    assert l1_lateral_accel(0.0, 1.0, 0.0, 50.0, 0.0, 15, 0.75) == pytest.approx(0.0)


def test_anticipation_is_the_tangent_length() -> None:
    assert anticipation_m(math.pi / 2, 500.0, 1e9) == pytest.approx(500.0)
    assert anticipation_m(math.radians(60), 500.0, 1e9) == pytest.approx(
        500 * math.tan(math.radians(30))
    )
    assert anticipation_m(math.pi / 2, 500.0, 120.0) == pytest.approx(120.0)  # capped
    assert anticipation_m(0.0, 500.0, 1e9) == 0.0


@pytest.mark.parametrize("left", [True, False])
def test_fillet_is_tangent_to_both_legs(left: bool) -> None:
    end = [1000.0, 1000.0] if left else [1000.0, -1000.0]
    geo = PathGeometry.from_waypoints(np.array([[0.0, 0.0], [1000.0, 0.0], end]))
    f = fillet(geo, 0, 300.0)
    assert f is not None
    assert f.radius_m == pytest.approx(300.0)  # 90 deg: tangent length = radius
    assert f.direction == (-1.0 if left else 1.0)
    for leg in (0, 1):
        _, cross = leg_frame(geo, leg, f.center_e_m, f.center_n_m)
        assert abs(cross) == pytest.approx(f.radius_m)  # centre is R from both lines
    # on the circle, flying its tangent at 50 m/s: the command is the centripetal v^2/R
    ang = math.atan2(0.0 - f.center_n_m, 700.0 - f.center_e_m)
    px, py = f.center_e_m + 300 * math.cos(ang), f.center_n_m + 300 * math.sin(ang)
    a = circle_lateral_accel(f, px, py, 50.0, 0.0)
    assert a == pytest.approx(f.direction * 2500.0 / 300.0)


def test_corner_speeds_stop_at_the_finish_and_slow_for_sharp_bends() -> None:
    pts = np.array([[0, 0], [500, 0], [500, 500], [520, 1000], [520, 1500]], dtype=float)
    geo = PathGeometry.from_waypoints(pts)
    v = corner_speeds_mps(geo, 20.0, 3.0, 2.0, 1.5)
    assert v[-1] == 0.0
    assert v[0] < 4.0  # 90 deg bend: sqrt(2 * 3 * 1.5) = 3 m/s
    assert v[1] == pytest.approx(20.0)  # 2.3 deg bend: no need to slow
    assert all(0.0 <= x <= 20.0 for x in v)
    # every corner speed is reachable by braking from the previous one
    for i in range(len(v) - 1):
        assert v[i] ** 2 <= v[i + 1] ** 2 + 2 * 2.0 * geo.length_m[i + 1] + 1e-9


@given(st.floats(-50, 50, allow_nan=False))
def test_wrap_pi(a: float) -> None:
    w = wrap_pi(a)
    assert -math.pi <= w < math.pi
    assert math.sin(w) == pytest.approx(math.sin(a), abs=1e-9)
    assert math.cos(w) == pytest.approx(math.cos(a), abs=1e-9)
