"""Scenarios in latitude and longitude: converted once, when the file is read, to the local
east/north metres every other part of Tether works in.

- ``[area] box_deg = [south, west, north, east]`` (degrees) instead of ``width_m``,
  ``height_m``, ``origin_lat_deg``, ``origin_lon_deg``: the origin is the south-west corner,
  the width and height the largest east and north offsets of the box's edges (sampled)
  from it (ENU on the WGS84 ellipsoid at ``origin_alt_m``, :mod:`scenarios.geodesy`).
- ``[mission] start_deg``/``finish_deg = [lat, lon]`` instead of ``start_m``/``finish_m``; a
  point just outside the area's rectangle (a box's parallels bend out of it in the plane: 1.6
  m at 5 km east of the corner at 40 degrees south) is moved onto its edge.
- ``[[stations]] lat_deg``/``lon_deg`` instead of ``x_m``/``y_m`` (``height_m`` stays the
  antenna's height above the ground).

A table gives one form or the other, never both, and an area given by ``box_deg`` has every
position in degrees (a start, finish or station in metres beside it is refused: its metres
would be from a corner the file never names); every problem is one
:class:`~scenarios.errors.ScenarioError` line naming the key.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import Any

import numpy as np

from scenarios.errors import ScenarioError

#: How far outside the area (m) a converted start or finish is moved onto its edge (with a
#: box: this plus how far the box's edges bend out of the rectangle, sampled at
#: :data:`EDGE_SAMPLES` points an edge).
EDGE_TOL_M = 1.0
EDGE_SAMPLES = 33

_AREA_METRIC = ("width_m", "height_m", "origin_lat_deg", "origin_lon_deg")
#: A position in metres beside ``[area] box_deg``.
_MIXED = "metres beside area.box_deg (degrees): give {} as the area is given"


def _number(v: Any) -> bool:
    return isinstance(v, int | float) and not isinstance(v, bool) and math.isfinite(v)


def _lat_lon(source: str, key: str, lat: Any, lon: Any) -> tuple[float, float]:
    if not _number(lat) or not -90.0 <= lat <= 90.0:
        raise ScenarioError(source, key, f"latitude must be a number in [-90, 90], got {lat!r:.40}")
    if not _number(lon) or not -180.0 <= lon <= 180.0:
        raise ScenarioError(
            source, key, f"longitude must be a number in [-180, 180], got {lon!r:.40}"
        )
    return float(lat), float(lon)


def _pair(source: str, key: str, v: Any) -> tuple[float, float]:
    if not isinstance(v, list) or len(v) != 2:
        raise ScenarioError(source, key, f"must be [latitude, longitude] in degrees, got {v!r:.60}")
    return _lat_lon(source, key, v[0], v[1])


def _onto_edge(v: float, side: float, tol: float) -> float:
    """``v`` moved into ``[0, side]`` when it is within ``tol`` of it."""
    if -tol <= v <= side + tol:
        return min(max(v, 0.0), side)
    return v


def has_geodetic(data: Mapping[str, Any]) -> bool:
    area, mission = data.get("area"), data.get("mission")
    stations = data.get("stations")
    return (
        (isinstance(area, dict) and "box_deg" in area)
        or (isinstance(mission, dict) and ("start_deg" in mission or "finish_deg" in mission))
        or (
            isinstance(stations, list)
            and any(isinstance(s, dict) and ("lat_deg" in s or "lon_deg" in s) for s in stations)
        )
    )


def resolve_geodetic(data: Mapping[str, Any], source: str) -> Mapping[str, Any]:
    """``data`` (a scenario's TOML tables) with the geodetic keys replaced by metric ones;
    ``data`` itself when it has none."""
    if not has_geodetic(data):
        return data
    from scenarios.geodesy import geodetic_to_enu_at

    out = dict(data)
    area = dict(data["area"]) if isinstance(data.get("area"), dict) else None
    tol = EDGE_TOL_M
    if area is None:
        raise ScenarioError(source, "area", "missing table (latitude/longitude need its origin)")
    alt = area.get("origin_alt_m", 0.0)
    alt = float(alt) if _number(alt) else 0.0
    boxed = "box_deg" in area
    if boxed:
        both = [k for k in _AREA_METRIC if k in area]
        if both:
            raise ScenarioError(source, f"area.{both[0]}", "give box_deg or this, not both")
        box = area.pop("box_deg")
        if not (isinstance(box, list) and len(box) == 4):
            raise ScenarioError(
                source, "area.box_deg", f"must be [south, west, north, east], got {box!r:.60}"
            )
        s, w = _lat_lon(source, "area.box_deg", box[0], box[1])
        n, e = _lat_lon(source, "area.box_deg", box[2], box[3])
        if not (s < n and w < e):
            raise ScenarioError(
                source,
                "area.box_deg",
                f"south < north and west < east, got [{s:g}, {w:g}, {n:g}, {e:g}] "
                "(a box across the antimeridian is not supported)",
            )
        f = np.linspace(0.0, 1.0, EDGE_SAMPLES)
        lats = np.concatenate(
            [np.full_like(f, s), np.full_like(f, n), s + f * (n - s), s + f * (n - s)]
        )
        lons = np.concatenate(
            [w + f * (e - w), w + f * (e - w), np.full_like(f, w), np.full_like(f, e)]
        )
        bx, by, _ = geodetic_to_enu_at((s, w, alt), lats, lons, np.full(len(lats), alt))
        tol = EDGE_TOL_M + max(0.0, -float(np.min(bx)), -float(np.min(by)))
        area |= {
            "origin_lat_deg": s,
            "origin_lon_deg": w,
            "width_m": float(np.max(bx)),
            "height_m": float(np.max(by)),
        }
        out["area"] = area
    lat0, lon0 = area.get("origin_lat_deg"), area.get("origin_lon_deg")
    if lat0 is None or lon0 is None:
        from scenarios.model import DEFAULT_ORIGIN_LAT_DEG, DEFAULT_ORIGIN_LON_DEG

        lat0 = DEFAULT_ORIGIN_LAT_DEG if lat0 is None else lat0
        lon0 = DEFAULT_ORIGIN_LON_DEG if lon0 is None else lon0
    lat0, lon0 = _lat_lon(source, "area.origin_lat_deg", lat0, lon0)
    origin = (lat0, lon0, alt)

    def enu(lat: float, lon: float) -> tuple[float, float]:
        x, y, _ = geodetic_to_enu_at(origin, lat, lon, alt)
        return float(x), float(y)

    mission = data.get("mission")
    if isinstance(mission, dict):
        m = dict(mission)
        width, height = area.get("width_m"), area.get("height_m")
        for key in ("start", "finish"):
            if f"{key}_deg" not in m:
                if boxed and f"{key}_m" in m:
                    raise ScenarioError(source, f"mission.{key}_m", _MIXED.format(f"{key}_deg"))
                continue
            if f"{key}_m" in m:
                raise ScenarioError(
                    source, f"mission.{key}_m", f"give {key}_deg or {key}_m, not both"
                )
            x, y = enu(*_pair(source, f"mission.{key}_deg", m.pop(f"{key}_deg")))
            if isinstance(width, int | float) and isinstance(height, int | float):
                x, y = _onto_edge(x, float(width), tol), _onto_edge(y, float(height), tol)
            m[f"{key}_m"] = [x, y]
        out["mission"] = m
    stations = data.get("stations")
    if isinstance(stations, list):
        new = []
        for i, st in enumerate(stations):
            if isinstance(st, dict) and ("lat_deg" in st or "lon_deg" in st):
                st = dict(st)
                where = f"stations[{i}]"
                for k in ("x_m", "y_m"):
                    if k in st:
                        raise ScenarioError(
                            source, f"{where}.{k}", "give lat_deg/lon_deg or x_m/y_m"
                        )
                for k in ("lat_deg", "lon_deg"):
                    if k not in st:
                        raise ScenarioError(source, f"{where}.{k}", "missing (lat_deg and lon_deg)")
                lat, lon = _lat_lon(source, where, st.pop("lat_deg"), st.pop("lon_deg"))
                st["x_m"], st["y_m"] = enu(lat, lon)
            elif boxed and isinstance(st, dict) and ("x_m" in st or "y_m" in st):
                key = "x_m" if "x_m" in st else "y_m"
                raise ScenarioError(
                    source, f"stations[{i}].{key}", _MIXED.format("lat_deg/lon_deg")
                )
            new.append(st)
        out["stations"] = new
    return out


def has_origin(text: str) -> bool:
    """Whether the scenario file ``text`` places its area on the Earth: ``[area] box_deg``,
    or both ``origin_lat_deg`` and ``origin_lon_deg`` (without them the area's corner is
    the default origin, a placeholder that no real position is near). A scenario without
    its text (built in code) is taken as placed."""
    if not text:
        return True
    import tomllib

    try:
        area = tomllib.loads(text).get("area")
    except tomllib.TOMLDecodeError:
        return True  # not a file's text: nothing to say
    if not isinstance(area, dict):
        return False
    return "box_deg" in area or ("origin_lat_deg" in area and "origin_lon_deg" in area)


def no_origin_error(source: str, what: str) -> ScenarioError:
    """The one line for a scenario without an origin (:func:`has_origin`) that was asked to
    place ``what`` (positions in latitude and longitude), which fell outside its area."""
    return ScenarioError(
        source,
        "area",
        "no geographic origin (origin_lat_deg and origin_lon_deg, or box_deg) to place "
        f"{what} by: placed by the default origin, they lie outside the area",
    )
