"""The viewer layouts a run's log opens with, one panel description drawn two ways (part of
the Foxglove seam with :mod:`telemetry.mcap_log`):

- ``run.layout.json`` for Foxglove, made with the SDK's layout types (``foxglove.layouts``);
- ``run.lichtblick.json`` for Lichtblick, in its own layout data (what its *Import from file*
  accepts: ``packages/suite-base/src/util/layout.ts``, ``validateLayoutData``).

Left: the Map panel (the true position ``/uav/fix``, the GNSS fixes ``/gnss/fix`` and the
filter's estimate ``/nav/estimate`` in their own colours, and the ``/map`` layer) over the
3-D panel, which follows frame ``uav`` in frame ``enu`` and draws ``/scene/*``. Right, top to
bottom: SNR to each station with ``S_min``; the current outage against ``tau_max``; the link
state, the serving station and the active leg; airspeed and ground speed; altitude and
cross-track error; the event log (``/events``).

Each layout is drawn for the topics its log has (:func:`panels`'s ``topics``): a topic the log
lacks (``/gnss/fix`` and ``/nav/estimate`` of a flight without a navigation filter, the radio
map of a run without one) is left out of every panel, and a panel left with nothing to show
is left out.
"""

from __future__ import annotations

import json
from collections.abc import Collection
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Literal

import foxglove.layouts as fl

from telemetry.scene import BLUE, COVER, FRAME, GREEN, GREY, ORANGE, RED, UAV_FRAME

#: The Foxglove layout file beside a log ``run.mcap``.
LAYOUT_SUFFIX = ".layout.json"
#: The Lichtblick layout file beside a log ``run.mcap``.
LICHTBLICK_SUFFIX = ".lichtblick.json"

PanelKind = Literal["map", "3d", "plot", "states", "log"]


def _hex(c: tuple[float, float, float, float]) -> str:
    return "#" + "".join(f"{int(255 * v):02x}" for v in c[:3])


@dataclass(frozen=True)
class Series:
    """One plotted message path (``/topic.field[index]``), timed by the log time (the
    mission clock: the project messages carry no header)."""

    value: str
    label: str
    color: str | None = None
    dashed: bool = False

    @property
    def topic(self) -> str:
        return self.value.split(".", 1)[0]


@dataclass(frozen=True)
class Panel:
    """One panel: ``key`` names it within the layout (the id part of Lichtblick's
    ``Type!id``); ``series`` for a plot or state panel; ``topics`` every other topic it
    names (the map's coloured topics, the 3-D scene, the log panel's topic)."""

    kind: PanelKind
    key: str
    title: str
    series: tuple[Series, ...] = ()
    topics: tuple[str, ...] = ()


@dataclass(frozen=True)
class Split:
    """Panels or splits side by side (``row``) or stacked (``column``), with their weights."""

    direction: Literal["row", "column"]
    items: tuple[tuple[float, Panel | Split], ...]


#: The topic the map follows (the true position).
FOLLOW_TOPIC = "/uav/fix"
#: The map's topics and colours.
MAP_COLORS = {"/uav/fix": _hex(GREY), "/gnss/fix": _hex(ORANGE), "/nav/estimate": _hex(BLUE)}
#: What the 3-D panel draws (Lichtblick shows a topic only when its config says so).
SCENE_TOPICS = ("/scene/static", "/scene/flown", "/scene/uav", "/radio/map")
#: The radio map's grid (``foxglove.Grid``) coloured by its ``p_up``, 0 to 1 (the 3-D
#: panels' grid settings: Foxglove's ``BaseRendererGridTopicSettings``, Lichtblick's
#: ``panels/ThreeDeeRender/renderables/FoxgloveGrid.ts``).
RADIO_MAP_TOPIC = "/radio/map"
RADIO_MAP_COLOR = {
    "colorMode": "colormap",
    "colorMap": "turbo",
    "colorField": "p_up",
    "minValue": 0.0,
    "maxValue": 1.0,
    "explicitAlpha": 0.6,
}
EVENTS_TOPIC = "/events"
MAP_ZOOM = 14.0


def panels(
    station_names: tuple[str, ...],
    topics: Collection[str] | None = None,
    unwritten: Collection[str] = (),
) -> Split:
    """The layout for a log of stations ``station_names`` (one SNR series each) whose
    topics are ``topics`` (``None``: every topic a run can log) and which left the fields
    ``unwritten`` (``/topic.field``) out of every message; see :func:`keep`."""
    return keep(_all_panels(station_names), topics, unwritten)


