"""Which boundary samples ``exact``'s graph on a radio map may leave out (numpy, no state kept).

A boundary sample at a grid vertex sees four cells. With three of them covered it is a
*reflex* vertex of the covered region (the one uncovered cell a notch into coverage). In still
air, without ``tau_min`` and with a limit of at least :data:`MIN_RUN_CELLS` cells, no shortest
path needs to bend there (``docs/radio-maps.md``, "Fewer graph nodes"):

- a bend whose two legs leave the vertex into coverage (its edges count: closed cells) can be
  cut by a short chord; the chord's outage, if any, is a run of its own shorter than the limit
  (no ``tau_min`` to break), so the bend was not needed;
- a bend with a leg into the uncovered cell: that leg's direction ``a`` lies strictly inside the
  cell's quadrant, and the covered 270 degrees around the vertex hold a direction ``d`` with
  ``a . d >= 0`` and ``(a + b) . d > 0`` (``b`` the other leg): moving the bend along ``d``
  shortens the path, ends the run on ``a``'s leg no later, and keeps the other leg's start
  covered. (The directions within 90 degrees of ``a``, less the open quadrant, are two arcs
  that together span ``a - 90`` to ``a + 90``; ``a + b``, unless zero, is within 90 degrees
  of one of them.)

So an optimal path bends at a reflex vertex only by the graph's discretisation (its bends are
at grid vertices), which the polish's slides along the boundary replace. The rule is local and
continuous; that the graph without these vertices, after the polish, finds the same optimum to
the issue's accuracy and a path wherever the full graph does is held by a brute-force search
over every sample (``tests/planning/test_raster_nodes.py``).
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

#: The pruning applies only when the limit's run on the ground is at least this many cells:
#: a shorter run cannot cut a notch's corner through the neighbouring vertices (a cell's
#: diagonal is 1.41 cells), so the reflex vertex may be the only bend the graph offers there.
MIN_RUN_CELLS = 3.0


def covered_around(
    mask: NDArray[np.uint8], x0: float, y0: float, cell: float, pts: NDArray[np.float64]
) -> tuple[NDArray[np.int64], NDArray[np.bool_]]:
    """Per point ``(N, 2)``: how many of the four cells around it are covered (cells off the
    raster are not) and whether it is a grid vertex (to within 1e-9 of a cell): ``(count (N,),
    vertex (N,))``; ``count`` is meaningful at vertices only."""
    ny, nx = mask.shape
    fx = (pts[:, 0] - x0) / cell
    fy = (pts[:, 1] - y0) / cell
    j = np.rint(fx).astype(np.int64)
    i = np.rint(fy).astype(np.int64)
    vertex = (np.abs(fx - j) < 1e-9) & (np.abs(fy - i) < 1e-9)
    pad = np.zeros((ny + 2, nx + 2), dtype=np.int64)
    pad[1:-1, 1:-1] = mask != 0
    # vertex (i, j) touches cells (i-1..i, j-1..j): pad rows i..i+1, columns j..j+1
    ii = np.clip(i, 0, ny)
    jj = np.clip(j, 0, nx)
    count = pad[ii, jj] + pad[ii + 1, jj] + pad[ii, jj + 1] + pad[ii + 1, jj + 1]
    return count, vertex


def reflex(
    mask: NDArray[np.uint8], x0: float, y0: float, cell: float, pts: NDArray[np.float64]
) -> NDArray[np.bool_]:
    """``(N,)``: which points ``(N, 2)`` are reflex vertices (three of their four cells
    covered)."""
    count, vertex = covered_around(mask, x0, y0, cell, pts)
    return vertex & (count == 3)


def prunable(still: bool, min_reconnect_m: float, max_disconnect_m: float, cell: float) -> bool:
    """Whether a problem may plan without the reflex vertices: still air, no ``tau_min`` and
    a limit of at least :data:`MIN_RUN_CELLS` cells (metres at V, still air's ground metres)."""
    return still and min_reconnect_m <= 0.0 and max_disconnect_m >= MIN_RUN_CELLS * cell


def pruned(
    mask: NDArray[np.uint8], x0: float, y0: float, cell: float, pts: NDArray[np.float64]
) -> NDArray[np.float64]:
    """The points ``(N, 2)`` that are not reflex vertices, in their order."""
    return np.ascontiguousarray(pts[~reflex(mask, x0, y0, cell, pts)])
