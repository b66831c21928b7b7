"""The main job, typed: plan -> fly -> measure -> judge -> log.

:func:`run` is what ``tether run`` calls; tests call it directly. Stages hand frozen records
along (``Plan -> FlownTrack -> LinkTrace -> Verdict``); the sinks (``plan.json``,
``summary.json``, the MCAP log and the rerun recording) consume the finished results.

Randomness: the scenario's ``seed`` gives independent streams for the flight (wind,
turbulence, GNSS; the same stream ``tether fly`` uses) and for the link (LoS states, shadow
fading), so changing the link model never changes the flight.

Airframes: the scenario's ``[uav] airframe`` (or ``RunOptions.airframe``) is flown by
``flightsim.fly``; the airframe name ``ideal`` is the perfect flyer, which moves exactly along
the plan's polyline at ``V`` and ``H`` (a sample on every waypoint), so its free-space outages
equal the planner's checker.
"""

from __future__ import annotations

import dataclasses
import functools
import json
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from flightsim.track import FlownTrack, ideal_track
from planning import PlanOptions, plan
from planning.api import DEFAULT_METHOD
from planning.records import Plan
from scenarios.errors import InputError
from scenarios.model import Scenario
from telemetry.geo import track_geodetic
from telemetry.link import evaluate
from telemetry.messages import TrackArrays, run_messages
from telemetry.records import LinkTrace, Verdict
from telemetry.verdict import judge_run, planned_outages, summary

IDEAL_AIRFRAME = "ideal"
PLAN_FILE = "plan.json"
LOG_FILE = "run.mcap"
RRD_FILE = "run.rrd"
SUMMARY_FILE = "summary.json"

#: ``(plan, scenario, rng) -> FlownTrack``
Flyer = Callable[[Plan, Scenario, np.random.Generator], FlownTrack]


@dataclass(frozen=True)
class RunOptions:
    """How to run. ``airframe`` overrides the scenario's (``"ideal"`` = the perfect flyer);
    ``out_dir`` ``None`` writes nothing; ``flight_options`` goes to ``flightsim.fly``
    unchanged (``None``: its defaults)."""

    method: str = DEFAULT_METHOD
    plan_options: PlanOptions = field(default_factory=PlanOptions)
    airframe: str | None = None
    out_dir: Path | None = None
    write_mcap: bool = True
    write_rrd: bool = True
    flight_options: Any = None


@dataclass(frozen=True)
class Timings:
    """Wall-clock seconds per stage."""

    plan_s: float = 0.0
    fly_s: float = 0.0
    measure_s: float = 0.0
    mcap_s: float = 0.0
    rrd_s: float = 0.0
    files_s: float = 0.0

    @property
    def logging_s(self) -> float:
        return self.mcap_s + self.rrd_s + self.files_s


@dataclass(frozen=True)
class RunResult:
    """One run. ``track``/``trace`` are ``None`` when the plan had no path to fly."""

    scenario: Scenario
    plan: Plan
    airframe: str
    track: FlownTrack | None
    trace: LinkTrace | None
    verdict: Verdict | None
    summary: dict[str, Any]
    files: dict[str, Path]
    timings: Timings

    @property
    def flown(self) -> bool:
        return self.track is not None


def rng_streams(seed: int) -> tuple[np.random.Generator, np.random.Generator]:
    """``(flight_rng, link_rng)``: independent generators from one seed.

    The flight's is ``default_rng(seed)``, as ``tether fly`` uses, so both commands fly the
    same track; the link's is a child of ``SeedSequence(seed)`` (independent of it)."""
    (link_seq,) = np.random.SeedSequence(seed).spawn(1)
    return np.random.default_rng(seed), np.random.default_rng(link_seq)


def ideal_flight(
    plan: Plan, scenario: Scenario, rng: np.random.Generator | None = None
) -> FlownTrack:
    """The perfect flyer: along ``plan.waypoints_m`` at ``V`` and ``H``, sampled at
    ``[flight] output_hz`` plus one sample on every waypoint (so the chords are the plan)."""
    del rng  # a perfect flyer draws nothing
    return ideal_track(
        plan.waypoints_m, scenario.uav.speed_mps, scenario.uav.altitude_m, scenario.flight.output_hz
    )


