"""The path checker: exact coverage along a polyline, from segment/disk intersections.

The limits are in seconds: :class:`SpeedModel` says how fast the aircraft covers the ground
along each leg (``V`` as ground speed, or as airspeed in the forecast wind: the wind
triangle), :class:`Clock` turns arclength into time along a path and :func:`time_check` gives
a :class:`PathCheck`'s runs their durations and judges them against ``tau_max``/``tau_min``.

Every planner's output is re-verified here (telemetry measures flown tracks with its own
kernel; its tests compare an ideally flown track with this checker). Nothing is sampled:
covered intervals come from solving each segment against each disk; runs are carried across
vertices.

Definitions (``docs/problem.md``): an *outage run* is a maximal uncovered stretch of the
path; the runs at the start and at the finish count like any other. A *connected stretch* is a
maximal covered one. A covered stretch shorter than :data:`GRAZE_M` is a *grazing contact*: it
ends a run mathematically, but no real flight would keep a link through it, so it is reported.
"""

from __future__ import annotations

import bisect
import math
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from planning import raster as _raster
from planning._kernels import buffers, segment_cover
from planning.kept import keep
from scenarios.coverage import COVER_TOL_M, GRAZE_M, MERGE_TOL_M

#: The one feasibility tolerance (m; ``docs/problem.md``, "Feasibility tolerance"): the
#: planners search against ``tau_max`` less this and ``tau_min`` plus this
#: (:func:`planning.prepare.for_search`), so that rounding in their own arithmetic cannot take
#: a path over a limit, and the checker judges with no slack at all: a plan called feasible
#: never has a run over ``tau_max`` (nor a reconnection under ``tau_min``) as measured here.
LENGTH_TOL_M = 1e-6
#: A clock of at most this many legs is computed on Python floats (:meth:`Clock._along`).
FLOAT_CLOCK_LEGS = 32
#: How many answers of :func:`check_path` (on disks), :meth:`Clock.along` and
#: :func:`time_check` :func:`shared` keeps, the oldest dropped first.
CHECKS_KEPT = 8
#: Covered intervals closer than :data:`MERGE_TOL_M` (1 nm) are one: a vertex on a circle must
#: not open a rounding-sized outage between the segments that meet there.


@dataclass(frozen=True)
class OutageRun:
    """An uncovered stretch ``[start_m, start_m + length_m]`` of arclength along the path."""

    start_m: float
    length_m: float
    at_start: bool
    at_finish: bool

    @property
    def end_m(self) -> float:
        return self.start_m + self.length_m


@dataclass(frozen=True)
class Stretch:
    """A connected stretch ``[start_m, start_m + length_m]`` of arclength along the path."""

    start_m: float
    length_m: float
    after_outage: bool
    at_finish: bool

    @property
    def end_m(self) -> float:
        return self.start_m + self.length_m

    @property
    def grazing(self) -> bool:
        return self.length_m < GRAZE_M


@dataclass(frozen=True)
class PathCheck:
    """What a polyline does against the coverage disks.

    Runs and stretches alternate and tile ``[0, length_m]`` in order.
    """

    length_m: float
    outages: tuple[OutageRun, ...]
    connected: tuple[Stretch, ...]
    inside_area: bool

    @property
    def longest_outage_m(self) -> float:
        return max((o.length_m for o in self.outages), default=0.0)

    @property
    def grazing_m(self) -> tuple[float, ...]:
        """Arclength positions of grazing contacts."""
        return tuple(s.start_m for s in self.connected if s.grazing)

    def short_reconnects(self, min_reconnect_m: float) -> tuple[Stretch, ...]:
        """Connected stretches that follow an outage, do not end at the finish, and are
        shorter than ``min_reconnect_m`` (the tau_min rule, paper eq. 7)."""
        if min_reconnect_m <= 0.0:
            return ()
        return tuple(
            s
            for s in self.connected
            if s.after_outage and not s.at_finish and s.length_m < min_reconnect_m
        )

    def violations(self, max_disconnect_m: float, min_reconnect_m: float = 0.0) -> list[str]:
        """Human-readable reasons the path breaks the mission's rules (empty when it is fine)."""
        out: list[str] = []
        for o in self.outages:
            if not o.length_m <= max_disconnect_m:
                out.append(
                    f"outage at {o.start_m:.1f} m lasts {o.length_m:.2f} m > limit "
                    f"{max_disconnect_m:.2f} m"
                )
        for s in self.short_reconnects(min_reconnect_m):
            out.append(
                f"reconnection at {s.start_m:.1f} m lasts {s.length_m:.2f} m < "
                f"{min_reconnect_m:.2f} m before the next outage"
            )
        if not self.inside_area:
            out.append("path leaves the area")
        return out

    def feasible(self, max_disconnect_m: float, min_reconnect_m: float = 0.0) -> bool:
        return not self.violations(max_disconnect_m, min_reconnect_m)


