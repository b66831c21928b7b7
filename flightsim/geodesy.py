"""Local ENU metres <-> WGS84 geodetic, around the scenario area's south-west corner.

The one module that imports ``pymap3d`` (no hand-written ellipsoid formulas).
"""

from __future__ import annotations

import numpy as np
import pymap3d
from numpy.typing import ArrayLike, NDArray

from scenarios.model import Area


def enu_to_geodetic(
    area: Area, east_m: ArrayLike, north_m: ArrayLike, up_m: ArrayLike
) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
    """``(lat_deg, lon_deg, alt_m)``; ``up_m`` is above the area's ground (``origin_alt_m``)."""
    lat, lon, alt = pymap3d.enu2geodetic(
        np.asarray(east_m, dtype=np.float64),
        np.asarray(north_m, dtype=np.float64),
        np.asarray(up_m, dtype=np.float64),
        area.origin_lat_deg,
        area.origin_lon_deg,
        area.origin_alt_m,
    )
    return np.asarray(lat), np.asarray(lon), np.asarray(alt)


def geodetic_to_enu(
    area: Area, lat_deg: ArrayLike, lon_deg: ArrayLike, alt_m: ArrayLike
) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
    """Inverse of :func:`enu_to_geodetic`."""
    e, n, u = pymap3d.geodetic2enu(
        np.asarray(lat_deg, dtype=np.float64),
        np.asarray(lon_deg, dtype=np.float64),
        np.asarray(alt_m, dtype=np.float64),
        area.origin_lat_deg,
        area.origin_lon_deg,
        area.origin_alt_m,
    )
    return np.asarray(e), np.asarray(n), np.asarray(u)
