"""Coverage from a radio map: the covered cells at a confidence, as the planners see them.

On a radio map (:class:`scenarios.radiomap.RadioMap`) the coverage region at confidence
``q`` is the union of the closed squares of the cells with ``p_up >= q``
(``docs/problem.md``, "Planning on a radio map"). A :class:`RasterCover` is that region, the
map it came from and ``q``; every planner and the checker read it through
:mod:`planning._raster_kernels` (exact segment/cell crossings, nothing sampled).
"""

from __future__ import annotations

import dataclasses
import functools
import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from planning import _raster_kernels as rk
from scenarios.radiomap import RadioMap


@dataclass(frozen=True, eq=False)
class RasterCover:
    """The covered cells of ``radio_map`` at ``confidence``, shrunk by ``shrink_m``.

    ``mask``: shape ``(ny, nx)`` uint8, 1 where covered (the map's grid, row 0 south)."""

    radio_map: RadioMap
    confidence: float
    mask: NDArray[np.uint8]
    shrink_m: float = 0.0

    @property
    def x0_m(self) -> float:
        return float(self.radio_map.x0_m)

    @property
    def y0_m(self) -> float:
        return float(self.radio_map.y0_m)

    @property
    def cell_m(self) -> float:
        return float(self.radio_map.cell_m)

    @property
    def args(self) -> tuple[NDArray[np.uint8], float, float, float]:
        """``(mask, x0, y0, cell)``: the kernels' arguments."""
        return self.mask, self.x0_m, self.y0_m, self.cell_m

    @functools.cached_property
    def clearance(self) -> NDArray[np.int32]:
        """``(ny, nx)``: each cell's uniform block radius
        (:func:`planning._raster_kernels.clearance`), what the striding walk reads; computed
        once per cover."""
        return rk.clearance(self.mask)

    def point_covered(self, xy_m: NDArray[np.float64]) -> bool:
        """Whether the point ``xy_m`` ``(2,)`` is covered (a closed cell of the mask)."""
        return bool(rk.point_covered(float(xy_m[0]), float(xy_m[1]), *self.args))

    def at(self, confidence: float) -> RasterCover:
        """The same map at another confidence (the same shrink)."""
        return cover_of(self.radio_map, confidence).shrunk(self.shrink_m)

    def shrunk(self, by_m: float) -> RasterCover:
        """The region shrunk by ``by_m`` metres more (:func:`planning._raster_kernels.erode`:
        a cell stays when every cell centre within ``by_m`` of its own is covered). The same
        object for the same ``by_m`` (remembered per cover: what is known of a cover, its
        clearance and bottlenecks, is then reused by every plan on it)."""
        if by_m <= 0.0:
            return self
        known = self._shrunk
        key = float(by_m)
        if key not in known:
            mask = rk.erode(self.mask, by_m / self.cell_m)
            known[key] = dataclasses.replace(self, mask=mask, shrink_m=self.shrink_m + by_m)
        return known[key]

    @functools.cached_property
    def _shrunk(self) -> dict[float, RasterCover]:
        return {}

    def describe(self) -> dict[str, object]:
        """What the plan's JSON says of the coverage it planned on (a fresh dict each call)."""
        d = dict(self._described)
        d["shape"] = list(self.radio_map.shape)
        return d

    @functools.cached_property
    def _described(self) -> dict[str, object]:
        """:meth:`describe`'s values, computed once per cover: every plan on the map states
        them, and hashing the map's values (``digest``) costs more than a small plan's
        search."""
        return {
            "source": self.radio_map.source,
            "cell_m": self.cell_m,
            "coverage_confidence": self.confidence,
            "shape": list(self.radio_map.shape),
            "covered_fraction": float(np.mean(self.mask)) if self.mask.size else 0.0,
            "digest": self.radio_map.digest(),
        }


#: The attribute under which a radio map keeps its covers by confidence (on the map, not in
#: a table here: a cover holds its map, so a table would keep every map alive).
_COVERS_ATTR = "_planning_covers"


def cover_of(radio_map: RadioMap, confidence: float) -> RasterCover:
    """The covered cells of ``radio_map`` at ``confidence`` (``p_up >= confidence``); the
    same object for the same map and confidence when the map's ``p_up`` is read-only (as
    :func:`telemetry.radiomap.radio_map_for`'s are), so that nothing can change under it."""
    q = float(confidence)
    if radio_map.p_up.flags.writeable:
        return RasterCover(radio_map, q, _mask(radio_map, q))
    known: dict[float, RasterCover] | None = getattr(radio_map, _COVERS_ATTR, None)
    if known is None:
        known = {}
        object.__setattr__(radio_map, _COVERS_ATTR, known)  # a frozen map: no field of it
    if q not in known:
        known[q] = RasterCover(radio_map, q, _mask(radio_map, q))
    return known[q]


def _mask(radio_map: RadioMap, q: float) -> NDArray[np.uint8]:
    return np.ascontiguousarray(radio_map.covered(q), dtype=np.uint8)


def segment_cover_of(
    cover: RasterCover,
) -> tuple[NDArray[np.float64], NDArray[np.float64], Callable[[float, float, float, float], int]]:
    """``(lo, hi, cover_ab)``: ``cover_ab(ax, ay, bx, by)`` writes the merged covered intervals
    of segment A->B on ``cover`` into ``lo``, ``hi`` (metres from A) and returns how many.
    :func:`planning.checker.covered_intervals` walks a path with it, as with the disks'
    ``segment_cover``; a path of one point asks for ``A = B``: one interval ``[0, 0]`` where
    its cell is covered."""
    mask, x0, y0, cell = cover.args
    lo, hi = rk.buffers(mask)

    def cover_ab(ax: float, ay: float, bx: float, by: float) -> int:
        return int(rk.raster_cover(ax, ay, bx, by, mask, x0, y0, cell, lo, hi))

    return lo, hi, cover_ab


def boundary_nodes(cover: RasterCover, spacing_m: float) -> NDArray[np.float64]:
    """``(N, 2)``: points on the covered region's boundary: every corner of a boundary cell
    edge (an edge between a covered and an uncovered cell, or a covered cell and the
    raster's border) and, on each such edge, samples ``spacing_m`` or less apart."""
    mask = cover.mask.astype(bool)
    ny, nx = mask.shape
    pad = np.zeros((ny + 2, nx + 2), dtype=bool)
    pad[1:-1, 1:-1] = mask
    # vertical edges: between columns j-1 and j (j = 0..nx), rows i
    v = pad[1:-1, :-1] != pad[1:-1, 1:]  # (ny, nx + 1)
    h = pad[:-1, 1:-1] != pad[1:, 1:-1]  # (ny + 1, nx)
    k = max(1, int(math.ceil(cover.cell_m / spacing_m))) if spacing_m > 0 else 1
    frac = np.arange(k + 1) / k
    c, x0, y0 = cover.cell_m, cover.x0_m, cover.y0_m
    vi, vj = np.nonzero(v)
    hi_, hj = np.nonzero(h)
    xs = [
        (x0 + vj[:, None] * c + 0.0 * frac[None, :]).ravel(),
        (x0 + (hj[:, None] + frac[None, :]) * c).ravel(),
    ]
    ys = [
        (y0 + (vi[:, None] + frac[None, :]) * c).ravel(),
        (y0 + hi_[:, None] * c + 0.0 * frac[None, :]).ravel(),
    ]
    pts = np.column_stack([np.concatenate(xs), np.concatenate(ys)])
    if len(pts) == 0:
        return pts.reshape(0, 2)
    return np.unique(pts, axis=0)
