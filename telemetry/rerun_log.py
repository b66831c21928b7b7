"""The rerun seam.

:class:`RecordingWriter` saves one run as a ``.rrd`` file as its samples come in
(:func:`write_recording`: a finished run's, in one go) with a default blueprint: a 3-D view
(``world/``: area, stations, coverage circles at the flight altitude, planned path, flown
track coloured by link state, the UAV over time), a map view (``map/``: the same from
latitude/longitude), time series of each station's SNR (``snr/stations``, one series a
station, named after it), the best SNR and the ``S_min`` line
(``snr/``), the current outage length against ``tau_max`` (``outage/``) and a text log of
outages and handovers (``events``). Everything goes in as Arrow record batches (see
:class:`_Columns`): static ones (the scene first, the flown track's strips at the end), and the
time-varying data as columns on the single timeline ``sim_time`` (simulation seconds), a batch
every few simulated seconds; the log-time and log-tick timelines are off, so
the recording's content depends on the run alone (its chunk ids still differ). The only
module that imports ``rerun`` (and ``pyarrow``, for those batches).
"""

from __future__ import annotations

import functools
import tempfile
from pathlib import Path
from typing import Any

import numpy as np
import pyarrow as pa
import rerun as rr
import rerun.blueprint as rrb
import rerun_bindings
from numpy.typing import NDArray
from rerun.chunk import Chunk, RrdReader

from flightsim.track import TrackBlock
from scenarios.coverage import coverage_disks
from scenarios.errors import InputError
from scenarios.model import Area, Scenario
from telemetry.geo import circle_xy, geodetic
from telemetry.messages import BLUE, COVER, GREEN, GREY, RED, SampleLink
from telemetry.records import LinkTrace
from telemetry.summary import Summary

TIMELINE = "sim_time"
APPLICATION_ID = "tether"


def _rgba8(color: tuple[float, ...]) -> tuple[int, ...]:
    """A colour of :mod:`telemetry.messages` (0..1 floats) as rerun's 0..255."""
    return tuple(round(255 * c) for c in color)


# the log's colours (telemetry.messages), so that Foxglove and rerun draw alike
_GREEN = _rgba8(GREEN)
_RED = _rgba8(RED)
_BLUE = _rgba8(BLUE)
_GREY = _rgba8(GREY)
_CYAN = (*_rgba8(COVER)[:3], 200)  # the circles a little more transparent than the log's
_PALETTE = [
    (31, 119, 180),
    (255, 127, 14),
    (44, 160, 44),
    (214, 39, 40),
    (148, 103, 189),
    (140, 86, 75),
    (227, 119, 194),
    (127, 127, 127),
    (188, 189, 34),
    (23, 190, 207),
]


def blueprint() -> rrb.Blueprint:
    """3-D view and map side by side, the SNR and outage time series below the map."""
    return rrb.Blueprint(
        rrb.Horizontal(
            rrb.Spatial3DView(origin="world", name="3D (ENU m)"),
            rrb.Vertical(
                rrb.MapView(origin="map", name="Map"),
                rrb.TimeSeriesView(origin="snr", name="SNR (dB)"),
                rrb.TimeSeriesView(origin="outage", name="Outage (s)"),
                rrb.TextLogView(origin="events", name="Events"),
                row_shares=[3, 2, 2, 1],
            ),
            column_shares=[3, 2],
        ),
        collapse_panels=True,
    )


def _runs(mask: NDArray[np.bool_]) -> list[tuple[int, int, bool]]:
    """Maximal runs ``(start, stop_inclusive, value)`` of a boolean array, each extended by
    one sample so consecutive strips join."""
    n = len(mask)
    if n == 0:
        return []
    edges = np.flatnonzero(mask[1:] != mask[:-1]) + 1
    starts = np.concatenate([[0], edges])
    stops = np.concatenate([edges, [n - 1]])
    return [(int(a), int(b), bool(mask[a])) for a, b in zip(starts, stops, strict=True)]


