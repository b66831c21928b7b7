"""The paper's link: line of sight, unit gains, free-space path loss.

``snr_db = ref_snr_db - 20 log10(d)`` with ``d`` the 3-D distance in metres, so a station at
height ``h`` covers, at altitude ``H``, the horizontal disk of radius
``sqrt(10**((ref_snr_db - min_snr_db) / 10) - (H - h)**2)`` (none when that is negative).
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray


def free_space_snr_db(ref_snr_db: float, distance_m: ArrayLike) -> NDArray[np.float64]:
    """SNR (dB) at 3-D distance ``distance_m`` (any shape, metres, > 0)."""
    d = np.asarray(distance_m, dtype=np.float64)
    return ref_snr_db - 20.0 * np.log10(d)


def max_range_m(ref_snr_db: float, min_snr_db: float) -> float:
    """3-D distance at which the SNR falls to ``min_snr_db``."""
    return float(10.0 ** ((ref_snr_db - min_snr_db) / 20.0))


def coverage_radius_m(
    ref_snr_db: float, min_snr_db: float, altitude_m: float, station_height_m: float
) -> float:
    """Horizontal coverage radius at ``altitude_m``; 0.0 when the station cannot reach it."""
    r2 = 10.0 ** ((ref_snr_db - min_snr_db) / 10.0) - (altitude_m - station_height_m) ** 2
    return float(np.sqrt(r2)) if r2 > 0.0 else 0.0