@dataclass(frozen=True)
class SpeedModel:
    """How fast the aircraft moves over the ground along a leg: the time budget's rule.

    ``airspeed_hold`` ``False``: ``V`` is the ground speed along every leg (a multirotor's
    speed plan, the ideal flyer) and the wind changes no time, as long as the airspeed that
    takes, ``|V u - w|``, is within ``max_airspeed_mps`` (a multirotor's top speed; ``None``:
    no ceiling); beyond it the aircraft flies the leg at that airspeed, its ground speed the
    wind triangle's at it. ``True``: ``V`` is the airspeed the aircraft holds (a fixed-wing's
    speed loop) and it crabs into the wind ``w`` to stay on a leg of unit direction ``u``, so
    its ground speed is the wind triangle's ``w.u + sqrt(V**2 - (w x u)**2)``; 0 (the leg
    takes forever) where the crosswind reaches ``V`` or a headwind stops it.
    """

    speed_mps: float
    wind_mps: tuple[float, float] = (0.0, 0.0)
    airspeed_hold: bool = False
    max_airspeed_mps: float | None = None

    @property
    def ceiling_binds(self) -> bool:
        """Holding ``V`` over the ground takes more than ``max_airspeed_mps`` on some leg
        (not for ``V`` itself over it: that speed cannot be flown at all, and the flight
        says so)."""
        cap = self.max_airspeed_mps
        if self.airspeed_hold or cap is None or self.speed_mps > cap:
            return False
        return self.speed_mps + math.hypot(*self.wind_mps) > cap

    @property
    def constant(self) -> bool:
        """Every leg is flown at ``V`` over the ground."""
        if not self.airspeed_hold:
            return not self.ceiling_binds
        return self.wind_mps[0] == 0.0 and self.wind_mps[1] == 0.0

    def ground_speed_mps(self, dx: ArrayLike, dy: ArrayLike) -> NDArray[np.float64]:
        """Ground speed (m/s) along legs of direction ``(dx, dy)`` (any length, any shape)."""
        dx = np.asarray(dx, dtype=np.float64)
        dy = np.asarray(dy, dtype=np.float64)
        v = float(self.speed_mps)
        if self.constant:
            return np.full(np.broadcast(dx, dy).shape, v)
        n = np.hypot(dx, dy)
        n = np.where(n > 0.0, n, 1.0)
        ux, uy = dx / n, dy / n
        we, wn = self.wind_mps
        along = we * ux + wn * uy
        cross = we * uy - wn * ux
        air = v if self.airspeed_hold else float(self.max_airspeed_mps or v)
        disc = air * air - cross * cross
        gs = along + np.sqrt(np.maximum(disc, 0.0))
        gs = np.where((disc > 0.0) & (gs > 0.0), gs, 0.0)
        if not self.airspeed_hold:  # V over the ground, where the ceiling allows it
            need = np.hypot(v * ux - we, v * uy - wn)
            gs = np.where(need <= air, v, np.minimum(gs, v))
        return np.asarray(gs, dtype=np.float64)