def write_recording(
    path: str | Path,
    scenario: Scenario,
    waypoints_m: NDArray[np.float64],
    track: TrackBlock,
    trace: LinkTrace,
    *,
    max_disconnect_s: float,
    recording_id: str,
    summary: Summary | None = None,
) -> None:
    """Save a finished run as ``path`` (a ``.rrd`` file) in one go; see :class:`RecordingWriter`
    for the parameters (``track`` and ``trace``: the whole run, ``N`` samples)."""
    rec = RecordingWriter(
        path,
        scenario,
        waypoints_m,
        trace.station_names,
        trace.min_snr_db,
        max_disconnect_s=max_disconnect_s,
        recording_id=recording_id,
    )
    try:
        if trace.n:
            rec.rows(track, trace)
    finally:
        rec.close(trace, summary)


class RecordingWriter:
    """One run's recording, sent as its samples come in (see the module docstring).

    The static scene goes out first; the time series every ``send_every_s`` simulated seconds
    (a batch each); the flown track's strips (coloured by the link state of the whole run) and
    the text log of outages and handovers at :meth:`close`.

    Parameters
    ----------
    path : str or Path
        The recording; missing folders are created.
    scenario : Scenario
        Area, stations and altitude for the static scene.
    waypoints_m : ndarray, shape (P, 2)
        The planned path (ENU m); may be empty.
    names : tuple of str
        The stations' names; ``min_snr_db`` the ``S_min`` line (dB).
    max_disconnect_s : float
        ``tau_max`` (s), drawn beside the current outage length.
    recording_id : str
        Stored as the recording's id (pass one that depends on the run alone).
    """

    def __init__(
        self,
        path: str | Path,
        scenario: Scenario,
        waypoints_m: NDArray[np.float64],
        names: tuple[str, ...],
        min_snr_db: float,
        *,
        max_disconnect_s: float,
        recording_id: str,
        send_every_s: float = 2.5,
    ) -> None:
        p = Path(path)
        p.parent.mkdir(parents=True, exist_ok=True)
        self._waypoints = np.asarray(waypoints_m, dtype=np.float64).reshape(-1, 2)
        self._names = names
        self._min_snr_db = float(min_snr_db)
        self._limit = float(max_disconnect_s)
        self._every = send_every_s
        self._pending: list[tuple[TrackBlock, SampleLink]] = []
        self._points: list[tuple[NDArray[np.float64], NDArray[np.float64]]] = []  # sent so far
        self._rec = rr.RecordingStream(
            APPLICATION_ID, recording_id=recording_id, send_properties=False
        )
        self._closed = False
        try:
            _save_with_blueprint(self._rec, p)
        except (OSError, RuntimeError) as exc:
            raise InputError(f"{p}: cannot write the rerun recording: {exc}") from None
        self._rec.set_log_time_enabled(False)
        self._rec.set_log_tick_enabled(False)
        scene = _Columns()
        _static(scene, scenario, self._waypoints, names)
        scene.send(self._rec)

    def rows(self, track: TrackBlock, link: SampleLink) -> None:
        """The next samples' track and link rows (the same number)."""
        if len(track.t_s):
            self._pending.append((track, link))
            if track.t_s[-1] - self._pending[0][0].t_s[0] >= self._every:
                self._send_series()

    def close(self, trace: LinkTrace | None, summary: Summary | None = None) -> None:
        """Send the rest: the series still held, the static scene with the flown track of
        ``trace`` (the whole run's; ``None`` for none) and the text log; close the file."""
        if self._closed:
            return
        self._closed = True
        try:
            self._send_series()
            static = _Columns()
            batches = [static]
            if trace is not None and trace.n:
                pos = np.concatenate([p for p, _ in self._points]).reshape(-1, 3)
                latlon = np.concatenate([g for _, g in self._points]).reshape(-1, 2)
                batches += _track_strips(static, pos, latlon, trace, self._limit)
            if summary is not None:
                static.add(
                    "events/summary",
                    rr.TextLog,
                    "text",
                    f"verdict {summary.verdict}: {summary.reason}",
                )
            for columns in batches:
                columns.send(self._rec)
        finally:
            self._rec.disconnect()  # flushes and closes the file

    def _send_series(self) -> None:
        if not self._pending:
            return
        tracks = [t for t, _ in self._pending]
        links = [lk for _, lk in self._pending]
        self._pending = []
        pos = np.concatenate([t.pos_enu_m for t in tracks])
        latlon = np.column_stack(
            [
                np.concatenate([t.lat_deg for t in tracks]),
                np.concatenate([t.lon_deg for t in tracks]),
            ]
        )
        self._points.append((pos, latlon))

        def cat(name: str) -> NDArray[Any]:
            return np.concatenate([getattr(lk, name) for lk in links])

        _series(
            np.concatenate([t.t_s for t in tracks]),
            pos,
            latlon,
            cat("connected"),
            cat("snr_db").reshape(len(pos), len(self._names)),
            cat("best_snr_db"),
            cat("outage_s"),
            self._min_snr_db,
            self._limit,
        ).send(self._rec)


