"""The reference for ``telemetry.rerun_log``: the same recording written with rerun's high-level
archetype API (``rec.log(path, rr.LineStrips3D(...))``, ``rr.Points3D.columns(...)``), which is
what the module did before it assembled Arrow record batches itself. ``test_rerun`` checks that
both write the same chunks (entity paths, component descriptors and Arrow types, values).
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
import rerun as rr
from numpy.typing import NDArray

from flightsim.track import TrackBlock
from scenarios.coverage import coverage_disks
from scenarios.model import Scenario
from telemetry.geo import circle_xy, geodetic
from telemetry.records import LinkTrace
from telemetry.rerun_log import (
    _BLUE,
    _CYAN,
    _GREEN,
    _GREY,
    _PALETTE,
    _RED,
    APPLICATION_ID,
    TIMELINE,
    _runs,
    area_outline,
    link_events,
)


def write_reference(
    path: Path,
    scenario: Scenario,
    waypoints_m: NDArray[np.float64],
    track: TrackBlock,
    trace: LinkTrace,
    *,
    max_disconnect_s: float,
    summary: dict[str, Any] | None = None,
) -> None:
    rec = rr.RecordingStream(APPLICATION_ID, recording_id="reference", send_properties=False)
    rec.save(path)
    rec.set_log_time_enabled(False)
    rec.set_log_tick_enabled(False)
    try:
        _static(rec, scenario, np.asarray(waypoints_m, dtype=np.float64).reshape(-1, 2), trace)
        if trace.n:
            _track(rec, scenario, track, trace, max_disconnect_s)
        if summary is not None:
            rec.log(
                "events/summary",
                rr.TextLog(f"verdict {summary.verdict}: {summary.reason}"),
                static=True,
            )
    finally:
        rec.disconnect()


def _static(
    rec: rr.RecordingStream, scenario: Scenario, wp: NDArray[np.float64], trace: LinkTrace
) -> None:
    h = scenario.uav.altitude_m
    area = scenario.area
    rec.log("world", rr.ViewCoordinates.RIGHT_HAND_Z_UP, static=True)  # x east, y north, z up
    rec.log("world/area", rr.LineStrips3D([area_outline(area)], colors=[_GREY]), static=True)
    names = list(trace.station_names)
    if scenario.stations:
        st = np.array([(s.x_m, s.y_m, s.height_m) for s in scenario.stations], dtype=np.float64)
        colors = [_PALETTE[i % len(_PALETTE)] for i in range(len(st))]
        rec.log(
            "world/stations", rr.Points3D(st, radii=15.0, labels=names, colors=colors), static=True
        )
        masts = [np.array([[x, y, 0.0], [x, y, z]]) for x, y, z in st]
        rec.log("world/stations/masts", rr.LineStrips3D(masts, colors=[_GREY]), static=True)
        disks = coverage_disks(scenario)
        circles = [
            np.column_stack([c := circle_xy(float(x), float(y), float(r)), np.full(len(c), h)])
            for x, y, r in disks
            if r > 0
        ]
        if circles:
            closed = [np.vstack([c, c[:1]]) for c in circles]
            rec.log("world/coverage", rr.LineStrips3D(closed, colors=[_CYAN]), static=True)
            covered = disks[disks[:, 2] > 0]
            rec.log(
                "world/coverage/disks",
                rr.Cylinders3D(
                    lengths=np.full(len(covered), 1.0),
                    radii=covered[:, 2],
                    centers=np.column_stack([covered[:, :2], np.full(len(covered), h)]),
                    colors=[(51, 191, 242, 40)],
                    fill_mode="solid",
                ),
                static=True,
            )
            lat, lon, _ = geodetic(area, np.vstack(closed))
            geo_circles = np.split(np.column_stack([lat, lon]), len(closed))
            rec.log(
                "map/coverage", rr.GeoLineStrings(lat_lon=geo_circles, colors=[_CYAN]), static=True
            )
        lat, lon, _ = geodetic(area, st)
        rec.log(
            "map/stations",
            rr.GeoPoints(
                lat_lon=np.column_stack([lat, lon]), radii=rr.Radius.ui_points(8.0), colors=colors
            ),
            static=True,
        )
        rec.log("snr/stations", rr.SeriesLines(colors=colors, names=names), static=True)
    if len(wp):
        rec.log(
            "world/plan",
            rr.LineStrips3D([np.column_stack([wp, np.full(len(wp), h)])], colors=[_BLUE]),
            static=True,
        )
        lat, lon, _ = geodetic(area, np.column_stack([wp, np.zeros(len(wp))]))
        rec.log(
            "map/plan",
            rr.GeoLineStrings(lat_lon=[np.column_stack([lat, lon])], colors=[_BLUE]),
            static=True,
        )
    rec.log(
        "snr/best", rr.SeriesLines(colors=[(20, 20, 20)], names="best", widths=2.5), static=True
    )
    rec.log("snr/min", rr.SeriesLines(colors=[_RED], names="S_min", widths=1.5), static=True)
    rec.log("outage/current_s", rr.SeriesLines(colors=[_RED], names="current outage"), static=True)
    rec.log("outage/limit_s", rr.SeriesLines(colors=[(20, 20, 20)], names="tau_max"), static=True)


def _track(
    rec: rr.RecordingStream,
    scenario: Scenario,
    track: TrackBlock,
    trace: LinkTrace,
    max_disconnect_s: float,
) -> None:
    t = np.asarray(trace.t_s, dtype=np.float64)
    times = [rr.TimeColumn(TIMELINE, duration=t)]
    pos = np.asarray(track.pos_enu_m, dtype=np.float64)
    latlon = np.column_stack([track.lat_deg, track.lon_deg])
    state_colors = np.where(trace.connected[:, None], np.array(_GREEN), np.array(_RED)).astype(
        np.uint8
    )

    strips, strip_colors, geo, geo_colors = [], [], [], []
    for a, b, conn in _runs(trace.connected):
        strips.append(pos[a : b + 1])
        geo.append(latlon[a : b + 1])
        strip_colors.append(_GREEN if conn else _RED)
        geo_colors.append(_GREEN if conn else _RED)
    rec.log("world/track", rr.LineStrips3D(strips, colors=strip_colors), static=True)
    rec.log("map/track", rr.GeoLineStrings(lat_lon=geo, colors=geo_colors), static=True)

    rec.send_columns(
        "world/uav",
        indexes=times,
        columns=rr.Points3D.columns(
            positions=pos, colors=state_colors, radii=np.full(len(t), 12.0, dtype=np.float32)
        ),
    )
    rec.send_columns(
        "map/uav",
        indexes=times,
        columns=rr.GeoPoints.columns(positions=latlon, colors=state_colors),
    )
    if trace.snr_db.shape[1]:  # one series a station, in one entity: one call, not one each
        rec.send_columns(
            "snr/stations", indexes=times, columns=rr.Scalars.columns(scalars=trace.snr_db)
        )
    best = np.where(np.isfinite(trace.best_snr_db), trace.best_snr_db, np.nan)
    rec.send_columns("snr/best", indexes=times, columns=rr.Scalars.columns(scalars=best))
    rec.send_columns(
        "snr/min",
        indexes=times,
        columns=rr.Scalars.columns(scalars=np.full(len(t), trace.min_snr_db)),
    )
    rec.send_columns(
        "outage/current_s", indexes=times, columns=rr.Scalars.columns(scalars=trace.outage_s)
    )
    rec.send_columns(
        "outage/limit_s",
        indexes=times,
        columns=rr.Scalars.columns(scalars=np.full(len(t), max_disconnect_s)),
    )

    ev_t, ev_text, ev_level = link_events(trace, max_disconnect_s)
    if len(ev_t):
        rec.send_columns(
            "events/link",
            indexes=[rr.TimeColumn(TIMELINE, duration=ev_t)],
            columns=rr.TextLog.columns(text=ev_text, level=ev_level),
        )
