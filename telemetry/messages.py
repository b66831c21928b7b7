"""The log's messages, made as a run's samples come in (no I/O here).

:class:`RunMessages` yields ``(log_time_ns, topic, message)`` in time order; the MCAP sink
(:mod:`telemetry.mcap_log`) only writes them. A message is either one of the Foxglove SDK's
typed messages (``foxglove.messages``: written as protobuf with the SDK's own schema) or the
JSON text (UTF-8 bytes) of a project channel described in :mod:`telemetry.schemas`; the
scene and map messages come from :mod:`telemetry.scene`. With it, :mod:`telemetry.layout`
and :mod:`telemetry.mcap_log`, this module is the Foxglove seam.

Times: a message's log time is the mission epoch (``[mission] start_time``) plus the
simulation time; the Foxglove messages carry the same time as their ``timestamp``, the
per-sample project messages the simulation time itself as ``t_s``. Positions are ENU metres in
frame ``enu`` (origin: the area's south-west corner on the ground); geodetic fixes are WGS84.

One encoder a message: the project channels' JSON comes from :mod:`telemetry.encoding` (the
per-sample channels a column at a time, the rare ones with ``to_json``), the Foxglove
messages from the SDK's types.
"""

from __future__ import annotations

import json
from collections import deque
from collections.abc import Iterator, Mapping, Sequence
from typing import Any, Protocol

import foxglove.messages as fm
import numpy as np
from numpy.typing import NDArray

from flightsim.track import TrackBlock, sample_hz
from scenarios.model import Scenario
from scenarios.radiomap import RadioMap
from telemetry.encoding import column, json_rows, ns, plan_message, stamp, summary_message, to_json
from telemetry.geo import NearGeodetic, quaternion_enu
from telemetry.modem import STATE_NAMES
from telemetry.records import FlownOutage
from telemetry.scene import (
    BLUE,
    FRAME,
    ORANGE,
    UAV_FRAME,
    FlownPath,
    fox_color,
    geojson_layer,
    map_features,
    static_scene,
    timestamp,
    uav_scene,
)
from telemetry.summary import Summary

#: Simulated seconds between two ``/scene/flown`` messages (each the whole path so far, so
#: their bytes grow with the flight: every second they were half of a long flight's log).
FLOWN_EVERY_S = 2.0

#: The frame of ``/gnss/fix`` (the receiver's antenna, on the UAV).
GNSS_FRAME = "gnss"

#: A message: an SDK typed message, or a project channel's JSON text.
Message = Any


#: The radio map's topic (a ``foxglove.Grid``) and how far below the flight altitude it lies.
RADIO_MAP_TOPIC = "/radio/map"
RADIO_MAP_BELOW_M = 2.0


def radio_map_grid(t_ns: int, rmap: RadioMap) -> fm.Grid:
    """``/radio/map``: ``p_up`` as a ``foxglove.Grid`` in frame ``enu``, its corner at the
    raster's south-west corner :data:`RADIO_MAP_BELOW_M` under the flight altitude (so the
    track is drawn above it); one little-endian float32 field ``p_up`` per cell, rows
    northwards (the grid's +y) as in the record."""
    ny, nx = rmap.shape
    z = (0.0 if np.isnan(rmap.altitude_m) else rmap.altitude_m) - RADIO_MAP_BELOW_M
    return fm.Grid(
        timestamp=timestamp(t_ns),
        frame_id=FRAME,
        pose=fm.Pose(
            position=fm.Vector3(x=float(rmap.x0_m), y=float(rmap.y0_m), z=float(z)),
            orientation=fm.Quaternion(x=0.0, y=0.0, z=0.0, w=1.0),
        ),
        column_count=nx,
        cell_size=fm.Vector2(x=float(rmap.cell_m), y=float(rmap.cell_m)),
        row_stride=4 * nx,
        cell_stride=4,
        fields=[
            fm.PackedElementField(
                name="p_up", offset=0, type=fm.PackedElementFieldNumericType.Float32
            )
        ],
        data=np.ascontiguousarray(rmap.p_up, dtype="<f4").tobytes(),
    )