@dataclass(frozen=True)
class Clock:
    """Time along a polyline: arclength ``s_m`` ``(N,)`` and time ``t_s`` ``(N,)`` at its
    vertices, ground speed ``v_mps`` ``(N - 1,)`` on its segments (from a
    :class:`SpeedModel`); ``inf`` times after a leg that cannot be flown. ``speed_mps`` is
    ``V``; ``constant``: every leg at ``V`` (times are then ``s / V`` exactly)."""

    s_m: NDArray[np.float64]
    t_s: NDArray[np.float64]
    v_mps: NDArray[np.float64]
    speed_mps: float
    constant: bool

    @classmethod
    def along(cls, waypoints_m: ArrayLike, speed: SpeedModel) -> Clock:
        """The clock of the polyline ``waypoints_m`` ``(N, 2)`` under ``speed`` (within
        :func:`shared`, kept by the waypoints' values and the speed model)."""
        pts = _as_points(waypoints_m)
        key = (pts.tobytes(), speed)
        got = _kept(_CLOCKS, key)
        if got is not None:
            return got
        return _keep(_CLOCKS, key, cls._along(pts, speed))

    @classmethod
    def _along(cls, pts: NDArray[np.float64], speed: SpeedModel) -> Clock:
        """:meth:`along` computed: on Python floats for a few legs
        (:data:`FLOAT_CLOCK_LEGS`, :meth:`_along_floats`), else on arrays."""
        if len(pts) - 1 <= FLOAT_CLOCK_LEGS:
            return cls._along_floats(pts, speed)
        return cls._along_arrays(pts, speed)

    @classmethod
    def _along_floats(cls, pts: NDArray[np.float64], speed: SpeedModel) -> Clock:
        """:meth:`_along_arrays` leg by leg on Python floats: the same operations in the same
        order on the same values (IEEE arithmetic and square roots are exact to the last
        bit either way; the one library function, the norm that makes a leg's direction a
        unit vector, is numpy's ``hypot`` on all the legs at once)."""
        d = np.diff(pts, axis=0)
        dx, dy = d[:, 0].tolist(), d[:, 1].tolist()
        v = float(speed.speed_mps)
        constant = speed.constant
        if constant:
            gs = [v] * len(dx)
        else:
            norms = np.hypot(d[:, 0], d[:, 1]).tolist()
            we, wn = speed.wind_mps
            air = v if speed.airspeed_hold else float(speed.max_airspeed_mps or v)
            gs = []
            units = []
            for x, y, n in zip(dx, dy, norms, strict=True):
                n = n if n > 0.0 else 1.0
                ux, uy = x / n, y / n
                units.append((ux, uy))
                along = we * ux + wn * uy
                cross = we * uy - wn * ux
                disc = air * air - cross * cross
                g = along + math.sqrt(max(disc, 0.0))
                gs.append(g if (disc > 0.0 and g > 0.0) else 0.0)
            if not speed.airspeed_hold:
                ax = np.array([v * ux - we for ux, _ in units], dtype=np.float64)
                ay = np.array([v * uy - wn for _, uy in units], dtype=np.float64)
                need = np.hypot(ax, ay).tolist()
                gs = [v if q <= air else min(g, v) for q, g in zip(need, gs, strict=True)]
        s = [0.0]
        t = [0.0]
        for x, y, g in zip(dx, dy, gs, strict=True):
            seg = math.sqrt(x * x + y * y)
            s.append(s[-1] + seg)
            dt = 0.0
            if seg > 0.0:
                dt = seg / g if g > 0.0 else math.inf
            t.append(t[-1] + dt)
        return cls(
            np.array(s, dtype=np.float64),
            np.array(t, dtype=np.float64),
            np.array(gs, dtype=np.float64),
            v,
            constant,
        )

    @classmethod
    def _along_arrays(cls, pts: NDArray[np.float64], speed: SpeedModel) -> Clock:
        """:meth:`along` on numpy arrays."""
        d = np.diff(pts, axis=0)
        # the checker's own arclength (covered_intervals): the same formula, summed in order
        seg = np.sqrt(d[:, 0] * d[:, 0] + d[:, 1] * d[:, 1])
        s = np.concatenate([[0.0], np.cumsum(seg)])
        v = speed.ground_speed_mps(d[:, 0], d[:, 1])
        with np.errstate(divide="ignore"):
            dt = np.where(seg > 0.0, seg / np.where(v > 0.0, v, 0.0), 0.0)
        t = np.concatenate([[0.0], np.cumsum(dt)])
        return cls(s, t, v, float(speed.speed_mps), speed.constant)

    def time_at(self, s_m: ArrayLike) -> NDArray[np.float64]:
        """Time (s) at arclength ``s_m`` (clipped to the path)."""
        s = np.clip(np.asarray(s_m, dtype=np.float64), 0.0, self.s_m[-1])
        if self.constant:
            return s / self.speed_mps
        i = np.clip(np.searchsorted(self.s_m, s, side="right") - 1, 0, max(len(self.v_mps) - 1, 0))
        if len(self.v_mps) == 0:
            return np.zeros_like(s)
        with np.errstate(divide="ignore", invalid="ignore"):
            dt = np.where(s > self.s_m[i], (s - self.s_m[i]) / self.v_mps[i], 0.0)
        return np.asarray(self.t_s[i] + dt, dtype=np.float64)

    def duration_s(self, start_m: float, length_m: float) -> float:
        """Time (s) to fly ``[start_m, start_m + length_m]``: ``inf`` when it covers part of
        a leg that cannot be flown, finite on flyable legs however many endless legs come
        before them (where ``time_at`` is ``inf`` at both ends)."""
        if self.constant:
            return length_m / self.speed_mps
        a, b = self.time_at([start_m, start_m + length_m])
        if math.isfinite(b):
            return float(b - a)
        # an endless leg on the way: time the span's own legs alone
        lo_m, hi_m = np.clip([start_m, start_m + length_m], 0.0, self.s_m[-1])
        inside = (self.s_m[1:] > lo_m) & (self.s_m[:-1] < hi_m)
        if np.any(self.v_mps[inside] <= 0.0):
            return math.inf
        lo = np.maximum(self.s_m[:-1][inside], lo_m)
        hi = np.minimum(self.s_m[1:][inside], hi_m)
        return float(np.sum((hi - lo) / self.v_mps[inside]))

    @property
    def total_s(self) -> float:
        return float(self.t_s[-1])


