"""The track a flight log of another tool gives: :class:`FlightLog`, and :func:`make_log`,
which keeps only usable fixes and reports what it dropped, the gaps and the time jumps.

A *fix* is a record with a real position: a GNSS sample with a 3D fix (ULog ``fix_type >= 3``,
DataFlash ``Status >= 3``, MAVLink ``fix_type >= 3``, ROS ``NavSatFix`` ``status >= 0``), a
GPX ``<trkpt>``, an estimator's position (ULog ``vehicle_global_position``, MAVLink
``GLOBAL_POSITION_INT``, ``foxglove.LocationFix``). Records without one are dropped before
anything else: a receiver without a fix can log garbage positions (thousands of kilometres
away). The track is the fixes with a time, in time order, every time later than the one
before (a fix whose time goes back or repeats is dropped and reported as a time jump).
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field
from typing import Literal

import numpy as np
from numpy.typing import NDArray

from scenarios.errors import InputError

LogFormat = Literal["ulog", "dataflash", "dataflash-text", "tlog", "gpx", "mcap"]

#: A step between two fixes is a gap when it is longer than this (s) and than
#: :data:`GAP_FACTOR` times the log's median step.
GAP_MIN_S = 1.0
GAP_FACTOR = 3.0
#: A fix's time on the log's own clock (boot or UNIX time, s) past this is damage, not a time
#: (2**64 - 1 ns or us, a counter's "unset"): 2**32 s, the year 2106 as UNIX time, which the
#: logs Tether writes cannot hold either (Foxglove's ``Timestamp`` counts 32-bit seconds).
LAST_CLOCK_S = float(2**32)


@dataclass(frozen=True)
class Gap:
    """No fix from ``start_s`` for ``duration_s`` (s on the track's clock)."""

    start_s: float
    duration_s: float

    def to_json(self) -> dict[str, float]:
        return {"start_s": self.start_s, "duration_s": self.duration_s}


@dataclass(frozen=True)
class LinkQuality:
    """Link quality the log measured: ``value`` ``(M,)`` of ``quantity`` (``unit``: ``"dB"``,
    ``"dBm"``, ``"%"``, or ``""`` for a radio's own scale such as a SiK radio's RSSI 0-255) at
    ``t_s`` ``(M,)`` on the track's clock; ``source`` the message and field."""

    source: str
    quantity: str
    unit: str
    t_s: NDArray[np.float64]
    value: NDArray[np.float64]

    @property
    def n(self) -> int:
        return len(self.t_s)


def link_quality(
    source: str,
    quantity: str,
    unit: str,
    t_raw_s: NDArray[np.float64],
    value: NDArray[np.float64],
    t0_s: float,
    invalid: tuple[float, ...] = (),
) -> LinkQuality | None:
    """A :class:`LinkQuality` from raw samples (times on the log's clock, ``t0_s`` its first
    fix's), finite and not ``invalid`` (a field's 'unknown' value); ``None`` when none is left
    or all are the same (nothing to compare)."""
    t = np.asarray(t_raw_s, dtype=np.float64) - t0_s
    v = np.asarray(value, dtype=np.float64)
    ok = np.isfinite(t) & np.isfinite(v) & ~np.isin(v, invalid)
    t, v = t[ok], v[ok]
    order = np.argsort(t, kind="stable")
    t, v = t[order], v[order]
    if len(v) < 2 or np.all(v == v[0]):
        return None
    return LinkQuality(source, quantity, unit, t, v)  # fmt: skip


@dataclass(frozen=True)
class FlightLog:
    """A flight log's track. ``records``: the position records read (fixes or not);
    ``fixes``: those with a real fix (see the module docstring); ``box_deg``: ``(lat_min,
    lat_max, lon_min, lon_max)`` and ``alt_range_m`` ``(min, max)`` over the fixes. The track:
    ``t_s`` ``(N,)`` seconds from its first fix, strictly increasing; ``lat_deg``,
    ``lon_deg`` ``(N,)``; ``alt_m`` ``(N,)`` the log's own altitude (MSL for ULog,
    DataFlash and MAVLink, ``<ele>`` for GPX, the ellipsoid for ``NavSatFix``).
    ``start_utc``: the first fix's UTC time (RFC 3339) when the log gives it. ``dropped``:
    fixes left out of the track, by reason; ``gaps``; ``time_jumps``: one line each;
    ``t0_s``: the first fix's time on the log's own clock; ``link``: the link quality the
    log measured, if any (see :class:`LinkQuality`); ``problem``: how the file ended early,
    if it did (what came before is kept)."""

    path: str
    format: LogFormat
    source: str
    records: int
    fixes: int
    box_deg: tuple[float, float, float, float]
    alt_range_m: tuple[float, float]
    t_s: NDArray[np.float64]
    lat_deg: NDArray[np.float64]
    lon_deg: NDArray[np.float64]
    alt_m: NDArray[np.float64]
    start_utc: str | None = None
    dropped: dict[str, int] = field(default_factory=dict)
    gaps: tuple[Gap, ...] = ()
    time_jumps: tuple[str, ...] = ()
    t0_s: float = 0.0
    link: LinkQuality | None = None
    problem: str = ""

    @property
    def n(self) -> int:
        return len(self.t_s)

    @property
    def span_s(self) -> float:
        return float(self.t_s[-1] - self.t_s[0]) if self.n else 0.0

    def with_problem(self, what: str) -> FlightLog:
        """This log with ``what`` (how the file ended early or was damaged; ``""``: nothing)
        added to its ``problem``."""
        if not what:
            return self
        return dataclasses.replace(self, problem="; ".join(x for x in (self.problem, what) if x))

    def to_json(self) -> dict[str, object]:
        return {
            "log": self.path,
            "format": self.format,
            "source": self.source,
            "records": self.records,
            "fixes": self.fixes,
            "track_samples": self.n,
            "span_s": self.span_s,
            "box_deg": list(self.box_deg),
            "alt_range_m": list(self.alt_range_m),
            "start_utc": self.start_utc,
            "dropped": dict(self.dropped),
            "gaps": [g.to_json() for g in self.gaps],
            "time_jumps": list(self.time_jumps),
            "problem": self.problem,
            "link_quality": None
            if self.link is None
            else {
                "source": self.link.source,
                "quantity": self.link.quantity,
                "unit": self.link.unit,
                "samples": self.link.n,
            },
        }


def make_log(
    path: str,
    fmt: LogFormat,
    source: str,
    t_s: NDArray[np.float64],
    lat_deg: NDArray[np.float64],
    lon_deg: NDArray[np.float64],
    alt_m: NDArray[np.float64],
    fix: NDArray[np.bool_],
    *,
    start_utc: str | None = None,
    time_jumps: tuple[str, ...] = (),
    extra_fixes: int = 0,
    extra_box: tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]] | None = None,
) -> FlightLog:
    """The :class:`FlightLog` of ``records`` position records (arrays ``(R,)``; ``t_s`` NaN
    where a record has no time), ``fix`` the records with a real fix. ``extra_fixes`` and
    ``extra_box``: fixes without a time (a GPX point without ``<time>``), counted and in the
    box but not on the track. One line when no fix with a time is left."""
    t = np.asarray(t_s, dtype=np.float64)
    lat = np.asarray(lat_deg, dtype=np.float64)
    lon = np.asarray(lon_deg, dtype=np.float64)
    alt = np.asarray(alt_m, dtype=np.float64)
    ok = np.asarray(fix, dtype=np.bool_)
    records = len(t) + extra_fixes
    dropped: dict[str, int] = {}

    def drop(reason: str, n: int) -> None:
        if n:
            dropped[reason] = dropped.get(reason, 0) + int(n)

    drop("no fix", int(np.count_nonzero(~ok)))
    finite_pos = np.isfinite(lat) & np.isfinite(lon) & np.isfinite(alt)
    sane = finite_pos & (np.abs(lat) <= 90.0) & (np.abs(lon) <= 180.0)
    drop("position not finite or out of range", int(np.count_nonzero(ok & ~sane)))
    ok &= sane
    box_lat, box_lon, box_alt = lat[ok], lon[ok], alt[ok]
    if extra_box is not None:
        box_lat = np.concatenate([box_lat, extra_box[0]])
        box_lon = np.concatenate([box_lon, extra_box[1]])
        box_alt = np.concatenate([box_alt, extra_box[2]])
    fixes = int(np.count_nonzero(ok)) + extra_fixes
    drop("no time", extra_fixes + int(np.count_nonzero(ok & ~np.isfinite(t))))
    ok &= np.isfinite(t)
    late = ok & (np.abs(np.where(ok, t, 0.0)) >= LAST_CLOCK_S)
    damaged = int(np.count_nonzero(late))
    drop("time past any clock (damaged)", damaged)
    ok &= ~late
    idx = np.flatnonzero(ok)
    if not len(idx):
        what = (
            f"{records} position records, none with a fix and a time"
            if records
            else ("no position records")
        )
        raise InputError(f"{path}: not a usable track: {what} ({source})")
    jumps = list(time_jumps)
    keep = [int(idx[0])]
    back = same = 0
    for i in idx[1:].tolist():
        if t[i] > t[keep[-1]]:
            keep.append(i)
        elif t[i] == t[keep[-1]]:
            same += 1
        else:
            if back == 0:
                jumps.append(
                    f"time goes back {t[keep[-1]] - t[i]:.3f} s after t = "
                    f"{t[keep[-1]] - t[idx[0]]:.3f} s"
                )
            back += 1
    drop("time goes back", back)
    drop("same time as the fix before", same)
    k = np.array(keep, dtype=np.int64)
    tt = t[k] - t[k[0]]
    step = np.diff(tt)
    gaps: tuple[Gap, ...] = ()
    if len(step):
        limit = max(GAP_MIN_S, GAP_FACTOR * float(np.median(step)))
        gaps = tuple(Gap(float(tt[i]), float(step[i])) for i in np.flatnonzero(step > limit))
    return FlightLog(
        path=path,
        format=fmt,
        source=source,
        records=records,
        fixes=fixes,
        box_deg=(
            float(box_lat.min()),
            float(box_lat.max()),
            float(box_lon.min()),
            float(box_lon.max()),
        ),
        alt_range_m=(float(box_alt.min()), float(box_alt.max())),
        t_s=tt,
        lat_deg=lat[k],
        lon_deg=lon[k],
        alt_m=alt[k],
        start_utc=start_utc,
        dropped=dropped,
        gaps=gaps,
        time_jumps=tuple(jumps),
        t0_s=float(t[k[0]]),
        problem=f"damaged: {damaged} fix(es) at a time past any clock (2**32 s), left out"
        if damaged
        else "",
    )
