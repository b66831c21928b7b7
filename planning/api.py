"""Planner front end: one entry point, a registry of methods, every result re-checked."""

from __future__ import annotations

import dataclasses
import math
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import NDArray

from planning import bottleneck, checker, exact, flyable, grid_exact, paper_dp, raster_exact
from planning.checker import LENGTH_TOL_M, Clock, SpeedModel, check_path, time_check
from planning.flyable import DisksAt, FlyableOptions
from planning.prepare import fold, for_search
from planning.problem import Problem, problem_from, time_rule
from planning.raster import RasterCover, cover_of
from planning.records import Plan
from scenarios.coverage import coverage_disks, coverage_radius_m
from scenarios.errors import InputError, PlanningError
from scenarios.fields import integer_of_digits
from scenarios.model import Scenario
from scenarios.radiomap import RadioMap
from scenarios.wind import check_wind as wind_rule

#: Work limits, checked before anything is allocated (``estimate_work``). Each is far above
#: what a real mission needs: the defaults use 2000 graph nodes and a 28-neighbour stencil.
MAX_NEIGHBOR_RANGE = 100
MAX_SAMPLES_PER_CIRCLE = 4096
#: grid methods: nodes x neighbours, the steps whose outage profiles are precomputed (32
#: bytes each: 10 million is 320 MB; Map 2 at n_r = 20 has 6.2 million, about 2 s)
MAX_GRID_STEPS = 10_000_000
#: ``exact``: graph nodes (samples on every usable circle); under ``tau_min`` each node holds
#: many labels and the edges grow with the square of the nodes, so the limit is lower
MAX_GRAPH_NODES = 200_000
MAX_GRAPH_NODES_TAU_MIN = 10_000
#: ``flyable``: its distances and times are bounded like the scenario's
_FLYABLE_BOUNDS = (
    ("turn_radius_m", 1_000_000.0, "m"),
    ("margin_m", 1_000_000.0, "m"),
    ("margin_db", 400.0, "dB"),
    ("reserve_s", 86_400.0, "s"),
    ("min_contact_s", 86_400.0, "s"),
)


def _short(v: int) -> str:
    return str(v) if abs(v) < 10**30 else integer_of_digits(v)


@dataclass(frozen=True)
class PlanOptions:
    """Method options. ``cell_m`` defaults to one of the paper's time units (``V x 1 s``)."""

    cell_m: float | None = None
    neighbor_range: int = 3
    #: ``exact``: samples per coverage circle in its graph (``None``: its default).
    samples_per_circle: int | None = None
    #: ``exact``: slide the bends to the continuous optimum (off: the graph path).
    polish: bool = True
    #: ``exact`` on a radio map under ``tau_min``: the labels' dominance slack on the
    #: connected length carried (m; 0: exact). ``flyable`` sets its base's.
    reconnect_eps_m: float = 0.0
    #: ``flyable``: margins and the turn radius (callers fill the radius from the airframe).
    flyable: FlyableOptions = field(default_factory=FlyableOptions)
    #: ``V`` is the airspeed the aircraft holds (a fixed-wing: ground speed from the wind
    #: triangle) rather than its ground speed (a multirotor, the ideal flyer); the
    #: application sets it from the airframe. Every plan's outage durations use it.
    airspeed_hold: bool = False
    #: The forecast wind ``(east, north)`` (m/s) the durations assume; ``None``: the
    #: scenario's ``[flight] wind_mps``.
    wind_mps: tuple[float, float] | None = None
    #: The forecast's error (m/s): outages hold for any steady wind within it; ``None``: the
    #: scenario's ``[flight] wind_error_mps``.
    wind_error_mps: float | None = None
    #: With ``V`` the ground speed: the most airspeed the aircraft has to hold it into the
    #: wind (a multirotor's top speed; the application sets it), ``None``: no ceiling.
    max_airspeed_mps: float | None = None

    def validate(self) -> None:
        """Reject bad values whichever method will use them (the message names the option)."""
        if self.cell_m is not None and not (math.isfinite(self.cell_m) and self.cell_m > 0):
            raise InputError(f"--cell-m: must be a positive number of metres, got {self.cell_m!r}")
        if not 1 <= self.neighbor_range <= MAX_NEIGHBOR_RANGE:
            raise InputError(
                f"--neighbor-range: must be >= 1 and <= {MAX_NEIGHBOR_RANGE} cells, "
                f"got {_short(self.neighbor_range)}"
            )
        m = self.samples_per_circle
        if m is not None and not 4 <= m <= MAX_SAMPLES_PER_CIRCLE:
            limit = MAX_SAMPLES_PER_CIRCLE
            raise InputError(f"--samples-per-circle: must be >= 4 and <= {limit}, got {_short(m)}")
        self.flyable.validate(require_radius=False)
        for name, hi, unit in _FLYABLE_BOUNDS:
            v = getattr(self.flyable, name, None)
            if v is not None and v > hi:
                flag = "--" + name.replace("_", "-")
                raise InputError(f"{flag}: must be <= {hi:g} {unit}, got {v:g}")
        if self.wind_mps is not None and not all(math.isfinite(w) for w in self.wind_mps):
            raise InputError(f"--wind-mps: must be finite, got {self.wind_mps!r}")
        e = self.wind_error_mps
        if e is not None and not (math.isfinite(e) and e >= 0.0):
            raise InputError(f"--wind-error-mps: must be a finite number >= 0, got {e!r}")
        cap = self.max_airspeed_mps
        if cap is not None and not (math.isfinite(cap) and cap > 0):
            raise InputError(f"max_airspeed_mps: must be finite and > 0, got {cap!r}")