def _jsbsim_flyer(flight_options: Any, airframe: str | None) -> Flyer:
    """``flightsim.fly`` (JSBSim), imported on first use so the ideal flyer never loads it.

    An ``airframe`` override goes into the flight options too, so a bad name is reported
    against ``--airframe`` (the scenario carries it as well, for the logs)."""
    try:
        from flightsim.simulate import FlyOptions, fly
    except (ImportError, AttributeError) as exc:
        raise InputError(
            f"--airframe: the JSBSim flight simulation cannot be loaded ({exc}); "
            f"use --airframe {IDEAL_AIRFRAME} for the perfect flyer"
        ) from None
    if airframe is not None:
        base = flight_options if flight_options is not None else FlyOptions()
        if getattr(base, "airframe", None) is None:
            flight_options = dataclasses.replace(base, airframe=airframe)

    def flyer(p: Plan, s: Scenario, rng: np.random.Generator) -> FlownTrack:
        track: FlownTrack = fly(p, s, flight_options, rng)
        return track

    return flyer


def run(
    scenario: Scenario, options: RunOptions | None = None, flyer: Flyer | None = None
) -> RunResult:
    """Plan, fly, measure, judge and (with ``options.out_dir``) log one run.

    Parameters
    ----------
    scenario : Scenario
        The mission; its ``seed`` seeds the flight and the link (see :func:`rng_streams`).
    options : RunOptions, optional
        Method, airframe override, output folder, sinks.
    flyer : callable, optional
        ``(plan, scenario, rng) -> FlownTrack`` replacing the flight (tests); by default the
        airframe decides: ``ideal`` is :func:`ideal_flight`, anything else ``flightsim.fly``.

    Returns
    -------
    RunResult
        The plan, track, link trace, verdict, ``summary.json`` object, files written and
        per-stage wall times. When the plan has no path nothing is flown (``track`` is None)
        and only ``plan.json`` and ``summary.json`` are written.

    Raises
    ------
    TetherError
        Bad input (unknown airframe, unwritable ``out_dir``, a planner refusing the request).
    """
    options = options or RunOptions()
    if options.airframe is not None:
        scenario = scenario.with_changes("uav", airframe=options.airframe)
    airframe = scenario.uav.airframe
    if flyer is None:
        flyer = (
            ideal_flight
            if airframe == IDEAL_AIRFRAME
            else _jsbsim_flyer(options.flight_options, options.airframe)
        )
    fly_rng, link_rng = rng_streams(scenario.seed)

    t0 = time.perf_counter()
    plan_options = options.plan_options
    if options.method == "flyable":
        from flightsim.pilots import with_corner_radius

        plan_options = with_corner_radius(plan_options, airframe, scenario.uav.speed_mps)
    p = plan(scenario, options.method, plan_options)
    t_plan = time.perf_counter() - t0

    track: FlownTrack | None = None
    trace: LinkTrace | None = None
    verdict: Verdict | None = None
    t_fly = t_measure = 0.0
    if len(p.waypoints_m) >= 2:
        t0 = time.perf_counter()
        track = flyer(p, scenario, fly_rng)
        t_fly = time.perf_counter() - t0
        if track.n == 0:
            raise InputError(
                f"{scenario.source}: the flight produced no samples "
                f"({track.status}: {track.reason})"
            )
        t0 = time.perf_counter()
        trace = evaluate(track, scenario, link_rng)
        verdict = judge_run(p, track, trace)
        t_measure = time.perf_counter() - t0
        summ = summary(
            verdict,
            trace,
            scenario=scenario.name,
            method=p.method,
            airframe=track.airframe or airframe,
            seed=scenario.seed,
            planned_outages=planned_outages(p),
        )
    else:
        summ = _not_flown_summary(scenario, p, airframe)

    files: dict[str, Path] = {}
    t_mcap = t_rrd = t_files = 0.0
    if options.out_dir is not None:
        out = Path(options.out_dir)
        try:
            out.mkdir(parents=True, exist_ok=True)
        except OSError as exc:
            raise InputError(f"--out: cannot create {out}: {exc.strerror or exc}") from None
        t0 = time.perf_counter()
        files["plan"] = _write_json(out / PLAN_FILE, p.to_json())
        files["summary"] = _write_json(out / SUMMARY_FILE, summ)
        t_files = time.perf_counter() - t0
        if track is not None and trace is not None:
            arrays = track_arrays(scenario, track)
            if options.write_mcap:
                t0 = time.perf_counter()
                files["mcap"] = write_run_log(
                    out / LOG_FILE, scenario, p, track, arrays, trace, summ
                )
                t_mcap = time.perf_counter() - t0
            if options.write_rrd:
                t0 = time.perf_counter()
                files["rrd"] = write_run_recording(out / RRD_FILE, scenario, p, arrays, trace, summ)
                t_rrd = time.perf_counter() - t0
    return RunResult(
        scenario=scenario,
        plan=p,
        airframe=track.airframe if track is not None else airframe,
        track=track,
        trace=trace,
        verdict=verdict,
        summary=summ,
        files=files,
        timings=Timings(t_plan, t_fly, t_measure, t_mcap, t_rrd, t_files),
    )