@functools.cache
def _descriptor(archetype: type, component: str) -> tuple[str, dict[bytes, bytes], Any]:
    """``(component name, Arrow field metadata, batch class)`` of ``archetype``'s
    ``component``, as rerun describes it (``rr.Points3D.descriptor_positions()``)."""
    d = getattr(archetype, f"descriptor_{component}")()
    metadata = {
        b"rerun:kind": b"data",
        b"rerun:archetype": d.archetype.encode(),
        b"rerun:component": d.component.encode(),
        b"rerun:component_type": d.component_type.encode(),
    }
    batch = getattr(rr.components, d.component_type.rsplit(".", 1)[1] + "Batch")
    return d.component, metadata, batch


class _Columns:
    """Component columns of one Arrow record batch, sent as one chunk an entity: static (one
    row) or on the ``sim_time`` timeline (a row a time).

    rerun's archetype API (``rec.log(path, rr.Points3D(...))``) costs about 0.25 ms of Python a
    call, most of a short run's recording; here each column is encoded by rerun's own
    component batch class and described by the archetype's descriptor, so the chunks are the
    ones that API writes (``tests/telemetry/rerun_reference.py`` writes them that way and
    ``test_rerun`` compares), sent with one ``send_chunks`` a batch.
    """

    def __init__(self, times_s: NDArray[np.float64] | None = None) -> None:
        self._fields: list[pa.Field] = []
        self._arrays: list[pa.Array] = []
        self._rows = 1
        if times_s is not None:
            index = rr.TimeColumn(TIMELINE, duration=np.asarray(times_s, dtype=np.float64)).times
            self._rows = len(index)
            self._fields.append(
                pa.field(
                    TIMELINE,
                    index.type,
                    metadata={b"rerun:kind": b"index", b"rerun:index_name": TIMELINE.encode()},
                )
            )
            self._arrays.append(index)
        self._timed = times_s is not None

    def add(
        self, entity: str, archetype: type, component: str, values: Any, width: int = 1
    ) -> None:
        """Add ``archetype``'s ``component`` of ``entity``: all of ``values`` in the one row of a
        static batch, ``width`` instances a row of a timed one."""
        name, metadata, batch = _descriptor(archetype, component)
        flat = batch(values).as_arrow_array()
        if self._timed:
            offsets = np.arange(self._rows + 1, dtype=np.int32) * width
            if offsets[-1] != len(flat):
                raise ValueError(f"{entity} {name}: {len(flat)} values for {self._rows} rows")
        else:
            offsets = np.array([0, len(flat)], dtype=np.int32)
        rows = pa.ListArray.from_arrays(pa.array(offsets), flat)
        path = "/" + entity.strip("/")
        self._fields.append(
            pa.field(
                f"{path}:{name}",
                rows.type,
                metadata={b"rerun:entity_path": path.encode()} | metadata,
            )
        )
        self._arrays.append(rows)

    def send(self, rec: rr.RecordingStream) -> None:
        if len(self._arrays) == int(self._timed):
            return  # nothing but the index
        batch = pa.RecordBatch.from_arrays(self._arrays, schema=pa.schema(self._fields))
        rec.send_chunks(Chunk.from_record_batch(batch, index=TIMELINE if self._timed else None))


