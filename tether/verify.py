"""Monte Carlo validation of a plan: fly it with N seeds, count the passes.

Flight ``i`` of ``N`` is the flight ``tether run --seed S+i`` would fly (``S`` the scenario's
seed: the first is the run's own flight), with the same link draws, judged by the same
verdict. The pass rate comes with a Wilson score interval, which stays inside [0, 1] and
keeps its coverage with few flights and rates near 0 or 1, where the normal approximation
does not.
"""

from __future__ import annotations

import dataclasses
import math
import os
import time
from collections.abc import Callable, Iterable, Iterator
from dataclasses import dataclass, field
from typing import Any

from flightsim.track import FlownTrack
from planning.records import Plan
from scenarios.errors import InputError, TetherError
from scenarios.model import Scenario
from telemetry.records import LinkTrace, Verdict
from telemetry.stream import FlightEnd, TelemetrySetup
from telemetry.summary import Summary
from tether.prestart import FLIGHT_PRELOAD

#: The most flights ``--verify`` flies (a c172x flight of a few km takes about a second, so
#: this is hours; a mistyped count beyond it is refused rather than flown for days).
MAX_VERIFY = 10_000
#: z for a two-sided 95% interval
Z95 = 1.959963984540054


@dataclass(frozen=True)
class Flight:
    """One seeded flight of a plan and its verdict."""

    seed: int
    track: FlownTrack
    trace: LinkTrace
    verdict: Verdict
    summary: Summary


@dataclass(frozen=True)
class SeedResult:
    """What ``--verify`` keeps of one seeded flight (never its track): its seed, verdict
    word, how the flight ended and every flown outage's duration (s) as the verdict judged
    it, in order; and, left out of comparisons (they differ from one run to the next), what
    it cost where it was flown."""

    seed: int
    verdict: str
    flight_status: str
    outages_s: tuple[float, ...]
    longest_outage_s: float
    #: bad input met while flying this seed (one line; the verification stops on it)
    error: str = ""
    #: the CPU seconds the flight took (``time.process_time`` in the process that flew it)
    cpu_s: float = field(default=0.0, compare=False)
    #: the process that flew it (its pid) ...
    pid: int = field(default=0, compare=False)
    #: ... and the CPU seconds that process had spent when the flight ended (since it started)
    process_cpu_s: float = field(default=0.0, compare=False)

    @property
    def passed(self) -> bool:
        return self.verdict == "pass"

    @classmethod
    def of(cls, f: Flight) -> SeedResult:
        return cls(
            f.seed,
            f.verdict.word,
            f.track.status,
            tuple(float(o.duration_s) for o in f.verdict.outages),
            float(f.verdict.flown_longest_outage_s),
        )


