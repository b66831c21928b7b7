"""The problem a planner searches: redundant stations folded, the limits inside the
feasibility tolerance.

*Folding* (``docs/problem.md``, "Redundant stations"): a station whose coverage disk lies
inside another's, :data:`FOLD_MARGIN_M` or more from its edge, adds nothing to the union of
coverage, and of identical disks one is enough; they are dropped before the search. The
checker's coverage of any path is then unchanged: a segment's covered interval in a nested
disk lies inside its interval in the outer one, at least :data:`FOLD_MARGIN_M` (far above
rounding) from either end, so the merged intervals are the same. The bottleneck value is
unchanged (an outer disk is nearer every other set than the disk inside it), and so is every
grid method's walk (their step profiles are the merged intervals). The work is the pairs of
overlapping disks (:func:`planning._disk_index.near_pairs`), never the square of the stations:
a thousand stations on one point fold to one.
"""

from __future__ import annotations

import dataclasses

import numpy as np
from numpy.typing import NDArray

from planning._disk_index import near_pairs
from planning.checker import LENGTH_TOL_M
from planning.kept import keep
from planning.problem import Problem

#: How far inside another disk's edge (m) a disk must lie to be folded: ten times the
#: coverage tolerance, so rounding cannot make its intervals poke out of the outer one's.
FOLD_MARGIN_M = 1e-6


def redundant(disks_m: NDArray[np.float64]) -> NDArray[np.bool_]:
    """``(K,)`` mask of the disks ``(K, 3)`` a search can drop: each but the first of identical
    rows, and every disk of positive radius lying inside another one at least
    :data:`FOLD_MARGIN_M` from its edge. Disks of radius ``<= 0`` are kept (they cover nothing
    and the searches skip them)."""
    d = np.asarray(disks_m, dtype=np.float64).reshape(-1, 3)
    k = len(d)
    drop = np.zeros(k, dtype=bool)
    if k < 2:
        return drop
    _, first = np.unique(d, axis=0, return_index=True)
    drop[:] = True
    drop[first] = False
    drop &= d[:, 2] > 0.0
    keep = np.flatnonzero(~drop & (d[:, 2] > 0.0))
    cx, cy, r = (np.ascontiguousarray(d[keep, c]) for c in range(3))
    a, b = near_pairs(cx, cy, r, 0.0)  # nested disks overlap
    dc = np.hypot(cx[a] - cx[b], cy[a] - cy[b])
    drop[keep[b[dc + r[b] <= r[a] - FOLD_MARGIN_M]]] = True
    drop[keep[a[dc + r[a] <= r[b] - FOLD_MARGIN_M]]] = True
    return drop


#: How many disk sets :func:`fold` keeps its mask of (a plan folds its disks more than once).
FOLDS_KEPT = 8
_FOLDS: dict[bytes, NDArray[np.bool_]] = {}


def fold(problem: Problem) -> Problem:
    """``problem`` without its redundant disks (:func:`redundant`, kept by the disks'
    values for the last :data:`FOLDS_KEPT` sets), the others in order."""
    d = np.ascontiguousarray(problem.disks_m, dtype=np.float64)
    key = d.tobytes() + bytes(str(d.shape), "ascii")
    drop = _FOLDS.get(key)
    if drop is None:
        drop = redundant(d)
        drop.flags.writeable = False
        keep(_FOLDS, key, drop, FOLDS_KEPT)
    if not drop.any():
        return problem
    return dataclasses.replace(problem, disks_m=np.ascontiguousarray(problem.disks_m[~drop]))


def for_search(problem: Problem) -> Problem:
    """``problem`` folded, with the limits a planner searches against: ``tau_max`` less
    :data:`planning.checker.LENGTH_TOL_M` (not below 0) and a positive ``tau_min`` plus it
    (``docs/problem.md``, "Feasibility tolerance"). A path a planner accepts under these limits
    meets the mission's own ones in the checker, which judges with no slack."""
    m_r = problem.min_reconnect_m
    return dataclasses.replace(
        fold(problem),
        max_disconnect_m=max(problem.max_disconnect_m - LENGTH_TOL_M, 0.0),
        min_reconnect_m=m_r + LENGTH_TOL_M if m_r > 0.0 else m_r,
    )