_CLOCKS: dict[tuple[bytes, SpeedModel], Clock] = {}


@dataclass(frozen=True)
class TimedCheck:
    """A :class:`PathCheck` with the duration of every run and stretch (s), in order."""

    check: PathCheck
    outage_s: tuple[float, ...]
    connected_s: tuple[float, ...]
    duration_s: float
    #: ``V`` (m/s)
    speed_mps: float

    @property
    def longest_outage_s(self) -> float:
        return max(self.outage_s, default=0.0)

    def violations(self, max_disconnect_s: float, min_reconnect_s: float = 0.0) -> list[str]:
        """Human-readable reasons the path breaks the mission's limits, in seconds."""
        out: list[str] = []
        for o, d in zip(self.check.outages, self.outage_s, strict=True):
            if math.isinf(d):
                out.append(
                    f"outage at {o.start_m:.1f} m ({o.length_m:.1f} m) cannot be flown: the "
                    "wind stops the aircraft on it (as fast as the airspeed against the leg)"
                )
            elif not d <= max_disconnect_s:
                out.append(
                    f"outage at {o.start_m:.1f} m lasts {d:.2f} s ({o.length_m:.1f} m) > limit "
                    f"{max_disconnect_s:.2f} s"
                )
        if min_reconnect_s > 0.0:
            for s, d in zip(self.check.connected, self.connected_s, strict=True):
                if s.after_outage and not s.at_finish and d < min_reconnect_s:
                    out.append(
                        f"reconnection at {s.start_m:.1f} m lasts {d:.2f} s < "
                        f"{min_reconnect_s:.2f} s before the next outage"
                    )
        if not self.check.inside_area:
            out.append("path leaves the area")
        return out


def time_check(check: PathCheck, clock: Clock) -> TimedCheck:
    """The durations of ``check``'s runs and stretches along ``clock`` (the same path): each
    :meth:`Clock.duration_s`, the times at all the ends taken in one call (within
    :func:`shared`, kept by the two objects)."""
    key = (id(check), id(clock))
    got = _kept(_TIMED, key)
    if got is not None and got[0] is check and got[1] is clock:
        return got[2]
    runs, stretches = check.outages, check.connected
    starts = [o.start_m for o in runs] + [s.start_m for s in stretches] + [0.0]
    lengths = [o.length_m for o in runs] + [s.length_m for s in stretches] + [check.length_m]
    d = _durations(clock, starts, lengths)
    n = len(runs)
    out = TimedCheck(check, d[:n], d[n:-1], d[-1], clock.speed_mps)
    _keep(_TIMED, key, (check, clock, out))
    return out