@dataclass(frozen=True)
class Verification:
    """``flights`` flown, ``passed`` of them passed; ``interval``: Wilson 95% interval of the
    pass rate; ``worst_outage_s``: the longest outage flown in any of them; ``seeds``
    and ``verdicts``: each flight's seed and ``"pass"``/``"fail"``, in seed order;
    ``outages_s``: each flight's flown outages (s); ``requested``: the flights asked for
    (more than ``flights`` when ``interrupted``)."""

    flights: int
    passed: int
    interval: tuple[float, float]
    worst_outage_s: float
    seeds: tuple[int, ...]
    verdicts: tuple[str, ...]
    outages_s: tuple[tuple[float, ...], ...] = ()
    requested: int = 0
    interrupted: bool = False

    @property
    def rate(self) -> float:
        return self.passed / self.flights if self.flights else 0.0

    @classmethod
    def of(
        cls, results: Iterable[SeedResult], requested: int, interrupted: bool = False
    ) -> Verification:
        """The verification of ``results`` (any order), ``requested`` flights asked for."""
        done = sorted(results, key=lambda r: r.seed)
        passed = sum(r.passed for r in done)
        return cls(
            flights=len(done),
            passed=passed,
            interval=wilson_interval(passed, len(done)),
            worst_outage_s=max((r.longest_outage_s for r in done), default=0.0),
            seeds=tuple(r.seed for r in done),
            verdicts=tuple(r.verdict for r in done),
            outages_s=tuple(r.outages_s for r in done),
            requested=requested,
            interrupted=interrupted,
        )

    def to_json(self) -> dict[str, Any]:
        return {
            "flights": self.flights,
            "passed": self.passed,
            "pass_rate": self.rate,
            "wilson_95": list(self.interval),
            "worst_outage_s": self.worst_outage_s,
            "seeds": list(self.seeds),
            "verdicts": list(self.verdicts),
            "flown_outages_s": [list(o) for o in self.outages_s],
            "requested": self.requested,
            "interrupted": self.interrupted,
        }

    def line(self) -> str:
        lo, hi = self.interval
        head = "verify"
        if self.interrupted:
            head = f"verify (interrupted after {self.flights} of {self.requested} flights)"
        return (
            f"{head}: {self.passed} of {self.flights} seeded flights passed ({self.rate:.1%}, "
            f"95% Wilson interval {lo:.1%}-{hi:.1%}); worst flown outage "
            f"{self.worst_outage_s:.2f} s"
        )


def wilson_interval(passed: int, n: int, z: float = Z95) -> tuple[float, float]:
    """The Wilson score interval of a binomial proportion ``passed / n`` (``(0, 1)`` for
    ``n = 0``): exactly 0 at ``passed = 0`` and 1 at ``passed = n`` (the formula's rounding
    leaves those bounds 1e-16 off), and never excluding ``passed / n``.

    Written out rather than taken from ``scipy.stats.binomtest(...).proportion_ci("wilson")``,
    which gives the same interval (within 4e-16 for every ``n < 200``, tested): SciPy is no
    dependency of Tether's (it comes only through filterpy, the tests' reference for the
    flight's filter), ``scipy.stats``'s import costs seconds in a command that plans or draws
    figures only, and it refuses ``n = 0``. The formula is tested against Newcombe (1998)'s
    published values."""
    if n <= 0:
        return 0.0, 1.0
    p = passed / n
    den = 1.0 + z * z / n
    centre = (p + z * z / (2 * n)) / den
    half = z * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / den
    lo = 0.0 if passed <= 0 else min(p, max(0.0, centre - half))
    hi = 1.0 if passed >= n else max(p, min(1.0, centre + half))
    return lo, hi


def fly_track(
    plan: Plan, scenario: Scenario, seed: int, airframe: str, flight_options: Any = None
) -> FlownTrack:
    """The track ``tether run --seed seed`` flies along ``plan`` (no telemetry)."""
    from tether.run import IDEAL_AIRFRAME, ideal_flight, rng_streams

    sc = dataclasses.replace(scenario, seed=seed).with_changes("uav", airframe=airframe)
    fly_rng, _ = rng_streams(seed)
    if airframe == IDEAL_AIRFRAME:
        return ideal_flight(plan, sc, fly_rng)
    from flightsim.simulate import FlyOptions, fly

    options = flight_options if flight_options is not None else FlyOptions()
    track: FlownTrack = fly(plan, sc, options, fly_rng)
    return track


def fly_once(
    plan: Plan, scenario: Scenario, seed: int, airframe: str, flight_options: Any = None
) -> Flight:
    """Fly ``plan`` as ``tether run --seed seed`` would (inline telemetry, no files)."""
    from tether.run import measure_after, rng_streams

    sc = dataclasses.replace(scenario, seed=seed).with_changes("uav", airframe=airframe)
    _, link_rng = rng_streams(seed)
    track = fly_track(plan, scenario, seed, airframe, flight_options)
    setup = TelemetrySetup(sc, plan, track.airframe or airframe, link_rng)
    tel = measure_after(setup, track, FlightEnd(track.status, track.reason))
    return Flight(seed, track, tel.trace, tel.verdict, tel.summary)


