"""The log's messages as plain JSON-ready dicts or their JSON text (no I/O here).

:class:`RunMessages` yields ``(log_time_ns, topic, message)`` in time order as a run's samples
come in (:func:`run_messages`: a finished run's, in one go); the MCAP sink only encodes and
writes them. Positions are ENU metres in frame ``enu`` (origin: the area's
south-west corner on the ground); geodetic fixes are WGS84.
"""

from __future__ import annotations

import bisect
import functools
import json
from collections import deque
from collections.abc import Iterator, Mapping, Sequence
from dataclasses import dataclass
from typing import Any, Protocol

import numpy as np
from numpy.typing import NDArray

from flightsim.track import TrackBlock
from scenarios.coverage import coverage_disks
from scenarios.model import Scenario
from telemetry.geo import circle_xy, quaternion_enu
from telemetry.records import FlownOutage, LinkTrace
from telemetry.summary import Summary

#: A message: a JSON-ready dict, or its JSON text already encoded (UTF-8).
Message = dict[str, Any] | bytes

# Precision of the per-sample channels (the templates below and _dict_sample): decimal
# places 9 for latitude/longitude (0.1 mm), 3 for metres and m/s, 6 for radians and
# quaternions, 4 for SNR (dB) and outage seconds (an SNR step of 1e-4 dB moves a free-space
# crossing by under a centimetre at the coverage edge).
FRAME = "enu"
#: Colours (r, g, b, a) in the 3-D scene.
GREEN = (0.10, 0.75, 0.25, 1.0)
RED = (0.90, 0.15, 0.15, 1.0)
BLUE = (0.20, 0.45, 0.95, 1.0)
GREY = (0.55, 0.55, 0.55, 1.0)
COVER = (0.20, 0.75, 0.95, 0.8)


def ns(t_s: float) -> int:
    """Simulation seconds to integer nanoseconds (never negative)."""
    return max(0, int(round(t_s * 1e9)))