@functools.cache
def _blueprint_chunks() -> tuple[Chunk, ...]:
    """The default blueprint as chunks, made once a process: :func:`blueprint` saved as a
    ``.rbl`` and read back."""
    with tempfile.TemporaryDirectory() as tmp:
        f = Path(tmp) / "blueprint.rbl"
        blueprint().save(APPLICATION_ID, f)
        reader = RrdReader(f)
        (store,) = reader.blueprints()
        return tuple(reader.stream(store=store))


def _save_with_blueprint(rec: rr.RecordingStream, path: Path) -> None:
    """``rec.save(path, default_blueprint=blueprint())``, from the chunks of
    :func:`_blueprint_chunks`: building a blueprint through the blueprint API costs about
    2 ms a recording. rerun (pinned to 0.41 in ``pyproject.toml``) has no public call that
    takes a ready blueprint stream, so this uses the three internals its own ``save`` uses;
    ``test_rerun`` checks the stored blueprint against one made by ``rec.save``."""
    stream = rr.RecordingStream._from_native(
        rerun_bindings.new_blueprint(
            application_id=APPLICATION_ID,
            make_default=False,
            make_thread_default=False,
            default_enabled=True,
        )
    )
    stream.send_chunks(_blueprint_chunks())
    memory = stream.memory_recording()
    try:
        rerun_bindings.save(
            path=str(path),
            default_blueprint=memory.storage,
            recording=rec.to_native(),
            write_footer=True,
        )
    except BaseException:
        memory.drain_as_bytes()  # left full, rerun warns on stderr as it is dropped
        raise


def area_outline(area: Area) -> NDArray[np.float64]:
    """The area's border at the ground, closed: ``(5, 3)`` ENU m."""
    w, h = area.width_m, area.height_m
    return np.array([[0, 0, 0], [w, 0, 0], [w, h, 0], [0, h, 0], [0, 0, 0]], dtype=np.float64)


