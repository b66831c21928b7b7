"""Plans as QGroundControl missions, GeoJSON and KML, parsed back (json, xml.etree) and their
points taken back to ENU with pymap3d directly: the plan's waypoints within centimetres."""

from __future__ import annotations

import json
import math
from xml.etree import ElementTree as ET

import numpy as np
import pymap3d
import pytest

from flightsim.mission_export import export_text, kml, qgc_plan
from planning import plan
from planning.records import Plan
from scenarios import library
from scenarios.coverage import coverage_disks
from scenarios.errors import InputError
from scenarios.model import Scenario

CM = 0.01


@pytest.fixture(scope="module")
def zigzag() -> tuple[Scenario, Plan]:
    """Map 2 at tau_max = 2 s: a path with several bends."""
    sc = library.load("paper/map2").with_mission(max_disconnect_s=2.0)
    p = plan(sc, "paper-dp")
    assert p.feasible and len(p.waypoints_m) >= 4
    return sc, p


def _enu(sc: Scenario, lat, lon, alt) -> np.ndarray:
    a = sc.area
    e, n, u = pymap3d.geodetic2enu(
        lat, lon, alt, a.origin_lat_deg, a.origin_lon_deg, a.origin_alt_m
    )
    return np.column_stack([e, n, u])


def test_the_qgc_mission_flies_the_plans_waypoints(zigzag) -> None:
    sc, p = zigzag
    doc = json.loads(export_text("qgc", sc, p))
    assert doc["fileType"] == "Plan" and doc["version"] == 1
    assert doc["groundStation"] == "QGroundControl"
    assert doc["geoFence"] == {"circles": [], "polygons": [], "version": 2}
    assert doc["rallyPoints"] == {"points": [], "version": 2}
    m = doc["mission"]
    # what QGroundControl's loader requires (MissionController::_loadJsonMissionFileV2)
    assert (
        m["version"] == 2 and m["firmwareType"] == 12 and m["vehicleType"] == 1
    )  # PX4, fixed wing
    assert m["cruiseSpeed"] == m["hoverSpeed"] == p.speed_mps
    items = m["items"]
    for k, it in enumerate(items):
        assert it["type"] == "SimpleItem" and it["autoContinue"] is True
        assert len(it["params"]) == 7 and it["doJumpId"] == k + 1
    takeoff, speed, *waypoints = items
    assert takeoff["command"] == 22 and takeoff["frame"] == 3
    assert speed["command"] == 178 and speed["frame"] == 2
    assert speed["params"][:3] == [1, p.speed_mps, -1]  # ground speed V, throttle unchanged
    assert {w["command"] for w in waypoints} == {16}
    assert {w["frame"] for w in waypoints} == {3}  # altitude relative to home
    positioned = [takeoff, *waypoints]
    assert len(positioned) == len(p.waypoints_m)
    h = sc.uav.altitude_m
    assert all(w["params"][6] == h for w in positioned)
    assert all(w["params"][:3] == [0, 0, 0] and w["params"][3] is None for w in positioned)
    home = m["plannedHomePosition"]
    assert home[2] == sc.area.origin_alt_m
    lat = np.array([w["params"][4] for w in positioned])
    lon = np.array([w["params"][5] for w in positioned])
    back = _enu(sc, lat, lon, np.full(len(lat), sc.area.origin_alt_m + h))
    np.testing.assert_allclose(back[:, :2], p.waypoints_m, atol=CM)
    np.testing.assert_allclose(_enu(sc, *home)[0, :2], p.waypoints_m[0], atol=CM)  # home: the start


def test_a_multirotor_mission_is_a_quadrotors() -> None:
    sc = library.load("paper/map2")
    sc = sc.with_changes("uav", airframe="quad", speed_mps=15.0)
    p = plan(sc, "exact")
    assert qgc_plan(sc, p)["mission"]["vehicleType"] == 2


