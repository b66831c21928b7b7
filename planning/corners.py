"""Corner geometry: the tangent arcs a fixed-wing flies round the bends of a polyline.

One tangent-arc rule (:func:`tangent_length_m`, :func:`arc_radius_m`, capped at
:data:`MAX_ARC_TURN_DEG`) serves the ``flyable`` planner's rounded paths here and the
flight's guidance (``flightsim.guidance``), so the planner checks the corners the aircraft
flies.
"""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np
from numpy.typing import NDArray

#: A bend whose arc must be tighter than this fraction of the turn radius counts as tight:
#: the guidance plans its turns at 80% of the bank limit, so arcs down to about 77% of its
#: radius can still be flown at the limit; the rest is room for gusts.
TIGHT_FRACTION = 0.85
#: The largest turn (degrees) a tangent arc rounds: beyond it a turn is a reversal (the
#: tangent points would run off to infinity). :func:`round_corners` keeps a reversal sharp
#: and counts it tight; the flight's guidance (``flightsim.guidance``) turns on the arc of
#: this angle.
MAX_ARC_TURN_DEG = 179.0
MAX_ARC_TURN_RAD = math.radians(MAX_ARC_TURN_DEG)


def tangent_length_m(turn_rad: float, radius_m: float) -> float:
    """How far before a bend of ``turn_rad`` (either sign) the arc of ``radius_m`` tangent to
    both legs leaves the incoming leg: ``R tan(turn / 2)``, the turn capped at
    :data:`MAX_ARC_TURN_DEG`."""
    return radius_m * math.tan(min(abs(turn_rad), MAX_ARC_TURN_RAD) / 2.0)


def arc_radius_m(turn_rad: float, tangent_m: float) -> float:
    """The radius of the arc tangent to both legs of a bend of ``turn_rad`` that leaves the
    incoming leg ``tangent_m`` before it (:func:`tangent_length_m`'s inverse)."""
    return tangent_m / math.tan(min(abs(turn_rad), MAX_ARC_TURN_RAD) / 2.0)


def _bends(pts: NDArray[np.float64], radius_m: float) -> tuple[NDArray[np.float64], ...]:
    """Per interior vertex: signed turn ``theta`` (+ left), the tangent length wanted
    ``R tan(|theta| / 2)`` and the one granted: wanted, unless the two arcs sharing a leg
    want more than the leg (then each gets its share of it, in proportion), or the first or
    last leg is shorter than its arc."""
    legs = np.diff(pts, axis=0)
    lens = np.hypot(legs[:, 0], legs[:, 1])
    u = legs / lens[:, None]
    cross = u[:-1, 0] * u[1:, 1] - u[:-1, 1] * u[1:, 0]
    dot = np.clip(np.sum(u[:-1] * u[1:], axis=1), -1.0, 1.0)
    theta = np.arctan2(cross, dot)
    rev = np.abs(theta) > MAX_ARC_TURN_RAD
    # tangent_length_m's arithmetic on Python floats (the same operations, no call a bend)
    r = float(radius_m)
    want = np.array(
        [
            0.0 if q else r * math.tan(min(abs(t), MAX_ARC_TURN_RAD) / 2.0)
            for t, q in zip(theta.tolist(), rev.tolist(), strict=True)
        ],
        dtype=np.float64,
    )
    # leg j is shared by bend j - 1 (its end) and bend j (its start); bends are 0..n-3
    demand = np.zeros(len(lens))
    demand[1:] += want  # bend i uses leg i + 1's start
    demand[:-1] += want  # ... and leg i's end
    share = np.ones_like(lens)
    over = demand > lens
    share[over] = lens[over] / demand[over]
    granted = want * np.minimum(share[:-1], share[1:])
    return theta, want, granted


