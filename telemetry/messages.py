"""The log's messages as plain JSON-ready dicts, built from a finished run (no I/O here).

:func:`run_messages` yields ``(log_time_ns, topic, message)`` in time order; the MCAP sink
only encodes and writes them. Positions are ENU metres in frame ``enu`` (origin: the area's
south-west corner on the ground); geodetic fixes are WGS84.
"""

from __future__ import annotations

import json
from collections.abc import Iterator, Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from planning.problem import coverage_disks
from scenarios.model import Scenario
from telemetry.geo import circle_xy, quaternion_enu
from telemetry.records import TIME_TOL_S, LinkTrace

#: A message: a JSON-ready dict, or its JSON text already encoded.
Message = dict[str, Any] | str

#: Decimal places of the per-sample channels: latitude/longitude 9 (0.1 mm), metres and m/s
#: 3, radians and quaternions 6, SNR (dB) and outage seconds 4 (an SNR step of 1e-4 dB moves a
#: free-space crossing by under a centimetre at the coverage edge).
PRECISION = {"deg": 9, "m": 3, "mps": 3, "rad": 6, "quat": 6, "db": 4, "s": 4}
FRAME = "enu"
#: Colours (r, g, b, a) in the 3-D scene.
GREEN = (0.10, 0.75, 0.25, 1.0)
RED = (0.90, 0.15, 0.15, 1.0)
BLUE = (0.20, 0.45, 0.95, 1.0)
GREY = (0.55, 0.55, 0.55, 1.0)
COVER = (0.20, 0.75, 0.95, 0.8)


@dataclass(frozen=True)
class TrackArrays:
    """The flown track as the sinks need it (``N`` samples): ``t_s`` ``(N,)``,
    ``pos_enu_m`` ``(N, 3)``, geodetic ``lat_deg``/``lon_deg``/``alt_m`` ``(N,)``,
    ``vel_enu_mps`` ``(N, 3)``, ``attitude_rad`` ``(N, 3)`` (roll, pitch, heading)."""

    t_s: NDArray[np.float64]
    pos_enu_m: NDArray[np.float64]
    lat_deg: NDArray[np.float64]
    lon_deg: NDArray[np.float64]
    alt_m: NDArray[np.float64]
    vel_enu_mps: NDArray[np.float64]
    attitude_rad: NDArray[np.float64]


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
        "points": [_vec(*p) for p in points],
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


def flown_scene(
    t_ns: int, index: int, pos: NDArray[np.float64], connected: NDArray[np.bool_]
) -> Message:
    """One piece of the flown path (entity ``flown/<index>``): one solid line per run of equal
    link state, green where connected and red in outage (points rounded to the centimetre)."""
    p = np.asarray(np.round(pos, 2), dtype=np.float64)
    c = np.asarray(connected, dtype=np.bool_)
    lines = []
    edges = np.flatnonzero(c[1:] != c[:-1]) + 1
    for a, b in zip(np.concatenate([[0], edges]), np.concatenate([edges, [len(c)]]), strict=True):
        # each run ends on the next run's first point, so the pieces join
        seg = p[a : min(b + 1, len(p))]
        lines.append(_line(seg, GREEN if c[a] else RED))
    return {"deletions": [], "entities": [_entity(t_ns, f"flown/{index:05d}", lines=lines)]}


