"""The main job, typed: plan -> fly -> measure -> judge -> log.

:func:`run` is what ``tether run`` calls; tests call it directly. Stages hand frozen records
along (``Plan -> FlownTrack -> LinkTrace -> Verdict``); the sinks (``plan.json``,
``summary.json``, the MCAP log and the rerun recording) consume them.

Randomness: the scenario's ``seed`` gives independent streams for the flight (wind,
turbulence, GNSS; the same stream ``tether fly`` uses) and for the link (LoS states, shadow
fading), so changing the link model never changes the flight.

Telemetry: :class:`telemetry.stream.RunTelemetry` measures the link and writes both logs,
after the flight or, with a core to spare, in a second process while a JSBSim flight flies
(``RunOptions.telemetry``; ``tether.worker``), with the same results.

Airframes: the scenario's ``[uav] airframe`` (or ``RunOptions.airframe``) is flown by
``flightsim.fly``; the airframe name ``ideal`` is the perfect flyer, which moves exactly along
the plan's polyline at ``V`` and ``H`` (a sample on every waypoint), so its free-space outages
equal the planner's checker.
"""

from __future__ import annotations

import contextlib
import dataclasses
import math
import time
import warnings
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Literal, get_args

import numpy as np

from flightsim.airframes import DEFAULT_AIRFRAME
from flightsim.track import IDEAL_AIRFRAME, FlownTrack, TrackBlock, ideal_track, sample_hz
from planning import PlanOptions, plan
from planning.api import DEFAULT_METHOD
from planning.records import Plan
from planning.warm import uses_search, warm_search
from scenarios.errors import InputError
from scenarios.model import Scenario
from scenarios.radiomap import RadioMap
from telemetry.records import LinkTrace, Verdict
from telemetry.stream import (
    INTERRUPTED,
    FlightEnd,
    RunTelemetry,
    TelemetryResult,
    TelemetrySetup,
)
from telemetry.summary import Summary, not_flown
from tether.outputs import (
    LOCK_FILE,
    LOG_FILE,
    PLAN_FILE,
    RRD_FILE,
    SUMMARY_FILE,
    RunLogs,
    check_not_input,
    check_writable,
    make_folder,
    output_lock,
    write_json,
)

#: where a run's telemetry runs (see :class:`RunOptions`)
TelemetryMode = Literal["inline", "worker", "auto"]


#: ``(plan, scenario, rng) -> FlownTrack``
Flyer = Callable[[Plan, Scenario, np.random.Generator], FlownTrack]
#: ``(plan, scenario, airframe) -> flyer or None``: see :func:`run`
OnPlan = Callable[[Plan, Scenario, str], "Flyer | None"]


@dataclass(frozen=True)
class RunOptions:
    """How to run. ``airframe`` overrides the scenario's (``"ideal"`` = the perfect flyer);
    ``out_dir`` ``None`` writes nothing; ``flight_options`` goes to ``flightsim.fly``
    unchanged (``None``: its defaults). ``telemetry``: where the link is measured and the
    logs written: ``inline`` after the flight, ``worker`` in a second process while a JSBSim
    flight flies (``tether.worker``), ``auto`` the worker where there is a core
    to spare. The results are the same either way."""

    method: str = DEFAULT_METHOD
    plan_options: PlanOptions = field(default_factory=PlanOptions)
    airframe: str | None = None
    out_dir: Path | None = None
    write_mcap: bool = True
    write_rrd: bool = True
    flight_options: Any = None
    telemetry: TelemetryMode = "inline"

    def __post_init__(self) -> None:
        if self.telemetry not in get_args(TelemetryMode):
            raise ValueError(
                f"RunOptions.telemetry: {self.telemetry!r} is not one of "
                f"{', '.join(get_args(TelemetryMode))}"
            )


@dataclass(frozen=True)
class Timings:
    """Wall-clock seconds per stage. ``measure_s``, ``mcap_s``, ``rrd_s``: time spent
    measuring and writing each log (in the worker, beside the flight, when ``streamed``);
    ``wait_s``: from the flight's end until the logs were closed, what the run waited for
    them."""

    plan_s: float = 0.0
    fly_s: float = 0.0
    measure_s: float = 0.0
    mcap_s: float = 0.0
    rrd_s: float = 0.0
    files_s: float = 0.0
    wait_s: float = 0.0
    streamed: bool = False


