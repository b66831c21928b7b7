"""Coverage: the paper's free-space link, the disks it gives, and the shared radio tolerances.

The paper's link is line of sight with unit gains and free-space path loss:
``snr_db = ref_snr_db - 20 log10(d)`` with ``d`` the 3-D distance in metres, so a station at
height ``h`` covers, at altitude ``H``, the horizontal disk of radius
``sqrt(10**((ref_snr_db - min_snr_db) / 10) - (H - h)**2)`` (none when that is negative).

Every stage reads coverage from here: the planners and the checker (disks, tolerances), the
link measurement along the flown track (tolerances, range) and the scene in the logs (disks).
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

from scenarios.model import Scenario

#: A point within this distance outside a disk still counts as covered. It absorbs rounding
#: (a bend placed on a circle lands a few nanometres off it) and nothing else.
COVER_TOL_M = 1e-7
#: Covered intervals closer than this are merged (rounding where two disks touch).
MERGE_TOL_M = 1e-9
#: A connected stretch shorter than this (metres) is reported as a grazing contact: it ends an
#: outage mathematically, but no real flight keeps a link through it.
GRAZE_M = 0.05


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


def coverage_disks(scenario: Scenario) -> NDArray[np.float64]:
    """``(K, 3)`` array of ``(x_m, y_m, radius_m)`` at the scenario's altitude."""
    link, uav = scenario.link, scenario.uav
    rows = [
        (
            st.x_m,
            st.y_m,
            coverage_radius_m(link.ref_snr_db, link.min_snr_db, uav.altitude_m, st.height_m),
        )
        for st in scenario.stations
    ]
    return np.array(rows, dtype=np.float64).reshape(-1, 3)


def covered_fraction(
    disks_m: ArrayLike, width_m: float, height_m: float, rows: int = 4000
) -> float:
    """Fraction of the ``width_m x height_m`` area inside at least one disk.

    Exact along x (the union of each row's chords), midpoint rule along y with ``rows`` rows:
    the error is far below 1e-3 for ``rows >= 1000``.
    """
    disks = np.asarray(disks_m, dtype=np.float64).reshape(-1, 3)
    disks = disks[disks[:, 2] > 0]
    if len(disks) == 0:
        return 0.0
    ys = (np.arange(rows) + 0.5) * (height_m / rows)
    total = 0.0
    for y in ys:
        dy = y - disks[:, 1]
        inside = np.abs(dy) < disks[:, 2]
        if not inside.any():
            continue
        half = np.sqrt(disks[inside, 2] ** 2 - dy[inside] ** 2)
        lo = np.clip(disks[inside, 0] - half, 0.0, width_m)
        hi = np.clip(disks[inside, 0] + half, 0.0, width_m)
        order = np.argsort(lo)
        cur_lo, cur_hi = lo[order[0]], hi[order[0]]
        for k in order[1:]:
            if lo[k] <= cur_hi:
                cur_hi = max(cur_hi, hi[k])
            else:
                total += cur_hi - cur_lo
                cur_lo, cur_hi = lo[k], hi[k]
        total += cur_hi - cur_lo
    return float(total / (rows * width_m))