def tight_bends(waypoints_m: NDArray[np.float64], radius_m: float) -> NDArray[np.int64]:
    """Indices (into ``waypoints_m``) of the bends that cannot be rounded with an arc of at
    least :data:`TIGHT_FRACTION` of ``radius_m`` (reversals included)."""
    pts = _dedup(np.asarray(waypoints_m, dtype=np.float64))
    if radius_m <= 0 or len(pts) < 3:
        return np.zeros(0, dtype=np.int64)
    return np.flatnonzero(_tight(*_bends(pts, radius_m))) + 1


def _tight(
    theta: NDArray[np.float64], want: NDArray[np.float64], granted: NDArray[np.float64]
) -> NDArray[np.bool_]:
    """Per bend of :func:`_bends`: whether it is tight (a reversal, or granted less than
    :data:`TIGHT_FRACTION` of the tangent it wants)."""
    return np.asarray((np.abs(theta) > MAX_ARC_TURN_RAD) | (granted < TIGHT_FRACTION * want))


def round_corners(
    waypoints_m: NDArray[np.float64], radius_m: float, arc_step_deg: float = 5.0
) -> tuple[NDArray[np.float64], int]:
    """Replace every bend of ``waypoints_m`` ``(N, 2)`` by a tangent arc of ``radius_m``.

    Each arc's tangent length is ``R tan(theta / 2)``; where the two arcs sharing a leg want
    more than the leg, each gets its share of it (in proportion), so neighbouring arcs never
    overlap, and an arc longer than the first or last leg is cut to it. The second return
    value counts the tight bends (:func:`tight_bends`). Arcs are densified to chords
    spanning at most ``arc_step_deg``. A reversal (a turn of more than 179 degrees) has no
    tangent arc and stays sharp. The start and finish stay put; every arc lies inside the
    triangle of its corner.
    """
    pts = _dedup(np.asarray(waypoints_m, dtype=np.float64))
    if radius_m <= 0 or len(pts) < 3:
        return pts.copy(), 0
    theta, want, granted = _bends(pts, radius_m)
    tight = int(np.count_nonzero(_tight(theta, want, granted)))  # tight_bends, on pts
    legs = np.diff(pts, axis=0)
    lens = np.hypot(legs[:, 0], legs[:, 1])
    # scalar arithmetic on Python floats: the same IEEE operations, in the same order, as
    # on the arrays' rows, without an array per point
    xy = pts.tolist()
    lg = legs.tolist()
    ln = lens.tolist()
    out: list[tuple[float, float] | list[float]] = [xy[0]]
    for i in range(1, len(pts) - 1):
        th = float(theta[i - 1])
        if abs(th) < 1e-9 or abs(th) > MAX_ARC_TURN_RAD:
            out.append(xy[i])
            continue
        ux, uy = lg[i - 1][0] / ln[i - 1], lg[i - 1][1] / ln[i - 1]  # the incoming leg's unit
        t = float(granted[i - 1])
        r = arc_radius_m(th, t)
        ax, ay = xy[i][0] - ux * t, xy[i][1] - uy * t  # where the arc leaves the leg
        side = 1.0 if th > 0 else -1.0
        cx, cy = ax + (-uy * side) * r, ay + (ux * side) * r  # its centre, on the turn's side
        start = math.atan2(ay - cy, ax - cx)
        steps = max(1, math.ceil(abs(math.degrees(th)) / arc_step_deg))
        for k in range(steps + 1):
            ang = start + side * abs(th) * k / steps
            out.append((cx + r * math.cos(ang), cy + r * math.sin(ang)))
    out.append(xy[-1])
    arr = _dedup(np.array(out, dtype=np.float64))
    arr[-1] = pts[-1]  # an arc may end a rounding error short of the finish: land on it
    return arr, tight