def test_the_geojson_is_the_path_the_ends_and_the_stations(zigzag) -> None:
    sc, p = zigzag
    doc = json.loads(export_text("geojson", sc, p))
    assert doc["type"] == "FeatureCollection"
    by_role: dict[str, list[dict]] = {}
    for f in doc["features"]:
        assert f["type"] == "Feature"
        by_role.setdefault(f["properties"]["role"], []).append(f)
    (path,) = by_role["path"]
    assert path["geometry"]["type"] == "LineString"
    lon, lat, alt = np.array(path["geometry"]["coordinates"]).T  # GeoJSON: [lon, lat, height]
    back = _enu(sc, lat, lon, alt)
    np.testing.assert_allclose(back[:, :2], p.waypoints_m, atol=CM)
    np.testing.assert_allclose(back[:, 2], sc.uav.altitude_m, atol=CM)
    assert path["properties"]["feasible"] is True
    assert path["properties"]["length_m"] == pytest.approx(p.length_m)
    for role, point in (("start", p.waypoints_m[0]), ("finish", p.waypoints_m[-1])):
        (f,) = by_role[role]
        lon1, lat1, alt1 = f["geometry"]["coordinates"]
        np.testing.assert_allclose(_enu(sc, lat1, lon1, alt1)[0, :2], point, atol=CM)
    stations = by_role["station"]
    disks = coverage_disks(sc)
    assert [f["properties"]["name"] for f in stations] == [s.name for s in sc.stations]
    for f, s, (_, _, r) in zip(stations, sc.stations, disks, strict=True):
        lon1, lat1, alt1 = f["geometry"]["coordinates"]
        np.testing.assert_allclose(
            _enu(sc, lat1, lon1, alt1)[0], [s.x_m, s.y_m, s.height_m], atol=CM
        )
        assert f["properties"]["coverage_radius_m"] == pytest.approx(r)
    assert any(f["properties"]["coverage_radius_m"] > 0 for f in stations)


def test_the_kml_is_the_path_at_absolute_altitude(zigzag) -> None:
    sc, p = zigzag
    ns = {"k": "http://www.opengis.net/kml/2.2"}
    root = ET.fromstring(kml(sc, p))
    marks = root.findall("k:Document/k:Placemark", ns)
    assert [m.findtext("k:name", namespaces=ns) for m in marks] == ["path", "start", "finish"]
    line = marks[0].find("k:LineString", ns)
    assert line is not None and line.findtext("k:altitudeMode", namespaces=ns) == "absolute"
    text = line.findtext("k:coordinates", namespaces=ns) or ""
    lon, lat, alt = np.array([[float(v) for v in c.split(",")] for c in text.split()]).T
    back = _enu(sc, lat, lon, alt)
    np.testing.assert_allclose(back[:, :2], p.waypoints_m, atol=CM)
    np.testing.assert_allclose(back[:, 2], sc.uav.altitude_m, atol=CM)
    finish = marks[2].findtext("k:Point/k:coordinates", namespaces=ns) or ""
    lon1, lat1, alt1 = (float(v) for v in finish.split(","))
    np.testing.assert_allclose(_enu(sc, lat1, lon1, alt1)[0, :2], p.waypoints_m[-1], atol=CM)


def test_json_is_the_plans_json(zigzag) -> None:
    sc, p = zigzag
    assert json.loads(export_text("json", sc, p)) == json.loads(json.dumps(p.to_json()))


def test_a_plan_without_a_path_is_refused(zigzag) -> None:
    sc, _ = zigzag
    none = plan(sc.with_mission(max_disconnect_s=0.0), "paper-dp")
    assert len(none.waypoints_m) == 0
    for fmt in ("qgc", "geojson", "kml"):
        with pytest.raises(InputError, match="no path to export"):
            export_text(fmt, sc, none)  # type: ignore[arg-type]
    assert json.loads(export_text("json", sc, none))["waypoints_m"] == []


def test_points_far_from_the_origin_keep_centimetres() -> None:
    """A 40 km area: the tangent plane lies 250 m above the ground at its far corner; the
    round trip still holds the waypoints within centimetres (pymap3d both ways)."""
    sc = library.load("paper/map2")
    p = plan(sc, "exact")
    far = Plan(
        **{
            **p.__dict__,
            "waypoints_m": np.array([[0.0, 0.0], [40_000.0, 0.0], [40_000.0, 40_000.0]]),
        }
    )
    doc = qgc_plan(sc, far)
    takeoff, _, *wps = doc["mission"]["items"]
    lat = np.array([w["params"][4] for w in [takeoff, *wps]])
    lon = np.array([w["params"][5] for w in [takeoff, *wps]])
    # where the ENU point at the flight altitude is: its geodetic height, not origin + H
    a = sc.area
    _, _, alt = pymap3d.enu2geodetic(
        *far.waypoints_m.T,
        np.full(3, sc.uav.altitude_m),
        a.origin_lat_deg,
        a.origin_lon_deg,
        a.origin_alt_m,
    )
    np.testing.assert_allclose(_enu(sc, lat, lon, alt)[:, :2], far.waypoints_m, atol=CM)
    assert math.isclose(float(alt[-1] - alt[0]), (2 * 40_000.0**2) / (2 * 6.371e6), rel_tol=0.05)