def radio_map_from_grid(grid: Any) -> RadioMap | None:
    """The map of a ``/radio/map`` message as read back (:func:`radio_map_grid`'s layout; any
    object with the ``foxglove.Grid`` fields), or ``None`` if it is not that layout."""
    nx = int(grid.column_count)
    fields = list(grid.fields)
    data = bytes(grid.data)
    if nx < 1 or len(fields) != 1 or grid.cell_stride != 4 or grid.row_stride != 4 * nx:
        return None
    if len(data) % (4 * nx) or not data:
        return None
    p = np.frombuffer(data, dtype="<f4").astype(np.float64).reshape(-1, nx)
    pos = grid.pose.position
    return RadioMap(
        float(pos.x),
        float(pos.y),
        float(grid.cell_size.x),
        p,
        source="log",
        altitude_m=float(pos.z) + RADIO_MAP_BELOW_M,
    )


#: ``/link/state``'s ``link_state`` texts, by code.
_STATE_JSON = [json.dumps(name).encode() for name in STATE_NAMES]


def _arrays(values: NDArray[np.float64], m: int) -> list[bytes | None]:
    """Per row, the JSON array of a ``(m, K)`` array's row (4 decimals; ``None``: a row with a
    value JSON cannot hold). One ``%``-template a row: each value as ``column`` formats it."""
    a = np.asarray(values, dtype=np.float64)
    template = b"[" + b",".join([b"%.4f"] * a.shape[1]) + b"]"
    out: list[bytes | None] = list(map(template.__mod__, map(tuple, a.tolist())))
    for i in np.flatnonzero(~np.isfinite(a).all(axis=1)).tolist():
        out[i] = None
    return out


# -- Foxglove messages ---------------------------------------------------------------------------


def event(t_ns: int, level: str, text: str) -> fm.Log:
    """An ``/events`` line (``level``: info, warning or error)."""
    levels = {"info": fm.LogLevel.Info, "warning": fm.LogLevel.Warning, "error": fm.LogLevel.Error}
    return fm.Log(timestamp=timestamp(t_ns), level=levels[level], message=text, name="tether")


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
    @property
    def link_state(self) -> NDArray[np.int8] | None: ...
    @property
    def sinr_db(self) -> NDArray[np.float64] | None: ...
    @property
    def rsrp_dbm(self) -> NDArray[np.float64] | None: ...


