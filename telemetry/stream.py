"""A run's telemetry as its flight comes in: the link measured and both logs written a block
at a time.

:class:`RunTelemetry` takes the flown track in :class:`~flightsim.track.TrackBlock` s (what
``flightsim.fly`` hands to ``on_samples`` every few simulated seconds, or a finished track in one
block) and passes each block along ``LinkMeter -> RunMessages -> LogWriter`` and
``RecordingWriter``; :meth:`RunTelemetry.finish` judges the run and closes both logs. However
the track is cut into blocks, the trace, the summary and the logs' messages are the same
(tests compare). ``tether.worker`` runs one in a second process, beside the
flight, so that a run's logs are done soon after its flight.

The MCAP log's ``tether.run`` metadata record is written first, so it holds what is known
before the flight ends; how the flight ended goes into the record ``tether.flight``, written
last: the flight's status, or :data:`INTERRUPTED` when the run stopped before its logs were
done (Ctrl-C, SIGTERM, a failure: :meth:`RunTelemetry.abort`). A log cut short has none (its
flight's end is unknown); ``tether review`` fails both as incomplete.
"""

from __future__ import annotations

import bisect
import contextlib
import hashlib
import heapq
import json
import os
import time
from collections.abc import Iterable
from dataclasses import dataclass, field
from pathlib import Path, PurePath
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import NDArray

from flightsim.track import TrackBlock, sample_hz
from planning.records import Plan
from scenarios.errors import InputError
from scenarios.model import Scenario
from scenarios.radiomap import RadioMap
from telemetry.encoding import epoch_ns, ns
from telemetry.geo import with_geodetic
from telemetry.link import LinkMeter, LinkRows
from telemetry.messages import RunMessages
from telemetry.modem import OutageRule
from telemetry.records import LinkTrace, Verdict
from telemetry.summary import Summary, planned_outages, summarise
from telemetry.verdict import judge_plan
from telemetry.version import tether_version

if TYPE_CHECKING:  # imported where used: a run without logs never loads them
    from telemetry.mcap_log import LogWriter
    from telemetry.rerun_log import RecordingWriter


@dataclass(frozen=True)
class TelemetrySetup:
    """What a run's telemetry needs before the first sample (picklable: it goes to a worker).

    ``airframe``: the name the logs give the flyer; ``link_rng``: the link's random stream
    (see ``tether.run.rng_streams``); ``mcap_path``/``rrd_path``: the files to write
    (``None``: that log is not written)."""

    scenario: Scenario
    plan: Plan
    airframe: str
    link_rng: np.random.Generator
    mcap_path: Path | None = None
    rrd_path: Path | None = None
    #: ``(log_time_ns, topic, json_bytes)`` messages on project topics to interleave with the
    #: run's by time (a reviewed flight log's ``/link/measured``), in time order.
    extra_messages: tuple[tuple[int, str, bytes], ...] = ()
    #: ``(label, t_s, value)``: the same measurement as one series for ``run.rrd``
    #: (:meth:`telemetry.rerun_log.RecordingWriter.measured`), ``None``: none.
    measured_series: tuple[str, NDArray[np.float64], NDArray[np.float64]] | None = None
    #: The radio map both logs show under the track (``None``: ``radio_map_for(scenario)``;
    #: either no finer than ``telemetry.radiomap.LOG_MAX_CELLS``).
    radio_map: RadioMap | None = None
    #: ``(name, record)``: metadata records the MCAP log gets beside ``tether.flight`` when
    #: it is closed (a reviewed flight log's ``tether.flight_log``).
    log_metadata: tuple[tuple[str, dict[str, str]], ...] = ()


#: ``FlightEnd.status`` of a run stopped before its logs were done (Ctrl-C, SIGTERM, a failure
#: during the flight or while the logs were written): its logs hold the flight up to there.
INTERRUPTED = "interrupted"


@dataclass(frozen=True)
class FlightEnd:
    """How the flight ended (``flightsim.track.FlightStatus`` and its reason, or
    :data:`INTERRUPTED` and what stopped the run)."""

    status: str
    reason: str = ""

    def record(self) -> dict[str, str]:
        """The log's ``tether.flight`` metadata record."""
        return {"flight_status": self.status, "flight_reason": self.reason}


