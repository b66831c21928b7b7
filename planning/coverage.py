"""Area statistics of the coverage disks (for ``tether scenario check``)."""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike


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