def keep(node: Split, topics: Collection[str] | None, unwritten: Collection[str] = ()) -> Split:
    """``node`` naming only ``topics``: each panel's series on other topics or on a field in
    ``unwritten`` (``/topic.field``, any index) and its topics on others are dropped, then
    each panel left without any (and each split left empty)."""
    if topics is None and not unwritten:
        return node
    have, gone = set(topics or ()), set(unwritten)

    def shown(s: Series) -> bool:
        return (topics is None or s.topic in have) and s.value.split("[", 1)[0] not in gone

    def prune(item: Panel | Split) -> Panel | Split | None:
        if isinstance(item, Split):
            kept = tuple((w, k) for w, i in item.items if (k := prune(i)) is not None)
            return Split(item.direction, kept) if kept else None
        series = tuple(s for s in item.series if shown(s))
        named = tuple(t for t in item.topics if topics is None or t in have)
        if not series and not named:
            return None
        return Panel(item.kind, item.key, item.title, series=series, topics=named)

    kept = prune(node)
    return kept if isinstance(kept, Split) else Split(node.direction, ())


def _all_panels(station_names: tuple[str, ...]) -> Split:
    snr = tuple(
        Series(f"/link/snr.snr_db[{i}]", f"{name} (dB)") for i, name in enumerate(station_names)
    ) + (Series("/link/snr.min_snr_db", "S_min (dB)", _hex(RED), dashed=True),)

    def plot(key: str, title: str, *series: Series) -> Panel:
        return Panel("plot", key, title, series=series)

    left = Split(
        "column",
        (
            (1.0, Panel("map", "map", "map", topics=(*MAP_COLORS, "/map"))),
            (1.0, Panel("3d", "scene", "3D", topics=SCENE_TOPICS)),
        ),
    )
    right = Split(
        "column",
        (
            (1.0, plot("snr", "SNR and S_min", *snr)),
            (
                1.0,
                plot(
                    "outage",
                    "outage against tau_max",
                    Series("/link/state.outage_s", "current outage (s)", _hex(RED)),
                    Series("/link/state.max_disconnect_s", "tau_max (s)", _hex(BLUE), True),
                ),
            ),
            (
                0.6,
                Panel(
                    "states",
                    "link",
                    "link",
                    series=(
                        Series("/link/state.connected", "connected"),
                        Series("/link/state.serving_name", "serving station"),
                        Series("/flight/state.active_leg", "active leg"),
                    ),
                ),
            ),
            (
                1.0,
                plot(
                    "speeds",
                    "airspeed and ground speed",
                    Series("/flight/state.airspeed_mps", "airspeed (m/s)", _hex(BLUE)),
                    Series("/flight/state.ground_speed_mps", "ground speed (m/s)", _hex(GREEN)),
                ),
            ),
            (
                1.0,
                plot(
                    "flight",
                    "flight",
                    Series("/flight/state.altitude_m", "altitude (m)", _hex(COVER)),
                    Series("/flight/state.cross_track_m", "cross-track error (m)", _hex(GREEN)),
                ),
            ),
            (1.0, Panel("log", "events", "events", topics=(EVENTS_TOPIC,))),
        ),
    )
    return Split("row", ((1.2, left), (1.0, right)))


def leaves(node: Panel | Split) -> list[Panel]:
    """The panels of ``node``, left to right, top to bottom."""
    if isinstance(node, Panel):
        return [node]
    return [p for _, item in node.items for p in leaves(item)]


# -- Foxglove ------------------------------------------------------------------------------


def _foxglove_panel(p: Panel) -> Any:
    def series(s: Series) -> fl.PlotSeries:
        kw: dict[str, Any] = {"line_style": "dashed"} if s.dashed else {}
        return fl.PlotSeries(value=s.value, label=s.label, color=s.color, **kw)

    if p.kind == "map":
        return fl.MapPanel(
            title=p.title,
            config=fl.MapConfig(
                follow_topic=FOLLOW_TOPIC if FOLLOW_TOPIC in p.topics else None,
                zoom_level=MAP_ZOOM,
                topic_colors=_map_colors(p),
            ),
        )
    if p.kind == "3d":
        return fl.ThreeDeePanel(
            title=p.title,
            config=fl.ThreeDeeConfig(
                follow_tf=UAV_FRAME,
                fixed_frame=FRAME,
                follow_mode="follow-position",
                topics={
                    t: fl.BaseRendererGridTopicSettings(
                        visible=True,
                        color_mode="colormap",
                        color_map="turbo",
                        color_field="p_up",
                        min_value=0.0,
                        max_value=1.0,
                        explicit_alpha=0.6,
                        frame_locked=True,
                    )
                    for t in p.topics
                    if t == RADIO_MAP_TOPIC
                },
            ),
        )
    if p.kind == "plot":
        return fl.PlotPanel(
            title=p.title,
            config=fl.PlotConfig(paths=[series(s) for s in p.series], show_legend=True),
        )
    if p.kind == "states":
        return fl.StateTransitionsPanel(
            title=p.title,
            config=fl.StateTransitionsConfig(
                paths=[fl.StateTransitionsSeries(value=s.value, label=s.label) for s in p.series]
            ),
        )
    return fl.LogPanel(title=p.title, config=fl.LogConfig(topic_to_render=p.topics[0]))