def run_messages(
    scenario: Scenario,
    plan_json: Mapping[str, Any],
    track: TrackArrays,
    trace: LinkTrace,
    summary: Mapping[str, Any] | None,
    fix_every: int = 1,
) -> Iterator[tuple[int, str, Message]]:
    """Every message of a run's log, ordered by log time (ties: the order listed here).

    Per sample: ``/uav/pose`` (true pose, ENU), ``/link/snr`` and ``/link/state``;
    ``/uav/fix`` (the true position, geodetic, for Foxglove's Map panel) on every
    ``fix_every``-th sample and the last (a GNSS-like rate). Per simulated second: a piece
    of the flown path on ``/scene``. At each outage's end: ``/link/outage``. First ``/plan``
    and the static ``/scene``; last ``/summary`` (when given).
    """
    if fix_every < 1:
        raise ValueError(f"fix_every must be >= 1, got {fix_every}")
    names = trace.station_names
    t = track.t_s
    n = len(t)
    t0 = ns(float(t[0])) if n else 0
    waypoints = np.asarray(plan_json.get("waypoints_m", []), dtype=np.float64).reshape(-1, 2)
    yield t0, "/plan", dict(plan_json)
    yield t0, "/scene", static_scene(t0, scenario, waypoints, names)

    quat = quaternion_enu(track.attitude_rad)
    outage_ends = sorted(((ns(o.end_s), i) for i, o in enumerate(trace.outages)))
    next_out = 0
    limit = float(plan_json.get("max_disconnect_s", np.inf))
    piece_start = 0
    piece = 0
    second = int(t[0]) if n else 0
    # Per-sample messages are the bulk of a log: they are formatted from plain lists with
    # f-strings (several times faster than json.dumps of nested dicts; the schema tests parse
    # every one), at fixed precision: see PRECISION. A sample holding a non-finite value
    # falls back to the dict form, which writes null for it.
    cols = _columns(track, trace, quat)
    name_json = [json.dumps(nm) for nm in names]
    for i in range(n):
        t_ns = ns(float(t[i]))
        while next_out < len(outage_ends) and outage_ends[next_out][0] < t_ns:
            yield from _outage(outage_ends[next_out][0], trace, outage_ends[next_out][1], limit)
            next_out += 1
        fix = i % fix_every == 0 or i == n - 1
        if cols.finite[i]:
            yield from _fast_sample(t_ns, i, cols, name_json, trace.min_snr_db, fix)
        else:
            yield from _dict_sample(t_ns, i, track, trace, quat, fix)
        # the flown path grows in the 3-D scene one simulated second at a time
        sec = int(t[i])
        if sec != second or i == n - 1:
            end = i + 1
            yield (
                t_ns,
                "/scene",
                flown_scene(
                    t_ns, piece, track.pos_enu_m[piece_start:end], trace.connected[piece_start:end]
                ),
            )
            piece += 1
            piece_start = i
            second = sec
    while next_out < len(outage_ends):
        yield from _outage(outage_ends[next_out][0], trace, outage_ends[next_out][1], limit)
        next_out += 1
    if summary is not None:
        yield (ns(float(t[-1])) if n else t0), "/summary", dict(summary)


@dataclass(frozen=True)
class _Columns:
    """The per-sample arrays as Python lists (one ``tolist`` each, not one call per value)."""

    pos: list[list[float]]
    vel: list[list[float]]
    quat: list[list[float]]
    lat: list[float]
    lon: list[float]
    alt: list[float]
    heading: list[float]
    snr: list[list[float]]
    best: list[float]
    best_station: list[int]
    connected: list[bool]
    outage_s: list[float]
    s_m: list[float]
    finite: list[bool]


def _columns(track: TrackArrays, trace: LinkTrace, quat: NDArray[np.float64]) -> _Columns:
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
    finite = np.ones(len(track.t_s), dtype=np.bool_)
    for a in numeric:
        if a.shape[1]:
            finite &= np.all(np.isfinite(a), axis=1)
    return _Columns(
        pos=track.pos_enu_m.tolist(),
        vel=track.vel_enu_mps.tolist(),
        quat=quat.tolist(),
        lat=track.lat_deg.tolist(),
        lon=track.lon_deg.tolist(),
        alt=track.alt_m.tolist(),
        heading=track.attitude_rad[:, 2].tolist(),
        snr=trace.snr_db.tolist(),
        best=trace.best_snr_db.tolist(),
        best_station=trace.best_station.tolist(),
        connected=trace.connected.tolist(),
        outage_s=trace.outage_s.tolist(),
        s_m=trace.s_m.tolist(),
        finite=finite.tolist(),
    )


