"""Small polyline helpers shared by the exact planners."""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray

#: Largest nudge tried, in units in the last place of a coordinate.
_MAX_ULPS = 3


def _agree(ax: float, ay: float, bx: float, by: float) -> bool:
    dx, dy = bx - ax, by - ay
    return float(np.hypot(dx, dy)) == math.sqrt(dx * dx + dy * dy)


def harmonise_lengths(waypoints_m: NDArray[np.float64]) -> NDArray[np.float64]:
    """Nudge interior waypoints by a few ulps (~1e-13 m) so every segment's length is the same
    float whether computed as ``np.hypot`` or as ``sqrt(dx*dx + dy*dy)``.

    The checker accumulates arclength with ``np.hypot`` while the coverage kernel clips covered
    intervals at ``sqrt(dx*dx + dy*dy)``; where the two differ by one ulp, a connected stretch
    that runs through a vertex shows a phantom outage of ~1e-13 m there, which splits it (and
    under ``tau_min`` can fail it). Moving a vertex by 1e-13 m changes nothing physical (cover
    tolerance 1e-7 m). ``waypoints_m``: ``(N, 2)``; returns a new array, ends unchanged.
    """
    pts = np.array(waypoints_m, dtype=np.float64, copy=True)
    n = len(pts)
    steps = [
        (i, j) for i in range(-_MAX_ULPS, _MAX_ULPS + 1) for j in range(-_MAX_ULPS, _MAX_ULPS + 1)
    ]
    steps.sort(key=lambda s: abs(s[0]) + abs(s[1]))
    for i in range(1, n - 1):
        x0, y0 = float(pts[i, 0]), float(pts[i, 1])
        last = i == n - 2
        for sx, sy in steps:
            x = _ulps(x0, sx)
            y = _ulps(y0, sy)
            if not _agree(pts[i - 1, 0], pts[i - 1, 1], x, y):
                continue
            if last and not _agree(x, y, pts[i + 1, 0], pts[i + 1, 1]):
                continue
            pts[i] = (x, y)
            break
    return pts


def _ulps(v: float, k: int) -> float:
    for _ in range(abs(k)):
        v = math.nextafter(v, math.inf if k > 0 else -math.inf)
    return v