def _durations(clock: Clock, starts_m: list[float], lengths_m: list[float]) -> tuple[float, ...]:
    """``clock.duration_s(start, length)`` of each pair, element for element the same
    arithmetic (:meth:`Clock.time_at` of all the starts and of all the ends at once)."""
    if clock.constant:
        return tuple(length / clock.speed_mps for length in lengths_m)
    ends_m = [a + n for a, n in zip(starts_m, lengths_m, strict=True)]
    a = _times_at(clock, starts_m)
    b = _times_at(clock, ends_m)
    return tuple(
        b[i] - a[i] if math.isfinite(b[i]) else clock.duration_s(starts_m[i], lengths_m[i])
        for i in range(len(starts_m))
    )


def _times_at(clock: Clock, s_m: list[float]) -> list[float]:
    """:meth:`Clock.time_at` of the finite arclengths ``s_m`` on Python floats: the same
    clipping, the same segment (the last vertex at or before), the same division (by a
    zero speed: ``inf``) and the same sum, so the same values, without numpy's overhead on
    a few points."""
    if len(clock.v_mps) == 0:
        return [0.0] * len(s_m)
    s_at = clock.s_m.tolist()
    t_at = clock.t_s.tolist()
    v = clock.v_mps.tolist()
    end = s_at[-1]
    last = len(v) - 1
    out = []
    for x in s_m:
        x = min(max(x, 0.0), end)
        i = min(max(bisect.bisect_right(s_at, x) - 1, 0), last)
        dt = 0.0
        if x > s_at[i]:
            dt = (x - s_at[i]) / v[i] if v[i] != 0.0 else math.inf
        out.append(t_at[i] + dt)
    return out


_TIMED: dict[tuple[int, int], tuple[PathCheck, Clock, TimedCheck]] = {}


def timed_check(
    waypoints_m: ArrayLike,
    disks_m: ArrayLike | _raster.RasterCover,
    speed: SpeedModel,
    area_m: tuple[float, float] | None = None,
) -> TimedCheck:
    """:func:`check_path` and :func:`time_check` in one call."""
    return time_check(check_path(waypoints_m, disks_m, area_m), Clock.along(waypoints_m, speed))


def covered_intervals(
    waypoints_m: ArrayLike, disks_m: ArrayLike | _raster.RasterCover
) -> tuple[float, NDArray[np.float64]]:
    """Total length and the merged covered intervals ``(n, 2)`` along the polyline (on a
    radio map's covered cells when ``disks_m`` is a :class:`planning.raster.RasterCover`)."""
    pts = _as_points(waypoints_m)
    if isinstance(disks_m, _raster.RasterCover):
        lo, hi, cover = _raster.segment_cover_of(disks_m)
        point_covered: Callable[[NDArray[np.float64]], bool] = disks_m.point_covered
    else:
        disks = np.asarray(disks_m, dtype=np.float64).reshape(-1, 3)
        cx = np.ascontiguousarray(disks[:, 0])
        cy = np.ascontiguousarray(disks[:, 1])
        r = np.ascontiguousarray(disks[:, 2])
        lo, hi = buffers(len(r))

        def cover(ax: float, ay: float, bx: float, by: float) -> int:
            return int(segment_cover(ax, ay, bx, by, cx, cy, r, lo, hi))

        def disk_point(p: NDArray[np.float64]) -> bool:
            return cover(p[0], p[1], p[0], p[1]) > 0

        point_covered = disk_point

    merged: list[list[float]] = []
    s = 0.0
    for i in range(len(pts) - 1):
        (ax, ay), (bx, by) = pts[i], pts[i + 1]
        # the kernel's own formula: a covered interval that reaches B ends at exactly ``seg``
        seg = math.sqrt((bx - ax) * (bx - ax) + (by - ay) * (by - ay))
        n = cover(ax, ay, bx, by)
        for k in range(n):
            a, b = s + lo[k], s + hi[k]
            if merged and a <= merged[-1][1] + MERGE_TOL_M:
                merged[-1][1] = max(merged[-1][1], b)
            else:
                merged.append([a, b])
        s += seg
    if len(pts) == 1 and point_covered(pts[0]):
        merged.append([0.0, 0.0])
    return s, np.array(merged, dtype=np.float64).reshape(-1, 2)


