"""Geometry shared by the sinks: geodetic coordinates of the scene and simple shapes.

Geodetic conversions go through :mod:`flightsim.geodesy` (the pymap3d seam).
"""

from __future__ import annotations

import dataclasses

import numpy as np
from numpy.typing import NDArray

from flightsim.geodesy import enu_to_geodetic
from flightsim.track import TrackBlock
from scenarios.model import Area

Geodetic = tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]


def geodetic(area: Area, pos_enu_m: NDArray[np.float64]) -> Geodetic:
    """``(lat_deg, lon_deg, alt_m)`` of ENU points ``(N, 3)`` (alt above the ellipsoid)."""
    p = np.asarray(pos_enu_m, dtype=np.float64).reshape(-1, 3)
    lat, lon, alt = enu_to_geodetic(area, p[:, 0], p[:, 1], p[:, 2])
    return (
        np.atleast_1d(np.asarray(lat, dtype=np.float64)),
        np.atleast_1d(np.asarray(lon, dtype=np.float64)),
        np.atleast_1d(np.asarray(alt, dtype=np.float64)),
    )


def track_geodetic(
    area: Area,
    pos_enu_m: NDArray[np.float64],
    lat_deg: NDArray[np.float64],
    lon_deg: NDArray[np.float64],
    alt_m: NDArray[np.float64],
) -> Geodetic:
    """The track's own geodetic arrays, or ones computed from ``pos_enu_m`` when they hold
    NaNs (e.g. the ideal flyer's)."""
    if np.all(np.isfinite(lat_deg)) and np.all(np.isfinite(lon_deg)) and np.all(np.isfinite(alt_m)):
        return lat_deg, lon_deg, alt_m
    return geodetic(area, pos_enu_m)


def with_geodetic(area: Area, block: TrackBlock) -> TrackBlock:
    """``block`` with its geodetic arrays filled in (see :func:`track_geodetic`): what the
    sinks take."""
    lat, lon, alt = track_geodetic(area, block.pos_enu_m, block.lat_deg, block.lon_deg, block.alt_m)
    return dataclasses.replace(block, lat_deg=lat, lon_deg=lon, alt_m=alt)


def circle_xy(cx: float, cy: float, radius_m: float, n: int = 72) -> NDArray[np.float64]:
    """``(n, 2)`` points on a circle (first point not repeated)."""
    a = np.linspace(0.0, 2.0 * np.pi, n, endpoint=False)
    return np.column_stack([cx + radius_m * np.cos(a), cy + radius_m * np.sin(a)])


def quaternion_enu(attitude_rad: NDArray[np.float64]) -> NDArray[np.float64]:
    """Body (x forward, y left, z up) to ENU quaternions ``(N, 4)`` as ``(x, y, z, w)`` from
    ``attitude_rad`` ``(N, 3)``: roll (right wing down +), pitch (nose up +), true heading
    (clockwise from north)."""
    att = np.asarray(attitude_rad, dtype=np.float64).reshape(-1, 3)
    roll, pitch, heading = att[:, 0], att[:, 1], att[:, 2]
    yaw = np.pi / 2.0 - heading  # counter-clockwise from east
    # q = qz(yaw) * qy(-pitch) * qx(roll)
    cr, sr = np.cos(roll / 2), np.sin(roll / 2)
    cp, sp = np.cos(-pitch / 2), np.sin(-pitch / 2)
    cy, sy = np.cos(yaw / 2), np.sin(yaw / 2)
    w = cy * cp * cr + sy * sp * sr
    x = cy * cp * sr - sy * sp * cr
    y = cy * sp * cr + sy * cp * sr
    z = sy * cp * cr - cy * sp * sr
    return np.column_stack([x, y, z, w])