@dataclass(frozen=True)
class Context:
    """What a planner may need beyond the problem: the time rule, and the disks at a raised
    SNR threshold (``flyable``'s dB margin)."""

    speed: SpeedModel
    disks_at: DisksAt


def speed_model(scenario: Scenario, options: PlanOptions) -> SpeedModel:
    """The time rule of ``scenario`` under ``options``: ``V``, the forecast wind, and whether
    ``V`` is the airspeed."""
    wind = options.wind_mps if options.wind_mps is not None else scenario.flight.wind_mps
    return SpeedModel(
        scenario.uav.speed_mps,
        (float(wind[0]), float(wind[1])),
        options.airspeed_hold,
        None if options.airspeed_hold else options.max_airspeed_mps,
    )


def disks_at(scenario: Scenario) -> DisksAt:
    """``margin_db -> disks``: every station's coverage disk at ``S_min + margin_db`` (one
    margin for all, or an array of one per station)."""
    link, uav = scenario.link, scenario.uav

    def at(margin_db: float | NDArray[np.float64]) -> NDArray[np.float64]:
        disks = coverage_disks(scenario)
        db = np.broadcast_to(np.asarray(margin_db, dtype=np.float64), (len(disks),))
        for j, (st, m) in enumerate(zip(scenario.stations, db, strict=True)):
            if m != 0.0:
                disks[j, 2] = coverage_radius_m(
                    link.ref_snr_db, link.min_snr_db + float(m), uav.altitude_m, st.height_m
                )
        return disks

    return at


@dataclass(frozen=True)
class PlannerResult:
    waypoints_m: NDArray[np.float64] | None
    stats: dict[str, Any]
    reason: str = ""


PlannerFn = Callable[[Problem, PlanOptions, Context], PlannerResult]


def _no_grid_tau_min(problem: Problem, method: str) -> None:
    if problem.raster is not None and problem.min_reconnect_m > 0:
        raise PlanningError(
            f"{method} on a radio map does not support min_reconnect_s (tau_min); use "
            "--method exact"
        )


def _paper_dp(problem: Problem, options: PlanOptions, ctx: Context) -> PlannerResult:
    if problem.min_reconnect_m > 0:
        # the paper states tau_min (its eq. 7) as a possible extension but gives no algorithm
        others = "exact" if problem.raster is not None else "exact or grid-exact"
        raise PlanningError(
            "paper-dp does not support min_reconnect_s (tau_min): the paper's Algorithm 1 "
            f"has none; use --method {others}"
        )
    cell = options.cell_m if options.cell_m is not None else problem.speed_mps * 1.0
    pts, stats, reason = paper_dp.solve(for_search(problem), cell, options.neighbor_range)
    return PlannerResult(pts, stats, reason)


def _grid_exact(problem: Problem, options: PlanOptions, ctx: Context) -> PlannerResult:
    _no_grid_tau_min(problem, "grid-exact")
    cell = options.cell_m if options.cell_m is not None else problem.speed_mps * 1.0
    pts, stats, reason = grid_exact.solve(for_search(problem), cell, options.neighbor_range)
    return PlannerResult(pts, stats, reason)


def _exact(problem: Problem, options: PlanOptions, ctx: Context | None = None) -> PlannerResult:
    if problem.raster is not None:
        pts, stats, reason = raster_exact.solve(
            for_search(problem), options.polish, options.reconnect_eps_m
        )
        return PlannerResult(pts, stats, reason)
    pts, stats, reason = exact.solve(
        for_search(problem), options.samples_per_circle, options.polish
    )
    return PlannerResult(pts, stats, reason)