def stamp(t_ns: int) -> dict[str, int]:
    return {"sec": t_ns // 1_000_000_000, "nsec": t_ns % 1_000_000_000}


def _color(c: tuple[float, float, float, float]) -> dict[str, float]:
    return {"r": c[0], "g": c[1], "b": c[2], "a": c[3]}


def _vec(x: float, y: float, z: float) -> dict[str, float]:
    return {"x": float(x), "y": float(y), "z": float(z)}


IDENTITY = {"x": 0.0, "y": 0.0, "z": 0.0, "w": 1.0}


def _pose(x: float = 0.0, y: float = 0.0, z: float = 0.0) -> dict[str, Any]:
    return {"position": _vec(x, y, z), "orientation": dict(IDENTITY)}


def _line(
    points: NDArray[np.float64],
    color: Any,
    loop: bool = False,
    thickness: float = 4.0,
    colors: list[dict[str, float]] | None = None,
) -> dict[str, Any]:
    return {
        "type": 1 if loop else 0,
        "pose": _pose(),
        "thickness": thickness,
        "scale_invariant": True,
        # to the centimetre: shorter text, and float repr of a 2-decimal value is quick
        "points": [
            {"x": x, "y": y, "z": z} for x, y, z in np.round(points, 2).astype(float).tolist()
        ],
        "color": _color(color),
        "colors": colors or [],
        "indices": [],
    }


def _entity(t_ns: int, ident: str, **prims: list[dict[str, Any]]) -> dict[str, Any]:
    ent: dict[str, Any] = {
        "timestamp": stamp(t_ns),
        "frame_id": FRAME,
        "id": ident,
        "lifetime": {"sec": 0, "nsec": 0},
        "frame_locked": False,
        "metadata": [],
    }
    for key in ("arrows", "cubes", "spheres", "cylinders", "lines", "triangles", "texts", "models"):
        ent[key] = prims.get(key, [])
    return ent


def static_scene(
    t_ns: int, scenario: Scenario, waypoints_m: NDArray[np.float64], names: tuple[str, ...]
) -> Message:
    """Stations, their coverage circles at the flight altitude, the area and the plan."""
    h = scenario.uav.altitude_m
    disks = coverage_disks(scenario)
    cylinders, texts, circles = [], [], []
    for st, name, (cx, cy, r) in zip(scenario.stations, names, disks, strict=True):
        height = max(st.height_m, 1.0)
        cylinders.append(
            {
                "pose": _pose(st.x_m, st.y_m, height / 2.0),
                "size": _vec(30.0, 30.0, height),
                "bottom_scale": 1.0,
                "top_scale": 0.4,
                "color": _color(GREY),
            }
        )
        texts.append(
            {
                "pose": _pose(st.x_m, st.y_m, height + 25.0),
                "billboard": True,
                "font_size": 14.0,
                "scale_invariant": True,
                "color": _color((1.0, 1.0, 1.0, 1.0)),
                "text": name,
            }
        )
        if r > 0:
            xy = circle_xy(float(cx), float(cy), float(r))
            circles.append(
                _line(np.column_stack([xy, np.full(len(xy), h)]), COVER, loop=True, thickness=2.0)
            )
    w, hh = scenario.area.width_m, scenario.area.height_m
    area = np.array([[0, 0, 0], [w, 0, 0], [w, hh, 0], [0, hh, 0]], dtype=np.float64)
    entities = [
        _entity(t_ns, "stations", cylinders=cylinders, texts=texts),
        _entity(t_ns, "coverage", lines=circles),
        _entity(t_ns, "area", lines=[_line(area, GREY, loop=True, thickness=1.0)]),
    ]
    if len(waypoints_m):
        wp = np.column_stack([waypoints_m, np.full(len(waypoints_m), h)])
        entities.append(_entity(t_ns, "plan", lines=[_line(wp, BLUE, thickness=3.0)]))
    return {"deletions": [], "entities": entities}


def to_json(obj: Any) -> bytes:
    """Compact JSON (UTF-8) of a JSON-ready value; NaN or inf is a ValueError."""
    return json.dumps(obj, separators=(",", ":"), allow_nan=False).encode()


_POINT = b'{"x":%.2f,"y":%.2f,"z":%.2f}'


@functools.cache
def _flown_templates() -> tuple[bytes, dict[bool, bytes]]:
    """The ``/scene`` text of a flown-path piece as bytes %-templates, made once from the
    same dicts as every other scene message: the piece ``(sec, nsec, index, lines)`` and a
    line by link state ``(points,)``."""

    def holed(obj: Any, *subs: tuple[bytes, bytes]) -> bytes:
        text = to_json(obj).replace(b"%", b"%%")
        for old, new in subs:
            if text.count(old) != 1:
                raise RuntimeError(f"flown-scene template: {old!r} not found once")
            text = text.replace(old, new)
        return text

    hole = (b'"\\u0000hole"', b"%b")
    lines = {}
    for state, color in ((True, GREEN), (False, RED)):
        line = _line(np.empty((0, 3)), color)
        line["points"] = ["\x00hole"]
        lines[state] = holed(line, hole)
    entity = _entity(0, "\x00id", lines=["\x00hole"])  # type: ignore[list-item]
    piece = holed(
        {"deletions": [], "entities": [entity]},
        (b'"timestamp":{"sec":0,"nsec":0}', b'"timestamp":{"sec":%d,"nsec":%d}'),
        (b'"\\u0000id"', b'"flown/%05d"'),
        hole,
    )
    return piece, lines


def flown_scene(
    t_ns: int, index: int, pos: NDArray[np.float64], connected: NDArray[np.bool_]
) -> Message:
    """One piece of the flown path (entity ``flown/<index>``): one solid line per run of equal
    link state, green where connected and red in outage (points to the centimetre; samples
    with a non-finite position are left out). Formatted from templates: a piece per simulated
    second is most of ``/scene``."""
    path = _FlownPath()
    path.extend(pos, connected)
    return path.piece(t_ns, index, 0, len(connected))


class _FlownPath:
    """The flown path's point texts and link-state runs, formatted as the samples come in, so
    that each second's piece is a few joins (a piece at a time cost ~70 us of numpy calls)."""

    def __init__(self) -> None:
        self._n = 0  # samples seen
        self._sample: list[int] = []  # sample index of each kept point
        self._points: list[bytes] = []
        self._connected: list[bool] = []
        self._run_starts: list[int] = []  # kept points where the link state changes

    def extend(self, pos: NDArray[np.float64], connected: NDArray[np.bool_]) -> None:
        """Add the next samples."""
        p = np.asarray(pos, dtype=np.float64).reshape(-1, 3)
        c = np.asarray(connected, dtype=np.bool_)
        keep = np.all(np.isfinite(p), axis=1)
        p, c = p[keep], c[keep]
        base = len(self._points)
        self._sample += (np.flatnonzero(keep) + self._n).tolist()
        self._n += len(keep)
        self._points += map(_POINT.__mod__, zip(*p.T.tolist(), strict=True))
        state = c.tolist()
        if self._connected and state and state[0] != self._connected[-1]:
            self._run_starts.append(base)
        self._run_starts += (np.flatnonzero(c[1:] != c[:-1]) + 1 + base).tolist()
        self._connected += state

    def piece(self, t_ns: int, index: int, start: int, stop: int) -> bytes:
        """The ``/scene`` text of samples ``start:stop`` as piece ``index`` at ``t_ns``."""
        template, line = _flown_templates()
        a = bisect.bisect_left(self._sample, start)
        b = bisect.bisect_left(self._sample, stop)
        lines = []
        if b > a:
            i = bisect.bisect_right(self._run_starts, a)
            j = bisect.bisect_left(self._run_starts, b)
            bounds = [a, *self._run_starts[i:j], b]
            for lo, hi in zip(bounds[:-1], bounds[1:], strict=True):
                # each run ends on the next run's first point, so the pieces join
                points = b",".join(self._points[lo : min(hi + 1, b)])
                lines.append(line[self._connected[lo]] % points)
        sec, nsec = divmod(t_ns, 1_000_000_000)
        return template % (sec, nsec, index, b",".join(lines))


class SampleLink(Protocol):
    """The per-sample link arrays the messages need, for some rows of a track, and the outages
    known with them: a :class:`~telemetry.records.LinkTrace` (all of them) or a
    :class:`~telemetry.link.LinkRows` (some, and the outages that ended by the newest sample
    fed to the meter)."""

    @property
    def outages(self) -> Sequence[FlownOutage]: ...

    @property
    def snr_db(self) -> NDArray[np.float64]: ...
    @property
    def best_station(self) -> NDArray[np.int64]: ...
    @property
    def best_snr_db(self) -> NDArray[np.float64]: ...
    @property
    def serving_station(self) -> NDArray[np.int64]: ...
    @property
    def connected(self) -> NDArray[np.bool_]: ...
    @property
    def outage_s(self) -> NDArray[np.float64]: ...
    @property
    def s_m(self) -> NDArray[np.float64]: ...


def run_messages(
    scenario: Scenario,
    plan_json: Mapping[str, Any],
    track: TrackBlock,
    trace: LinkTrace,
    summary: Summary | None,
    fix_every: int = 1,
) -> Iterator[tuple[int, str, Message]]:
    """Every message of a finished run's log (see :class:`RunMessages`), in one go."""
    stream = RunMessages(scenario, plan_json, trace.station_names, trace.min_snr_db, fix_every)
    yield from stream.rows(track, trace, last=True)
    yield from stream.end(summary)


class RunMessages:
    """The log's messages of a run, made as its samples come in, ordered by log time (ties:
    the order listed here).

    Per sample: ``/uav/pose`` (true pose, ENU), ``/link/snr`` and ``/link/state``;
    ``/uav/fix`` (the true position, geodetic, for Foxglove's Map panel) on every
    ``fix_every``-th sample and the last (a GNSS-like rate). Per simulated second: a piece
    of the flown path on ``/scene``. At each outage's end: ``/link/outage``. First ``/plan``
    and the static ``/scene``; last ``/summary`` (when given).

    :meth:`rows` takes the next samples (their track and link rows, with the outages that
    became known with them); :meth:`end` closes the run. Fed in any blocks, the messages are
    the same, in the same order.
    """

    def __init__(
        self,
        scenario: Scenario,
        plan_json: Mapping[str, Any],
        names: tuple[str, ...],
        min_snr_db: float,
        fix_every: int = 1,
    ) -> None:
        if fix_every < 1:
            raise ValueError(f"fix_every must be >= 1, got {fix_every}")
        self._scenario = scenario
        self._plan = plan_json
        self._names = names
        self._min_snr_db = float(min_snr_db)
        self._fix_every = fix_every
        self._limit = float(plan_json.get("max_disconnect_s", np.inf))
        self._pending: deque[FlownOutage] = deque()  # known, not yet logged
        self._flown = _FlownPath()
        self._n = 0  # samples logged
        self._piece = 0
        self._piece_start = 0
        self._second = 0
        self._t0: int | None = None
        self._last_ns = 0
        self._ended = False

    def rows(
        self,
        track: TrackBlock,
        link: SampleLink,
        last: bool = False,
    ) -> Iterator[tuple[int, str, Message]]:
        """The messages of the next samples: ``track`` and ``link`` hold their rows (the same
        number) and ``link.outages`` the outages known now; ``last``: these rows end the
        track."""
        if self._ended:
            raise RuntimeError("RunMessages: rows after end")
        self._pending.extend(link.outages)
        t = track.t_s
        m = len(t)
        if self._t0 is None:
            if not m:
                return
            self._t0 = ns(float(t[0]))
            self._second = int(t[0])
            waypoints = np.asarray(self._plan.get("waypoints_m", []), dtype=np.float64)
            yield self._t0, "/plan", dict(self._plan)
            yield (
                self._t0,
                "/scene",
                static_scene(self._t0, self._scenario, waypoints.reshape(-1, 2), self._names),
            )
        if not m:
            return
        n0 = self._n
        quat = quaternion_enu(track.attitude_rad)
        self._flown.extend(track.pos_enu_m, link.connected)
        pending, limit, flown = self._pending, self._limit, self._flown
        seconds = t.astype(np.int64).tolist()  # whole seconds: the piece a sample falls in
        # Per-sample messages are the bulk of a log: they are formatted column-wise up front,
        # one bytes %-template a message (several times faster than json.dumps of nested
        # dicts; the schema tests parse every one), at the fixed precision noted at the top. A
        # sample holding a non-finite value falls back to the dict form, which writes null
        # for it.
        t_ns_all = np.maximum(np.round(t * 1e9), 0).astype(np.int64).tolist()  # ns() of each
        every = self._fix_every
        fix_rows = [r for r in range(m) if (n0 + r) % every == 0 or (last and r == m - 1)]
        texts = _sample_texts(track, link, self._names, self._min_snr_db, quat, t_ns_all, fix_rows)
        fix_at, finite, pose, snr, state = (
            texts.fix,
            texts.finite,
            texts.pose,
            texts.snr,
            texts.state,
        )
        next_end = ns(pending[0].end_s) if pending else None
        second, piece, piece_start = self._second, self._piece, self._piece_start
        for r, t_ns in enumerate(t_ns_all):
            while next_end is not None and next_end < t_ns:
                yield _outage(next_end, pending.popleft(), limit)
                next_end = ns(pending[0].end_s) if pending else None
            fix = fix_at.get(r)
            if finite[r]:
                if fix is not None:
                    yield t_ns, "/uav/fix", fix
                yield t_ns, "/uav/pose", pose[r]
                yield t_ns, "/link/snr", snr[r]
                yield t_ns, "/link/state", state[r]
            else:
                yield from _dict_sample(
                    t_ns, r, track, link, self._names, self._min_snr_db, quat, fix is not None
                )
            # the flown path grows in the 3-D scene one simulated second at a time
            sec = seconds[r]
            if sec != second or (last and r == m - 1):
                yield t_ns, "/scene", flown.piece(t_ns, piece, piece_start, n0 + r + 1)
                piece += 1
                piece_start = n0 + r
                second = sec
        self._second, self._piece, self._piece_start = second, piece, piece_start
        self._n = n0 + m
        self._last_ns = t_ns_all[-1]

    def end(self, summary: Summary | None) -> Iterator[tuple[int, str, Message]]:
        """The outages still to log, then ``/summary`` (when given) at the last sample."""
        self._ended = True
        while self._pending:
            o = self._pending.popleft()
            yield _outage(ns(o.end_s), o, self._limit)
        if summary is not None:
            yield self._last_ns, "/summary", summary.to_json()


@dataclass(frozen=True)
class _SampleTexts:
    """The per-sample messages' JSON text: ``pose``, ``snr`` and ``state`` for every sample,
    ``fix`` for the ``/uav/fix`` samples; ``finite[i]``: sample ``i`` holds no NaN or inf (only
    those texts are valid JSON)."""

    pose: list[bytes]
    snr: list[bytes]
    state: list[bytes]
    fix: dict[int, bytes]
    finite: list[bool]


_STAMP = b'{"timestamp":{"sec":%d,"nsec":%d},'
_FIX = (
    _STAMP
    + b'"frame_id":"uav","latitude":%.9f,"longitude":%.9f,"altitude":%.3f,'
    + b'"position_covariance":['
    + b",".join([b"0.0"] * 9)
    + b'],"position_covariance_type":0,"heading":%.6f,"velocity":{"x":%.3f,"y":%.3f,"z":%.3f}}'
)
_POSE = (
    _STAMP
    + b'"frame_id":"'
    + FRAME.encode()
    + b'","pose":{"position":{"x":%.3f,"y":%.3f,"z":%.3f},'
    + b'"orientation":{"x":%.6f,"y":%.6f,"z":%.6f,"w":%.6f}}}'
)
_STATE = (
    _STAMP + b'"connected":%b,"serving_station":%d,"serving_name":%b,"outage_s":%.4f,"s_m":%.3f}'
)


def _sample_texts(
    track: TrackBlock,
    trace: SampleLink,
    station_names: tuple[str, ...],
    min_snr_db: float,
    quat: NDArray[np.float64],
    t_ns: list[int],
    fix_rows: list[int],
) -> _SampleTexts:
    """Format every sample's messages, one column list per value (one ``tolist`` each)."""
    n = len(t_ns)
    numeric = [
        track.pos_enu_m,
        track.vel_enu_mps,
        quat,
        track.lat_deg[:, None],
        track.lon_deg[:, None],
        track.alt_m[:, None],
        track.attitude_rad[:, 2:3],
        trace.snr_db,
        trace.best_snr_db[:, None],
        trace.outage_s[:, None],
        trace.s_m[:, None],
    ]
    finite = np.ones(n, dtype=np.bool_)
    for a in numeric:
        if a.shape[1]:
            finite &= np.all(np.isfinite(a), axis=1)
    sec = [v // 1_000_000_000 for v in t_ns]
    nsec = [v % 1_000_000_000 for v in t_ns]
    pose = list(
        map(
            _POSE.__mod__,
            zip(sec, nsec, *track.pos_enu_m.T.tolist(), *quat.T.tolist(), strict=True),
        )
    )

    snr_template = (
        _STAMP
        + b'"snr_db":['
        + b",".join([b"%.4f"] * trace.snr_db.shape[1])
        + b'],"best_snr_db":%b,"best_station":%d,"min_snr_db":'
        + repr(float(min_snr_db)).encode()
        + b"}"
    )
    station = trace.best_station.tolist()
    best = [
        b"%.4f" % v if k >= 0 else b"null"
        for v, k in zip(trace.best_snr_db.tolist(), station, strict=True)
    ]
    snr = list(
        map(
            snr_template.__mod__,
            zip(sec, nsec, *trace.snr_db.T.tolist(), best, station, strict=True),
        )
    )

    names = [json.dumps(nm).encode() for nm in station_names]
    connected = trace.connected.tolist()
    serving = trace.serving_station.tolist()
    state = list(
        map(
            _STATE.__mod__,
            zip(
                sec,
                nsec,
                [b"true" if c else b"false" for c in connected],
                serving,
                [names[k] if k >= 0 else b'""' for k in serving],
                trace.outage_s.tolist(),
                trace.s_m.tolist(),
                strict=True,
            ),
        )
    )

    rows = np.asarray(fix_rows, dtype=np.intp)
    fix_values = zip(
        [sec[i] for i in fix_rows],
        [nsec[i] for i in fix_rows],
        track.lat_deg[rows].tolist(),
        track.lon_deg[rows].tolist(),
        track.alt_m[rows].tolist(),
        track.attitude_rad[rows, 2].tolist(),
        *track.vel_enu_mps[rows].T.tolist(),
        strict=True,
    )
    fix = dict(zip(fix_rows, map(_FIX.__mod__, fix_values), strict=True))
    return _SampleTexts(pose=pose, snr=snr, state=state, fix=fix, finite=finite.tolist())


def _dict_sample(
    t_ns: int,
    i: int,
    track: TrackBlock,
    trace: SampleLink,
    station_names: tuple[str, ...],
    min_snr_db: float,
    quat: NDArray[np.float64],
    fix: bool = True,
) -> Iterator[tuple[int, str, Message]]:
    """Sample ``i``'s messages as :func:`_sample_texts` formats them, as dicts, rounded alike
    (non-finite values become null)."""
    st = stamp(t_ns)

    def num(v: float, digits: int) -> float | None:
        return round(float(v), digits) if np.isfinite(v) else None

    def vec(v: NDArray[np.float64], digits: int) -> dict[str, float | None]:
        return {"x": num(v[0], digits), "y": num(v[1], digits), "z": num(v[2], digits)}

    if fix:
        yield (
            t_ns,
            "/uav/fix",
            {
                "timestamp": st,
                "frame_id": "uav",
                "latitude": num(track.lat_deg[i], 9),
                "longitude": num(track.lon_deg[i], 9),
                "altitude": num(track.alt_m[i], 3),
                "position_covariance": [0.0] * 9,
                "position_covariance_type": 0,
                "heading": num(track.attitude_rad[i, 2], 6),
                "velocity": vec(track.vel_enu_mps[i], 3),
            },
        )
    q = quat[i]
    yield (
        t_ns,
        "/uav/pose",
        {
            "timestamp": st,
            "frame_id": FRAME,
            "pose": {
                "position": vec(track.pos_enu_m[i], 3),
                "orientation": {
                    "x": num(q[0], 6),
                    "y": num(q[1], 6),
                    "z": num(q[2], 6),
                    "w": num(q[3], 6),
                },
            },
        },
    )
    best = int(trace.best_station[i])
    yield (
        t_ns,
        "/link/snr",
        {
            "timestamp": st,
            "snr_db": [num(x, 4) for x in trace.snr_db[i]],
            "best_snr_db": num(trace.best_snr_db[i], 4) if best >= 0 else None,
            "best_station": best,
            "min_snr_db": min_snr_db,
        },
    )
    conn = bool(trace.connected[i])
    serving = int(trace.serving_station[i])
    yield (
        t_ns,
        "/link/state",
        {
            "timestamp": st,
            "connected": conn,
            "serving_station": serving,
            "serving_name": station_names[serving] if serving >= 0 else "",
            "outage_s": num(trace.outage_s[i], 4),
            "s_m": num(trace.s_m[i], 3),
        },
    )


def _outage(t_ns: int, o: FlownOutage, limit: float) -> tuple[int, str, Message]:
    return (
        t_ns,
        "/link/outage",
        {
            "timestamp": stamp(t_ns),
            "start": stamp(ns(o.start_s)),
            "end": stamp(ns(o.end_s)),
            **o.to_json(limit),
        },
    )