@dataclass(frozen=True)
class TelemetryResult:
    """The measured run: the link trace, the verdict, the :class:`Summary`, the files
    written and the seconds spent measuring and writing each log (busy time)."""

    trace: LinkTrace
    verdict: Verdict
    summary: Summary
    files: dict[str, Path] = field(default_factory=dict)
    measure_s: float = 0.0
    mcap_s: float = 0.0
    rrd_s: float = 0.0
    log_error: str = ""  # the MCAP log could not be written (one line); the rest was


def run_metadata(
    scenario: Scenario, plan: Plan, airframe: str, names: tuple[str, ...] = ()
) -> dict[str, str]:
    """The log's ``tether.run`` metadata record (strings only, per MCAP). The scenario file
    is named by its file name and the SHA-256 of its text (the text itself is attached),
    never by the path it was given as: logs are shared."""
    return {
        "scenario": scenario.name,
        "scenario_file": scenario_file_name(scenario.source),
        "scenario_sha256": hashlib.sha256(scenario.text.encode()).hexdigest(),
        "stations": json.dumps(list(names)),
        "start_time": scenario.mission.start_time,
        "epoch_ns": str(epoch_ns(scenario.mission.start_time)),
        "method": plan.method,
        "airframe": airframe,
        "link_model": scenario.link.model,
        "outage_rule": json.dumps(OutageRule.from_link(scenario.link).record()),
        "link_load": repr(scenario.link.load),
        "l3_filter_k": str(scenario.link.l3_filter_k),
        "seed": str(scenario.seed),
        "max_disconnect_s": repr(plan.max_disconnect_s),
        "min_reconnect_s": repr(plan.min_reconnect_s),
        "speed_mps": repr(plan.speed_mps),
        "output_hz": repr(scenario.flight.output_hz),
        "tether_version": tether_version(),
    }


def scenario_file_name(source: str) -> str:
    """The last part of a scenario's source (a path, or a bundled name such as
    ``paper/map2``)."""
    return PurePath(source.replace("\\", "/")).name or source


def fix_every(scenario: Scenario) -> int:
    """Samples between two ``/uav/fix`` (and ``/uav/pose``, ``/flight/state``) messages: the
    track's rate (``flightsim.track.sample_hz`` of ``[flight] output_hz``) over the output
    rate or the GNSS rate (``[gnss] rate_hz``), whichever is lower, at least 1. The link's
    channels (``/tf``, ``/link/snr``, ``/link/state``) carry every sample: the link is
    measured on them (and ``tether review`` measures them again)."""
    fl = scenario.flight
    return max(1, round(sample_hz(fl.output_hz) / min(fl.output_hz, scenario.gnss.rate_hz)))


def recording_id(scenario: str, method: str, airframe: str, seed: int | str) -> str:
    """A recording id that depends on the run alone."""
    return f"tether:{scenario}:{method}:{airframe}:seed{seed}"