def _flyable(problem: Problem, options: PlanOptions, ctx: Context) -> PlannerResult:
    def base(p: Problem) -> tuple[NDArray[np.float64] | None, dict[str, Any], str]:
        cell = p.raster.cell_m if p.raster is not None else 0.0
        slack = dataclasses.replace(
            options, reconnect_eps_m=flyable.BASE_RECONNECT_EPS_CELLS * cell
        )
        r = _exact(p, slack)
        return r.waypoints_m, r.stats, r.reason

    def bound(p: Problem) -> float:  # below it ``exact`` refuses: its bottleneck
        return min_feasible_disconnect_s(dataclasses.replace(p, min_reconnect_m=0.0))

    pts, stats, reason = flyable.solve(
        problem, options.flyable, base, ctx.speed, ctx.disks_at, lower_bound=bound
    )
    return PlannerResult(pts, stats, reason)


PLANNERS: dict[str, PlannerFn] = {
    "exact": _exact,
    "flyable": _flyable,
    "grid-exact": _grid_exact,
    "paper-dp": _paper_dp,
}
DEFAULT_METHOD = "exact"


def min_feasible_disconnect_s(problem: Problem) -> float:
    """The smallest ``tau_max`` (s) for which the mission has a path (``inf`` if none), in
    the problem's time rule (``problem.time_rule``: in the forecast wind, in seconds of it).

    Without ``tau_min``: the bottleneck path value, exact (:mod:`planning.bottleneck`). With
    ``tau_min``: the smallest limit at which ``exact``'s graph has a path, found by bisection
    from that lower bound (to 0.1% or 0.01 s). The planners search against the limit less
    :data:`planning.checker.LENGTH_TOL_M` (:func:`planning.prepare.for_search`), so the answer
    is that much above the path value: at it, ``exact`` finds the path.
    """
    tol = LENGTH_TOL_M
    problem = fold(problem)
    if problem.raster is not None:
        p = dataclasses.replace(problem, min_reconnect_m=problem.min_reconnect_m + tol)
        if problem.min_reconnect_m <= 0.0:
            p = problem
        return (raster_exact.min_feasible_disconnect_m(p) + tol) / problem.speed_mps
    if problem.min_reconnect_m > 0.0:
        p = dataclasses.replace(problem, min_reconnect_m=problem.min_reconnect_m + tol)
        return (exact.min_feasible_disconnect_m(p) + tol) / problem.speed_mps
    return (bottleneck.solve(problem).value_m + tol) / problem.speed_mps


def estimate_work(problem: Problem, method: str, options: PlanOptions) -> None:
    """Refuse, with one line giving the size and the limit, a request whose work would be
    unbounded for its use: the grid methods' steps (nodes x neighbours), ``exact``'s graph
    nodes (samples x usable circles). Computed from the sizes alone, before any allocation
    (``--neighbor-range 1000`` was a MemoryError, ``--samples-per-circle 1000000`` 70 s)."""
    if method in ("grid-exact", "paper-dp"):
        cell = options.cell_m if options.cell_m is not None else problem.speed_mps * 1.0
        nx = problem.width_m / cell + 1.0  # floats: a tiny cell must not make huge integers
        ny = problem.height_m / cell + 1.0
        n_r = options.neighbor_range
        neighbours = round(math.pi * n_r * n_r)  # lattice points in the disk of radius n_r
        steps = nx * ny * neighbours
        if steps > MAX_GRID_STEPS:
            raise InputError(
                f"--cell-m/--neighbor-range: a grid of {nx:.6g} x {ny:.6g} nodes with about "
                f"{neighbours} neighbours each is {steps:.3g} steps, over the limit of "
                f"{MAX_GRID_STEPS:.3g} (a larger --cell-m or a smaller --neighbor-range)"
            )
        return
    if method in ("exact", "flyable"):
        m = options.samples_per_circle
        if m is None:
            return  # the default keeps to about 2000 nodes
        circles = int(np.count_nonzero(problem.r > 0.0))
        nodes = m * circles
        tau_min = problem.min_reconnect_m > 0.0 or method == "flyable"
        limit = MAX_GRAPH_NODES_TAU_MIN if tau_min else MAX_GRAPH_NODES
        if nodes > limit:
            raise InputError(
                f"--samples-per-circle: {m} samples on {circles} circles is {nodes} graph "
                f"nodes, over the limit of {limit}" + (" under tau_min" if tau_min else "")
            )


#: The planners that search in the forecast wind (``paper-dp`` is the paper's algorithm, in
#: still air; its path is judged in the wind like every other).
WIND_METHODS = ("exact", "flyable", "grid-exact")


