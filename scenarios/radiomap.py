"""The radio map record: the probability that the link is up at each point of the area.

A :class:`RadioMap` is a raster at the flight altitude in the scenario's local frame (east,
north metres from the area's south-west corner). Cell ``(i, j)`` (row ``i`` northwards, column
``j`` eastwards) covers ``[x0_m + j cell_m, x0_m + (j + 1) cell_m) x [y0_m + i cell_m,
y0_m + (i + 1) cell_m)`` and holds one value for that square, taken at its centre.

``p_up`` is the probability that the link is up there, "up" as the scenario's outage
definition means it (``docs/problem.md``). A point is *covered at confidence q* where
``p_up >= q`` (``[plan] coverage_confidence``); the paper's free-space model gives 0 or 1, so
its disks are the special case. Where the map comes from (computed from ``[link]``, or read
from a measured or ray-traced file) is the producer's business; planners read only this.
"""

from __future__ import annotations

import hashlib
from dataclasses import dataclass, field, fields
from typing import Any

import numpy as np
from numpy.typing import NDArray


@dataclass(frozen=True, eq=False)
class RadioMap:
    """``p_up``: shape ``(ny, nx)``, float64 in ``[0, 1]``, row 0 the southernmost.
    ``sinr_db``: the same shape, the map's SINR (dB) where the source gives one, else
    ``None`` (then the flight's link is the model's). ``source``: where it came from, for
    messages and logs (a file path, or ``"model:<scenario sha256>"``)."""

    x0_m: float
    y0_m: float
    cell_m: float
    p_up: NDArray[np.float64]
    sinr_db: NDArray[np.float64] | None = None
    source: str = ""
    altitude_m: float = field(default=float("nan"))

    def __post_init__(self) -> None:
        p = self.p_up
        if p.ndim != 2 or p.shape[0] < 1 or p.shape[1] < 1:
            raise ValueError(f"p_up must be a non-empty 2-D array, got shape {p.shape}")
        if not (np.isfinite(self.cell_m) and self.cell_m > 0):
            raise ValueError(f"cell_m must be a positive number, got {self.cell_m!r}")
        if self.sinr_db is not None and self.sinr_db.shape != p.shape:
            raise ValueError(f"sinr_db has shape {self.sinr_db.shape}, p_up {p.shape}")

    def __getstate__(self) -> dict[str, Any]:
        """Its fields only: what a layer above keeps on a map (a planner's cover of it) stays
        in the process that made it, out of pickles sent to workers."""
        return {f.name: getattr(self, f.name) for f in fields(self)}

    @property
    def shape(self) -> tuple[int, int]:
        return (int(self.p_up.shape[0]), int(self.p_up.shape[1]))

    @property
    def width_m(self) -> float:
        return self.shape[1] * self.cell_m

    @property
    def height_m(self) -> float:
        return self.shape[0] * self.cell_m

    def centres_m(self) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """``(xs, ys)``: the cell centres' coordinates, shapes ``(nx,)`` and ``(ny,)``."""
        ny, nx = self.shape
        xs = self.x0_m + (np.arange(nx) + 0.5) * self.cell_m
        ys = self.y0_m + (np.arange(ny) + 0.5) * self.cell_m
        return xs, ys

    def covered(self, q: float) -> NDArray[np.bool_]:
        """``(ny, nx)``: the cells covered at confidence ``q`` (``p_up >= q``)."""
        return np.asarray(self.p_up >= q)

    def cell_of(self, xy_m: NDArray[np.float64]) -> tuple[NDArray[np.int64], NDArray[np.int64]]:
        """``(rows, cols)`` of the cells holding points ``xy_m`` (shape ``(N, 2)``), clipped
        to the raster (a point outside it takes the nearest edge cell)."""
        pts = np.asarray(xy_m, dtype=np.float64).reshape(-1, 2)
        ny, nx = self.shape
        cols = np.floor((pts[:, 0] - self.x0_m) / self.cell_m).astype(np.int64)
        rows = np.floor((pts[:, 1] - self.y0_m) / self.cell_m).astype(np.int64)
        return np.clip(rows, 0, ny - 1), np.clip(cols, 0, nx - 1)

    def inside(self, xy_m: NDArray[np.float64]) -> NDArray[np.bool_]:
        """``(N,)``: whether each point of ``xy_m`` ``(N, 2)`` lies on the raster (its cells'
        closed extent)."""
        pts = np.asarray(xy_m, dtype=np.float64).reshape(-1, 2)
        return np.asarray(
            (pts[:, 0] >= self.x0_m)
            & (pts[:, 0] <= self.x0_m + self.width_m)
            & (pts[:, 1] >= self.y0_m)
            & (pts[:, 1] <= self.y0_m + self.height_m)
        )

    def p_at(self, xy_m: NDArray[np.float64]) -> NDArray[np.float64]:
        """``(N,)``: ``p_up`` of the cell holding each point (nearest-cell lookup); 0 for a
        point off the raster (:meth:`inside`): the map says nothing there, and unknown
        coverage is not coverage."""
        rows, cols = self.cell_of(xy_m)
        p = np.asarray(self.p_up[rows, cols], dtype=np.float64)
        return np.where(self.inside(xy_m), p, 0.0)

    def digest(self) -> str:
        """SHA-256 of the grid and its values: equal maps have equal digests."""
        h = hashlib.sha256()
        h.update(np.array([self.x0_m, self.y0_m, self.cell_m], dtype=np.float64).tobytes())
        h.update(np.array(self.shape, dtype=np.int64).tobytes())
        h.update(np.ascontiguousarray(self.p_up, dtype=np.float64).tobytes())
        if self.sinr_db is not None:
            h.update(np.ascontiguousarray(self.sinr_db, dtype=np.float64).tobytes())
        return h.hexdigest()