@dataclass(frozen=True)
class SeedTask:
    """One seeded flight of ``--verify``, a pure task for the sweeps' pool
    (:func:`tether.sweep.pool.run_local`): :func:`attempt_seed` flies it anywhere.
    ``track``: hand back the flown track itself (:class:`KeptTrack`: the run's own flight,
    which the run then measures and logs) instead of its :class:`SeedResult`."""

    plan: Plan
    scenario: Scenario
    seed: int
    airframe: str
    flight_options: Any = None
    track: bool = False

    @property
    def task_id(self) -> str:
        return f"verify-seed-{self.seed}"


@dataclass(frozen=True)
class KeptTrack:
    """The track of a :class:`SeedTask` with ``track`` set, or the bad input met flying it
    (one line in ``error``; ``track`` then ``None``)."""

    seed: int
    track: FlownTrack | None
    error: str = ""


def fly_seed(task: SeedTask) -> Any:
    """The flight of ``task``, reduced to what verification keeps (with its CPU cost); bad
    input is a result with its ``error``. A ``task.track`` task: its :class:`KeptTrack`."""
    if task.track:
        try:
            return KeptTrack(task.seed, fly_track(*_flight_args(task)))
        except TetherError as exc:
            return KeptTrack(task.seed, None, str(exc))
    t0 = time.process_time()
    try:
        r = SeedResult.of(fly_once(*_flight_args(task)))
    except TetherError as exc:
        r = SeedResult(task.seed, "fail", "", (), 0.0, str(exc))
    t1 = time.process_time()
    return dataclasses.replace(r, cpu_s=t1 - t0, pid=os.getpid(), process_cpu_s=t1)


def _flight_args(task: SeedTask) -> tuple[Plan, Scenario, int, str, Any]:
    return task.plan, task.scenario, task.seed, task.airframe, task.flight_options


def attempt_seed(task: SeedTask) -> Any:
    """:func:`fly_seed` in a pool's worker, a bug caught as a ``Failure`` to retry."""
    from tether.sweep.tasks import Failure

    try:
        return fly_seed(task)
    except Exception as exc:  # a bug: retried once, then given up on
        return Failure(f"{type(exc).__name__}: {exc}")


def _give_up(task: SeedTask, error: str, attempts: int) -> SeedResult:
    raise RuntimeError(f"--verify: the flight of seed {task.seed} failed {attempts} times: {error}")


#: What the pool's fork server imports for seeded flights: the flight's modules and kernels
#: (not the sweeps' planner warm-up, which would cost seconds before the first flight)
PRELOAD = FLIGHT_PRELOAD

#: Seeds a pool worker holds at a time, the one it flies included: one, so that the last
#: seeds go to whichever worker is free first (a second one queued, as the sweeps' short
#: tasks have, would save a message's round trip, well under a millisecond, against a flight
#: of a tenth of a second or more, and can leave one worker idle for a whole flight at the
#: end while the other flies the seed queued on it).
QUEUE = 1

#: What one kept seed costs (bytes: its result, with a few outages) ...
SEED_BYTES = 2_000
#: ... and one flight being flown, per recorded sample (its rows, track, link trace and logs'
#: buffers: about 105 MB for the 40 000 samples of a 100 km corridor at 20 Hz).
FLIGHT_BYTES_PER_SAMPLE = 3_000


def available_memory_bytes() -> int | None:
    """``MemAvailable`` of ``/proc/meminfo`` (bytes), or ``None`` where there is none."""
    try:
        with open("/proc/meminfo", encoding="ascii") as fh:
            for line in fh:
                if line.startswith("MemAvailable:"):
                    return int(line.split()[1]) * 1024
    except (OSError, ValueError, IndexError):
        return None
    return None