def wind_error(scenario: Scenario, options: PlanOptions) -> float:
    """The forecast's error (m/s) the plan holds against: the option, else the scenario's."""
    e = options.wind_error_mps
    return float(scenario.flight.wind_error_mps if e is None else e)


def check_wind(speed: SpeedModel, scenario: Scenario, options: PlanOptions) -> None:
    """Refuse a wind the aircraft cannot make way against (:func:`scenarios.wind.check_wind`:
    at or above the airspeed ``V`` when it is the airspeed, the ceiling when ``V`` is the
    ground speed under one), the forecast's error added. The line names the options and the
    scenario keys."""
    where = "--wind-mps"
    if options.wind_mps is None:
        where = f"--wind-mps or {scenario.source}: flight.wind_mps"
    wind_rule(
        speed.speed_mps,
        speed.wind_mps,
        wind_error(scenario, options),
        speed.airspeed_hold,
        speed.max_airspeed_mps,
        where,
        "--wind-error-mps / flight.wind_error_mps",
    )


def searched_problem(scenario: Scenario, method: str, options: PlanOptions) -> Problem:
    """The problem ``method`` searches: in the forecast wind for :data:`WIND_METHODS`, in
    still air for ``paper-dp``."""
    problem = problem_from(scenario)
    if method not in WIND_METHODS:
        return problem
    speed = speed_model(scenario, options)
    check_wind(speed, scenario, options)
    rule = time_rule(speed, wind_error(scenario, options))
    return dataclasses.replace(problem, time_rule=rule)


def _or_none(v: float) -> float | None:
    return v if np.isfinite(v) else None


#: ``flyable`` on a radio map plans at this confidence (or the scenario's, if higher) at its
#: full margins; the bisection lowers it towards the scenario's with the other margins.
FLYABLE_CONFIDENCE = 0.99


def on_radio_map(problem: Problem, cover: RasterCover) -> Problem:
    """``problem`` with the radio map's covered cells as its coverage (no disks)."""
    return dataclasses.replace(problem, disks_m=np.zeros((0, 3)), raster=cover)


def flyable_confidence(scenario: Scenario) -> float:
    """The confidence ``flyable`` plans at on a radio map at its full margins."""
    return max(FLYABLE_CONFIDENCE, float(scenario.plan.coverage_confidence))


def _map_context(
    scenario: Scenario, options: PlanOptions, cover: RasterCover
) -> tuple[PlanOptions, DisksAt]:
    """``flyable``'s options and coverage on a radio map: the dB margin becomes a margin
    of confidence (one unit: from the scenario's ``q`` to :func:`flyable_confidence`), the
    lateral margin shrinks the covered cells."""
    q0 = cover.confidence
    q1 = flyable_confidence(scenario)
    fly = dataclasses.replace(options.flyable, margin_db=1.0, station_margin_db=None)
    cache: dict[float, RasterCover] = {}

    def at(margin: float | NDArray[np.float64]) -> Any:
        m = float(np.max(np.atleast_1d(margin))) if np.size(margin) else 0.0
        q = q0 + min(max(m, 0.0), 1.0) * (q1 - q0)
        if q not in cache:
            cache[q] = cover.at(q)
        return cache[q]

    return dataclasses.replace(options, flyable=fly), at


def plan(
    scenario: Scenario,
    method: str = DEFAULT_METHOD,
    options: PlanOptions | None = None,
    radio_map: RadioMap | None = None,
) -> Plan:
    """Plan ``scenario`` with ``method`` and re-verify the path with the checker.

    ``radio_map``: plan on its covered cells at ``[plan] coverage_confidence`` instead of the
    stations' disks (``docs/problem.md``, "Planning on a radio map"); ``None``: the disks.
    The plan's checks of one path are done once (:func:`planning.checker.shared`)."""
    with checker.shared():
        return _plan(scenario, method, options, radio_map)