def _map_colors(p: Panel) -> dict[str, str]:
    """The map panel's coloured topics among those it names."""
    return {t: c for t, c in MAP_COLORS.items() if t in p.topics}


def _foxglove(node: Panel | Split) -> Any:
    if isinstance(node, Panel):
        return _foxglove_panel(node)
    return fl.SplitContainer(
        direction=node.direction,
        items=[fl.SplitItem(proportion=w, content=_foxglove(item)) for w, item in node.items],
    )


def run_layout(
    station_names: tuple[str, ...],
    topics: Collection[str] | None = None,
    unwritten: Collection[str] = (),
) -> fl.Layout:
    """The Foxglove layout (``run.layout.json``) for a log of stations ``station_names``
    whose topics are ``topics``, without the fields ``unwritten`` (:func:`panels`)."""
    return fl.Layout(content=_foxglove(panels(station_names, topics, unwritten)))


# -- Lichtblick ----------------------------------------------------------------------------
# Paths below are in github.com/lichtblick-suite/lichtblick, packages/suite-base/src/.

#: Panel kind -> Lichtblick's panel type (``panels/index.ts``; each panel's ``panelType``).
LICHTBLICK_TYPES: dict[PanelKind, str] = {
    "map": "map",
    "3d": "3D",
    "plot": "Plot",
    "states": "StateTransitions",
    "log": "RosOut",  # panels/Log/index.tsx: the legacy name, kept by Lichtblick
}
#: The config key of a panel's title (``util/layout.ts``, ``PANEL_TITLE_CONFIG_KEY``).
TITLE_KEY = "lichtblickPanelTitle"
#: The 3-D camera: far enough out to see a few hundred metres round the UAV (the fields of
#: ``panels/ThreeDeeRender/camera.ts``'s ``CameraState``; degrees and metres).
CAMERA = {"distance": 600.0, "phi": 50.0, "thetaOffset": 45.0, "far": 20000.0}


def _lichtblick_config(p: Panel) -> dict[str, Any]:
    if p.kind == "map":  # panels/Map/config.ts, Config
        return {
            "followTopic": FOLLOW_TOPIC if FOLLOW_TOPIC in p.topics else "",  # "": none
            "topicColors": _map_colors(p),
            "zoomLevel": MAP_ZOOM,
            "layer": "map",
            "disabledTopics": [],
            "customTileUrl": "",
        }
    if p.kind == "3d":  # panels/ThreeDeeRender/IRenderer.ts, RendererConfig
        return {
            "followTf": UAV_FRAME,
            "followMode": "follow-position",
            "cameraState": dict(CAMERA),
            "scene": {},
            "topics": {
                t: {"visible": True, **(RADIO_MAP_COLOR if t == RADIO_MAP_TOPIC else {})}
                for t in p.topics
            },
            # panels/ThreeDeeRender/renderables/Grids.ts, LayerSettingsGrid: 100 m cells on
            # the ground, 10 km round the area's corner (the frame's origin)
            "layers": {
                "grid": {
                    "layerId": "foxglove.Grid",
                    "instanceId": "grid",
                    "label": "Grid",
                    "visible": True,
                    "frameId": FRAME,
                    "size": 20000,
                    "divisions": 200,
                }
            },
        }
    # panels/Plot/utils/config.ts, PlotConfig and PlotPath (which has no line style: the
    # dashed series are solid here)
    if p.kind == "plot":
        return {
            "paths": [
                {
                    "value": s.value,
                    "label": s.label,
                    "enabled": True,
                    "timestampMethod": "receiveTime",  # the log time: the mission clock
                    **({"color": s.color} if s.color else {}),
                }
                for s in p.series
            ],
            "showLegend": True,
            "legendDisplay": "floating",
            "showPlotValuesInLegend": False,
            "showXAxisLabels": True,
            "showYAxisLabels": True,
            "isSynced": True,
            "xAxisVal": "timestamp",
            "sidebarDimension": 240,
        }
    if p.kind == "states":  # panels/StateTransitions/types.ts, StateTransitionConfig
        return {
            "paths": [
                {
                    "value": s.value,
                    "label": s.label,
                    "enabled": True,
                    "timestampMethod": "receiveTime",
                }
                for s in p.series
            ],
            "isSynced": True,
        }
    # panels/Log/types.ts, Config: minLogLevel 1 (DEBUG) shows every level
    return {"searchTerms": [], "minLogLevel": 1, "topicToRender": p.topics[0]}


