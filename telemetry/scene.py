"""The 3-D scene and the map layer of the log, as the Foxglove SDK's typed messages (part of
the Foxglove seam with :mod:`telemetry.messages` and :mod:`telemetry.mcap_log`).

``/scene/static`` (area, stations, coverage circles at ``H``, the plan, start and finish),
``/scene/flown`` (:class:`FlownPath`: the whole path so far, decimated), ``/scene/uav`` (the
UAV in frame ``uav``, coloured by link state) and ``/map`` (GeoJSON for the Map panel).
Positions are ENU metres in frame ``enu`` (origin: the area's south-west corner on the
ground).
"""

from __future__ import annotations

import json
from typing import Any

import foxglove.messages as fm
import numpy as np
from numpy.typing import NDArray

from scenarios.coverage import coverage_disks
from scenarios.model import Scenario
from telemetry.geo import circle_xy, geodetic

FRAME = "enu"
UAV_FRAME = "uav"
#: Colours (r, g, b, a), shared with the rerun recording.
GREEN = (0.10, 0.75, 0.25, 1.0)
RED = (0.90, 0.15, 0.15, 1.0)
BLUE = (0.20, 0.45, 0.95, 1.0)
GREY = (0.55, 0.55, 0.55, 1.0)
COVER = (0.20, 0.75, 0.95, 0.8)
WHITE = (1.0, 1.0, 1.0, 1.0)
ORANGE = (0.95, 0.55, 0.10, 1.0)  # the GNSS fixes

#: The UAV's marker in the 3-D scene: an arrow along the body's x axis (m).
UAV_LENGTH_M = 30.0
#: The flown path on ``/scene/flown`` keeps a point every 2 s of flight (and every change of
#: link state); past this many points, every second point of those is dropped, and so on.
FLOWN_MAX_POINTS = 150


def fox_color(c: tuple[float, float, float, float]) -> fm.Color:
    return fm.Color(r=c[0], g=c[1], b=c[2], a=c[3])


def _pose(x: float = 0.0, y: float = 0.0, z: float = 0.0) -> fm.Pose:
    return fm.Pose(
        position=fm.Vector3(x=float(x), y=float(y), z=float(z)),
        orientation=fm.Quaternion(x=0.0, y=0.0, z=0.0, w=1.0),
    )


def timestamp(t_ns: int) -> fm.Timestamp:
    """Nanoseconds on the mission clock as the SDK's timestamp."""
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
        color=fox_color(color),
    )


def _entity(t_ns: int, ident: str, frame: str = FRAME, **prims: Any) -> fm.SceneEntity:
    return fm.SceneEntity(
        timestamp=timestamp(t_ns),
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
                color=fox_color(GREY),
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
        ends.append(fm.SpherePrimitive(pose=_pose(x, y, h), size=size, color=fox_color(color)))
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
        color=fox_color(WHITE),
        text=text,
    )


def uav_scene(t_ns: int, connected: bool) -> fm.SceneUpdate:
    """``/scene/uav``: the UAV, an arrow :data:`UAV_LENGTH_M` long along the body's x axis
    with a wing across it, in frame ``uav`` (it moves with ``/tf``), green when connected and
    red in an outage."""
    color = fox_color(GREEN if connected else RED)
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
    in outage), decimated to a point every 2 s of flight plus every change of link state and
    the newest sample, at most about :data:`FLOWN_MAX_POINTS` points (a long flight keeps
    every 2nd, 4th, ... of those points). Samples without a finite position are left out."""

    def __init__(self, output_hz: float) -> None:
        self._per_point = max(1, int(round(2.0 * output_hz)))  # samples in 2 s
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


_Shape = tuple[str, NDArray[np.float64], float, str, tuple[float, ...]]


def map_features(
    scenario: Scenario, waypoints_m: NDArray[np.float64], names: tuple[str, ...]
) -> list[dict[str, Any]]:
    """The static features of ``/map``: stations, coverage circles and the plan."""
    h = scenario.uav.altitude_m
    shapes: list[_Shape] = []
    for st, name, (cx, cy, r) in zip(
        scenario.stations, names, coverage_disks(scenario), strict=True
    ):
        shapes.append(("Point", np.array([[st.x_m, st.y_m]]), 0.0, name, GREY))
        if r > 0:
            ring = circle_xy(float(cx), float(cy), float(r))
            ring = np.vstack([ring, ring[:1]])
            shapes.append(("Polygon", ring, h, f"{name} coverage at {h:g} m", COVER))
    if len(waypoints_m):
        shapes.append(("LineString", np.asarray(waypoints_m), h, "plan", BLUE))
    return _features(scenario, shapes)


def _features(scenario: Scenario, shapes: list[_Shape]) -> list[dict[str, Any]]:
    """GeoJSON features of ``shapes`` (one geodetic conversion for all of their points)."""
    feats: list[dict[str, Any]] = []
    if shapes:
        xyz = np.vstack([np.column_stack([xy, np.full(len(xy), z)]) for _, xy, z, _, _ in shapes])
        lat, lon, _ = geodetic(scenario.area, xyz)
        lonlat = np.round(np.column_stack([lon, lat]), 8).tolist()
        at = 0
        for kind, xy, _, name, color in shapes:
            coords: Any = lonlat[at : at + len(xy)]
            at += len(xy)
            coords = coords[0] if kind == "Point" else [coords] if kind == "Polygon" else coords
            rgb = "#" + "".join(f"{int(255 * c):02x}" for c in color[:3])
            feats.append(
                {
                    "type": "Feature",
                    "geometry": {"type": kind, "coordinates": coords},
                    "properties": {"name": name, "style": {"color": rgb, "weight": 3}},
                }
            )
    return feats


def geojson_layer(
    scenario: Scenario,
    waypoints_m: NDArray[np.float64],
    names: tuple[str, ...],
    flown: FlownPath | None = None,
    static: list[dict[str, Any]] | None = None,
) -> fm.GeoJson:
    """``/map``: coverage circles, stations, the plan (``static``: their features made before
    by :func:`map_features`) and (at the end) the flown path by link state, WGS84, for the
    Map panel."""
    feats = list(static if static is not None else map_features(scenario, waypoints_m, names))
    if flown is not None:
        h = scenario.uav.altitude_m
        shapes: list[_Shape] = []
        pos, conn = flown.points()
        bounds = [0, *(np.flatnonzero(conn[1:] != conn[:-1]) + 1).tolist(), len(pos)]
        for lo, hi in zip(bounds[:-1], bounds[1:], strict=True):
            seg = pos[lo : min(hi + 1, len(pos)), :2]
            if len(seg) >= 2:
                label = "flown, connected" if conn[lo] else "flown, outage"
                shapes.append(("LineString", seg, h, label, GREEN if conn[lo] else RED))
        feats += _features(scenario, shapes)
    return fm.GeoJson(geojson=json.dumps({"type": "FeatureCollection", "features": feats}))
