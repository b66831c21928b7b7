"""Body-to-ENU quaternions of /uav/pose, and the geodetic helpers of the sinks."""

from __future__ import annotations

import math

import numpy as np
import pytest

from scenarios.model import Area
from telemetry.geo import circle_xy, geodetic, quaternion_enu, track_geodetic


def _rotate(q: np.ndarray, v: np.ndarray) -> np.ndarray:
    x, y, z, w = q
    u = np.array([x, y, z])
    return 2 * np.dot(u, v) * u + (w * w - np.dot(u, u)) * v + 2 * w * np.cross(u, v)


@pytest.mark.parametrize("heading_deg", [0.0, 45.0, 90.0, 200.0])
def test_nose_points_along_the_heading(heading_deg: float) -> None:
    q = quaternion_enu(np.array([[0.0, 0.0, math.radians(heading_deg)]]))[0]
    assert np.linalg.norm(q) == pytest.approx(1.0)
    nose = _rotate(q, np.array([1.0, 0.0, 0.0]))
    h = math.radians(heading_deg)
    assert nose == pytest.approx([math.sin(h), math.cos(h), 0.0], abs=1e-12)


def test_pitch_up_and_roll_right() -> None:
    q = quaternion_enu(np.array([[0.0, math.radians(10.0), math.radians(90.0)]]))[0]
    nose = _rotate(q, np.array([1.0, 0.0, 0.0]))
    assert nose[2] == pytest.approx(math.sin(math.radians(10.0)))  # nose up
    q = quaternion_enu(np.array([[math.radians(20.0), 0.0, math.radians(90.0)]]))[0]
    left_wing = _rotate(q, np.array([0.0, 1.0, 0.0]))
    assert left_wing[2] == pytest.approx(math.sin(math.radians(20.0)))  # right wing down


def test_geodetic_round_trip_and_fallback() -> None:
    area = Area(width_m=1000.0, height_m=1000.0)
    pos = np.array([[0.0, 0.0, 0.0], [1000.0, 0.0, 90.0], [0.0, 1000.0, 90.0]])
    lat, lon, alt = geodetic(area, pos)
    assert lat[0] == pytest.approx(area.origin_lat_deg) and lon[0] == pytest.approx(
        area.origin_lon_deg
    )
    assert lon[1] > lon[0] and lat[2] > lat[0] and alt[1] == pytest.approx(90.0, abs=0.1)
    nan = np.full(3, np.nan)
    got = track_geodetic(area, pos, nan, nan, nan)
    assert np.allclose(got[0], lat) and np.allclose(got[1], lon)
    own = track_geodetic(area, pos, lat + 1, lon, alt)
    assert np.allclose(own[0], lat + 1)  # the track's own values win when finite


def test_circle() -> None:
    xy = circle_xy(10.0, -5.0, 3.0, n=12)
    assert xy.shape == (12, 2)
    assert np.allclose(np.hypot(xy[:, 0] - 10.0, xy[:, 1] + 5.0), 3.0)
