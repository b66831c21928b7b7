"""The log's messages, made as a run's samples come in (no I/O here).

:class:`RunMessages` yields ``(log_time_ns, topic, message)`` in time order; the MCAP sink
(:mod:`telemetry.mcap_log`) only writes them. A message is either one of the Foxglove SDK's
typed messages (``foxglove.messages``: written as protobuf with the SDK's own schema) or the
JSON text (UTF-8 bytes) of a project channel described in :mod:`telemetry.schemas`. This
module and :mod:`telemetry.mcap_log` are the Foxglove seam.

Times: a message's log time is the mission epoch (``[mission] start_time``) plus the
simulation time; the Foxglove messages carry the same time as their ``timestamp``, the
per-sample project messages the simulation time itself as ``t_s``. Positions are ENU metres in
frame ``enu`` (origin: the area's south-west corner on the ground); geodetic fixes are WGS84.

One encoder a message: the per-sample JSON channels are formatted a column at a time
(:func:`json_rows`: a value that is not finite is left out of its message, as the schemas
allow), the rare ones (``/plan``, ``/summary``, ``/link/outage``) with :func:`to_json`.
"""

from __future__ import annotations

import json
import re
from collections import deque
from collections.abc import Iterator, Mapping, Sequence
from datetime import datetime
from typing import Any, Protocol

import foxglove.messages as fm
import numpy as np
from numpy.typing import NDArray

from flightsim.track import TrackBlock
from scenarios.coverage import coverage_disks
from scenarios.model import Scenario
from telemetry.geo import circle_xy, geodetic, quaternion_enu
from telemetry.records import FlownOutage
from telemetry.schemas import NULLABLE_SUMMARY
from telemetry.summary import Summary

#: A message: an SDK typed message, or a project channel's JSON text.
Message = Any

FRAME = "enu"
UAV_FRAME = "uav"
#: Colours (r, g, b, a), shared with the rerun recording.
GREEN = (0.10, 0.75, 0.25, 1.0)
RED = (0.90, 0.15, 0.15, 1.0)
BLUE = (0.20, 0.45, 0.95, 1.0)
GREY = (0.55, 0.55, 0.55, 1.0)
COVER = (0.20, 0.75, 0.95, 0.8)
WHITE = (1.0, 1.0, 1.0, 1.0)

#: The UAV's marker in the 3-D scene: an arrow along the body's x axis (m).
UAV_LENGTH_M = 30.0
#: The flown path on ``/scene/flown`` keeps a point a second of flight (and every change of
#: link state); past this many points, every second point of those is dropped, and so on.
FLOWN_MAX_POINTS = 150


def ns(t_s: float) -> int:
    """Simulation seconds to integer nanoseconds (never negative)."""
    return max(0, int(round(t_s * 1e9)))


def epoch_ns(start_time: str) -> int:
    """The mission epoch (an RFC 3339 UTC time, checked by the scenario reader) in ns since
    the Unix epoch."""
    m = re.fullmatch(r"(\d{4}-\d{2}-\d{2})[Tt ](\d{2}:\d{2}:\d{2})(?:\.(\d+))?.*", start_time)
    if m is None:
        raise ValueError(f"not an RFC 3339 time: {start_time!r}")
    whole = datetime.fromisoformat(f"{m[1]}T{m[2]}+00:00").timestamp()
    return int(whole) * 1_000_000_000 + int((m[3] or "0")[:9].ljust(9, "0"))


def to_json(obj: Any) -> bytes:
    """Compact JSON (UTF-8) of a JSON-ready value; NaN or inf is a ValueError."""
    return json.dumps(obj, separators=(",", ":"), allow_nan=False).encode()