class RunMessages:
    """The log's messages of a run, made as its samples come in, ordered by log time (ties:
    the order listed here).

    First: ``/plan``, ``/scene/static``, ``/radio/map`` (when given a map), ``/map``
    (without the flown path) and ``/events`` (the flight's start). Per sample: ``/tf``
    (``enu`` -> ``uav``: the true pose) and ``/link/snr`` (the measurement);
    ``/link/state`` at the GNSS rate and at both samples around each change of link state or
    serving station (see :meth:`_state_rows`); ``/uav/fix`` (the true position,
    geodetic), ``/uav/pose`` (the true pose in ``enu``), ``/nav/estimate`` (the navigation
    filter's position with its covariance) and ``/flight/state`` (airspeed, ground speed,
    attitude, the leg guidance was flying and the cross-track error from it) on every
    ``fix_every``-th sample and the last. ``/gnss/fix``: every GNSS fix the filter took, at
    its own time, with the receiver's noise as its covariance. ``/scene/uav`` at the
    first sample and whenever the link state changes; ``/events`` at an outage's start, at
    the sample where it passes ``tau_max`` and at its end (with ``/link/outage``), and at a
    handover. Every :data:`FLOWN_EVERY_S` simulated seconds: ``/scene/flown``, the whole path
    so far. Last: ``/map``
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
        radio_map: RadioMap | None = None,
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
        self._radio_map = radio_map
        self._limit = float(plan_json.get("max_disconnect_s", np.inf))
        self._pending: deque[FlownOutage] = deque()  # known, not yet logged
        self._flown = FlownPath(sample_hz(scenario.flight.output_hz))
        self._n = 0  # samples logged
        self._second: int | None = None
        self._started = False
        self._last_ns = self._epoch
        self._conn: bool | None = None  # the link state of the newest sample
        self._serving = -1
        self._over = False  # the current outage has passed the limit
        self._ended = False
        self._map: list[dict[str, Any]] | None = None  # /map's static features, made once
        # the paths (``/topic.field``) of /link/state and /flight/state written, and those
        # some message carried
        self._fields: set[str] = set()
        self._valued: set[str] = set()
        # /link/state: the newest sample's (time, text, kept whatever comes next), held until
        # the next sample is known; the link state (connected, serving) of the newest sample
        self._held_state: tuple[int, bytes, bool] | None = None
        self._state_key: tuple[bool, int, int] | None = None
        self._state_must = np.zeros(0, dtype=np.bool_)
        g = scenario.gnss
        # the fixes' covariance: the receiver's noise (its bias is not in it), ENU row-major
        h, v = g.sigma_h_m**2, g.sigma_v_m**2
        self._fix_cov = [h, 0.0, 0.0, 0.0, h, 0.0, 0.0, 0.0, v]
        # the fixes' and estimates' latitude and longitude
        self._near = NearGeodetic(scenario.area, scenario.uav.altitude_m)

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
            self._second = int(track.t_s[0] // FLOWN_EVERY_S)
            yield t0, "/plan", to_json(plan_message(self._plan))
            yield (
                t0,
                "/scene/static",
                static_scene(t0, self._scenario, self._waypoints, self._names),
            )
            if self._radio_map is not None:
                yield t0, RADIO_MAP_TOPIC, radio_map_grid(t0, self._radio_map)
            self._map = map_features(self._scenario, self._waypoints, self._names)
            yield (
                t0,
                "/map",
                geojson_layer(self._scenario, self._waypoints, self._names, None, self._map),
            )
            yield t0, "/events", event(t0, "info", "flight started")
        n0 = self._n
        self._flown.extend(track.pos_enu_m, link.connected)
        every = self._fix_every
        fix_rows = [r for r in range(m) if (n0 + r) % every == 0 or (last and r == m - 1)]
        state_rows, changed = self._state_rows(link, n0, last)
        snr, state_texts, flight_texts = self._json(track, link, t_ns, fix_rows, state_rows)
        flight = dict(zip(fix_rows, flight_texts, strict=True))
        state = dict(zip(state_rows, state_texts, strict=True))
        held = self._held_state  # the newest sample's /link/state, before this block
        if held is not None and (held[2] or changed):
            yield held[0], "/link/state", held[1]  # the sample before a change is kept
        self._held_state = None
        tfs, poses = self._poses(track, t_ns, fix_rows)
        fixes = dict(self._fixes(track, t_ns, fix_rows))
        estimates, gnss = self._located(track, t_ns, fix_rows)
        g = 0
        pending, limit = self._pending, self._limit
        names = self._names
        connected = link.connected.tolist()
        serving = link.serving_station.tolist()
        outage_s = link.outage_s.tolist()
        seconds = (track.t_s // FLOWN_EVERY_S).astype(np.int64).tolist()
        never = t_ns[-1] + 1  # no outage pending: its end is after every row
        next_end = ns(pending[0].end_s) + epoch if pending else never
        for r, t in enumerate(t_ns):
            while next_end < t:
                yield from self._outage(pending.popleft())
                next_end = ns(pending[0].end_s) + epoch if pending else never
            while g < len(gnss) and gnss[g][0] <= t:
                yield gnss[g]
                g += 1
            fix = fixes.get(r)
            if fix is not None:
                yield t, "/uav/fix", fix
                yield t, "/uav/pose", poses[r]
            estimate = estimates.get(r)
            if estimate is not None:
                yield t, "/nav/estimate", estimate
            yield t, "/tf", tfs[r]
            yield t, "/link/snr", snr[r]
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
            # the flown path grows in the 3-D scene FLOWN_EVERY_S simulated seconds at a time
            sec = seconds[r]
            if sec != self._second or (last and r == m - 1) or n0 + r == 0:
                yield t, "/scene/flown", self._flown.scene(t, n0 + r + 1)
                self._second = sec
            # a sample's /link/state comes last of its messages, so that the last sample's,
            # held until the next block, is in the same place however the rows come in
            text = state.get(r)
            if text is not None:
                if r < m - 1 or last:
                    yield t, "/link/state", text
                else:  # written once the next sample says whether its state changes
                    self._held_state = (t, text, bool(self._state_must[-1]))
        yield from gnss[g:]  # none: a block's fixes are up to its last sample
        self._n = n0 + m
        self._last_ns = max(t_ns[-1], gnss[-1][0]) if gnss else t_ns[-1]

    def end(self, summary: Summary | None) -> Iterator[tuple[int, str, Message]]:
        """The outages still to log, then the final ``/map``, ``/summary`` and the verdict
        (when given) at the last sample."""
        self._ended = True
        if self._held_state is not None:  # the rows ended without their last: keep it
            yield self._held_state[0], "/link/state", self._held_state[1]
            self._held_state = None
        while self._pending:
            yield from self._outage(self._pending.popleft())
        t = self._last_ns
        if self._started:
            yield (
                t,
                "/map",
                geojson_layer(self._scenario, self._waypoints, self._names, self._flown, self._map),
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

    def _state_rows(self, link: SampleLink, n0: int, last: bool) -> tuple[list[int], bool]:
        """The rows whose ``/link/state`` is written (or held, the block's last), and whether
        the first row's link state differs from the sample before it.

        ``/link/state`` is written at the GNSS rate (every ``fix_every``-th sample, like
        ``/flight/state``), at the first and the last sample, and at both samples around each
        change of the link state or the serving station: the transitions are exact, and so is
        an outage's longest ``outage_s`` (at its last sample)."""
        conn = np.asarray(link.connected, dtype=np.bool_)
        serving = np.asarray(link.serving_station, dtype=np.int64)
        codes = self._codes(link)
        m = len(conn)
        change = np.empty(m, dtype=np.bool_)
        first = (bool(conn[0]), int(serving[0]), int(codes[0]))
        change[0] = self._state_key is None or first != self._state_key
        change[1:] = (
            (conn[1:] != conn[:-1]) | (serving[1:] != serving[:-1]) | (codes[1:] != codes[:-1])
        )
        self._state_key = (bool(conn[-1]), int(serving[-1]), int(codes[-1]))
        must = change | ((n0 + np.arange(m)) % self._fix_every == 0)
        must[:-1] |= change[1:]  # the sample before a change
        self._state_must = must
        keep = must.copy()
        keep[-1] = True  # written when last, else held until the next sample is known
        return np.flatnonzero(keep).tolist(), bool(change[0])

    def _json(
        self,
        track: TrackBlock,
        link: SampleLink,
        t_ns: list[int],
        flight_rows: list[int],
        state_rows: list[int],
    ) -> tuple[list[bytes], list[bytes], list[bytes]]:
        """``/link/snr`` of every row, ``/link/state`` of ``state_rows``, ``/flight/state`` of
        ``flight_rows`` (decimal places: 4 for dB and outage seconds, 3 for distances, 2 for
        the flight state, 6 for t_s)."""
        m = len(t_ns)
        t_s = column(track.t_s, b"%.6f")
        snr_arrays = _arrays(link.snr_db, m)
        best = link.best_station
        best_snr = column(np.where(best >= 0, link.best_snr_db, np.nan), b"%.4f")
        extra = [
            (key, _arrays(a, m))
            for key, a in (("sinr_db", link.sinr_db), ("rsrp_dbm", link.rsrp_dbm))
            if a is not None
        ]
        snr = json_rows(
            [
                ("t_s", t_s),
                ("snr_db", snr_arrays),
                ("best_station", [b"%d" % k for k in best.tolist()]),
                ("best_snr_db", best_snr),
                ("min_snr_db", [self._min_snr] * m),
                *extra,
            ]
        )
        names = [json.dumps(nm).encode() for nm in self._names]
        srows = np.asarray(state_rows, dtype=np.intp)
        serving = link.serving_station[srows].tolist()
        state = self._noted(
            "/link/state",
            [
                ("t_s", [t_s[i] for i in state_rows]),
                (
                    "connected",
                    [b"true" if c else b"false" for c in link.connected[srows].tolist()],
                ),
                ("serving_station", [b"%d" % k for k in serving]),
                ("serving_name", [names[k] if k >= 0 else b'""' for k in serving]),
                ("outage_s", column(link.outage_s[srows], b"%.4f")),
                ("max_disconnect_s", [b"%r" % self._limit] * len(state_rows)),
                ("s_m", column(link.s_m[srows], b"%.3f")),
                ("link_state", [_STATE_JSON[c] for c in self._codes(link)[srows].tolist()]),
            ],
        )
        rows = np.asarray(flight_rows, dtype=np.intp)
        pos, vel = track.pos_enu_m[rows], track.vel_enu_mps[rows]
        att = np.degrees(track.attitude_rad[rows])
        flight = self._noted(
            "/flight/state",
            [
                ("t_s", [t_s[i] for i in flight_rows]),
                ("altitude_m", column(pos[:, 2], b"%.2f")),
                ("airspeed_mps", column(track.airspeed_mps[rows], b"%.2f")),
                ("ground_speed_mps", column(np.hypot(vel[:, 0], vel[:, 1]), b"%.2f")),
                ("climb_mps", column(vel[:, 2], b"%.2f")),
                ("roll_deg", column(att[:, 0], b"%.2f")),
                ("pitch_deg", column(att[:, 1], b"%.2f")),
                ("heading_deg", column(np.mod(att[:, 2], 360.0), b"%.2f")),
                ("cross_track_m", column(track.cross_track_m[rows], b"%.2f")),
                ("active_leg", [b"%d" % k for k in track.leg[rows].tolist()]),
            ],
        )
        return snr, state, flight

    def _noted(
        self, topic: str, fields: Sequence[tuple[str, Sequence[bytes | None]]]
    ) -> list[bytes]:
        """:func:`json_rows` of ``fields``, noting which fields a row carries."""
        for key, values in fields:
            path = f"{topic}.{key}"
            self._fields.add(path)
            if path not in self._valued and any(v is not None for v in values):
                self._valued.add(path)
        return json_rows(fields)

    @property
    def unwritten(self) -> frozenset[str]:
        """The fields (``/topic.field``) of ``/link/state`` and ``/flight/state`` that no
        message so far has carried: a flight log without airspeed leaves
        ``/flight/state.airspeed_mps`` out of every row."""
        return frozenset(self._fields - self._valued)

    @staticmethod
    def _codes(link: SampleLink) -> NDArray[np.int8]:
        """The rows' link state codes (:data:`telemetry.modem.STATE_NAMES`): the link's own,
        or in-sync / failure from ``connected`` where it has none."""
        codes = link.link_state
        if codes is None:
            return np.where(link.connected, 0, 3).astype(np.int8)
        return codes

    def _poses(
        self, track: TrackBlock, t_ns: list[int], pose_rows: list[int]
    ) -> tuple[list[fm.FrameTransforms], dict[int, fm.PoseInFrame]]:
        """``/tf`` of every row, ``/uav/pose`` of ``pose_rows`` (the same translation and
        rotation)."""
        quat = quaternion_enu(track.attitude_rad)
        tfs = []
        parts = []
        Vector3, Quaternion, Timestamp = fm.Vector3, fm.Quaternion, fm.Timestamp
        for t, (x, y, z), (qx, qy, qz, qw) in zip(
            t_ns, np.round(track.pos_enu_m, 3).tolist(), np.round(quat, 6).tolist(), strict=True
        ):
            ts = Timestamp(t // 1_000_000_000, t % 1_000_000_000)
            position = Vector3(x=x, y=y, z=z)
            rotation = Quaternion(x=qx, y=qy, z=qz, w=qw)
            parts.append((ts, position, rotation))
            tfs.append(
                fm.FrameTransforms(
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
            )
        poses = {}
        for r in pose_rows:
            ts, position, rotation = parts[r]
            pose = fm.Pose(position=position, orientation=rotation)
            poses[r] = fm.PoseInFrame(timestamp=ts, frame_id=FRAME, pose=pose)
        return tfs, poses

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

    def _located(
        self, track: TrackBlock, t_ns: list[int], rows: list[int]
    ) -> tuple[dict[int, fm.LocationFix], list[tuple[int, str, fm.LocationFix]]]:
        """``/nav/estimate`` of ``rows`` and ``/gnss/fix`` of the block's fixes, placed on
        WGS84 beside the true position's geodetic coordinates (:class:`NearGeodetic`)."""
        idx = np.asarray(rows, dtype=np.intp)
        pos = track.nav_pos_enu_m[idx]
        cov = track.nav_cov_enu_m2[idx].reshape(-1, 9)
        ok = np.all(np.isfinite(pos), axis=1) & np.all(np.isfinite(cov), axis=1)
        keep = np.flatnonzero(ok)
        n_fix = len(track.gnss_t_s)
        if not n_fix and not len(keep):
            return {}, []
        # each fix beside the first sample at or after it, each estimate beside its own
        near = np.searchsorted(track.t_s, track.gnss_t_s, side="left").clip(0, track.n - 1)
        base = np.concatenate([near, idx[keep]])
        truth = np.column_stack([track.lat_deg, track.lon_deg, track.alt_m])
        enu = np.vstack([track.gnss_enu_m, pos[keep]])
        lla = self._near(track.pos_enu_m[base], truth[base], enu).tolist()
        fix_ns = np.maximum(np.round(track.gnss_t_s * 1e9), 0).astype(np.int64) + self._epoch
        return (
            self._estimates([rows[j] for j in keep.tolist()], t_ns, lla[n_fix:], cov[keep]),
            self._gnss(fix_ns.tolist(), lla[:n_fix]),
        )

    def _gnss(
        self, t_ns: list[int], lla: list[list[float]]
    ) -> list[tuple[int, str, fm.LocationFix]]:
        """``/gnss/fix``: the GNSS fixes the filter took, at their own times, with the
        receiver's noise as a diagonal covariance."""
        orange, known = fox_color(ORANGE), fm.LocationFixPositionCovarianceType.DiagonalKnown
        return [
            (t, "/gnss/fix", _location(t, GNSS_FRAME, p, self._fix_cov, known, orange))
            for t, p in zip(t_ns, lla, strict=True)
        ]

    def _estimates(
        self, rows: list[int], t_ns: list[int], lla: list[list[float]], cov: NDArray[np.float64]
    ) -> dict[int, fm.LocationFix]:
        """``/nav/estimate`` of ``rows``: the filter's position with the covariance of its
        ``P`` (ENU, row-major, as ``foxglove.LocationFix`` defines it; the area's ENU axes
        differ from the tangent plane at the estimate by well under a milliradian). Rows
        without a finite estimate and covariance (a flyer without a filter) have none."""
        blue, known = fox_color(BLUE), fm.LocationFixPositionCovarianceType.Known
        return {
            r: _location(t_ns[r], UAV_FRAME, p, c, known, blue)
            for r, p, c in zip(rows, lla, cov.tolist(), strict=True)
        }


def _location(
    t: int,
    frame: str,
    lla: list[float],
    cov: list[float],
    kind: fm.LocationFixPositionCovarianceType,
    color: fm.Color,
) -> fm.LocationFix:
    """A ``foxglove.LocationFix`` at log time ``t`` (ns) with an ENU covariance ``cov``."""
    return fm.LocationFix(
        timestamp=fm.Timestamp(t // 1_000_000_000, t % 1_000_000_000),
        frame_id=frame,
        latitude=lla[0],
        longitude=lla[1],
        altitude=lla[2],
        position_covariance=cov,
        position_covariance_type=kind,
        color=color,
    )


def run_messages(
    scenario: Scenario,
    plan_json: Mapping[str, Any],
    track: TrackBlock,
    trace: Any,
    summary: Summary | None,
    fix_every: int = 1,
    epoch: int = 0,
    radio_map: RadioMap | None = None,
) -> Iterator[tuple[int, str, Message]]:
    """Every message of a finished run's log (see :class:`RunMessages`), in one go."""
    stream = RunMessages(
        scenario, plan_json, trace.station_names, trace.min_snr_db, fix_every, epoch, radio_map
    )
    yield from stream.rows(track, trace, last=True)
    yield from stream.end(summary)