def check_verify_memory(n: int, samples: int, workers: int, available: int | None) -> int:
    """The bytes ``--verify n`` needs (``workers`` flights of up to ``samples`` samples in
    flight at once, and ``n`` kept results), or one line when that is more than
    ``available``."""
    need = n * SEED_BYTES + max(1, workers) * samples * FLIGHT_BYTES_PER_SAMPLE
    if available is not None and need > available:
        raise InputError(
            f"--verify: {n} flights on {workers} worker(s) need about {need / 1e9:.2f} GB "
            f"({samples} samples a flight), more than the {available / 1e9:.2f} GB available "
            "(fewer --workers, a lower flight.output_hz or a shorter plan)"
        )
    return need


def seed_results(
    plan: Plan,
    scenario: Scenario,
    seeds: Iterable[int],
    airframe: str,
    flight_options: Any = None,
    workers: int = 1,
) -> Iterator[SeedResult]:
    """The flight of each of ``seeds``: here, one after another (``workers`` 1, or a single
    seed), or as tasks of the sweeps' pool in ``workers`` processes forked from a server
    warmed for flights (:data:`PRELOAD`), each worker given its next seed when it hands back
    the last (:data:`QUEUE`); in completion order."""
    tasks = [SeedTask(plan, scenario, s, airframe, flight_options) for s in seeds]
    if workers <= 1 or len(tasks) <= 1:
        for t in tasks:
            yield fly_seed(t)
        return
    from tether.sweep.pool import Stats, run_local

    yield from run_local(
        tasks,
        workers,
        Stats(),
        depth=QUEUE,
        work=attempt_seed,
        give_up=_give_up,
        preload=PRELOAD,
    )


class SeedPool:
    """``--verify``'s flights flown in the background while the run measures and logs its
    own: seeds ``scenario.seed .. scenario.seed + n - 1`` as tasks of the sweeps' pool in
    ``workers`` processes, driven from a thread of this process, started as soon as the
    plan is known (:meth:`start`). The first seed is the run's own flight: its task hands
    back the track (:meth:`own_track`), which the run measures and logs as it would have
    flown it; the others' :class:`SeedResult` come from :meth:`results`. Each flight is the
    same pure function of its seed wherever it is flown, so the results are the same as
    flying the run here and the seeds one after another.

    Used as a context manager: leaving it (the verification done, or stopped by Ctrl-C,
    SIGTERM or an error) kills the workers still flying and joins the thread.
    ``while_waiting``: what the run does before it waits for its own track."""

    def __init__(
        self,
        n: int,
        workers: int,
        flight_options: Any = None,
        while_waiting: Callable[[], None] | None = None,
    ) -> None:
        import queue
        import threading

        self.n = n
        self.workers = workers
        self.flight_options = flight_options
        self.while_waiting = while_waiting
        self.seed = 0
        self._queue: queue.Queue[Any] = queue.Queue()
        self._stop = threading.Event()
        self._thread: threading.Thread | None = None
        self._waiting: list[SeedResult] = []  # results that came before the run's own track

    def __enter__(self) -> SeedPool:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    @property
    def started(self) -> bool:
        return self._thread is not None

    def start(self, plan: Plan, scenario: Scenario, airframe: str) -> None:
        """Fly the seeds of ``plan`` (``scenario``'s first) by ``airframe``, in the
        background."""
        import threading

        if self._thread is not None:
            raise RuntimeError("SeedPool.start: already started")
        self.seed = scenario.seed
        fo = self.flight_options
        tasks = [SeedTask(plan, scenario, self.seed, airframe, fo, track=True)] + [
            SeedTask(plan, scenario, s, airframe, fo)
            for s in range(self.seed + 1, self.seed + self.n)
        ]
        self._thread = threading.Thread(
            target=self._drive, args=(tasks,), name="tether-verify-pool", daemon=True
        )
        self._thread.start()

    def _drive(self, tasks: list[SeedTask]) -> None:
        from tether.sweep.pool import Stats, run_local

        try:
            for r in run_local(
                tasks,
                min(self.workers, len(tasks)),
                Stats(),
                depth=QUEUE,
                work=attempt_seed,
                give_up=_give_up,
                preload=PRELOAD,
                stop=self._stop,
            ):
                self._queue.put(r)
        except BaseException as exc:  # handed to the main thread, raised there
            self._queue.put(_Raised(exc))
        self._queue.put(_DONE)

    def _next(self) -> Any:
        item = self._queue.get()
        if isinstance(item, _Raised):
            raise item.exc
        return item

    def own_track(self) -> FlownTrack:
        """The run's own flight (its seed's track), once flown; bad input met flying it is
        raised here, as the flight here would have raised it."""
        while True:
            item = self._next()
            if item is _DONE:
                raise RuntimeError("--verify: the pool ended without the run's own flight")
            if isinstance(item, KeptTrack):
                if item.track is None:
                    raise InputError(item.error)
                return item.track
            self._waiting.append(item)

    def results(self) -> Iterator[SeedResult]:
        """Every other seed's result, in completion order (those that came while the run
        waited for its own track first)."""
        while self._waiting:
            yield self._waiting.pop(0)
        while (item := self._next()) is not _DONE:
            if not isinstance(item, KeptTrack):
                yield item

    def flyer(self, plan: Plan, scenario: Scenario, rng: Any) -> FlownTrack:
        """A ``tether.run`` flyer: the run's own track from the pool (``rng`` unused: the
        worker draws the same streams from the seed), ``while_waiting()`` called first (the
        run's log libraries imported while the workers start and fly)."""
        del plan, scenario, rng
        if self.while_waiting is not None:
            self.while_waiting()
        return self.own_track()

    def close(self) -> None:
        """Stop the workers still flying and join the thread."""
        self._stop.set()
        if self._thread is not None:
            self._thread.join()


