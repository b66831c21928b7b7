"""Review a flight log of another tool against a scenario: the link evaluated along the track
it flew, exactly as along a simulated flight.

:func:`review_flight` converts the log's fixes to the scenario's ENU frame (the area's
south-west corner, ``up`` above its ``origin_alt_m``), makes them a
:class:`~flightsim.track.FlownTrack` (one sample a fix, velocities by finite differences)
and hands it to :class:`telemetry.stream.RunTelemetry` like a simulated flight: the same link
model (the scenario's), the same outage measurement on the sample-to-sample chords, the same
verdict (:func:`telemetry.verdict.judge_plan`) and the same outputs (``run.mcap`` with its
layout, ``run.rrd``; the caller writes ``summary.json``). Without a plan the verdict judges the
flown track alone (the plan's figures are ``None``; ``method`` is :data:`NO_PLAN`).
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from flightsim.geodesy import geodetic_to_enu
from flightsim.track import FlownTrack
from planning.records import Plan
from scenarios.errors import InputError, TetherError
from scenarios.geodetic import has_origin, no_origin_error
from scenarios.model import Scenario
from telemetry.encoding import epoch_ns, ns, to_json
from telemetry.flightlogs.measured import Agreement, agreement
from telemetry.flightlogs.track import FlightLog
from telemetry.mcap_log import FLIGHT_LOG_METADATA
from telemetry.review import FOREIGN_AIRFRAME_PREFIX
from telemetry.stream import FlightEnd, RunTelemetry, TelemetryResult, TelemetrySetup

#: ``Summary.method`` of a review without a plan.
NO_PLAN = "none"


@dataclass(frozen=True)
class FlightReview:
    """A flight log reviewed: the log's track, the scenario (its mission epoch the log's first
    fix where the log gives UTC), the plan judged against (``planned``: one was given), the
    track in ENU, and what the telemetry measured (trace, verdict, summary, files).
    ``outside_area``: fixes outside the scenario's area (reported, not judged); ``measured``:
    the log's link quality beside the predicted SNR (``None``: the log measured none)."""

    log: FlightLog
    scenario: Scenario
    plan: Plan
    planned: bool
    track: FlownTrack
    result: TelemetryResult
    outside_area: int
    measured: Agreement | None = None

    def to_json(self) -> dict[str, object]:
        return {
            "log": self.log.to_json(),
            "scenario": self.scenario.name,
            "planned": self.planned,
            "outside_area": self.outside_area,
            "measured_link": None if self.measured is None else self.measured.to_json(),
            "summary": self.result.summary.to_json(),
        }


def no_plan(scenario: Scenario) -> Plan:
    """The plan of a review without one: no path, feasible (nothing to fail), the scenario's
    limits."""
    return Plan(
        scenario=scenario.name,
        method=NO_PLAN,
        feasible=True,
        waypoints_m=np.zeros((0, 2)),
        check=None,
        max_disconnect_s=scenario.mission.max_disconnect_s,
        min_reconnect_s=scenario.mission.min_reconnect_s,
        speed_mps=scenario.uav.speed_mps,
        plan_time_s=0.0,
        reason="no plan given: the flown track is judged alone",
    )


def flown_track(log: FlightLog, scenario: Scenario) -> FlownTrack:
    """The log's fixes as a :class:`FlownTrack` in the scenario's ENU frame: ``(N, 3)``
    positions, ground velocity by :func:`numpy.gradient` over the fixes' times (zero for a
    single fix), heading from it, no airspeed (NaN), the log's own latitude, longitude and
    altitude."""
    e, n, u = geodetic_to_enu(scenario.area, log.lat_deg, log.lon_deg, log.alt_m)
    pos = np.column_stack([np.atleast_1d(e), np.atleast_1d(n), np.atleast_1d(u)])
    count = len(pos)
    vel = np.gradient(pos, log.t_s, axis=0) if count > 1 else np.zeros_like(pos)
    heading = np.arctan2(vel[:, 0], vel[:, 1])
    steps = np.diff(log.t_s)
    hz = 1.0 / float(np.median(steps)) if len(steps) else 1.0
    return FlownTrack(
        t_s=np.asarray(log.t_s, dtype=np.float64),
        pos_enu_m=pos,
        lat_deg=np.asarray(log.lat_deg, dtype=np.float64),
        lon_deg=np.asarray(log.lon_deg, dtype=np.float64),
        alt_m=np.asarray(log.alt_m, dtype=np.float64),
        vel_enu_mps=vel,
        air_vel_enu_mps=vel.copy(),
        airspeed_mps=np.full(count, np.nan),
        attitude_rad=np.column_stack([np.zeros(count), np.zeros(count), heading]),
        nav_pos_enu_m=pos.copy(),
        leg=np.zeros(count, dtype=np.int64),
        cross_track_m=np.zeros(count),
        status="completed",
        reason="",
        airframe=f"{FOREIGN_AIRFRAME_PREFIX}{log.format}",
        output_hz=hz,
        speed_mps=scenario.uav.speed_mps,
        altitude_m=scenario.uav.altitude_m,
    )


def link_rng(seed: int) -> np.random.Generator:
    """The link's random stream of a run with ``seed`` (``tether.run.rng_streams``' second):
    a review draws the same LoS states and shadowing as a run of the scenario would."""
    (seq,) = np.random.SeedSequence(seed).spawn(1)
    return np.random.default_rng(seq)


