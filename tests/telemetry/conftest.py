"""Shared fixtures: a small free-space scenario and exactly flown polyline tracks."""

from __future__ import annotations

import numpy as np
import pytest
from numpy.typing import NDArray

from flightsim.track import FlownTrack, ideal_track
from scenarios.model import Scenario, load_text

SCENARIO_TOML = """
name = "telemetry-test"
description = "three stations on a 3 km x 1.5 km strip; gaps between them"
seed = 7

[area]
width_m = 3000.0
height_m = 1500.0

[link]
ref_snr_db = 80.0
min_snr_db = 26.02

[uav]
altitude_m = 90.0
speed_mps = 50.0
airframe = "ideal"

[mission]
start_m = [100.0, 750.0]
finish_m = [2900.0, 750.0]
max_disconnect_s = 12.0

[[stations]]
x_m = 500.0
y_m = 800.0
height_m = 12.5
name = "west"

[[stations]]
x_m = 1500.0
y_m = 600.0
height_m = 12.5
name = "middle"

[[stations]]
x_m = 2500.0
y_m = 750.0
height_m = 12.5
"""


@pytest.fixture(scope="session")
def scenario() -> Scenario:
    return load_text(SCENARIO_TOML, "test:telemetry")


def polyline_track(
    waypoints_m: NDArray[np.float64], speed_mps: float, altitude_m: float, hz: float = 20.0
) -> FlownTrack:
    """Like :func:`flightsim.track.ideal_track` but with a sample on every waypoint, so the
    sampled chords are exactly the polyline (``ideal_track`` cuts corners between samples)."""
    pts = np.asarray(waypoints_m, dtype=np.float64)
    seg = np.hypot(*np.diff(pts, axis=0).T)
    t_wp = np.concatenate([[0.0], np.cumsum(seg)]) / speed_mps
    base = ideal_track(pts, speed_mps, altitude_m, hz)
    t = np.union1d(base.t_s, t_wp)
    t = t[np.concatenate([[True], np.diff(t) > 1e-9])]
    xy = np.column_stack([np.interp(t, t_wp, pts[:, 0]), np.interp(t, t_wp, pts[:, 1])])
    leg = np.clip(np.searchsorted(t_wp, t, side="right") - 1, 0, len(pts) - 2)
    n = len(t)
    pos = np.column_stack([xy, np.full(n, altitude_m)])
    d = pts[leg + 1] - pts[leg]
    u = d / np.hypot(d[:, 0], d[:, 1])[:, None]
    vel = np.column_stack([u * speed_mps, np.zeros(n)])
    heading = np.arctan2(d[:, 0], d[:, 1])
    nan = np.full(n, np.nan)
    return FlownTrack(
        t_s=t,
        pos_enu_m=pos,
        lat_deg=nan,
        lon_deg=nan.copy(),
        alt_m=nan.copy(),
        vel_enu_mps=vel,
        air_vel_enu_mps=vel.copy(),
        airspeed_mps=np.full(n, speed_mps),
        attitude_rad=np.column_stack([np.zeros(n), np.zeros(n), heading]),
        nav_pos_enu_m=pos.copy(),
        leg=leg.astype(np.int64),
        cross_track_m=np.zeros(n),
        status="completed",
        reason="",
        airframe="ideal",
        output_hz=hz,
        waypoints_m=pts,
    )
