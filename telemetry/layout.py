"""``run.layout.json``: the Foxglove layout a run's log opens with, made with the SDK's layout
types (``foxglove.layouts``; part of the Foxglove seam with :mod:`telemetry.mcap_log`).

Left: the Map panel (the true position ``/uav/fix``, the GNSS fixes ``/gnss/fix`` and the
filter's estimate ``/nav/estimate`` in their own colours, and the ``/map`` layer) over the
3-D panel, which follows frame ``uav`` in frame ``enu`` and draws ``/scene/*``. Right, top to
bottom: SNR to each station with ``S_min``; the current outage against ``tau_max``; the link
state, the serving station and the active leg; airspeed and ground speed; altitude and
cross-track error; the event log (``/events``).
"""

from __future__ import annotations

import json
from pathlib import Path

import foxglove.layouts as fl

from telemetry.scene import BLUE, COVER, FRAME, GREEN, GREY, ORANGE, RED, UAV_FRAME

#: The layout file beside a log ``run.mcap``.
LAYOUT_SUFFIX = ".layout.json"


def _hex(c: tuple[float, float, float, float]) -> str:
    return "#" + "".join(f"{int(255 * v):02x}" for v in c[:3])


def run_layout(station_names: tuple[str, ...]) -> fl.Layout:
    """The layout for a log of stations ``station_names`` (one SNR series each)."""

    def series(value: str, label: str, color: str | None = None, **kw: object) -> fl.PlotSeries:
        # timed by the log time: the mission clock (the project messages carry no header)
        return fl.PlotSeries(value=value, label=label, color=color, **kw)  # type: ignore[arg-type]

    snr = [series(f"/link/snr.snr_db[{i}]", f"{name} (dB)") for i, name in enumerate(station_names)]
    snr.append(series("/link/snr.min_snr_db", "S_min (dB)", _hex(RED), line_style="dashed"))
    outage = [
        series("/link/state.outage_s", "current outage (s)", _hex(RED)),
        series("/link/state.max_disconnect_s", "tau_max (s)", _hex(BLUE), line_style="dashed"),
    ]
    speeds = [
        series("/flight/state.airspeed_mps", "airspeed (m/s)", _hex(BLUE)),
        series("/flight/state.ground_speed_mps", "ground speed (m/s)", _hex(GREEN)),
    ]
    flight = [
        series("/flight/state.altitude_m", "altitude (m)", _hex(COVER)),
        series("/flight/state.cross_track_m", "cross-track error (m)", _hex(GREEN)),
    ]
    states = fl.StateTransitionsPanel(
        title="link",
        config=fl.StateTransitionsConfig(
            paths=[
                fl.StateTransitionsSeries(value="/link/state.connected", label="connected"),
                fl.StateTransitionsSeries(
                    value="/link/state.serving_name", label="serving station"
                ),
                fl.StateTransitionsSeries(value="/flight/state.active_leg", label="active leg"),
            ]
        ),
    )
    left = fl.SplitContainer(
        direction="column",
        items=[
            fl.SplitItem(
                content=fl.MapPanel(
                    title="map",
                    config=fl.MapConfig(
                        follow_topic="/uav/fix",
                        zoom_level=14.0,
                        topic_colors={
                            "/uav/fix": _hex(GREY),
                            "/gnss/fix": _hex(ORANGE),
                            "/nav/estimate": _hex(BLUE),
                        },
                    ),
                )
            ),
            fl.SplitItem(
                content=fl.ThreeDeePanel(
                    title="3D",
                    config=fl.ThreeDeeConfig(
                        follow_tf=UAV_FRAME, fixed_frame=FRAME, follow_mode="follow-position"
                    ),
                )
            ),
        ],
    )
    right = fl.SplitContainer(
        direction="column",
        items=[
            fl.SplitItem(
                content=fl.PlotPanel(
                    title="SNR and S_min", config=fl.PlotConfig(paths=snr, show_legend=True)
                )
            ),
            fl.SplitItem(
                content=fl.PlotPanel(
                    title="outage against tau_max",
                    config=fl.PlotConfig(paths=outage, show_legend=True),
                )
            ),
            fl.SplitItem(proportion=0.6, content=states),
            fl.SplitItem(
                content=fl.PlotPanel(
                    title="airspeed and ground speed",
                    config=fl.PlotConfig(paths=speeds, show_legend=True),
                )
            ),
            fl.SplitItem(
                content=fl.PlotPanel(
                    title="flight", config=fl.PlotConfig(paths=flight, show_legend=True)
                )
            ),
            fl.SplitItem(
                content=fl.LogPanel(title="events", config=fl.LogConfig(topic_to_render="/events"))
            ),
        ],
    )
    return fl.Layout(
        content=fl.SplitContainer(
            direction="row",
            items=[fl.SplitItem(proportion=1.2, content=left), fl.SplitItem(content=right)],
        )
    )


def layout_path(mcap_path: str | Path) -> Path:
    """``run.mcap`` -> ``run.layout.json`` beside it."""
    p = Path(mcap_path)
    return p.with_name(p.stem + LAYOUT_SUFFIX)


def write_layout(mcap_path: str | Path, station_names: tuple[str, ...]) -> Path:
    """Write the layout beside the log at ``mcap_path``; returns its path. An ``OSError``
    is the caller's to report."""
    path = layout_path(mcap_path)
    text = json.dumps(json.loads(run_layout(station_names).to_json()), indent=2) + "\n"
    path.write_text(text, encoding="utf-8")
    return path
