"""The two viewer layouts beside a log: Lichtblick's import rules, and every topic and message
path either layout names present in the log with that field.

The rules are transcribed from Lichtblick's source (github.com/lichtblick-suite/lichtblick,
``packages/suite-base/src/``): ``util/layout.ts`` ``validateLayoutData`` (what *Import from
file* accepts), ``getPanelTypeFromId`` (a panel id is ``Type!id``), react-mosaic's tree
(``direction``/``first``/``second``/``splitPercentage``), the panel types of
``panels/index.ts`` and the schemas the Map panel draws (``panels/Map/support.ts``,
``isSupportedSchema``).
"""

from __future__ import annotations

import json
import re
from pathlib import Path
from typing import Any

import pytest

from telemetry.layout import Panel, Split, leaves, lichtblick_layout
from telemetry.mcap_log import LogContent, read_log

#: ``panels/index.ts``: the panel types Lichtblick builds.
LICHTBLICK_PANEL_TYPES = {
    "3D", "DiagnosticStatusPanel", "DiagnosticSummary", "Image", "Indicator", "Gauge", "Teleop",
    "map", "Parameters", "Plot", "PieChart", "Publish", "CallService", "RawMessages",
    "RawMessagesVirtual", "RosOut", "StateTransitions", "Table", "TopicGraph", "SourceInfo",
    "GlobalVariableSliderPanel", "NodePlayground", "Tab", "PlaybackPerformance",
}  # fmt: skip
#: ``panels/Map/support.ts``, ``isSupportedSchema`` (the protobuf names).
MAP_SCHEMAS = {"foxglove.LocationFix", "foxglove.GeoJSON"}
#: Message paths in a layout: ``/topic.field`` with an optional ``[index]``.
PATH = re.compile(r"^(/[\w/]+)\.(\w+)(?:\[(\d+)\])?$")


def validate_layout_data(data: Any) -> list[str]:
    """``validateLayoutData``'s errors for ``data`` (empty: it imports)."""
    if not isinstance(data, dict):
        return ["expected an object"]
    errors = []
    missing = [f for f in ("configById", "globalVariables") if not isinstance(data.get(f), dict)]
    pc = data.get("playbackConfig")
    speed = pc.get("speed") if isinstance(pc, dict) else None
    if not isinstance(speed, int | float) or isinstance(speed, bool):
        missing.append("playbackConfig")
    if missing:
        errors.append(f"missing or invalid fields: {missing}")
    if "userNodes" in data and not isinstance(data["userNodes"], dict):
        errors.append('invalid "userNodes"')
    if data.get("layout") is not None and not isinstance(data["layout"], str | dict):
        errors.append('invalid "layout"')
    if data.get("version") is not None and not isinstance(data["version"], int | float):
        errors.append('invalid "version"')
    return errors


def mosaic_leaves(node: Any) -> list[str]:
    """The leaves of a react-mosaic tree, checking each parent's shape on the way."""
    if isinstance(node, str):
        return [node]
    assert isinstance(node, dict), node
    assert node["direction"] in ("row", "column")
    assert 0.0 < node["splitPercentage"] < 100.0
    assert set(node) <= {"direction", "first", "second", "splitPercentage"}
    return mosaic_leaves(node["first"]) + mosaic_leaves(node["second"])


def lichtblick_names(config_by_id: dict[str, dict[str, Any]]) -> tuple[set[str], set[str]]:
    """``(topics, message paths)`` the Lichtblick panels name."""
    topics: set[str] = set()
    paths: set[str] = set()
    for pid, cfg in config_by_id.items():
        kind = pid.split("!")[0]
        if kind in ("Plot", "StateTransitions"):
            paths |= {p["value"] for p in cfg["paths"]}
        elif kind == "map":
            topics |= {cfg["followTopic"], *cfg["topicColors"]}
        elif kind == "3D":
            topics |= set(cfg["topics"])
        elif kind == "RosOut":
            topics.add(cfg["topicToRender"])
    return topics, paths


def foxglove_names(node: dict[str, Any]) -> tuple[set[str], set[str]]:
    """``(topics, message paths)`` the Foxglove layout's panels name."""
    if node.get("type") == "split":
        topics: set[str] = set()
        paths: set[str] = set()
        for item in node["items"]:
            t, p = foxglove_names(item["content"])
            topics, paths = topics | t, paths | p
        return topics, paths
    cfg = node["config"]
    if node["panelType"] in ("Plot", "StateTransitions"):
        return set(), {p["value"] for p in cfg["paths"]}
    if node["panelType"] == "Map":
        return {cfg["followTopic"], *cfg["topicColors"]}, set()
    if node["panelType"] == "Log":
        return {cfg["topicToRender"]}, set()
    return set(), set()