_COV0 = "[" + ",".join(["0.0"] * 9) + "]"


def _fast_sample(
    t_ns: int, i: int, c: _Columns, name_json: list[str], min_snr_db: float, fix: bool = True
) -> Iterator[tuple[int, str, Message]]:
    st = f'{{"sec":{t_ns // 1_000_000_000},"nsec":{t_ns % 1_000_000_000}}}'
    x, y, z = c.pos[i]
    if fix:
        ve, vn, vu = c.vel[i]
        yield (
            t_ns,
            "/uav/fix",
            f'{{"timestamp":{st},"frame_id":"uav","latitude":{c.lat[i]:.9f},'
            f'"longitude":{c.lon[i]:.9f},"altitude":{c.alt[i]:.3f},'
            f'"position_covariance":{_COV0},"position_covariance_type":0,'
            f'"heading":{c.heading[i]:.6f},"velocity":{{"x":{ve:.3f},"y":{vn:.3f},"z":{vu:.3f}}}}}',
        )
    qx, qy, qz, qw = c.quat[i]
    yield (
        t_ns,
        "/uav/pose",
        f'{{"timestamp":{st},"frame_id":"{FRAME}","pose":{{"position":'
        f'{{"x":{x:.3f},"y":{y:.3f},"z":{z:.3f}}},"orientation":'
        f'{{"x":{qx:.6f},"y":{qy:.6f},"z":{qz:.6f},"w":{qw:.6f}}}}}}}',
    )
    snr = ",".join([f"{v:.4f}" for v in c.snr[i]])
    best = f"{c.best[i]:.4f}" if c.best_station[i] >= 0 else "null"
    yield (
        t_ns,
        "/link/snr",
        f'{{"timestamp":{st},"snr_db":[{snr}],"best_snr_db":{best},'
        f'"best_station":{c.best_station[i]},"min_snr_db":{min_snr_db!r}}}',
    )
    conn = c.connected[i]
    serving = c.best_station[i] if conn else -1
    yield (
        t_ns,
        "/link/state",
        f'{{"timestamp":{st},"connected":{"true" if conn else "false"},'
        f'"serving_station":{serving},'
        f'"serving_name":{name_json[serving] if serving >= 0 else chr(34) * 2},'
        f'"outage_s":{c.outage_s[i]:.4f},"s_m":{c.s_m[i]:.3f}}}',
    )


def _dict_sample(
    t_ns: int,
    i: int,
    track: TrackArrays,
    trace: LinkTrace,
    quat: NDArray[np.float64],
    fix: bool = True,
) -> Iterator[tuple[int, str, Message]]:
    """The same four messages as :func:`_fast_sample`, as dicts, rounded alike (non-finite
    values become null)."""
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
            "min_snr_db": trace.min_snr_db,
        },
    )
    conn = bool(trace.connected[i])
    serving = best if conn else -1
    yield (
        t_ns,
        "/link/state",
        {
            "timestamp": st,
            "connected": conn,
            "serving_station": serving,
            "serving_name": trace.station_names[serving] if serving >= 0 else "",
            "outage_s": num(trace.outage_s[i], 4),
            "s_m": num(trace.s_m[i], 3),
        },
    )


def _outage(
    t_ns: int, trace: LinkTrace, i: int, limit: float
) -> Iterator[tuple[int, str, Message]]:
    o = trace.outages[i]
    yield (
        t_ns,
        "/link/outage",
        {
            "timestamp": stamp(t_ns),
            "start": stamp(ns(o.start_s)),
            "end": stamp(ns(o.end_s)),
            "start_s": o.start_s,
            "end_s": o.end_s,
            "duration_s": o.duration_s,
            "start_m": o.start_m,
            "length_m": o.length_m,
            "at_start": o.at_start,
            "at_finish": o.at_finish,
            "over_limit": o.duration_s > limit + TIME_TOL_S,
        },
    )
