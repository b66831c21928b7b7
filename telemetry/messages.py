"""The log's messages as plain JSON-ready dicts, built from a finished run (no I/O here).

:func:`run_messages` yields ``(log_time_ns, topic, message)`` in time order; the MCAP sink
only encodes and writes them. Positions are ENU metres in frame ``enu`` (origin: the area's
south-west corner on the ground); geodetic fixes are WGS84.
"""

from __future__ import annotations

from collections.abc import Iterator, Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from planning.problem import coverage_disks
from scenarios.model import Scenario
from telemetry.geo import circle_xy, quaternion_enu
from telemetry.records import TIME_TOL_S, LinkTrace

Message = dict[str, Any]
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
    """One piece of the flown path (entity ``flown/<index>``), coloured by link state."""
    colors = [_color(GREEN if c else RED) for c in connected]
    return {
        "deletions": [],
        "entities": [_entity(t_ns, f"flown/{index:05d}", lines=[_line(pos, GREEN, colors=colors)])],
    }


def run_messages(
    scenario: Scenario,
    plan_json: Mapping[str, Any],
    track: TrackArrays,
    trace: LinkTrace,
    summary: Mapping[str, Any] | None,
) -> Iterator[tuple[int, str, Message]]:
    """Every message of a run's log, ordered by log time (ties: the order listed here)."""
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
    cov0 = [0.0] * 9
    piece_start = 0
    piece = 0
    second = int(t[0]) if n else 0
    for i in range(n):
        t_ns = ns(float(t[i]))
        while next_out < len(outage_ends) and outage_ends[next_out][0] < t_ns:
            yield from _outage(outage_ends[next_out][0], trace, outage_ends[next_out][1], limit)
            next_out += 1
        p = track.pos_enu_m[i]
        v = track.vel_enu_mps[i]
        st = stamp(t_ns)
        yield (
            t_ns,
            "/uav/fix",
            {
                "timestamp": st,
                "frame_id": "uav",
                "latitude": float(track.lat_deg[i]),
                "longitude": float(track.lon_deg[i]),
                "altitude": float(track.alt_m[i]),
                "position_covariance": cov0,
                "position_covariance_type": 0,
                "heading": float(track.attitude_rad[i, 2]),
                "velocity": _vec(*v),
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
                    "position": _vec(*p),
                    "orientation": {
                        "x": float(q[0]),
                        "y": float(q[1]),
                        "z": float(q[2]),
                        "w": float(q[3]),
                    },
                },
            },
        )
        best = float(trace.best_snr_db[i])
        yield (
            t_ns,
            "/link/snr",
            {
                "timestamp": st,
                "snr_db": [float(x) for x in trace.snr_db[i]],
                "best_snr_db": best if np.isfinite(best) else None,
                "best_station": int(trace.best_station[i]),
                "min_snr_db": trace.min_snr_db,
            },
        )
        conn = bool(trace.connected[i])
        serving = int(trace.best_station[i]) if conn else -1
        yield (
            t_ns,
            "/link/state",
            {
                "timestamp": st,
                "connected": conn,
                "serving_station": serving,
                "serving_name": names[serving] if serving >= 0 else "",
                "outage_s": float(trace.outage_s[i]),
                "s_m": float(trace.s_m[i]),
            },
        )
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