@dataclass(frozen=True)
class RunResult:
    """One run. ``track``/``trace`` are ``None`` when the plan had no path to fly."""

    scenario: Scenario
    plan: Plan
    airframe: str
    track: FlownTrack | None
    trace: LinkTrace | None
    verdict: Verdict | None
    summary: Summary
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
    ``[flight] output_hz`` (at least every 0.1 s, as a flight: ``flightsim.track.sample_hz``)
    plus one sample on every waypoint (so the chords are the plan)."""
    del rng  # a perfect flyer draws nothing
    return ideal_track(
        plan.waypoints_m, scenario.uav.speed_mps, scenario.uav.altitude_m, scenario.flight.output_hz
    )


def _jsbsim_flyer(
    scenario: Scenario,
    flight_options: Any,
    airframe: str | None,
    on_samples: Callable[[TrackBlock], None] | None,
) -> tuple[Flyer, str]:
    """``flightsim.fly`` (JSBSim), imported on first use so the ideal flyer never loads it, and
    the name of the airframe it will fly (checked: one line if unknown); ``on_samples`` goes
    to ``fly``.

    An ``airframe`` override goes into the flight options too, so a bad name is reported
    against ``--airframe`` (the scenario carries it as well, for the logs)."""
    try:
        from flightsim.simulate import FlyOptions, fly, resolve_airframe
    except (ImportError, AttributeError) as exc:
        raise InputError(
            f"--airframe: the JSBSim flight simulation cannot be loaded ({exc}); "
            f"use --airframe {IDEAL_AIRFRAME} for the perfect flyer"
        ) from None
    options = flight_options if flight_options is not None else FlyOptions()
    if airframe is not None and getattr(options, "airframe", None) is None:
        options = dataclasses.replace(options, airframe=airframe)

    def flyer(p: Plan, s: Scenario, rng: np.random.Generator) -> FlownTrack:
        track: FlownTrack = fly(p, s, options, rng, on_samples=on_samples)
        return track

    return flyer, str(resolve_airframe(scenario, options).name)


def run(
    scenario: Scenario,
    options: RunOptions | None = None,
    flyer: Flyer | None = None,
    on_plan: OnPlan | None = None,
) -> RunResult:
    """Plan, fly, measure, judge and (with ``options.out_dir``) log one run.

    Parameters
    ----------
    scenario : Scenario
        The mission; its ``seed`` seeds the flight and the link (see :func:`rng_streams`).
    options : RunOptions, optional
        Method, airframe override, output folder, sinks, where the telemetry runs.
    flyer : callable, optional
        ``(plan, scenario, rng) -> FlownTrack`` replacing the flight (tests); by default the
        airframe decides: ``ideal`` is :func:`ideal_flight`, anything else ``flightsim.fly``.
    on_plan : callable, optional
        ``(plan, scenario, airframe)``, called once the plan is known to be flown (feasible,
        of a size to fly) with the scenario and airframe it is flown with; a flyer it
        returns flies the run instead (``--verify`` flies the run's own flight in its pool,
        beside its other seeds: :class:`tether.verify.SeedPool`). Bad input it raises stops
        the run before the flight.

    Returns
    -------
    RunResult
        The plan, track, link trace, verdict, ``summary.json`` object, files written and
        per-stage wall times. When the plan is infeasible nothing is flown (``track`` is
        None; ``tether fly`` refuses it too) and only ``plan.json`` and ``summary.json`` are
        written.

    Raises
    ------
    TetherError
        Bad input (unknown airframe, unwritable ``out_dir``, a planner refusing the request).
    """
    options = options or RunOptions()
    if options.airframe is not None:
        scenario = scenario.with_changes("uav", airframe=options.airframe)
    out = Path(options.out_dir) if options.out_dir is not None else None
    if flyer is None:  # before a folder is made for the run
        check_run_speed(scenario, scenario.uav.airframe or DEFAULT_AIRFRAME, options)
    if out is None:
        return _run(scenario, options, flyer, None, on_plan)
    make_folder(out)
    if scenario.source and not scenario.source.startswith(("bundled:", "<")):
        from telemetry.layout import layout_path

        names = [PLAN_FILE, SUMMARY_FILE, LOG_FILE, RRD_FILE, LOCK_FILE]
        targets = [out / n for n in names] + [layout_path(out / LOG_FILE)]
        check_not_input("--out", targets, [Path(scenario.source)])
    with output_lock(out):
        logs = [(LOG_FILE, options.write_mcap), (RRD_FILE, options.write_rrd)]
        for name in [PLAN_FILE, SUMMARY_FILE] + [n for n, on in logs if on]:
            check_writable(out / name)  # before planning and flying, not after
        # an earlier run's verdict must not stand beside this run's plan if this one fails
        (out / SUMMARY_FILE).unlink(missing_ok=True)
        return _run(scenario, options, flyer, out, on_plan)


def _run(
    scenario: Scenario,
    options: RunOptions,
    flyer: Flyer | None,
    out: Path | None,
    on_plan: OnPlan | None = None,
) -> RunResult:
    """:func:`run` once the output folder (if any) is locked."""
    airframe = scenario.uav.airframe
    fly_rng, link_rng = rng_streams(scenario.seed)
    t0 = time.perf_counter()
    p, streams, rmap = _plan_run(scenario, options, flyer, airframe)
    t_plan = time.perf_counter() - t0

    files: dict[str, Path] = {}
    # the logs' files, settled (what exists of them; no earlier run's) however the run ends
    logs = RunLogs(out, options.write_mcap, options.write_rrd)
    t0 = time.perf_counter()
    if out is not None:
        files["plan"] = write_json(out / PLAN_FILE, p.to_json())
    t_files = time.perf_counter() - t0
    if not p.feasible or len(p.waypoints_m) < 2:
        # one rule for run and fly: an infeasible plan is never flown (paper-dp's readout
        # can return a path that breaks its limit: it is reported, not flown)
        summ = not_flown(p, airframe=airframe, link_model=scenario.link.model, seed=scenario.seed)
        logs.settle()  # nothing flown: no log, and no earlier run's beside this plan
        if out is not None:
            files["summary"] = write_json(out / SUMMARY_FILE, summ.to_json())
        return RunResult(
            scenario, p, airframe, None, None, None, summ, files, Timings(t_plan, files_s=t_files)
        )

    try:
        check_flight_size(p, scenario, ideal=airframe == IDEAL_AIRFRAME)
        if on_plan is not None and flyer is None:
            name = flown_airframe(scenario, options)
            if (elsewhere := on_plan(p, scenario, name)) is not None:
                flyer, airframe = elsewhere, name
    except InputError:
        logs.settle()  # refused before flying: no earlier run's log beside this plan
        raise
    stream, flyer, airframe = _stream_and_flyer(scenario, options, flyer, airframe, streams)
    setup = TelemetrySetup(
        scenario, p, airframe, link_rng, logs.mcap_tmp, logs.rrd_tmp, radio_map=rmap
    )
    flown = _fly_and_measure(stream, setup, flyer, fly_rng, logs)
    files.update(flown.files)
    tel = flown.telemetry
    t0 = time.perf_counter()
    if out is not None:
        files["summary"] = write_json(out / SUMMARY_FILE, tel.summary.to_json())
    t_files += time.perf_counter() - t0
    if tel.log_error:  # the other outputs are written: now say what could not be
        raise InputError(logs.public(tel.log_error))
    return RunResult(
        scenario=scenario,
        plan=p,
        airframe=flown.airframe,
        track=flown.track,
        trace=tel.trace,
        verdict=tel.verdict,
        summary=tel.summary,
        files={
            k: files[k]
            for k in ("plan", "summary", "mcap", "layout", "lichtblick", "rrd")
            if k in files
        },
        timings=Timings(
            t_plan,
            flown.fly_s,
            tel.measure_s,
            tel.mcap_s,
            tel.rrd_s,
            t_files,
            flown.wait_s,
            stream.used,
        ),
    )


def flown_airframe(scenario: Scenario, options: RunOptions) -> str:
    """The name of the airframe the run flies (``ideal``, or the one ``flightsim.fly`` would
    resolve from the flight options and the scenario), without loading JSBSim."""
    af = scenario.uav.airframe or DEFAULT_AIRFRAME
    if af == IDEAL_AIRFRAME:
        return af
    from flightsim.airframes import get_airframe

    chosen = getattr(options.flight_options, "airframe", None) or options.airframe
    if chosen is not None:
        return str(get_airframe(chosen, "--airframe").name)
    return str(get_airframe(af, "uav.airframe").name)


def _plan_run(
    scenario: Scenario, options: RunOptions, flyer: Flyer | None, airframe: str
) -> tuple[Plan, bool, RadioMap | None]:
    """The run's plan, with what ``airframe`` tells the planner, whether its telemetry will
    stream to the worker (then a search planner's kernels warm while the worker starts), and
    the radio map it planned on (``None``: the disks), which the logs then show."""
    from tether.options import with_flight

    where = "--airframe" if options.airframe is not None else f"{scenario.source}: uav.airframe"
    plan_options = with_flight(options.plan_options, scenario, airframe, where)
    streams = flyer is None and airframe != IDEAL_AIRFRAME and _streams(options)
    if streams and uses_search(options.method, scenario.min_reconnect_m):
        plan_options.validate()  # bad input first, before a first run's compilation
        warm_search()  # while the worker compiles (or loads) the plan's other kernels
    from tether.coverage import planning_map

    rmap = planning_map(scenario)
    return plan(scenario, options.method, plan_options, radio_map=rmap), streams, rmap


def _stream_and_flyer(
    scenario: Scenario, options: RunOptions, flyer: Flyer | None, airframe: str, streams: bool
) -> tuple[_Stream, Flyer, str]:
    """Where the telemetry goes (the shared worker when it streams) and who flies: the
    caller's flyer, the ideal one, or JSBSim's (with the airframe it flies)."""
    worker = None
    if streams:
        from tether import worker as telemetry_worker

        try:
            worker = telemetry_worker.shared()
        except telemetry_worker.WorkerError as exc:
            warnings.warn(f"{exc}; measuring after the flight instead", stacklevel=2)
    stream = _Stream(worker)
    if flyer is None:
        if airframe == IDEAL_AIRFRAME:
            flyer = ideal_flight
        else:
            on_samples = stream.add if worker is not None else None
            flyer, airframe = _jsbsim_flyer(
                scenario, options.flight_options, options.airframe, on_samples
            )
    return stream, flyer, airframe


@dataclass(frozen=True)
class _Flown:
    """A flight and its telemetry, the logs settled."""

    track: FlownTrack
    telemetry: TelemetryResult
    airframe: str  # the one the logs name
    fly_s: float
    wait_s: float  # the telemetry after the flight, and the logs settled
    files: dict[str, Path]


def _fly_and_measure(
    stream: _Stream,
    setup: TelemetrySetup,
    flyer: Flyer,
    fly_rng: np.random.Generator,
    logs: RunLogs,
) -> _Flown:
    """Fly ``setup``'s plan and measure it (streamed, or after the flight), then settle the
    logs. Stopped or failed on the way, the logs keep what could be written, under their own
    names, and a log's error names the log."""
    scenario, p, airframe = setup.scenario, setup.plan, setup.airframe
    t0 = time.perf_counter()
    try:
        stream.begin(setup)
        try:
            track = flyer(p, scenario, fly_rng)
            if track.n == 0:
                raise InputError(
                    f"{scenario.source}: the flight produced no samples "
                    f"({track.status}: {track.reason})"
                )
        except BaseException as exc:
            stream.abort(stopped(exc, "during the flight"))
            raise
        t_fly = time.perf_counter() - t0
        t0 = time.perf_counter()
        end = FlightEnd(track.status, track.reason)
        try:
            tel = stream.finish(track, end)
        except BaseException as exc:
            stream.abort(stopped(exc, "while its logs were written"))
            raise
        if tel is None:  # after the flight: the logs name the airframe the flyer says it flew
            airframe = track.airframe or airframe
            tel = measure_after(dataclasses.replace(setup, airframe=airframe), track, end)
    except BaseException as exc:
        with contextlib.suppress(Exception):  # the failure in flight is the one to report
            logs.settle()  # what could be written is kept, under its own name
        if isinstance(exc, InputError):  # a log's error names the log, not its temporary name
            raise InputError(logs.public(str(exc)) + logs.kept()) from None
        raise
    written = logs.settle()
    return _Flown(track, tel, airframe, t_fly, time.perf_counter() - t0, written)


def check_run_speed(scenario: Scenario, airframe: str, options: RunOptions) -> None:
    """One line, before planning, if ``V`` is outside ``airframe``'s speed range (as the
    flight would refuse it after the plan), naming the scenario's file and key and the
    ``--airframe`` that chose the airframe, if one did."""
    if airframe == IDEAL_AIRFRAME or not getattr(options.flight_options, "check_envelope", True):
        return
    from flightsim.airframes import get_airframe

    named = "--airframe" if options.airframe is not None else f"{scenario.source}: uav.airframe"
    where = f"{scenario.source}: uav.speed_mps"
    if options.airframe is not None:
        where += f" (with --airframe {options.airframe})"
    get_airframe(airframe, named).check_speed(scenario.uav.speed_mps, where)


#: Most samples a flight may record (21 numbers each: 1 million is 170 MB, 14 h at 20 Hz).
MAX_FLIGHT_SAMPLES = 1_000_000


def check_flight_size(plan: Plan, scenario: Scenario, ideal: bool = False) -> int:
    """The samples the flight of ``plan`` may record, or one line if they are too many
    (estimated before flying: the flight runs to its time limit at worst,
    ``flightsim.timelimit.plan_time_limit``; the ideal flyer takes ``L / V`` and a sample on
    every waypoint)."""
    length = plan.length_m or 0.0
    speed = scenario.uav.speed_mps
    fl = scenario.flight
    hz = sample_hz(fl.output_hz)
    if ideal:
        duration = length / speed
        samples = math.ceil(duration * hz) + len(plan.waypoints_m) + 1
    else:
        from flightsim.airframes import DEFAULT_AIRFRAME, get_airframe
        from flightsim.timelimit import plan_time_limit

        af = get_airframe(scenario.uav.airframe or DEFAULT_AIRFRAME, "uav.airframe")
        duration = plan_time_limit(plan, scenario, af).limit_s
        samples = math.ceil(duration * hz) + 1
    if samples > MAX_FLIGHT_SAMPLES:
        raise InputError(
            f"{scenario.source}: the flight of the {length / 1000:.6g} km plan would record up "
            f"to {samples} samples ({duration:.0f} s at {hz:g} Hz), over the limit of "
            f"{MAX_FLIGHT_SAMPLES} (a lower flight.output_hz, time_limit_s or a shorter plan)"
        )
    return samples


def measure_after(setup: TelemetrySetup, track: FlownTrack, end: FlightEnd) -> TelemetryResult:
    """The telemetry of a finished flight, in this process, in one block. Stopped on the way
    (Ctrl-C, SIGTERM), the logs are closed with what they hold and an interrupted end."""
    sink = RunTelemetry(setup)  # stopped while opening, it leaves nothing behind
    try:
        sink.add(track.block(0))
        return sink.finish(end)
    except BaseException as exc:
        sink.abort(stopped(exc, "while its logs were written"))
        raise


def stopped(exc: BaseException, when: str) -> FlightEnd:
    """The ``tether.flight`` record of a run stopped by ``exc`` ``when``: an
    :data:`~telemetry.stream.INTERRUPTED` end naming what stopped it (Ctrl-C, SIGTERM, an
    error)."""
    if isinstance(exc, KeyboardInterrupt):
        what = "interrupted (Ctrl-C)"
    elif not isinstance(exc, Exception):  # SIGTERM (tether.cli.Terminated), SystemExit
        what = str(exc) or type(exc).__name__
    else:
        what = f"stopped by an error ({type(exc).__name__}: {exc})".splitlines()[0]
    return FlightEnd(INTERRUPTED, f"the run was {what} {when}")


class _Stream:
    """A run's telemetry in the worker while it flies, if there is a worker.

    A worker that fails for any reason but the user's input (it died, or a bug) is dropped:
    :meth:`finish` then returns ``None`` and the run measures after the flight instead, with
    the same results, and a warning says so."""

    def __init__(self, worker: Any) -> None:
        self._worker = worker
        self._sent = 0  # samples handed on during the flight

    @property
    def used(self) -> bool:
        """The worker has the run (still, after :meth:`finish`: it did it)."""
        return self._worker is not None

    def begin(self, setup: TelemetrySetup) -> None:
        if self._worker is not None:
            self._guard(self._worker.begin, setup)

    def add(self, block: TrackBlock) -> None:
        if self._worker is not None:
            self._guard(self._worker.add, block)
            self._sent = block.start + block.n

    def abort(self, end: FlightEnd) -> None:
        if self._worker is not None:
            with contextlib.suppress(Exception):
                self._worker.abort(end)

    def finish(self, track: FlownTrack, end: FlightEnd) -> TelemetryResult | None:
        if self._worker is None:
            return None
        self._guard(self._worker.add, track.block(self._sent))
        result: TelemetryResult | None = self._guard(self._worker.finish, end)
        return result

    def _guard(self, call: Callable[[Any], Any], arg: Any) -> Any:
        from tether.worker import WorkerError

        if self._worker is None:
            return None
        try:
            return call(arg)
        except WorkerError as exc:
            warnings.warn(f"{exc}; measuring after the flight instead", stacklevel=2)
            self._worker = None
            return None


def _streams(options: RunOptions) -> bool:
    """Whether this run's telemetry goes to the worker beside the flight."""
    if options.telemetry == "inline":
        return False
    from tether import worker as telemetry_worker

    return options.telemetry == "worker" or telemetry_worker.can_stream()