def path_problems(log: LogContent, path: str) -> list[str]:
    """Why ``path`` does not resolve to a plottable value in every message of its topic."""
    m = PATH.match(path)
    if m is None:
        return [f"{path}: not a message path"]
    topic, field, index = m.group(1), m.group(2), m.group(3)
    msgs = log.messages.get(topic, [])
    if not msgs:
        return [f"{path}: no topic {topic} in the log"]
    out = []
    for _, msg in msgs:
        value = msg.get(field, None) if isinstance(msg, dict) else None
        if index is not None:
            inside = isinstance(value, list) and int(index) < len(value)
            value = value[int(index)] if isinstance(value, list) and inside else None
        if not isinstance(value, bool | int | float | str):
            out.append(f"{path}: {field!r} missing or not a value in a message of {topic}")
            break
    return out


def _gpx_review(root: Path) -> Path:
    """``tether review`` of a GPX track (no filter, no GNSS topic, no radio map): the
    folder it wrote."""
    from tether.cli import main

    points = "".join(
        f'<trkpt lat="47.4" lon="{8.5 + i * 5 / 75_000:.7f}"><ele>500</ele>'
        f"<time>2024-05-01T12:00:{i:02d}Z</time></trkpt>"
        for i in range(20)
    )
    log = root / "walk.gpx"
    log.write_text(
        '<?xml version="1.0"?><gpx version="1.1" creator="test" '
        'xmlns="http://www.topografix.com/GPX/1/1">'
        f"<trk><trkseg>{points}</trkseg></trk></gpx>"
    )
    scenario = root / "around.toml"
    assert main(["scenario", "around", str(log), "--out", str(scenario)]) == 0
    out = root / "review"
    main(["review", str(log), "--scenario", str(scenario), "--out", str(out), "--no-rrd"])
    return out


@pytest.fixture(scope="module", params=["c172x", "ideal", "review"])
def flown(
    request: pytest.FixtureRequest, tmp_path_factory: pytest.TempPathFactory, scenario
) -> tuple[Path, LogContent]:
    """A c172x run of the test scenario (GNSS fixes and the filter's estimate logged), an
    ideal one (neither logged) and a flight log's review (neither, nor a radio map)."""
    from tether.run import RunOptions, run

    out = tmp_path_factory.mktemp("flown")
    if request.param == "review":
        out = _gpx_review(out)
    else:
        run(scenario, RunOptions(airframe=request.param, out_dir=out, write_rrd=False))
    return out, read_log(out / "run.mcap")


def test_the_lichtblick_layout_passes_lichtblicks_import(flown) -> None:
    out, log = flown
    data = json.loads((out / "run.lichtblick.json").read_text())
    assert validate_layout_data(data) == []
    leaves = mosaic_leaves(data["layout"])
    assert len(leaves) == len(set(leaves))
    assert set(leaves) == set(data["configById"])  # every leaf configured, none orphaned
    for pid in leaves:
        kind, _, key = pid.partition("!")
        assert kind in LICHTBLICK_PANEL_TYPES and key, pid
    assert {pid.split("!")[0] for pid in leaves} == {
        "map",
        "3D",
        "Plot",
        "StateTransitions",
        "RosOut",
    }
    topics, paths = lichtblick_names(data["configById"])
    topics |= {PATH.match(p).group(1) for p in paths}  # type: ignore[union-attr]
    assert topics - set(log.messages) == set()
    cfg = data["configById"]
    assert {
        log.schemas[t] for t in (cfg["map!map"]["followTopic"], *cfg["map!map"]["topicColors"])
    } <= MAP_SCHEMAS
    assert log.schemas[cfg["RosOut!events"]["topicToRender"]] == "foxglove.Log"
    # panels/ThreeDeeRender/renderables/FoxgloveGrid.ts draws foxglove.Grid (the radio map)
    assert {log.schemas[t] for t in cfg["3D!scene"]["topics"]} == {
        "foxglove.SceneUpdate",
        *(["foxglove.Grid"] if "/radio/map" in log.messages else []),
    }
    frames = {f.child_frame_id for _, m in log.messages["/tf"] for f in m.transforms}
    assert cfg["3D!scene"]["followTf"] in frames
    assert all(p["timestampMethod"] == "receiveTime" for p in cfg["Plot!snr"]["paths"])