def review_flight(
    log: FlightLog,
    scenario: Scenario,
    plan: Plan | None = None,
    mcap_path: Path | None = None,
    rrd_path: Path | None = None,
) -> FlightReview:
    """Measure the link along ``log``'s track with ``scenario``'s stations and link model, judge
    it against ``plan`` (or :func:`no_plan`), and write the logs asked for
    (:func:`check_placed` first)."""
    check_placed(log, scenario)
    sc = scenario
    if log.start_utc is not None:
        try:
            sc = sc.with_mission(start_time=log.start_utc)
        except InputError:  # a UTC time out of the scenario's range: keep its epoch
            sc = scenario
    if plan is not None and plan.scenario != sc.name:
        raise InputError(
            f"--plan: the plan is for scenario {plan.scenario!r}, not {sc.name!r} (the "
            "--scenario given)"
        )
    track = flown_track(log, sc)
    x, y = track.pos_enu_m[:, 0], track.pos_enu_m[:, 1]
    outside = int(
        np.count_nonzero((x < 0) | (y < 0) | (x > sc.area.width_m) | (y > sc.area.height_m))
    )
    setup = TelemetrySetup(
        scenario=sc,
        plan=plan if plan is not None else no_plan(sc),
        airframe=track.airframe,
        link_rng=link_rng(sc.seed),
        mcap_path=mcap_path,
        rrd_path=rrd_path,
        extra_messages=measured_messages(log, sc),
        measured_series=measured_series(log),
        log_metadata=((FLIGHT_LOG_METADATA, flight_log_record(log)),),
    )
    sink = RunTelemetry(setup)
    try:
        sink.add(track.block(0))
        result = sink.finish(FlightEnd("completed"))
    except BaseException:
        sink.abort(FlightEnd("interrupted", "the review stopped while its logs were written"))
        raise
    measured = None if log.link is None else agreement(log.link, result.trace)
    return FlightReview(log, sc, setup.plan, plan is not None, track, result, outside, measured)


def flight_log_record(log: FlightLog) -> dict[str, str]:
    """The review log's ``tether.flight_log`` metadata record: the flight log's file name
    (never its path: logs are shared), format, source, and ``problem`` (how the file ended
    early or was damaged; empty when it read whole)."""
    return {
        "file": Path(log.path).name,
        "format": log.format,
        "source": log.source,
        "problem": log.problem,
    }


def measured_messages(log: FlightLog, scenario: Scenario) -> tuple[tuple[int, str, bytes], ...]:
    """The ``/link/measured`` messages of the log's link quality within the track's span, on
    the mission clock."""
    q = log.link
    if q is None:
        return ()
    epoch = epoch_ns(scenario.mission.start_time)
    keep = (q.t_s >= 0.0) & (q.t_s <= log.span_s)
    return tuple(
        (epoch + ns(t), "/link/measured", to_json(
            {"t_s": t, "value": v, "quantity": q.quantity, "unit": q.unit, "source": q.source}
        ))
        for t, v in zip(q.t_s[keep].tolist(), q.value[keep].tolist(), strict=True)
    )  # fmt: skip


def measured_series(log: FlightLog) -> tuple[str, NDArray[np.float64], NDArray[np.float64]] | None:
    """The log's link quality within the track's span as ``run.rrd``'s series: ``(label, t_s,
    value)`` (the samples ``/link/measured`` carries)."""
    q = log.link
    if q is None:
        return None
    keep = (q.t_s >= 0.0) & (q.t_s <= log.span_s)
    label = f"measured {q.quantity}" + (f" ({q.unit})" if q.unit else "")
    return label, q.t_s[keep], q.value[keep]


def mission_from_log(scenario: Scenario, log: FlightLog) -> Scenario:
    """``scenario`` with its mission's start and finish at the log's first and last fix (one
    line when they lie outside its area, or coincide; when they lie outside an area without
    a geographic origin, the line says that)."""
    e, n, _ = geodetic_to_enu(
        scenario.area, log.lat_deg[[0, -1]], log.lon_deg[[0, -1]], log.alt_m[[0, -1]]
    )
    start = (float(e[0]), float(n[0]))
    finish = (float(e[1]), float(n[1]))
    if start == finish:
        raise InputError(f"--from-log: {log.path}: its first and last fix are the same point")
    try:
        return scenario.with_mission(start_m=start, finish_m=finish)
    except TetherError as exc:
        if not has_origin(scenario.text):
            what = f"the first and last fix of --from-log {log.path}"
            raise no_origin_error(scenario.source, what) from None
        raise InputError(f"--from-log: {log.path}: {exc}") from None


def check_placed(log: FlightLog, scenario: Scenario) -> None:
    """One line when no fix of ``log`` lies in ``scenario``'s area and the scenario has no
    geographic origin (:func:`scenarios.geodetic.has_origin`): its area is the default
    origin's, nowhere near the flight. A scenario with an origin is reviewed as it is (the
    fixes outside its area are counted)."""
    if has_origin(scenario.text):
        return
    a = scenario.area
    e, n, _ = geodetic_to_enu(a, log.lat_deg, log.lon_deg, log.alt_m)
    if not np.any((e >= 0) & (n >= 0) & (e <= a.width_m) & (n <= a.height_m)):
        raise no_origin_error(scenario.source, f"the fixes of {log.path}")