@dataclass(frozen=True)
class _Raised:
    exc: BaseException


_DONE = object()


#: ``progress(flights_done, passed_so_far)``
ProgressFn = Callable[[int, int], None]
#: ``on_stop(result_so_far)``
StopFn = Callable[[Verification], None]


def verify(
    plan: Plan,
    scenario: Scenario,
    n: int,
    airframe: str,
    flight_options: Any = None,
    first: Flight | None = None,
    workers: int = 1,
    progress: ProgressFn | None = None,
    on_stop: StopFn | None = None,
    results: Iterable[SeedResult] | None = None,
) -> Verification:
    """Fly ``plan`` with seeds ``scenario.seed + i`` for ``i < n`` and count the passes;
    ``first``: the flight of seed ``scenario.seed`` if it was flown already (the run's).

    The seeds are tasks: flown here one after another (``workers`` 1) or in ``workers``
    local processes (the sweeps' pool); the result is the same either way (each seed's
    flight is a pure function of the seed; results are kept in seed order). Only each
    seed's :class:`SeedResult` is kept. ``progress(done, passed)`` after each flight;
    ``on_stop(so_far)`` when Ctrl-C or SIGTERM stops it (then re-raised). ``results``: the
    other seeds' results flown elsewhere already (:meth:`SeedPool.results`), in place of
    flying them here.
    """
    done: list[SeedResult] = [] if first is None else [SeedResult.of(first)]
    seeds = range(scenario.seed + len(done), scenario.seed + n)
    passed = sum(r.passed for r in done)

    def add(r: SeedResult) -> None:
        nonlocal passed
        if r.error:
            raise InputError(r.error)
        done.append(r)
        passed += r.passed
        if progress is not None:
            progress(len(done), passed)

    try:
        if results is None:
            results = seed_results(plan, scenario, seeds, airframe, flight_options, workers)
        for r in results:
            add(r)
    except BaseException as exc:
        if on_stop is not None and not isinstance(exc, Exception):
            on_stop(Verification.of(done, n, interrupted=True))
        raise
    return Verification.of(done, n)
