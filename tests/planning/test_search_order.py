""":func:`planning._searches.shortest_path` searches the points renumbered in the order of
its candidate grid's cells (for memory locality): every decision must be the one the search
makes on the points as given, so the path, its length and the counts of labels and edges are
identical to those of the search on the original numbering (``_shortest_path`` with the
grid of the points as given), in still air and in the wind, on random maps with the finish
reachable and not."""

from __future__ import annotations

import math

import numpy as np
import pytest

from planning._disk_index import build_index
from planning._searches import _point_grid, _shortest_path, shortest_path
from planning.checker import SpeedModel
from planning.problem import time_rule


def _map(seed: int) -> tuple[np.ndarray, ...]:
    """Disks over 8 km x 8 km, points on their circles and scattered: ``(cx, cy, r, px,
    py)``."""
    rng = np.random.default_rng(seed)
    k = 45
    cx = rng.uniform(0.0, 8000.0, k)
    cy = rng.uniform(0.0, 8000.0, k)
    r = rng.uniform(300.0, 600.0, k)
    pts = [(100.0, 100.0), (7900.0, 7900.0)]
    for i in range(k):
        for a in rng.uniform(-math.pi, math.pi, 8):
            pts.append((cx[i] + r[i] * math.cos(a), cy[i] + r[i] * math.sin(a)))
    pts += list(map(tuple, rng.uniform(0.0, 8000.0, (30, 2))))
    p = np.array(pts)
    return cx, cy, r, p[:, 0].copy(), p[:, 1].copy()


@pytest.mark.parametrize("wind", [None, (-7.4, -3.0), (6.0, 9.0)])
@pytest.mark.parametrize("seed", range(4))
def test_the_renumbered_search_decides_as_the_search_on_the_points_as_given(
    seed: int, wind: tuple[float, float] | None
) -> None:
    cx, cy, r, px, py = _map(seed)
    index = build_index(cx, cy, r, 2.0 * float(r.max()))
    gp = np.zeros(0) if wind is None else time_rule(SpeedModel(50.0, wind, True))
    layer = np.full(len(px), -1, dtype=np.int64)
    radius = 2500.0
    grid = _point_grid(px, py, radius)
    # the renumbering is not the identity here (else this would prove nothing)
    assert np.any(grid[6] != np.arange(len(px)))
    found = 0
    for d_max in (150.0, 400.0, 900.0, 1600.0):
        got = shortest_path(px, py, layer, 0, 0, 1, index, radius, d_max, np.inf, gp)
        ref = _shortest_path(px, py, layer, 0, 0, 1, index, radius, d_max, np.inf, gp, grid, False)
        assert list(got[0]) == list(ref[0])
        assert got[1] == ref[1] or (math.isinf(got[1]) and math.isinf(ref[1]))
        assert (got[2], got[3]) == (ref[2], ref[3])
        found += len(got[0]) > 0
        if len(got[0]):
            assert got[0][0] == 0 and got[0][-1] == 1
    assert found >= 1
