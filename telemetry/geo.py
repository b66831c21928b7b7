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


class NearGeodetic:
    """Geodetic coordinates of points a few metres from points whose geodetic coordinates are
    known (a GNSS fix or the filter's estimate beside the true position JSBSim gives): the
    known point's plus the ENU offset through the Jacobian of :func:`geodetic` (pymap3d,
    by finite differences) at the centre of the ``cell_m`` square of the area the known point
    is in, ``up_m`` above the ground (one conversion a square, kept: the result does not
    depend on how the points come in). One exact conversion costs about 0.35 ms however few
    its points (a tenth of what a fast multirotor's log costs a sample); this one a few
    microseconds.

    Error: the Jacobian's change from the square's centre (up to ``0.71 cell_m`` away), about
    ``offset * 0.71 cell_m / R * (1 + |tan lat|)`` with ``R`` the Earth's radius (the local
    vertical turns, the longitude scale changes), plus the second-order ``offset^2 / R``:
    3-8 mm for an offset of 50 m up to 60 degrees latitude (and ``offset * dh / R`` for a
    height ``dh`` away from ``up_m``), against a GNSS noise of metres.
    The altitude is the known point's plus the offset up, so a fix ``u`` metres above the true
    position is ``u`` metres above its altitude (an exact conversion of the area's ENU frame
    bends it with the Earth's curvature: 2 cm at 500 m from the area's corner)."""

    def __init__(self, area: Area, up_m: float = 0.0, cell_m: float = 500.0) -> None:
        self._area = area
        self._up_m = up_m  # the height the Jacobians are taken at (the flight's: H)
        self._cell_m = cell_m
        self._jac: dict[tuple[int, int], NDArray[np.float64]] = {}

    def _jacobian(self, cell: tuple[int, int]) -> NDArray[np.float64]:
        """d(lat, lon, alt) / d(east, north, up) at the centre of ``cell``, ``up_m`` high."""
        jac = self._jac.get(cell)
        if jac is None:
            here = (np.array(cell, dtype=np.float64) + 0.5) * self._cell_m
            at = np.array([*here, self._up_m])
            pts = np.vstack([at, at + np.eye(3)])  # 1 m steps east, north, up
            lat, lon, alt = geodetic(self._area, pts)
            lla = np.column_stack([lat, lon, alt])
            jac = self._jac[cell] = (lla[1:] - lla[0]).T
        return jac

    def __call__(
        self,
        base_enu_m: NDArray[np.float64],
        base_lla: NDArray[np.float64],
        enu_m: NDArray[np.float64],
    ) -> NDArray[np.float64]:
        """``(N, 3)`` latitude, longitude (deg) and altitude (m) of ``enu_m`` ``(N, 3)``, each
        near the point of the same row of ``base_enu_m`` whose ``base_lla`` is known."""
        out = np.array(base_lla, dtype=np.float64).reshape(-1, 3)
        if not len(out):
            return out
        d = enu_m - base_enu_m
        cells = np.floor(base_enu_m[:, :2] / self._cell_m).astype(np.int64)
        for cell in {(int(a), int(b)) for a, b in cells.tolist()}:
            rows = np.flatnonzero((cells[:, 0] == cell[0]) & (cells[:, 1] == cell[1]))
            out[rows] += d[rows] @ self._jacobian(cell).T
        return out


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