def _static(
    out: _Columns, scenario: Scenario, wp: NDArray[np.float64], names_: tuple[str, ...]
) -> None:
    h = scenario.uav.altitude_m
    area = scenario.area
    # x east, y north, z up
    out.add("world", rr.ViewCoordinates, "xyz", rr.ViewCoordinates.RIGHT_HAND_Z_UP)
    out.add("world/area", rr.LineStrips3D, "strips", [area_outline(area)])
    out.add("world/area", rr.LineStrips3D, "colors", [_GREY])
    names = list(names_)
    # every geodetic point of the static scene in one conversion: coverage, stations, plan
    geo_parts: list[NDArray[np.float64]] = []
    closed: list[NDArray[np.float64]] = []
    colors: list[tuple[int, int, int]] = []
    if scenario.stations:
        st = np.array([(s.x_m, s.y_m, s.height_m) for s in scenario.stations], dtype=np.float64)
        colors = [_PALETTE[i % len(_PALETTE)] for i in range(len(st))]
        out.add("world/stations", rr.Points3D, "positions", st)
        out.add("world/stations", rr.Points3D, "radii", 15.0)
        out.add("world/stations", rr.Points3D, "colors", colors)
        out.add("world/stations", rr.Points3D, "labels", names)
        masts = [np.array([[x, y, 0.0], [x, y, z]]) for x, y, z in st]
        out.add("world/stations/masts", rr.LineStrips3D, "strips", masts)
        out.add("world/stations/masts", rr.LineStrips3D, "colors", [_GREY])
        disks = coverage_disks(scenario)
        closed = [
            np.column_stack([c := circle_xy(float(x), float(y), float(r)), np.full(len(c), h)])
            for x, y, r in disks
            if r > 0
        ]
        closed = [np.vstack([c, c[:1]]) for c in closed]
        if closed:
            out.add("world/coverage", rr.LineStrips3D, "strips", closed)
            out.add("world/coverage", rr.LineStrips3D, "colors", [_CYAN])
            covered = disks[disks[:, 2] > 0]
            entity = "world/coverage/disks"
            out.add(entity, rr.Cylinders3D, "lengths", np.full(len(covered), 1.0))
            out.add(entity, rr.Cylinders3D, "radii", covered[:, 2])
            out.add(
                entity,
                rr.Cylinders3D,
                "centers",
                np.column_stack([covered[:, :2], np.full(len(covered), h)]),
            )
            out.add(entity, rr.Cylinders3D, "colors", [(51, 191, 242, 40)])
            out.add(entity, rr.Cylinders3D, "fill_mode", "solid")
        geo_parts += [*closed, st]
    if len(wp):
        plan3 = np.column_stack([wp, np.full(len(wp), h)])
        geo_parts.append(np.column_stack([wp, np.zeros(len(wp))]))
    if geo_parts:
        lat, lon, _ = geodetic(area, np.vstack(geo_parts))
        latlon = np.split(np.column_stack([lat, lon]), np.cumsum([len(g) for g in geo_parts])[:-1])
    if scenario.stations:
        if closed:
            out.add("map/coverage", rr.GeoLineStrings, "line_strings", latlon[: len(closed)])
            out.add("map/coverage", rr.GeoLineStrings, "colors", [_CYAN])
        out.add("map/stations", rr.GeoPoints, "positions", latlon[len(closed)])
        out.add("map/stations", rr.GeoPoints, "radii", rr.Radius.ui_points(8.0))
        out.add("map/stations", rr.GeoPoints, "colors", colors)
        out.add("snr/stations", rr.SeriesLines, "colors", colors)
        out.add("snr/stations", rr.SeriesLines, "names", names)
    if len(wp):
        out.add("world/plan", rr.LineStrips3D, "strips", [plan3])
        out.add("world/plan", rr.LineStrips3D, "colors", [_BLUE])
        out.add("map/plan", rr.GeoLineStrings, "line_strings", [latlon[-1]])
        out.add("map/plan", rr.GeoLineStrings, "colors", [_BLUE])
    for entity, color, name, width in (
        ("snr/best", (20, 20, 20), "best", 2.5),
        ("snr/min", _RED, "S_min", 1.5),
        ("outage/current_s", _RED, "current outage", None),
        ("outage/limit_s", (20, 20, 20), "tau_max", None),
    ):
        out.add(entity, rr.SeriesLines, "colors", [color])
        out.add(entity, rr.SeriesLines, "names", name)
        if width is not None:
            out.add(entity, rr.SeriesLines, "widths", width)