def through_corners(
    waypoints_m: NDArray[np.float64], radius_m: float, iterations: int = 6
) -> NDArray[np.float64]:
    """The vertices moved out along their bisectors so that the arcs :func:`round_corners`
    puts in pass through the original vertices (the arc's midpoint on each).

    A planner's bend sits where its path touches a coverage circle, and the disk lies on
    the outside of the turn: a fillet tangent to both legs cuts the corner by
    ``r (1 / cos(theta / 2) - 1)`` (81 m for a 53-degree turn on a 693 m radius) and misses
    the disk. Moved out by that much (a fixed point: the move changes the turns), the
    rounded path touches the circle where the plan did. Start and finish stay put.
    """
    pts = _dedup(np.asarray(waypoints_m, dtype=np.float64))
    if radius_m <= 0 or len(pts) < 3:
        return pts.copy()
    target = pts.copy()
    cur = pts.copy()
    for _ in range(iterations):
        legs = np.diff(cur, axis=0)
        lens = np.hypot(legs[:, 0], legs[:, 1])
        if np.any(lens <= 1e-9):
            break
        u = legs / lens[:, None]
        theta, _, granted = _bends(cur, radius_m)
        half = np.abs(theta) / 2
        ok = (half > 1e-6) & (np.abs(theta) <= MAX_ARC_TURN_RAD)
        r = np.where(ok, granted / np.where(ok, np.tan(half), 1.0), 0.0)
        offset = np.where(ok, r * (1.0 / np.cos(np.where(ok, half, 0.0)) - 1.0), 0.0)
        out = u[:-1] - u[1:]
        n = np.hypot(out[:, 0], out[:, 1])
        out = out / np.where(n > 0, n, 1.0)[:, None]
        cur = cur.copy()
        cur[1:-1] = target[1:-1] + offset[:, None] * out
    return cur


def flown_path(
    waypoints_m: NDArray[np.float64],
    radius_m: float,
    arc_step_deg: float = 5.0,
    through: bool = True,
) -> tuple[NDArray[np.float64], int]:
    """What a guidance with turns of ``radius_m`` flies through ``waypoints_m``, rounded
    (:func:`round_corners`, which also counts the tight bends) after
    :func:`through_corners` (``through``) or as they are."""
    pts = through_corners(waypoints_m, radius_m) if through else waypoints_m
    return round_corners(pts, radius_m, arc_step_deg)


def loosened(
    waypoints_m: NDArray[np.float64],
    radius_m: float,
    accept: Callable[[NDArray[np.float64]], bool],
    arc_step_deg: float = 5.0,
    through: bool = True,
    memo: bool | RoundingMemo = True,
) -> tuple[NDArray[np.float64], int]:
    """``waypoints_m`` flown (:func:`flown_path`), with its tight bends repaired where a
    repair passes ``accept`` (called with the rounded candidate): a tight bend and a
    neighbour become one bend where their outer legs meet (two bends close together in the
    same sense), or the bend's vertex is dropped (a short zigzag). Greedy: the shortest
    accepted repair first, until no tight bend is left or none can be repaired. Returns the
    rounded path and the tight bends left.

    ``memo``: each distinct candidate (by its coordinates' bytes) is rounded and has its
    tight bends counted once (within the call, or across the calls sharing a
    :class:`RoundingMemo`), and ``accept`` is asked once per distinct rounded path within
    the call (it must be a function of its argument): merging bend ``i`` with ``i + 1`` and
    ``i + 1`` with ``i`` make the same candidate, and a repair elsewhere leaves the next
    round's candidates partly the same. The answer is the same, bit for bit, without
    (``False``)."""
    shared = memo if isinstance(memo, RoundingMemo) else RoundingMemo() if memo else None
    verdicts: dict[bytes, bool] = {}

    def flown(path: NDArray[np.float64]) -> tuple[NDArray[np.float64], int]:
        if shared is None:
            return flown_path(path, radius_m, arc_step_deg, through)
        return shared.flown(path, radius_m, arc_step_deg, through)

    def tight_of(path: NDArray[np.float64]) -> NDArray[np.int64]:
        if shared is None:
            return tight_bends(path, radius_m)
        return shared.tight(path, radius_m)

    def accepted(rounded: NDArray[np.float64]) -> bool:
        if shared is None:
            return accept(rounded)
        k = _key(rounded)
        if k not in verdicts:
            verdicts[k] = bool(accept(rounded))
        return verdicts[k]

    pts = _dedup(np.asarray(waypoints_m, dtype=np.float64))
    for _ in range(len(pts)):
        tight = tight_of(pts)
        if len(tight) == 0:
            break
        best: tuple[float, NDArray[np.float64]] | None = None
        for i in tight:
            for cand in _repairs(pts, int(i)):
                if len(tight_of(cand)) >= len(tight):
                    continue
                rounded, _ = flown(cand)
                length = float(np.sum(np.hypot(*np.diff(rounded, axis=0).T)))
                if (best is None or length < best[0]) and accepted(rounded):
                    best = (length, cand)
        if best is None:
            break
        pts = best[1]
    rounded, left = flown(pts)
    return rounded.copy(), left