def check_path(
    waypoints_m: ArrayLike,
    disks_m: ArrayLike | _raster.RasterCover,
    area_m: tuple[float, float] | None = None,
) -> PathCheck:
    """Check polyline ``waypoints_m`` (shape ``(N, 2)``, N >= 1) against ``disks_m``
    (shape ``(K, 3)``: x, y, radius), or a radio map's covered cells (a
    :class:`planning.raster.RasterCover`). ``area_m = (width, height)`` adds the area test.

    On disks and within :func:`shared`, kept by the waypoints', the disks' and the area's
    values."""
    pts = _as_points(waypoints_m)
    key = None
    if not isinstance(disks_m, _raster.RasterCover):
        d = np.ascontiguousarray(disks_m, dtype=np.float64)
        area_key = None if area_m is None else (float(area_m[0]), float(area_m[1]))
        key = (pts.tobytes(), d.tobytes(), d.size, area_key)
        got = _kept(_CHECKS, key)
        if got is not None:
            return got
    out = _check_path(pts, disks_m, area_m)
    if key is not None:
        _keep(_CHECKS, key, out)
    return out


_CHECKS: dict[tuple[bytes, bytes, int, tuple[float, float] | None], PathCheck] = {}


def _check_path(
    pts: NDArray[np.float64],
    disks_m: ArrayLike | _raster.RasterCover,
    area_m: tuple[float, float] | None,
) -> PathCheck:
    """:func:`check_path` computed."""
    total, cov = covered_intervals(pts, disks_m)
    outages: list[OutageRun] = []
    connected: list[Stretch] = []
    pos = 0.0
    for a, b in cov:
        a, b = float(a), float(b)
        if a > pos:
            outages.append(OutageRun(pos, a - pos, at_start=pos == 0.0, at_finish=False))
        at_finish = b >= total - MERGE_TOL_M
        connected.append(Stretch(a, b - a, after_outage=bool(outages), at_finish=at_finish))
        pos = b
    if pos < total - MERGE_TOL_M or not len(cov):
        outages.append(OutageRun(pos, total - pos, at_start=pos == 0.0, at_finish=True))
    inside = True
    if area_m is not None:
        w, h = area_m
        eps = COVER_TOL_M
        inside = bool(
            np.all(pts[:, 0] >= -eps)
            and np.all(pts[:, 0] <= w + eps)
            and np.all(pts[:, 1] >= -eps)
            and np.all(pts[:, 1] <= h + eps)
        )
    return PathCheck(float(total), tuple(outages), tuple(connected), inside)


_SHARING = [0]


@contextmanager
def shared() -> Iterator[None]:
    """Within it, :func:`check_path` (on disks), :meth:`Clock.along` and :func:`time_check`
    keep their last :data:`CHECKS_KEPT` answers and give them again for the same arguments
    (keyed by their values; :func:`time_check` by the very objects, which are frozen): one
    plan's final check and its judging check one path once. Everything kept is dropped when
    the outermost ``shared`` closes, so nothing outlives the plan."""
    _SHARING[0] += 1
    try:
        yield
    finally:
        _SHARING[0] -= 1
        if _SHARING[0] == 0:
            _CHECKS.clear()
            _CLOCKS.clear()
            _TIMED.clear()


def _kept(cache: dict[Any, Any], key: Any) -> Any:
    """The answer ``cache`` keeps for ``key`` within :func:`shared` (``None``: none)."""
    return cache.get(key) if _SHARING[0] else None


def _keep(cache: dict[Any, Any], key: Any, value: Any) -> Any:
    """Keep ``value`` for ``key`` within :func:`shared` (the oldest dropped past
    :data:`CHECKS_KEPT`); returns ``value``."""
    return keep(cache, key, value, CHECKS_KEPT) if _SHARING[0] else value


def _as_points(waypoints_m: ArrayLike) -> NDArray[np.float64]:
    pts = np.asarray(waypoints_m, dtype=np.float64)
    if pts.ndim != 2 or pts.shape[1] != 2 or len(pts) < 1:
        raise ValueError(f"waypoints must have shape (N, 2) with N >= 1, got {pts.shape}")
    if not np.all(np.isfinite(pts)):
        raise ValueError("waypoints must be finite")
    return pts