def _series(
    t: NDArray[np.float64],
    pos: NDArray[np.float64],
    latlon: NDArray[np.float64],
    connected: NDArray[np.bool_],
    snr_db: NDArray[np.float64],
    best_snr_db: NDArray[np.float64],
    outage_s: NDArray[np.float64],
    min_snr_db: float,
    max_disconnect_s: float,
) -> _Columns:
    """The time series of some samples, as one batch."""
    state_colors = np.where(connected[:, None], np.array(_GREEN), np.array(_RED)).astype(np.uint8)
    timed = _Columns(t)
    timed.add("world/uav", rr.Points3D, "positions", pos)
    timed.add("world/uav", rr.Points3D, "colors", state_colors)
    timed.add("world/uav", rr.Points3D, "radii", np.full(len(t), 12.0, dtype=np.float32))
    timed.add("map/uav", rr.GeoPoints, "positions", latlon)
    timed.add("map/uav", rr.GeoPoints, "colors", state_colors)
    k = snr_db.shape[1]
    if k:  # one series a station, in one entity
        timed.add("snr/stations", rr.Scalars, "scalars", snr_db.reshape(-1), width=k)
    best = np.where(np.isfinite(best_snr_db), best_snr_db, np.nan)
    timed.add("snr/best", rr.Scalars, "scalars", best)
    timed.add("snr/min", rr.Scalars, "scalars", np.full(len(t), min_snr_db))
    timed.add("outage/current_s", rr.Scalars, "scalars", outage_s)
    timed.add("outage/limit_s", rr.Scalars, "scalars", np.full(len(t), max_disconnect_s))
    return timed


def _track_strips(
    static: _Columns,
    pos: NDArray[np.float64],
    latlon: NDArray[np.float64],
    trace: LinkTrace,
    max_disconnect_s: float,
) -> list[_Columns]:
    """The flown track (strips by link state) into ``static``; the text log as a batch."""
    strips, geo, strip_colors = [], [], []
    for a, b, conn in _runs(trace.connected):
        strips.append(pos[a : b + 1])
        geo.append(latlon[a : b + 1])
        strip_colors.append(_GREEN if conn else _RED)
    static.add("world/track", rr.LineStrips3D, "strips", strips)
    static.add("world/track", rr.LineStrips3D, "colors", strip_colors)
    static.add("map/track", rr.GeoLineStrings, "line_strings", geo)
    static.add("map/track", rr.GeoLineStrings, "colors", strip_colors)

    ev_t, ev_text, ev_level = link_events(trace, max_disconnect_s)
    if not len(ev_t):
        return []
    events = _Columns(ev_t)
    events.add("events/link", rr.TextLog, "text", ev_text)
    events.add("events/link", rr.TextLog, "level", ev_level)
    return [events]


def link_events(
    trace: LinkTrace, max_disconnect_s: float
) -> tuple[NDArray[np.float64], list[str], list[str]]:
    """The text log's entries in time order: ``(t_s, text, level)``, an outage's start and
    end (``ERROR`` when it is over ``max_disconnect_s``) and every handover."""
    ev_t: list[float] = []
    ev_text: list[str] = []
    ev_level: list[str] = []
    for o in trace.outages:
        over = o.duration_s > max_disconnect_s
        ev_t += [o.start_s, o.end_s]
        ev_text += [
            f"outage begins at {o.start_m:.0f} m",
            f"outage ends: {o.duration_s:.2f} s, {o.length_m:.0f} m"
            + (" (over the limit)" if over else ""),
        ]
        ev_level += ["WARN", "ERROR" if over else "INFO"]
    for ho in trace.handovers:
        ev_t.append(ho.t_s)
        names = trace.station_names
        ev_text.append(f"handover {names[ho.from_station]} -> {names[ho.to_station]}")
        ev_level.append("INFO")
    order = np.argsort(ev_t, kind="stable")
    return (
        np.asarray(ev_t, dtype=np.float64)[order],
        [ev_text[i] for i in order],
        [ev_level[i] for i in order],
    )


def open_viewer(path: str | Path) -> None:
    """Open ``path`` in the rerun viewer that comes with the SDK (a separate process)."""
    import shutil
    import subprocess
    import sys

    exe = shutil.which("rerun") or str(Path(sys.executable).with_name("rerun"))
    try:
        subprocess.Popen([exe, str(path)])
    except OSError as exc:
        from scenarios.errors import InputError

        raise InputError(f"--spawn: cannot start the rerun viewer ({exe}): {exc}") from None