def test_the_two_layouts_show_the_same_panels(flown) -> None:
    out, _ = flown
    fox = foxglove_names(json.loads((out / "run.layout.json").read_text())["content"])
    lb_topics, lb_paths = lichtblick_names(
        json.loads((out / "run.lichtblick.json").read_text())["configById"]
    )
    assert fox[1] == lb_paths
    assert fox[0] <= lb_topics  # Lichtblick's 3-D panel also names the scene topics


@pytest.mark.parametrize("name", ["run.layout.json", "run.lichtblick.json"])
def test_every_topic_and_path_a_layout_names_is_in_the_log(flown, name: str) -> None:
    out, log = flown
    data = json.loads((out / name).read_text())
    topics, paths = (
        foxglove_names(data["content"])
        if "content" in data
        else lichtblick_names(data["configById"])
    )
    assert len(paths) >= 8 and topics
    assert topics - set(log.messages) == set()
    # every plotted field is in the log (a GPX track has no airspeed: /flight/state leaves the
    # field out of every row, and the layouts leave its series out)
    assert [q for p in sorted(paths) for q in path_problems(log, p)] == []
    assert ("/flight/state.airspeed_mps" in paths) != (out / "review.json").exists()
    # what the log has, the map shows: a filter's fixes and estimates when flown with one
    gnss = {"/gnss/fix", "/nav/estimate"}
    assert gnss <= topics if gnss <= set(log.messages) else not gnss & topics


def test_a_layout_for_fewer_topics_leaves_out_what_is_missing() -> None:
    """A panel keeps the series on topics the log has; a panel with none is left out."""
    from telemetry.layout import leaves, panels

    full = panels(("a", "b"))
    some = panels(("a", "b"), {"/uav/fix", "/map", "/link/snr", "/events"})
    assert {p.key for p in leaves(full)} == {
        "map", "scene", "snr", "outage", "link", "speeds", "flight", "events"
    }  # fmt: skip
    assert {p.key for p in leaves(some)} == {"map", "snr", "events"}
    by_key = {p.key: p for p in leaves(some)}
    assert by_key["map"].topics == ("/uav/fix", "/map")
    assert len(by_key["snr"].series) == 3
    speeds = {p.key: p for p in leaves(panels(("a",), None, {"/flight/state.airspeed_mps"}))}
    assert [s.value for s in speeds["speeds"].series] == ["/flight/state.ground_speed_mps"]
    no_snr = panels(("a", "b"), None, {"/link/snr.snr_db"})  # every index of the field
    assert [s.value for s in by_key_of(no_snr)["snr"].series] == ["/link/snr.min_snr_db"]
    data = lichtblick_layout(("a", "b"), {"/link/snr"})
    assert list(data["configById"]) == ["Plot!snr"] and data["layout"] == "Plot!snr"
    assert validate_layout_data(lichtblick_layout(("a",), set())) == []


def by_key_of(tree: Split) -> dict[str, Panel]:
    return {p.key: p for p in leaves(tree)}


def test_path_problems_sees_a_missing_field_and_index(flown) -> None:
    _, log = flown
    n = len(log.messages["/link/snr"][0][1]["snr_db"])
    if not n:
        pytest.skip("a log without stations has no SNR series to index")
    assert path_problems(log, f"/link/snr.snr_db[{n - 1}]") == []
    assert path_problems(log, f"/link/snr.snr_db[{n}]")
    assert path_problems(log, "/link/snr.snr_dB[0]")
    assert path_problems(log, "/link/nothing.x")


def test_the_import_check_sees_what_lichtblick_refuses() -> None:
    good = lichtblick_layout(("a", "b"))
    assert validate_layout_data(good) == []
    for bad in (
        {k: v for k, v in good.items() if k != "configById"},
        {**good, "globalVariables": []},
        {**good, "playbackConfig": {}},
        {**good, "playbackConfig": {"speed": "1"}},
        {**good, "userNodes": 3},
        {**good, "layout": 3},
    ):
        assert validate_layout_data(bad)
    with pytest.raises(AssertionError):
        assert set(mosaic_leaves({**good["layout"], "second": "Plot!nowhere"})) == set(
            good["configById"]
        )