def track_arrays(scenario: Scenario, track: FlownTrack) -> TrackArrays:
    """The sinks' view of a track, with geodetic coordinates filled in if the flyer left NaNs."""
    lat, lon, alt = track_geodetic(
        scenario.area, track.pos_enu_m, track.lat_deg, track.lon_deg, track.alt_m
    )
    return TrackArrays(
        track.t_s, track.pos_enu_m, lat, lon, alt, track.vel_enu_mps, track.attitude_rad
    )


@functools.cache
def tether_version() -> str:
    """The installed package's version (read once: it parses the package metadata)."""
    from importlib.metadata import PackageNotFoundError, version

    try:
        return version("tether")
    except PackageNotFoundError:  # pragma: no cover - running from a bare checkout
        return "unknown"


def run_metadata(
    scenario: Scenario, p: Plan, track: FlownTrack, trace: LinkTrace
) -> dict[str, str]:
    """The log's ``tether.run`` metadata record (strings only, per MCAP)."""
    return {
        "scenario": scenario.name,
        "source": scenario.source,
        "method": p.method,
        "airframe": track.airframe,
        "flight_status": track.status,
        "flight_reason": track.reason,
        "link_model": trace.model,
        "seed": str(scenario.seed),
        "max_disconnect_s": repr(p.max_disconnect_s),
        "min_reconnect_s": repr(p.min_reconnect_s),
        "speed_mps": repr(p.speed_mps),
        "output_hz": repr(track.output_hz),
        "tether_version": tether_version(),
    }


def write_run_log(
    path: Path,
    scenario: Scenario,
    p: Plan,
    track: FlownTrack,
    arrays: TrackArrays,
    trace: LinkTrace,
    summ: dict[str, Any],
) -> Path:
    from telemetry.mcap_log import write_log

    write_log(
        path,
        run_messages(
            scenario, p.to_json(), arrays, trace, summ, fix_every=fix_every(scenario, track)
        ),
        scenario_text=scenario.text,
        metadata=run_metadata(scenario, p, track, trace),
        station_names=trace.station_names,
    )
    return path


def write_run_recording(
    path: Path,
    scenario: Scenario,
    p: Plan,
    arrays: TrackArrays,
    trace: LinkTrace,
    summ: dict[str, Any],
) -> Path:
    from telemetry.rerun_log import write_recording

    write_recording(
        path,
        scenario,
        p.waypoints_m,
        arrays,
        trace,
        max_disconnect_s=p.max_disconnect_s,
        recording_id=recording_id(
            scenario.name, p.method, str(summ.get("airframe", "")), scenario.seed
        ),
        summary=summ,
    )
    return path


def fix_every(scenario: Scenario, track: FlownTrack) -> int:
    """Samples between two ``/uav/fix`` messages: the track's rate over the GNSS rate
    (``[gnss] rate_hz``), at least 1."""
    return max(1, round(track.output_hz / scenario.gnss.rate_hz))


def recording_id(scenario: str, method: str, airframe: str, seed: int) -> str:
    """A recording id that depends on the run alone."""
    return f"tether:{scenario}:{method}:{airframe}:seed{seed}"


def _not_flown_summary(scenario: Scenario, p: Plan, airframe: str) -> dict[str, Any]:
    return {
        "scenario": scenario.name,
        "method": p.method,
        "airframe": airframe,
        "link_model": scenario.link.model,
        "seed": scenario.seed,
        "feasible": p.feasible,
        "planned_length_m": p.length_m,
        "flown_length_m": 0.0,
        "flight_status": "not-flown",
        "flight_reason": "the plan has no path",
        "duration_s": 0.0,
        "max_disconnect_s": p.max_disconnect_s,
        "min_reconnect_s": p.min_reconnect_s,
        "planned_longest_outage_s": None,
        "flown_longest_outage_s": 0.0,
        "flown_longest_outage_m": 0.0,
        "time_over_limit_s": 0.0,
        "planned_outages": [],
        "outages": [],
        "handovers": 0,
        "handover_events": [],
        "short_reconnects": [],
        "verdict": "fail",
        "reason": f"not flown: {p.reason or 'the plan is infeasible'}",
    }


def _write_json(path: Path, obj: Any) -> Path:
    try:
        path.write_text(json.dumps(obj, indent=2, allow_nan=False) + "\n", encoding="utf-8")
    except OSError as exc:
        raise InputError(f"--out: cannot write {path}: {exc.strerror or exc}") from None
    return path