class RoundingMemo:
    """:func:`flown_path` and :func:`tight_bends` of the paths seen, by the path's bytes and
    the rounding's parameters: shared by the :func:`loosened` calls of one plan (its
    attempts' rounds meet the same base path and candidates again), each path is rounded
    once. Its answers are the arrays computed the first time (callers must not change them).
    """

    __slots__ = ("_flown", "_tight")

    def __init__(self) -> None:
        self._flown: dict[tuple[bytes, float, float, bool], tuple[NDArray[np.float64], int]] = {}
        self._tight: dict[tuple[bytes, float], NDArray[np.int64]] = {}

    def flown(
        self, path: NDArray[np.float64], radius_m: float, arc_step_deg: float, through: bool
    ) -> tuple[NDArray[np.float64], int]:
        """:func:`flown_path` of ``path`` ``(N, 2)``, computed once."""
        k = (_key(path), float(radius_m), float(arc_step_deg), bool(through))
        out = self._flown.get(k)
        if out is None:
            out = self._flown[k] = flown_path(path, radius_m, arc_step_deg, through)
        return out

    def tight(self, path: NDArray[np.float64], radius_m: float) -> NDArray[np.int64]:
        """:func:`tight_bends` of ``path`` ``(N, 2)``, computed once."""
        k = (_key(path), float(radius_m))
        out = self._tight.get(k)
        if out is None:
            out = self._tight[k] = tight_bends(path, radius_m)
        return out


def _key(path: NDArray[np.float64]) -> bytes:
    """A float64 path's identity in a memo: its shape's length and its values' bytes."""
    a = np.ascontiguousarray(path, dtype=np.float64)
    return a.shape[0].to_bytes(8, "little") + a.tobytes()


def _repairs(pts: NDArray[np.float64], i: int) -> list[NDArray[np.float64]]:
    """Candidate paths without the tight bend at vertex ``i``."""
    out = [np.delete(pts, i, axis=0)]
    for j in (i - 1, i + 1):  # merge bends i and j at the meeting point of their outer legs
        lo, hi = min(i, j), max(i, j)
        if lo < 1 or hi > len(pts) - 2:
            continue
        a, b = pts[lo - 1], pts[lo]  # the leg into the pair
        c, d = pts[hi], pts[hi + 1]  # the leg out of it
        r, s = b - a, d - c
        den = r[0] * s[1] - r[1] * s[0]
        if abs(den) < 1e-12:
            continue
        q = c - a
        ta = (q[0] * s[1] - q[1] * s[0]) / den  # along a->b
        tc = (q[0] * r[1] - q[1] * r[0]) / den  # along c->d
        if ta >= 1.0 and tc <= 0.0:  # beyond b on the way in, before c on the way out
            x = a + ta * r
            out.append(np.vstack([pts[:lo], x, pts[hi + 1 :]]))
    return out


def _dedup(pts: NDArray[np.float64]) -> NDArray[np.float64]:
    """``pts`` without points repeating the previous one (within a nanometre)."""
    if len(pts) < 2:
        return pts.copy()
    seg = np.hypot(*np.diff(pts, axis=0).T)
    return np.vstack([pts[0], pts[1:][seg > 1e-9]])