class RunTelemetry:
    """One run's telemetry, fed its track block after block (see the module docstring)."""

    def __init__(self, setup: TelemetrySetup) -> None:
        self._setup = setup
        self._meter = LinkMeter.for_scenario(setup.scenario, setup.link_rng)
        self._held: TrackBlock | None = None  # samples whose link rows are not final yet
        self._stopped = False  # a non-finite position came: the rest is not measured
        self._measure_s = self._mcap_s = self._rrd_s = 0.0
        self._log: LogWriter | None = None
        self._written: LogWriter | None = None  # the log opened, even if lost later
        self._messages: RunMessages | None = None
        self._unwritten: frozenset[str] = frozenset()  # the lost log's fields never carried
        self._rrd: RecordingWriter | None = None
        self._log_error = ""
        self._layout: Path | None = None
        self._lichtblick: Path | None = None
        self._extra = list(setup.extra_messages)  # not yet written
        self._touched: list[Path] = []  # the files this run's writers created (or began to)
        try:
            self._open(setup)
        except BaseException:  # a signal or a failure while opening: nothing is left behind
            self.abort()
            raise

    def _open(self, setup: TelemetrySetup) -> None:
        sc, p = setup.scenario, setup.plan
        names, smin = self._meter.names, self._meter.min_snr_db
        t0 = time.perf_counter()
        rmap = None
        if setup.mcap_path is not None or setup.rrd_path is not None:
            from telemetry.radiomap import log_map

            rmap = log_map(sc, setup.radio_map)
        if setup.mcap_path is not None:
            from telemetry.layout import layout_path, lichtblick_path
            from telemetry.mcap_log import LogWriteError, LogWriter

            self._claim(Path(setup.mcap_path))
            try:
                self._log = LogWriter(
                    setup.mcap_path,
                    scenario_text=sc.text,
                    metadata=run_metadata(sc, p, setup.airframe, names),
                )
            except LogWriteError as exc:  # opened, then failed (a full disk): the rest goes on
                self._log_error = str(exc)
            else:
                self._messages = RunMessages(
                    sc,
                    p.to_json(),
                    names,
                    smin,
                    fix_every(sc),
                    epoch_ns(sc.mission.start_time),
                    radio_map=rmap,
                )
                self._written = self._log
                self._claim(layout_path(setup.mcap_path))  # written when the log is closed
                self._claim(lichtblick_path(setup.mcap_path))
        t1 = time.perf_counter()
        if setup.rrd_path is not None:
            from telemetry.rerun_log import RecordingWriter

            self._claim(Path(setup.rrd_path))
            self._rrd = RecordingWriter(
                setup.rrd_path,
                sc,
                p.waypoints_m,
                names,
                smin,
                max_disconnect_s=p.max_disconnect_s,
                recording_id=recording_id(sc.name, p.method, setup.airframe, sc.seed),
                properties=run_metadata(sc, p, setup.airframe),
                radio_map=rmap,
            )
            if setup.measured_series is not None:
                self._rrd.measured(*setup.measured_series)
        self._mcap_s += t1 - t0
        self._rrd_s += time.perf_counter() - t1

    def _claim(self, path: Path) -> None:
        """``path`` is about to be written: if nothing is there yet, whatever appears there
        is this run's (:meth:`abort` removes it if nothing was flown)."""
        if not os.path.lexists(path):
            self._touched.append(path)

    def add(self, block: TrackBlock) -> None:
        """The next samples of the flight (``block.start`` = samples fed so far).

        A flight whose state became NaN (``diverged``) is measured and logged up to its last
        finite position; nothing after it is (its status says why it ended)."""
        if self._stopped:
            return
        if block.start != self._meter.n:
            raise ValueError(f"block starts at sample {block.start}, expected {self._meter.n}")
        finite = np.all(np.isfinite(block.pos_enu_m), axis=1)
        if not finite.all():
            self._stopped = True
            block = block.rows(0, int(np.argmin(finite)))
        if not block.n:
            return
        t0 = time.perf_counter()
        arrays = with_geodetic(self._setup.scenario.area, block)
        held = arrays if self._held is None else TrackBlock.concat([self._held, arrays])
        rows = self._meter.add(block.t_s, block.pos_enu_m)
        self._measure_s += time.perf_counter() - t0
        self._held = held.rows(rows.n, held.n)
        self._write(held.rows(0, rows.n), rows)

    def finish(self, end: FlightEnd) -> TelemetryResult:
        """Judge the run (the flight ended as ``end`` says) and close the logs."""
        sc, p = self._setup.scenario, self._setup.plan
        if self._meter.n == 0:
            raise InputError(
                f"{sc.source}: the flight has no sample with a finite position to measure "
                f"({end.status}: {end.reason})"
            )
        t0 = time.perf_counter()
        last, trace = self._meter.finish()
        verdict = judge_plan(p, end.status, end.reason, trace)
        summ = summarise(
            verdict,
            trace,
            scenario=sc.name,
            method=p.method,
            airframe=self._setup.airframe,
            seed=sc.seed,
            planned=planned_outages(p),
        )
        self._measure_s += time.perf_counter() - t0
        assert self._held is not None  # the meter had samples
        self._write(self._held, last, final=True)
        files: dict[str, Path] = {}
        t0 = time.perf_counter()
        if self._log is not None and self._messages is not None:
            from telemetry.mcap_log import FLIGHT_METADATA, LogWriteError

            sc_meta = self._setup.log_metadata
            try:
                self._log.write(self._messages.end(summ))
                self._log.close({FLIGHT_METADATA: end.record(), **dict(sc_meta)})
            except LogWriteError as exc:
                self._lost_log(exc)
            assert self._setup.mcap_path is not None  # the log exists because of it
            files["mcap"] = Path(self._setup.mcap_path)
        self._write_layouts()
        if self._layout is not None:
            files["layout"] = self._layout
        if self._lichtblick is not None:
            files["lichtblick"] = self._lichtblick
        t1 = time.perf_counter()
        if self._rrd is not None:
            from telemetry.rerun_log import RecordingWriteError

            try:
                self._rrd.close(trace, summ)
            except RecordingWriteError as exc:
                self._log_error = self._log_error or str(exc)
            assert self._setup.rrd_path is not None
            files["rrd"] = Path(self._setup.rrd_path)
        self._mcap_s += t1 - t0
        self._rrd_s += time.perf_counter() - t1
        return TelemetryResult(
            trace,
            verdict,
            summ,
            files,
            self._measure_s,
            self._mcap_s,
            self._rrd_s,
            self._log_error,
        )

    def abort(self, end: FlightEnd | None = None) -> None:
        """Close the logs as they are (the run stopped before its end): with what was flown
        and ``end`` as the ``tether.flight`` record (an :data:`INTERRUPTED` one, saying what
        stopped the run; ``None``: no record), or, if nothing was flown, not at all (the
        files opened are removed)."""
        try:
            if self._log is not None:
                from telemetry.mcap_log import FLIGHT_METADATA, LogWriteError

                record = (
                    {FLIGHT_METADATA: end.record(), **dict(self._setup.log_metadata)}
                    if end and self._meter.n
                    else None
                )
                with contextlib.suppress(LogWriteError):  # the run's own error is the news
                    self._log.close(record)
            if self._meter.n:
                self._write_layouts()
        finally:
            if self._rrd is not None:
                from telemetry.rerun_log import RecordingWriteError

                with contextlib.suppress(RecordingWriteError):  # the run's own error is the news
                    self._rrd.close(None)
        if self._meter.n == 0:
            opened = [
                Path(path)
                for sink, path in (
                    (self._log, self._setup.mcap_path),
                    (self._rrd, self._setup.rrd_path),
                    (self._layout, self._layout),
                    (self._lichtblick, self._lichtblick),
                )
                if sink is not None and path is not None
            ]
            for path in self._touched + opened:
                with contextlib.suppress(OSError):
                    path.unlink(missing_ok=True)

    def _write_layouts(self) -> None:
        """Write the viewers' layouts beside the log, naming the topics it has (once the log
        is closed: which topics it has is known then). A layout that cannot be written is
        the run's log error (the log itself is kept)."""
        log, path = self._written, self._setup.mcap_path
        if log is None or path is None or self._layout is not None:
            return
        from telemetry.layout import write_layout, write_lichtblick_layout

        names = self._meter.names
        gone = self._unwritten if self._messages is None else self._messages.unwritten
        try:
            self._layout = write_layout(path, names, log.topics, gone)
            self._lichtblick = write_lichtblick_layout(path, names, log.topics, gone)
        except OSError as exc:
            self._log_error = self._log_error or (
                f"{path}: cannot write its layout: {exc.strerror or exc}"
            )

    def _lost_log(self, exc: Exception) -> None:
        """The MCAP log failed (a full disk): keep what it holds, stop writing it, and let the
        run finish its other outputs before it says so."""
        self._log_error = self._log_error or str(exc)
        if self._messages is not None:
            self._unwritten = self._messages.unwritten
        log, self._log, self._messages = self._log, None, None
        if log is not None:
            with contextlib.suppress(Exception):
                log.close()

    def _with_extra(
        self, messages: Iterable[tuple[int, str, Any]], track: TrackBlock, final: bool
    ) -> Iterable[tuple[int, str, Any]]:
        """``messages`` merged by time with the extra messages up to ``track``'s last sample
        (all of them when ``final``)."""
        if final:
            take, self._extra = self._extra, []
        else:
            end = epoch_ns(self._setup.scenario.mission.start_time) + ns(float(track.t_s[-1]))
            k = bisect.bisect_right([m[0] for m in self._extra], end)
            take, self._extra = self._extra[:k], self._extra[k:]
        return heapq.merge(messages, take, key=lambda m: m[0])

    def _write(self, track: TrackBlock, rows: LinkRows, final: bool = False) -> None:
        t0 = time.perf_counter()
        if self._log is not None and self._messages is not None:
            from telemetry.mcap_log import LogWriteError

            try:
                messages: Iterable[tuple[int, str, Any]]
                messages = self._messages.rows(track, rows, last=final)
                if self._extra:
                    messages = self._with_extra(messages, track, final)
                self._log.write(messages)
            except LogWriteError as exc:
                self._lost_log(exc)
        t1 = time.perf_counter()
        if self._rrd is not None:
            self._rrd.rows(track, rows)
        self._mcap_s += t1 - t0
        self._rrd_s += time.perf_counter() - t1