def lichtblick_id(p: Panel) -> str:
    """The panel's id, ``Type!key`` (``util/layout.ts``: ``getPanelTypeFromId`` reads the type
    before the ``!``)."""
    return f"{LICHTBLICK_TYPES[p.kind]}!{p.key}"


def _mosaic(node: Panel | Split) -> str | dict[str, Any] | None:
    """A react-mosaic tree (binary: ``direction``, ``first``, ``second``,
    ``splitPercentage`` of the first): an n-way split becomes nested halves with the same
    shares; ``None`` for no panel at all."""
    if isinstance(node, Panel):
        return lichtblick_id(node)
    if not node.items:
        return None
    (w, first), *rest = node.items
    if not rest:
        return _mosaic(first)
    total = w + sum(v for v, _ in rest)
    second = rest[0][1] if len(rest) == 1 else Split(node.direction, tuple(rest))
    return {
        "direction": node.direction,
        "first": _mosaic(first),
        "second": _mosaic(second),
        "splitPercentage": round(100.0 * w / total, 3),
    }


def lichtblick_layout(
    station_names: tuple[str, ...],
    topics: Collection[str] | None = None,
    unwritten: Collection[str] = (),
) -> dict[str, Any]:
    """Lichtblick's layout data (``context/CurrentLayoutContext/actions.ts``, ``LayoutData``)
    for a log of stations ``station_names`` whose topics are ``topics``, without the fields
    ``unwritten`` (:func:`panels`):
    ``configById`` (panel id -> its config),
    ``globalVariables``, ``userNodes``, ``playbackConfig`` (real time) and the mosaic
    ``layout`` whose leaves are the ids of ``configById``."""
    tree = panels(station_names, topics, unwritten)
    return {
        "configById": {
            lichtblick_id(p): {**_lichtblick_config(p), TITLE_KEY: p.title} for p in leaves(tree)
        },
        "globalVariables": {},
        "userNodes": {},
        "playbackConfig": {"speed": 1.0},
        "layout": _mosaic(tree),
    }


# -- files ---------------------------------------------------------------------------------


def layout_path(mcap_path: str | Path) -> Path:
    """``run.mcap`` -> ``run.layout.json`` beside it (Foxglove)."""
    p = Path(mcap_path)
    return p.with_name(p.stem + LAYOUT_SUFFIX)


def lichtblick_path(mcap_path: str | Path) -> Path:
    """``run.mcap`` -> ``run.lichtblick.json`` beside it."""
    p = Path(mcap_path)
    return p.with_name(p.stem + LICHTBLICK_SUFFIX)


def write_layout(
    mcap_path: str | Path,
    station_names: tuple[str, ...],
    topics: Collection[str] | None = None,
    unwritten: Collection[str] = (),
) -> Path:
    """Write the Foxglove layout beside the log at ``mcap_path`` (whose topics are
    ``topics``, the fields ``unwritten`` in none of its messages); returns its path. An
    ``OSError`` is the caller's to report."""
    path = layout_path(mcap_path)
    layout = run_layout(station_names, topics, unwritten)
    text = json.dumps(json.loads(layout.to_json()), indent=2) + "\n"
    path.write_text(text, encoding="utf-8")
    return path


def write_lichtblick_layout(
    mcap_path: str | Path,
    station_names: tuple[str, ...],
    topics: Collection[str] | None = None,
    unwritten: Collection[str] = (),
) -> Path:
    """Write the Lichtblick layout beside the log at ``mcap_path`` (whose topics are
    ``topics``, the fields ``unwritten`` in none of its messages); returns its path. An
    ``OSError`` is the caller's to report."""
    path = lichtblick_path(mcap_path)
    data = lichtblick_layout(station_names, topics, unwritten)
    path.write_text(json.dumps(data, indent=2) + "\n", "utf-8")
    return path