def stamp(t_ns: int) -> dict[str, int]:
    return {"sec": t_ns // 1_000_000_000, "nsec": t_ns % 1_000_000_000}


# -- the project channels' JSON ------------------------------------------------------------------


def column(values: NDArray[np.float64], spec: bytes) -> list[bytes | None]:
    """Each value formatted with ``spec`` (``b"%.3f"``); ``None`` (left out) where it is not
    finite."""
    v = np.asarray(values, dtype=np.float64)
    out: list[bytes | None] = list(map(spec.__mod__, v.tolist()))
    bad = np.flatnonzero(~np.isfinite(v)).tolist()
    for i in bad:
        out[i] = None
    return out


def json_rows(fields: Sequence[tuple[str, Sequence[bytes | None]]]) -> list[bytes]:
    """Row ``i``'s JSON object from every field's ``i``-th JSON value text (``None``: the
    field is left out of that row)."""
    keys = [json.dumps(k).encode() + b":" for k, _ in fields]
    out = []
    for values in zip(*(v for _, v in fields), strict=True):
        out.append(
            b"{"
            + b",".join([k + v for k, v in zip(keys, values, strict=True) if v is not None])
            + b"}"
        )
    return out


def plan_message(plan_json: Mapping[str, Any]) -> dict[str, Any]:
    """``plan.json``'s object as ``/plan`` carries it (:data:`telemetry.schemas.PLAN`):
    waypoints as ``{x_m, y_m}``, stats as name/JSON rows, missing figures left out."""
    out = {k: v for k, v in plan_json.items() if v is not None and k not in ("waypoints_m",)}
    out["waypoints"] = [{"x_m": x, "y_m": y} for x, y in plan_json.get("waypoints_m", [])]
    out["stats"] = [
        {"name": str(k), "value_json": json.dumps(v, allow_nan=False)}
        for k, v in dict(plan_json.get("stats", {})).items()
    ]
    return out


def plan_json_from_message(msg: Any) -> Any:
    """:func:`plan_message` undone (also reads the older ``/plan``, which was ``plan.json``'s
    object); a value of the wrong shape is handed on for ``Plan.from_json`` to name."""
    if not isinstance(msg, dict) or "waypoints" not in msg:
        return msg
    out = {k: v for k, v in msg.items() if k != "waypoints"}
    wps = msg["waypoints"]
    if isinstance(wps, list) and all(isinstance(w, dict) for w in wps):
        out["waypoints_m"] = [[w.get("x_m"), w.get("y_m")] for w in wps]
    else:
        out["waypoints_m"] = wps
    stats = msg.get("stats", [])
    if isinstance(stats, list):
        try:
            out["stats"] = {str(s["name"]): json.loads(s["value_json"]) for s in stats}
        except (KeyError, TypeError, ValueError):
            out["stats"] = stats
    for key in ("length_m", "longest_outage_m"):
        out.setdefault(key, None)
    return out


def summary_message(summary: Summary) -> dict[str, Any]:
    return {k: v for k, v in summary.to_json().items() if v is not None}


def summary_json_from_message(msg: Any) -> Any:
    if isinstance(msg, dict):
        return {k: None for k in NULLABLE_SUMMARY} | msg
    return msg


# -- Foxglove messages ---------------------------------------------------------------------------


def _color(c: tuple[float, float, float, float]) -> fm.Color:
    return fm.Color(r=c[0], g=c[1], b=c[2], a=c[3])


def _pose(x: float = 0.0, y: float = 0.0, z: float = 0.0) -> fm.Pose:
    return fm.Pose(
        position=fm.Vector3(x=float(x), y=float(y), z=float(z)),
        orientation=fm.Quaternion(x=0.0, y=0.0, z=0.0, w=1.0),
    )


def _timestamp(t_ns: int) -> fm.Timestamp:
    return fm.Timestamp(t_ns // 1_000_000_000, t_ns % 1_000_000_000)


def _line(
    points: NDArray[np.float64], color: Any, loop: bool = False, thickness: float = 4.0
) -> fm.LinePrimitive:
    """A line through ``points`` ``(N, 3)`` (to the centimetre)."""
    pts = [fm.Point3(x=x, y=y, z=z) for x, y, z in np.round(points, 2).tolist()]
    return _line_of(pts, color, loop, thickness)


def _line_of(
    points: list[fm.Point3], color: Any, loop: bool = False, thickness: float = 4.0
) -> fm.LinePrimitive:
    return fm.LinePrimitive(
        type=fm.LinePrimitiveLineType.LineLoop if loop else fm.LinePrimitiveLineType.LineStrip,
        pose=_pose(),
        thickness=thickness,
        scale_invariant=True,
        points=points,
        color=_color(color),
    )


def _entity(t_ns: int, ident: str, frame: str = FRAME, **prims: Any) -> fm.SceneEntity:
    return fm.SceneEntity(
        timestamp=_timestamp(t_ns),
        frame_id=frame,
        id=ident,
        frame_locked=frame != FRAME,
        **prims,
    )


def static_scene(
    t_ns: int, scenario: Scenario, waypoints_m: NDArray[np.float64], names: tuple[str, ...]
) -> fm.SceneUpdate:
    """``/scene/static``: stations, their coverage circles at the flight altitude, the area,
    the plan and its start and finish."""
    h = scenario.uav.altitude_m
    cylinders, texts, circles = [], [], []
    for st, name, (cx, cy, r) in zip(
        scenario.stations, names, coverage_disks(scenario), strict=True
    ):
        height = max(st.height_m, 1.0)
        cylinders.append(
            fm.CylinderPrimitive(
                pose=_pose(st.x_m, st.y_m, height / 2.0),
                size=fm.Vector3(x=30.0, y=30.0, z=height),
                bottom_scale=1.0,
                top_scale=0.4,
                color=_color(GREY),
            )
        )
        texts.append(_text(st.x_m, st.y_m, height + 25.0, name))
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
    ends, labels = [], []
    for label, (x, y), color in (
        ("start", scenario.mission.start_m, GREEN),
        ("finish", scenario.mission.finish_m, RED),
    ):
        size = fm.Vector3(x=25.0, y=25.0, z=25.0)
        ends.append(fm.SpherePrimitive(pose=_pose(x, y, h), size=size, color=_color(color)))
        labels.append(_text(x, y, h + 30.0, label))
    entities.append(_entity(t_ns, "start-finish", spheres=ends, texts=labels))
    if len(waypoints_m):
        wp = np.column_stack([waypoints_m, np.full(len(waypoints_m), h)])
        entities.append(_entity(t_ns, "plan", lines=[_line(wp, BLUE, thickness=3.0)]))
    return fm.SceneUpdate(entities=entities)


def _text(x: float, y: float, z: float, text: str) -> fm.TextPrimitive:
    return fm.TextPrimitive(
        pose=_pose(x, y, z),
        billboard=True,
        font_size=14.0,
        scale_invariant=True,
        color=_color(WHITE),
        text=text,
    )


def uav_scene(t_ns: int, connected: bool) -> fm.SceneUpdate:
    """``/scene/uav``: the UAV, an arrow :data:`UAV_LENGTH_M` long along the body's x axis
    with a wing across it, in frame ``uav`` (it moves with ``/tf``), green when connected and
    red in an outage."""
    color = _color(GREEN if connected else RED)
    shaft = UAV_LENGTH_M * 0.7
    arrow = fm.ArrowPrimitive(
        pose=_pose(-UAV_LENGTH_M / 2.0),
        shaft_length=shaft,
        shaft_diameter=3.0,
        head_length=UAV_LENGTH_M - shaft,
        head_diameter=7.0,
        color=color,
    )
    wing = fm.CubePrimitive(
        pose=_pose(1.0), size=fm.Vector3(x=4.0, y=UAV_LENGTH_M * 0.8, z=0.8), color=color
    )
    return fm.SceneUpdate(entities=[_entity(t_ns, "uav", UAV_FRAME, arrows=[arrow], cubes=[wing])])


class FlownPath:
    """The flown path so far, for ``/scene/flown``: each message is one entity ``flown``
    holding the whole path (a solid line per run of equal link state, green connected, red
    in outage), decimated to a point a second of flight plus every change of link state and
    the newest sample, at most about :data:`FLOWN_MAX_POINTS` points (a long flight keeps
    every 2nd, 4th, ... of its seconds). Samples without a finite position are left out."""

    def __init__(self, output_hz: float) -> None:
        self._per_point = max(1, int(round(output_hz)))  # samples a second
        self._pos: list[NDArray[np.float64]] = []
        self._conn: list[NDArray[np.bool_]] = []
        self._index: list[NDArray[np.int64]] = []  # each kept sample's index in the track
        self._n = 0
        self._point3: dict[int, fm.Point3] = {}  # made once a kept point

    def extend(self, pos: NDArray[np.float64], connected: NDArray[np.bool_]) -> None:
        p = np.asarray(pos, dtype=np.float64).reshape(-1, 3)
        keep = np.all(np.isfinite(p), axis=1)
        self._index.append(np.flatnonzero(keep) + self._n)
        self._n += len(p)
        self._pos.append(p[keep])
        self._conn.append(np.asarray(connected, dtype=np.bool_)[keep])

    def _arrays(self) -> tuple[NDArray[np.float64], NDArray[np.bool_], NDArray[np.int64]]:
        if len(self._pos) > 1:
            self._pos = [np.concatenate(self._pos)]
            self._conn = [np.concatenate(self._conn)]
            self._index = [np.concatenate(self._index)]
        if not self._pos:
            return np.zeros((0, 3)), np.zeros(0, dtype=np.bool_), np.zeros(0, dtype=np.int64)
        return self._pos[0], self._conn[0], self._index[0]

    def kept(self, upto: int | None = None) -> NDArray[np.intp]:
        """Which finite samples of the first ``upto`` samples (all) the path keeps
        (positions in the finite samples)."""
        _, conn, index = self._arrays()
        n = len(conn) if upto is None else int(np.searchsorted(index, upto))
        if n == 0:
            return np.zeros(0, dtype=np.intp)
        step = self._per_point
        while n / step > FLOWN_MAX_POINTS:
            step *= 2
        c = conn[:n]
        changes = np.flatnonzero(c[1:] != c[:-1])
        return np.union1d(
            np.arange(0, n, step), np.concatenate([changes, changes + 1, [n - 1]])
        ).astype(np.intp)

    def points(self, upto: int | None = None) -> tuple[NDArray[np.float64], NDArray[np.bool_]]:
        """The kept points of the first ``upto`` samples (all) and their link state."""
        pos, conn, _ = self._arrays()
        idx = self.kept(upto)
        return pos[idx], conn[idx]

    def scene(self, t_ns: int, upto: int | None = None) -> fm.SceneUpdate:
        """The entity ``flown``: the path of the first ``upto`` samples (all)."""
        pos, conn, _ = self._arrays()
        idx = self.kept(upto).tolist()
        cache = self._point3
        for j in idx:
            if j not in cache:
                x, y, z = np.round(pos[j], 2).tolist()
                cache[j] = fm.Point3(x=x, y=y, z=z)
        state = conn[idx].tolist()
        lines = []
        bounds = [0, *[i for i in range(1, len(idx)) if state[i] != state[i - 1]], len(idx)]
        for lo, hi in zip(bounds[:-1], bounds[1:], strict=True):
            if hi > lo:  # each run ends on the next run's first point, so the runs join
                points = [cache[j] for j in idx[lo : hi + 1]]
                lines.append(_line_of(points, GREEN if state[lo] else RED))
        return fm.SceneUpdate(entities=[_entity(t_ns, "flown", lines=lines)])


def geojson_layer(
    scenario: Scenario,
    waypoints_m: NDArray[np.float64],
    names: tuple[str, ...],
    flown: FlownPath | None = None,
) -> fm.GeoJson:
    """``/map``: coverage circles, stations, the plan and (at the end) the flown path by link
    state, WGS84, for the Map panel."""
    area, h = scenario.area, scenario.uav.altitude_m

    def lonlat(xy: NDArray[np.float64], z: float = 0.0) -> list[list[float]]:
        p = np.column_stack([xy, np.full(len(xy), z)])
        lat, lon, _ = geodetic(area, p)
        return [[round(a, 8), round(b, 8)] for a, b in zip(lon.tolist(), lat.tolist(), strict=True)]

    feats: list[dict[str, Any]] = []

    def feature(kind: str, coords: Any, name: str, color: tuple[float, ...]) -> None:
        rgb = "#" + "".join(f"{int(255 * c):02x}" for c in color[:3])
        feats.append(
            {
                "type": "Feature",
                "geometry": {"type": kind, "coordinates": coords},
                "properties": {"name": name, "style": {"color": rgb, "weight": 3}},
            }
        )

    for st, name, (cx, cy, r) in zip(
        scenario.stations, names, coverage_disks(scenario), strict=True
    ):
        feature("Point", lonlat(np.array([[st.x_m, st.y_m]]))[0], name, GREY)
        if r > 0:
            ring = lonlat(circle_xy(float(cx), float(cy), float(r)), h)
            feature("Polygon", [ring + ring[:1]], f"{name} coverage at {h:g} m", COVER)
    if len(waypoints_m):
        feature("LineString", lonlat(np.asarray(waypoints_m), h), "plan", BLUE)
    if flown is not None:
        pos, conn = flown.points()
        if len(pos):
            bounds = [0, *(np.flatnonzero(conn[1:] != conn[:-1]) + 1).tolist(), len(pos)]
            for lo, hi in zip(bounds[:-1], bounds[1:], strict=True):
                seg = pos[lo : min(hi + 1, len(pos))]
                if len(seg) >= 2:
                    feature(
                        "LineString",
                        lonlat(seg[:, :2], h),
                        "flown, connected" if conn[lo] else "flown, outage",
                        GREEN if conn[lo] else RED,
                    )
    return fm.GeoJson(geojson=json.dumps({"type": "FeatureCollection", "features": feats}))


def event(t_ns: int, level: str, text: str) -> fm.Log:
    """An ``/events`` line (``level``: info, warning or error)."""
    levels = {"info": fm.LogLevel.Info, "warning": fm.LogLevel.Warning, "error": fm.LogLevel.Error}
    return fm.Log(timestamp=_timestamp(t_ns), level=levels[level], message=text, name="tether")


# -- a run's messages ----------------------------------------------------------------------------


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


class RunMessages:
    """The log's messages of a run, made as its samples come in, ordered by log time (ties:
    the order listed here).

    First: ``/plan``, ``/scene/static``, ``/map`` (without the flown path) and ``/events``
    (the flight's start). Per sample: ``/uav/pose`` (true pose, ENU), ``/tf`` (``enu`` ->
    ``uav``), ``/link/snr``, ``/link/state``; ``/uav/fix`` (the true position, geodetic) and
    ``/flight/state`` on every ``fix_every``-th sample and the last. ``/scene/uav`` at the
    first sample and whenever the link state changes; ``/events`` at an outage's start, at
    the sample where it passes ``tau_max`` and at its end (with ``/link/outage``), and at a
    handover. Per simulated second: ``/scene/flown``, the whole path so far. Last: ``/map``
    with the flown path, ``/summary`` and the verdict on ``/events``.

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
        epoch: int = 0,
    ) -> None:
        if fix_every < 1:
            raise ValueError(f"fix_every must be >= 1, got {fix_every}")
        self._scenario = scenario
        self._plan = plan_json
        self._waypoints = np.asarray(plan_json.get("waypoints_m", []), dtype=np.float64).reshape(
            -1, 2
        )
        self._names = names
        self._min_snr = b"%r" % float(min_snr_db)
        self._fix_every = fix_every
        self._epoch = int(epoch)
        self._limit = float(plan_json.get("max_disconnect_s", np.inf))
        self._pending: deque[FlownOutage] = deque()  # known, not yet logged
        self._flown = FlownPath(scenario.flight.output_hz)
        self._n = 0  # samples logged
        self._second: int | None = None
        self._started = False
        self._last_ns = self._epoch
        self._conn: bool | None = None  # the link state of the newest sample
        self._serving = -1
        self._over = False  # the current outage has passed the limit
        self._ended = False

    def rows(
        self, track: TrackBlock, link: SampleLink, last: bool = False
    ) -> Iterator[tuple[int, str, Message]]:
        """The messages of the next samples: ``track`` and ``link`` hold their rows (the same
        number) and ``link.outages`` the outages known now; ``last``: these rows end the
        track."""
        if self._ended:
            raise RuntimeError("RunMessages: rows after end")
        self._pending.extend(link.outages)
        m = track.n
        if not m:
            return
        epoch = self._epoch
        t_ns = (np.maximum(np.round(track.t_s * 1e9), 0).astype(np.int64) + epoch).tolist()
        if not self._started:
            self._started = True
            t0 = t_ns[0]
            self._second = int(track.t_s[0])
            yield t0, "/plan", to_json(plan_message(self._plan))
            yield (
                t0,
                "/scene/static",
                static_scene(t0, self._scenario, self._waypoints, self._names),
            )
            yield t0, "/map", geojson_layer(self._scenario, self._waypoints, self._names)
            yield t0, "/events", event(t0, "info", "flight started")
        n0 = self._n
        self._flown.extend(track.pos_enu_m, link.connected)
        every = self._fix_every
        fix_rows = [r for r in range(m) if (n0 + r) % every == 0 or (last and r == m - 1)]
        snr, state, flight_texts = self._json(track, link, t_ns, fix_rows)
        flight = dict(zip(fix_rows, flight_texts, strict=True))
        poses = self._poses(track, t_ns)
        fixes = dict(self._fixes(track, t_ns, fix_rows))
        pending, limit = self._pending, self._limit
        names = self._names
        connected = link.connected.tolist()
        serving = link.serving_station.tolist()
        outage_s = link.outage_s.tolist()
        seconds = track.t_s.astype(np.int64).tolist()
        for r, t in enumerate(t_ns):
            while pending and ns(pending[0].end_s) + epoch < t:
                yield from self._outage(pending.popleft())
            pose, tf = poses[r]
            fix = fixes.get(r)
            if fix is not None:
                yield t, "/uav/fix", fix
            yield t, "/uav/pose", pose
            yield t, "/tf", tf
            yield t, "/link/snr", snr[r]
            yield t, "/link/state", state[r]
            if fix is not None:
                yield t, "/flight/state", flight[r]
            c = connected[r]
            if c != self._conn:
                yield t, "/scene/uav", uav_scene(t, c)
                if not c:
                    yield t, "/events", event(t, "warning", "outage began")
                self._conn = c
                self._over = False
            if not c and not self._over and outage_s[r] > limit:
                self._over = True
                yield (
                    t,
                    "/events",
                    event(t, "error", f"outage passed the {limit:g} s limit (tau_max)"),
                )
            k = serving[r]
            if k >= 0 and self._serving >= 0 and k != self._serving:
                yield (
                    t,
                    "/events",
                    event(t, "info", f"handover {names[self._serving]} -> {names[k]}"),
                )
            self._serving = k
            # the flown path grows in the 3-D scene one simulated second at a time
            sec = seconds[r]
            if sec != self._second or (last and r == m - 1) or n0 + r == 0:
                yield t, "/scene/flown", self._flown.scene(t, n0 + r + 1)
                self._second = sec
        self._n = n0 + m
        self._last_ns = t_ns[-1]

    def end(self, summary: Summary | None) -> Iterator[tuple[int, str, Message]]:
        """The outages still to log, then the final ``/map``, ``/summary`` and the verdict
        (when given) at the last sample."""
        self._ended = True
        while self._pending:
            yield from self._outage(self._pending.popleft())
        t = self._last_ns
        if self._started:
            yield (
                t,
                "/map",
                geojson_layer(self._scenario, self._waypoints, self._names, self._flown),
            )
        if summary is not None:
            yield t, "/summary", to_json(summary_message(summary))
            level = "info" if summary.passed else "error"
            yield t, "/events", event(t, level, f"verdict: {summary.verdict}: {summary.reason}")

    # -- per-message pieces

    def _outage(self, o: FlownOutage) -> Iterator[tuple[int, str, Message]]:
        t = ns(o.end_s) + self._epoch
        body = {
            "timestamp": stamp(t),
            "start": stamp(ns(o.start_s) + self._epoch),
            "end": stamp(t),
            **o.to_json(self._limit),
        }
        yield t, "/link/outage", to_json(body)
        level = "error" if body["over_limit"] else "info"
        yield (
            t,
            "/events",
            event(t, level, f"outage ended: {o.duration_s:.2f} s, {o.length_m:.0f} m"),
        )

    def _json(
        self, track: TrackBlock, link: SampleLink, t_ns: list[int], flight_rows: list[int]
    ) -> tuple[list[bytes], list[bytes], list[bytes]]:
        """``/link/snr`` and ``/link/state`` of every row, ``/flight/state`` of
        ``flight_rows`` (decimal places: 4 for dB and outage seconds, 3 for distances, 2 for
        the flight state, 6 for t_s)."""
        m = len(t_ns)
        t_s = column(track.t_s, b"%.6f")
        snr_cols = [column(c, b"%.4f") for c in np.asarray(link.snr_db).T]
        snr_arrays = [
            None if any(v is None for v in row) else b"[" + b",".join(row) + b"]"
            for row in (zip(*snr_cols, strict=True) if snr_cols else [()] * m)
        ]
        best = link.best_station
        best_snr = column(np.where(best >= 0, link.best_snr_db, np.nan), b"%.4f")
        snr = json_rows(
            [
                ("t_s", t_s),
                ("snr_db", snr_arrays),
                ("best_station", [b"%d" % k for k in best.tolist()]),
                ("best_snr_db", best_snr),
                ("min_snr_db", [self._min_snr] * m),
            ]
        )
        names = [json.dumps(nm).encode() for nm in self._names]
        serving = link.serving_station.tolist()
        state = json_rows(
            [
                ("t_s", t_s),
                ("connected", [b"true" if c else b"false" for c in link.connected.tolist()]),
                ("serving_station", [b"%d" % k for k in serving]),
                ("serving_name", [names[k] if k >= 0 else b'""' for k in serving]),
                ("outage_s", column(link.outage_s, b"%.4f")),
                ("max_disconnect_s", [b"%r" % self._limit] * m),
                ("s_m", column(link.s_m, b"%.3f")),
            ]
        )
        rows = np.asarray(flight_rows, dtype=np.intp)
        pos, vel = track.pos_enu_m[rows], track.vel_enu_mps[rows]
        att = np.degrees(track.attitude_rad[rows])
        cross, leg = cross_track(self._waypoints, pos[:, :2])
        flight = json_rows(
            [
                ("t_s", [t_s[i] for i in flight_rows]),
                ("altitude_m", column(pos[:, 2], b"%.2f")),
                ("ground_speed_mps", column(np.hypot(vel[:, 0], vel[:, 1]), b"%.2f")),
                ("climb_mps", column(vel[:, 2], b"%.2f")),
                ("roll_deg", column(att[:, 0], b"%.2f")),
                ("pitch_deg", column(att[:, 1], b"%.2f")),
                ("heading_deg", column(np.mod(att[:, 2], 360.0), b"%.2f")),
                ("cross_track_m", column(cross, b"%.2f")),
                ("active_leg", [b"%d" % k for k in leg.tolist()]),
            ]
        )
        return snr, state, flight

    def _poses(
        self, track: TrackBlock, t_ns: list[int]
    ) -> list[tuple[fm.PoseInFrame, fm.FrameTransforms]]:
        quat = quaternion_enu(track.attitude_rad)
        out = []
        Vector3, Quaternion, Timestamp = fm.Vector3, fm.Quaternion, fm.Timestamp
        for t, (x, y, z), (qx, qy, qz, qw) in zip(
            t_ns, np.round(track.pos_enu_m, 3).tolist(), np.round(quat, 6).tolist(), strict=True
        ):
            ts = Timestamp(t // 1_000_000_000, t % 1_000_000_000)
            position = Vector3(x=x, y=y, z=z)
            rotation = Quaternion(x=qx, y=qy, z=qz, w=qw)
            pose = fm.PoseInFrame(
                timestamp=ts,
                frame_id=FRAME,
                pose=fm.Pose(position=position, orientation=rotation),
            )
            tf = fm.FrameTransforms(
                transforms=[
                    fm.FrameTransform(
                        timestamp=ts,
                        parent_frame_id=FRAME,
                        child_frame_id=UAV_FRAME,
                        translation=position,
                        rotation=rotation,
                    )
                ]
            )
            out.append((pose, tf))
        return out

    def _fixes(
        self, track: TrackBlock, t_ns: list[int], rows: list[int]
    ) -> Iterator[tuple[int, fm.LocationFix]]:
        idx = np.asarray(rows, dtype=np.intp)
        values = zip(
            rows,
            track.lat_deg[idx].tolist(),
            track.lon_deg[idx].tolist(),
            track.alt_m[idx].tolist(),
            np.round(track.attitude_rad[idx, 2], 6).tolist(),
            np.round(track.vel_enu_mps[idx], 3).tolist(),
            strict=True,
        )
        for r, lat, lon, alt, heading, (ve, vn, vu) in values:
            t = t_ns[r]
            yield (
                r,
                fm.LocationFix(
                    timestamp=fm.Timestamp(t // 1_000_000_000, t % 1_000_000_000),
                    frame_id=UAV_FRAME,
                    latitude=lat,
                    longitude=lon,
                    altitude=alt,
                    heading=heading,
                    velocity=fm.Vector3(x=ve, y=vn, z=vu),
                ),
            )


def cross_track(
    waypoints_m: NDArray[np.float64], xy: NDArray[np.float64]
) -> tuple[NDArray[np.float64], NDArray[np.int64]]:
    """Signed distance of each point ``(N, 2)`` from the polyline (positive to the right of
    the nearest leg's direction) and that leg's index; zeros without a leg."""
    wp = np.asarray(waypoints_m, dtype=np.float64).reshape(-1, 2)
    n = len(xy)
    if len(wp) < 2 or n == 0:
        return np.zeros(n), np.zeros(n, dtype=np.int64)
    a, b = wp[:-1], wp[1:]
    d = b - a
    L2 = np.maximum((d**2).sum(axis=1), 1e-12)
    rel = xy[:, None, :] - a[None, :, :]
    u = np.clip((rel * d[None]).sum(axis=2) / L2[None], 0.0, 1.0)
    near = a[None] + u[..., None] * d[None]
    dist = np.hypot(*(xy[:, None, :] - near).transpose(2, 0, 1))
    leg = np.argmin(dist, axis=1)
    rows = np.arange(n)
    dl = d[leg]
    side = dl[:, 0] * rel[rows, leg, 1] - dl[:, 1] * rel[rows, leg, 0]  # > 0: left
    return np.where(side > 0, -1.0, 1.0) * dist[rows, leg], leg.astype(np.int64)


def run_messages(
    scenario: Scenario,
    plan_json: Mapping[str, Any],
    track: TrackBlock,
    trace: Any,
    summary: Summary | None,
    fix_every: int = 1,
    epoch: int = 0,
) -> Iterator[tuple[int, str, Message]]:
    """Every message of a finished run's log (see :class:`RunMessages`), in one go."""
    stream = RunMessages(
        scenario, plan_json, trace.station_names, trace.min_snr_db, fix_every, epoch
    )
    yield from stream.rows(track, trace, last=True)
    yield from stream.end(summary)