def _plan(
    scenario: Scenario,
    method: str,
    options: PlanOptions | None,
    radio_map: RadioMap | None,
) -> Plan:
    """:func:`plan`."""
    if method not in PLANNERS:
        raise InputError(f"--method: unknown method {method!r} (choose from {', '.join(PLANNERS)})")
    options = options or PlanOptions()
    options.validate()
    problem = problem_from(scenario)
    estimate_work(problem, method, options)
    ctx = Context(speed_model(scenario, options), disks_at(scenario))
    cover = None
    if radio_map is not None:
        cover = cover_of(radio_map, float(scenario.plan.coverage_confidence))
        problem = on_radio_map(problem, cover)
        if method == "flyable":
            options, at = _map_context(scenario, options, cover)
            ctx = Context(ctx.speed, at)
    check_wind(ctx.speed, scenario, options)
    err = wind_error(scenario, options)
    windy = dataclasses.replace(problem, time_rule=time_rule(ctx.speed, err))
    searched = windy if method in WIND_METHODS else problem
    t0 = time.perf_counter()
    result = PLANNERS[method](searched, options, ctx)
    elapsed = time.perf_counter() - t0
    if err > 0.0:
        result.stats["wind_error_mps"] = err
    judged = problem
    if cover is not None:
        result.stats["radio_map"] = cover.describe()
        if method == "flyable" and "db_fraction" in result.stats:
            q1 = flyable_confidence(scenario)
            f = float(result.stats["db_fraction"])
            q = cover.confidence + f * (q1 - cover.confidence)
            result.stats["coverage_confidence"] = q
            result.stats["full_coverage_confidence"] = q1
            for key in ("margin_db", "margin_db_min", "full_margin_db", "full_margin_db_min"):
                result.stats[key] = 0.0
            # judged on the coverage it planned on: at its q, eroded by its lateral margin
            # (docs/problem.md, "flyable's q on a radio map")
            shrink = float(result.stats.get("margin_m") or 0.0)
            judged = on_radio_map(problem, cover.at(q).shrunk(shrink))
    plan_ = _finish(scenario, judged, method, result, elapsed, ctx.speed)
    limit, still = _limits(windy, problem)
    return dataclasses.replace(
        plan_, min_feasible_disconnect_s=limit, min_feasible_disconnect_still_s=still
    )


def _limits(windy: Problem, problem: Problem) -> tuple[float | None, float | None]:
    """The smallest feasible limits (s) in the wind and in still air (one bottleneck solve
    gives both without ``tau_min``)."""
    if windy.still:
        limit = _or_none(min_feasible_disconnect_s(problem))
        return limit, limit
    if problem.min_reconnect_m > 0.0 or problem.raster is not None:
        return (
            _or_none(min_feasible_disconnect_s(windy)),
            _or_none(min_feasible_disconnect_s(problem)),
        )
    bn = bottleneck.solve(fold(windy))
    v = problem.speed_mps
    tol = LENGTH_TOL_M
    return _or_none((bn.value_m + tol) / v), _or_none((bn.still_value_m + tol) / v)


def _finish(
    scenario: Scenario,
    problem: Problem,
    method: str,
    result: PlannerResult,
    elapsed: float,
    speed: SpeedModel,
) -> Plan:
    common: dict[str, Any] = dict(
        scenario=scenario.name,
        method=method,
        max_disconnect_s=scenario.mission.max_disconnect_s,
        min_reconnect_s=scenario.mission.min_reconnect_s,
        speed_mps=scenario.uav.speed_mps,
        plan_time_s=elapsed,
        stats=result.stats,
        wind_mps=speed.wind_mps,
        airspeed_hold=speed.airspeed_hold,
        max_airspeed_mps=speed.max_airspeed_mps,
    )
    if result.waypoints_m is None:
        return Plan(
            feasible=False,
            waypoints_m=np.zeros((0, 2)),
            check=None,
            reason=result.reason or f"{method} found no path",
            **common,
        )
    check = check_path(result.waypoints_m, problem.cover, (problem.width_m, problem.height_m))
    timing = time_check(check, Clock.along(result.waypoints_m, speed))
    # judged in seconds: with V the ground speed, exactly the metres' rule at V
    problems = timing.violations(
        scenario.mission.max_disconnect_s, scenario.mission.min_reconnect_s
    )
    reason = result.reason
    if problems:
        what = f"{method} returned a path that breaks the mission"
        if not speed.constant and check.feasible(
            problem.max_disconnect_m, problem.min_reconnect_m
        ):  # within the limits in metres at V: the wind's seconds break them
            what = (
                f"{method} plans in metres at V; timed in the forecast wind "
                f"({math.hypot(*speed.wind_mps):g} m/s, V = {speed.speed_mps:g} m/s the "
                "airspeed) its path breaks the mission"
            )
        if result.stats.get("readout_breaks_limit"):
            what = (
                f"{method}'s readout (the paper's Algorithm 2) returned a path that breaks the "
                "mission though its labels keep the limit (single-label DP: a predecessor "
                "relabelled later changed the path behind them; docs/problem.md)"
            )
        reason = f"{what}: " + "; ".join(problems[:3])
    return Plan(
        feasible=not problems,
        waypoints_m=np.asarray(result.waypoints_m, dtype=np.float64),
        check=check,
        timing=timing,
        reason=reason,
        **common,
    )
