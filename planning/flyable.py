"""``flyable``: plans that keep their promise when flown, in wind and turbulence.

The optimum of the paper's problem bends on coverage circles, grazes disks and touches a
station for a few metres to break an outage. A fixed-wing at 50 m/s turns on a radius of
hundreds of metres, drifts metres off its line in turbulence and flies slower over the ground
into a headwind: it cuts those corners, misses the touch, and an outage planned in metres
lasts longer in seconds. This planner budgets for what the aircraft will really do:

- **time, not distance**: outages and ``tau_min`` stretches are judged in seconds along the
  path, at the ground speed the :class:`~planning.checker.SpeedModel` gives each leg (the
  forecast wind and ``V`` as airspeed or ground speed);
- **margins**, each given as plain numbers (the application fills them from the airframe's
  calibration and the link model, see ``tether/options.py``): a lateral margin and an SNR
  margin in dB (one number, or one per station) that together shrink every station's
  coverage radius, and a time reserve taken off the limit of every outage;
- **adaptive**: the margins are scaled by ``k`` in ``[min_scale, 1]`` and the largest ``k``
  that still admits a path is kept (bisection); the plan reports the margins kept and a
  predicted pass probability. When even ``k = min_scale`` admits none, the last resort is
  ``k`` in ``[floor_scale, min_scale)`` (without the dB margins, the largest that admits a
  path kept); when ``floor_scale`` admits none either, the reason names the smallest
  ``tau_max`` at which this planner would find a path at that scale.

At one scale ``k``, with disks ``D_k`` (station ``j``'s radius at ``S_min + k' margin_db_j``,
less ``k margin_m``; the dB margins' own scale ``k' = (k - min_scale) / (1 - min_scale)``
runs from 1 to 0 over the bisection's range, so that the smallest scale plans on the
free-space disks, as without a dB margin: a link margin never makes this planner refuse a
mission it would plan without one) and limit ``T_k = tau_max - k reserve_s``:

1. plan with a base method (``exact``) on ``D_k`` with a distance limit ``d`` (first
   ``V T_k``) and every reconnection at least ``max(tau_min, min_contact_s)``;
2. round every bend with the airframe's turn radius (tangent arcs, the path an L1/fillet
   guidance flies), densified to short chords; a bend too tight for an arc of 85% of the
   radius (two bends close together, a zigzag) is merged with its neighbour or dropped
   where the result still passes step 3 (:func:`loosened`), else this scale fails;
3. time the rounded path on ``D_k``: if an outage lasts longer than ``T_k`` (a headwind, a
   corner cut), shrink ``d`` by the ratio and plan again; a short reconnection lengthens the
   reconnection asked of the base the same way.

A dB margin can make the path jump (disks of 290 m instead of 494 m may leave no way
between two sites but a long weave through others): where the path kept is more than
``max_db_extra_length`` longer than the one at the same scale without the dB margins, the
dB margins' fraction alone is bisected down to the largest that keeps within it (the plan
reports ``db_fraction`` and ``db_capped_by_length``).

The options live in :mod:`planning.flyable_options`, the corner geometry (step 2) in
:mod:`planning.corners`; this module holds the margins' bisection (steps 1 and 3).

The returned waypoints are the rounded path, so the flight follows what was checked. Margins
are not proofs: the flight and its measured link (``tether run``, ``--verify N``) remain the
verdict.
"""

from __future__ import annotations

import dataclasses
import math
import time
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from planning.checker import Clock, SpeedModel, TimedCheck, check_path, time_check
from planning.corners import (
    MAX_ARC_TURN_DEG,
    TIGHT_FRACTION,
    RoundingMemo,
    flown_path,
    loosened,
    round_corners,
    through_corners,
    tight_bends,
)
from planning.flyable_options import (
    DEFAULT_MARGIN_DB,
    DEFAULT_MARGIN_M,
    DEFAULT_RESERVE_S,
    FlyableOptions,
)
from planning.problem import Problem
from scenarios.errors import InputError, PlanningError

__all__ = [
    "DEFAULT_MARGIN_DB",
    "DEFAULT_MARGIN_M",
    "DEFAULT_RESERVE_S",
    "MAX_ARC_TURN_DEG",
    "TIGHT_FRACTION",
    "BasePlanner",
    "DisksAt",
    "LowerBound",
    "FlyableOptions",
    "db_scale",
    "flown_path",
    "loosened",
    "pass_probability",
    "round_corners",
    "smallest_base_limit_s",
    "smallest_limit_s",
    "solve",
    "through_corners",
    "tight_bends",
]

#: ``(problem) -> (waypoints or None, stats, reason)``: the base planner, on a given problem.
BasePlanner = Callable[[Problem], tuple[NDArray[np.float64] | None, dict[str, Any], str]]
#: ``(margin_db) -> disks (K, 3)``: the coverage disks at ``S_min + margin_db``, one margin
#: for every station or an array ``(K,)`` of one each (on a radio map: its covered cells, a
#: :class:`planning.raster.RasterCover`, at the confidence the margin stands for).
DisksAt = Callable[[float | NDArray[np.float64]], Any]

#: ``(problem) -> s``: the smallest outage limit at which the base can plan on the problem's
#: coverage (a bound: below it the base finds no path).
LowerBound = Callable[[Problem], float]
#: The limits :func:`smallest_limit_s` tries are multiples of this (s): what it names is
#: printed to it.
LIMIT_STEP_S = 0.01

#: How much deeper inside the disks the base plans, each time the rounded path lost what
#: the base path had (m).
CORNER_SHRINK_M = 10.0
#: The dominance slack on the connected length carried, in cells of the radio map, of the
#: base's search on a map under ``tau_min`` (``exact``'s own is 0): a label there is dropped
#: when another at its node is at most ``LABEL_EPS_M`` longer and carries at most this much
#: less connected length (docs/problem.md, "flyable's base under tau_min on a radio map").
#: Half a cell: the map places the coverage's edge to half a cell's diagonal.
BASE_RECONNECT_EPS_CELLS = 0.5
#: What a short reconnection adds to the reconnection asked of the base, besides its
#: shortfall (m): the next round asks for more even when the shortfall is tiny.
RECONNECT_STEP_M = 1.0
#: Bisection steps on the margins' scale (precision ``(1 - min_scale) / 2**steps``).
SCALE_STEPS = 4
#: Whether a plan's attempts reuse what they already computed at the same inputs: a path's
#: timing on the same coverage (whatever the limit it is judged at), a path's rounding and
#: tight bends (:class:`~planning.corners.RoundingMemo`, shared by every :func:`loosened`
#: call of the plan). The answers are the same either way, bit for bit; off, every repeat is
#: recomputed (the benchmark's and the tests' reference).
REUSE = True


@dataclass(frozen=True)
class _Attempt:
    """One scale's outcome: the rounded path and its timing on the shrunk disks, or why not."""

    scale: float
    waypoints_m: NDArray[np.float64] | None
    timing: TimedCheck | None
    rounds: int
    base_stats: dict[str, Any]
    reason: str
    tight_bends: int = 0
    extra_shrink_m: float = 0.0
    db_fraction: float = 1.0
    #: The smallest limit (s) at which one of the rounded paths this attempt timed would
    #: pass (its longest outage plus the scale's reserve; ``inf``: none would at any limit).
    need_s: float = math.inf

    @property
    def ok(self) -> bool:
        return self.waypoints_m is not None


class _Work:
    """What one :func:`solve` spent: its attempts (one scale each), their rounds, the base
    plans they made and the CPU seconds (``time.process_time``, every thread of the
    process) in the base and in the attempts around it (rounding, timing)."""

    __slots__ = (
        "attempts", "rounds", "base_plans", "base_cpu_s", "attempt_cpu_s", "rounding", "timings"
    )  # fmt: skip

    def __init__(self) -> None:
        self.attempts = 0
        self.rounds = 0
        self.base_plans = 0
        self.base_cpu_s = 0.0
        self.attempt_cpu_s = 0.0
        #: what :data:`REUSE` keeps for the plan's attempts: the paths' roundings, and their
        #: timings by coverage (the object a radio map's cells are, a disk set's bytes)
        self.rounding = RoundingMemo()
        self.timings: dict[tuple[Any, bytes], TimedCheck] = {}

    def stats(self) -> dict[str, Any]:
        """The plan's stats keys (``work_*``)."""
        return {
            "work_attempts": self.attempts,
            "work_rounds": self.rounds,
            "work_base_plans": self.base_plans,
            "work_base_cpu_s": self.base_cpu_s,
            "work_rounding_cpu_s": max(self.attempt_cpu_s - self.base_cpu_s, 0.0),
        }


def solve(
    problem: Problem,
    options: FlyableOptions,
    base: BasePlanner,
    speed: SpeedModel | None = None,
    disks_at: DisksAt | None = None,
    lower_bound: LowerBound | None = None,
) -> tuple[NDArray[np.float64] | None, dict[str, Any], str]:
    """Rounded waypoints with the largest margins that admit a path, the stats (the margins
    kept, the predicted pass probability), and a reason when there is none.

    ``speed``: the time rule (default: ``V`` over the ground, no wind); ``disks_at``: the
    disks at a raised SNR threshold (default: ``problem.disks_m`` whatever the dB margin);
    ``lower_bound``: the base's bottleneck, where a refusal's smallest limit starts its
    search (:func:`smallest_limit_s`; default: from the refused limit up).
    """
    options.validate()
    options = options.resolved()
    per_station = options.station_margin_db
    if per_station is not None and len(per_station) != len(problem.disks_m):
        raise InputError(
            f"station_margin_db: {len(per_station)} margins for {len(problem.disks_m)} stations"
        )
    speed = speed or SpeedModel(problem.speed_mps)
    disks_at = disks_at or (lambda _db: problem.cover)
    tau_max = problem.max_disconnect_m / problem.speed_mps
    work = _Work()
    first = _attempt(problem, options, base, speed, disks_at, 1.0, tau_max, work=work)
    best = first
    refused: float | None = None  # the smallest scale tried that admitted no path
    if not first.ok:
        low = _attempt(
            problem, options, base, speed, disks_at, options.min_scale, tau_max, work=work
        )
        lo, hi, db = options.min_scale, 1.0, None
        if not low.ok and options.floor_scale < options.min_scale:
            # the last resort: margins below min_scale (down to floor_scale, no dB margin)
            lo, hi, db = options.floor_scale, options.min_scale, 0.0
            low = _attempt(problem, options, base, speed, disks_at, lo, tau_max, db, work)
        if not low.ok:
            options = dataclasses.replace(options, min_scale=lo)  # the refusal's margins
            stats = _stats(options, low, None, speed, problem, tau_max)
            tau = smallest_limit_s(
                problem, options, base, speed, disks_at, lower_bound=lower_bound, work=work
            )
            # printed rounded up: the limit named is one at which a path was found
            tau = math.ceil(tau * 100.0 - 1e-6) / 100.0 if math.isfinite(tau) else tau
            where = (
                f"flyable would find one from tau_max = {tau:.2f} s"
                if math.isfinite(tau)
                else "no limit up to four times the area's perimeter helps"
            )
            slowest = float(np.min(speed.ground_speed_mps(*_directions(360))))
            if slowest < 0.1 * speed.speed_mps:  # the wind, not the map, is the obstacle
                against = "cannot be flown" if slowest <= 0.0 else f"make {slowest:.2g} m/s"
                where += (
                    f" (the {math.hypot(*speed.wind_mps):g} m/s wind is "
                    f"{'as fast as' if slowest <= 0.0 else 'nearly'} the "
                    f"{speed.speed_mps:g} m/s airspeed: legs against it {against})"
                )
            stats["smallest_flyable_disconnect_s"] = tau if math.isfinite(tau) else None
            stats.update(work.stats())
            return (
                None,
                stats,
                f"flyable: no path even with the margins at {options.min_scale:.0%} "
                f"({low.reason}); {where}",
            )
        best = low
        for _ in range(SCALE_STEPS):
            mid = 0.5 * (lo + hi)
            a = _attempt(problem, options, base, speed, disks_at, mid, tau_max, db, work)
            if a.ok:
                best, lo = a, mid
            else:
                hi = mid
        refused = hi
    best, capped = _length_capped(problem, options, base, speed, disks_at, best, tau_max, work)
    # the plan's own outages, timed on the real disks: what the pass probability is about
    assert best.waypoints_m is not None
    real = time_check(
        check_path(best.waypoints_m, problem.cover, (problem.width_m, problem.height_m)),
        Clock.along(best.waypoints_m, speed),
    )
    stats = _stats(options, best, real, speed, problem, tau_max)
    stats["margin_scale_refused"] = refused
    stats["db_capped_by_length"] = capped
    stats.update(work.stats())
    return best.waypoints_m, stats, ""


def _length(a: _Attempt) -> float:
    return a.timing.check.length_m if a.timing is not None else math.inf


def _length_capped(
    problem: Problem,
    options: FlyableOptions,
    base: BasePlanner,
    speed: SpeedModel,
    disks_at: DisksAt,
    best: _Attempt,
    tau_max: float,
    work: _Work | None = None,
) -> tuple[_Attempt, bool]:
    """``best``, or where its dB margins lengthen the path by more than
    ``max_db_extra_length`` over the path at its scale without them, the plan at that scale
    with the largest fraction of the dB margins that keeps within it (bisection)."""
    _, margin_db, _ = _full(options)
    if best.db_fraction <= 0.0 or not np.any(np.atleast_1d(margin_db) > 0.0):
        return best, False
    ref = _attempt(problem, options, base, speed, disks_at, best.scale, tau_max, 0.0, work)
    if not ref.ok:
        return best, False
    cap = (1.0 + options.max_db_extra_length) * _length(ref)
    if _length(best) <= cap:
        return best, False
    kept, lo, hi = ref, 0.0, best.db_fraction
    for _ in range(SCALE_STEPS):
        mid = 0.5 * (lo + hi)
        a = _attempt(problem, options, base, speed, disks_at, best.scale, tau_max, mid, work)
        if a.ok and _length(a) <= cap:
            kept, lo = a, mid
        else:
            hi = mid
    return kept, True


def pass_probability(
    outage_s: tuple[float, ...], max_disconnect_s: float, mean_s: float, sd_s: float
) -> float:
    """``prod_i P(excess <= tau_max - outage_i)``, the excess normal ``(mean_s, sd_s)``
    (independent outages; a step at the mean when ``sd_s`` is 0)."""
    p = 1.0
    for d in outage_s:
        room = max_disconnect_s - d - mean_s
        if sd_s <= 0.0:
            p *= 1.0 if room >= 0.0 else 0.0
        else:
            p *= 0.5 * math.erfc(-room / (sd_s * math.sqrt(2.0)))
    return p


def smallest_limit_s(
    problem: Problem,
    options: FlyableOptions,
    base: BasePlanner,
    speed: SpeedModel,
    disks_at: DisksAt,
    rel_tol: float = 0.0,
    lower_bound: LowerBound | None = None,
    work: _Work | None = None,
) -> float:
    """The smallest ``tau_max`` (s), a multiple of :data:`LIMIT_STEP_S`, at which this
    planner finds a path at the smallest useful margins; ``inf`` when none up to a limit of
    four times the area's perimeter flown at ``V``.

    ``lower_bound``: the smallest limit (s) at which ``base`` can find a path on a problem's
    coverage (its bottleneck, :func:`planning.api.min_feasible_disconnect_s` without
    ``tau_min``). With it the search starts from that bound, on the coverage the smallest
    margins plan on, plus their time reserve: every limit below is refused without planning
    (the base refuses a limit below its bottleneck), and where only the bottleneck binds
    (corners flown sharp) one attempt at the bound, rounded up to the step, is the answer.
    Where the corners, ``tau_min`` or the wind cost more, or without a bound: limits
    growing from the bound (else from the refused limit), then a bisection to
    ``rel_tol`` (default: to one step). Every limit tried is a multiple of the step, so the
    limit returned is one at which a path was found, and (``rel_tol`` 0) the step below it
    was tried and refused, or lies below the bound."""
    v = problem.speed_mps
    step = LIMIT_STEP_S
    cap = 8.0 * (problem.width_m + problem.height_m) / v

    def attempt(n: int) -> _Attempt:
        tau = n * step
        p = dataclasses.replace(problem, max_disconnect_m=tau * v)
        return _attempt(p, options, base, speed, disks_at, options.min_scale, tau, work=work)

    def at_least(tau_s: float) -> int:
        return math.ceil(tau_s / step - 1e-9) if math.isfinite(tau_s) else -1

    own = math.floor(problem.max_disconnect_m / v / step + 1e-9)  # refused by the caller
    if lower_bound is not None:
        bound = smallest_base_limit_s(problem, options, disks_at, lower_bound)
        if not bound <= cap:
            return math.inf
        lo = max(math.ceil(bound / step) - 1, own)  # every limit below the bound is refused
        n, grow = lo + 1, 0.02
    else:
        lo = own
        n, grow = max(2 * lo, lo + round(1.0 / step)), 1.0
    # growing: the next limit at least ``grow`` above the last refused, or where the last
    # attempt's own rounded path would have passed (its longest outage plus the reserve)
    while not (a := attempt(n)).ok:
        lo = n
        n = max(lo + 1, math.ceil(lo * (1.0 + grow)), at_least(a.need_s))
        grow = min(2.0 * grow, 1.0)
        if n * step > cap:
            return math.inf
    hi = n
    # bisection; a plan's path with room to spare (it would pass at a lower limit, below the
    # midpoint) is tried there first
    while hi - lo > max(1.0, rel_tol * hi):
        mid = (lo + hi) // 2
        pivot = at_least(a.need_s) if a.ok else -1
        n = pivot if lo < pivot < mid else mid
        a = attempt(n)
        if a.ok:
            hi = n
        else:
            lo = n
    return hi * step


def smallest_base_limit_s(
    problem: Problem, options: FlyableOptions, disks_at: DisksAt, lower_bound: LowerBound
) -> float:
    """Below this limit (s) no attempt at the smallest margins can plan: the base's bound on
    the coverage those margins leave (its dB margins at 0, the lateral margin's smallest
    scale), without ``tau_min``, plus the smallest scale's time reserve."""
    k = options.min_scale
    margin_m, margin_db, reserve_s = _full(options)
    frac = db_scale(k, k)
    cover = _shrunk(disks_at(frac * margin_db), k * margin_m)
    bare = dataclasses.replace(_with_cover(problem, cover), min_reconnect_m=0.0)
    return float(lower_bound(bare)) + k * reserve_s


def _attempt(
    problem: Problem,
    options: FlyableOptions,
    base: BasePlanner,
    speed: SpeedModel,
    disks_at: DisksAt,
    scale: float,
    tau_max: float,
    db_fraction: float | None = None,
    work: _Work | None = None,
) -> _Attempt:
    """The plan at margin scale ``scale``, the dB margins at ``db_fraction`` of theirs
    (default :func:`db_scale` of ``scale``); what it spent is added to ``work``."""
    work = _Work() if work is None else work
    c0 = time.process_time()
    timed_base = _timed_base(base, work)
    a = _attempt_at(
        problem, options, timed_base, speed, disks_at, scale, tau_max, db_fraction, work
    )
    work.attempts += 1
    work.rounds += a.rounds
    work.attempt_cpu_s += time.process_time() - c0
    return a


def _timed_base(base: BasePlanner, work: _Work) -> BasePlanner:
    """``base``, its calls and their CPU seconds counted in ``work``."""

    def timed_base(p: Problem) -> tuple[NDArray[np.float64] | None, dict[str, Any], str]:
        c0 = time.process_time()
        try:
            return base(p)
        finally:
            work.base_plans += 1
            work.base_cpu_s += time.process_time() - c0

    return timed_base


def _attempt_at(
    problem: Problem,
    options: FlyableOptions,
    base: BasePlanner,
    speed: SpeedModel,
    disks_at: DisksAt,
    scale: float,
    tau_max: float,
    db_fraction: float | None,
    work: _Work,
) -> _Attempt:
    """:func:`_attempt`'s work (what it reuses kept in ``work``)."""
    frac = db_scale(scale, options.min_scale) if db_fraction is None else db_fraction
    radius = float(options.turn_radius_m or 0.0)
    v = problem.speed_mps
    margin_m, margin_db, reserve_s = _full(options)
    limit_s = tau_max - scale * reserve_s
    reconnect_s = max(problem.min_reconnect_m / v, options.min_contact_s)
    if limit_s <= 0.0:
        return _Attempt(
            scale, None, None, 0, {}, "the time reserve takes the whole limit", 0, 0.0, frac
        )
    disks = _shrunk(disks_at(frac * margin_db), scale * margin_m)
    area = (problem.width_m, problem.height_m)
    # the base plans in metres at V (in the forecast wind when the problem has its time
    # rule): start from V x the time limits, tighten on what the timing says
    d_max = limit_s * v
    gs_max = float(np.max(speed.ground_speed_mps(*_directions(64))))
    per_s = gs_max if problem.still else v  # the base's metres a second of reconnection
    reconnect_m = reconnect_s * per_s
    reason = ""
    base_stats: dict[str, Any] = {}

    cover_key = disks if not isinstance(disks, np.ndarray) else disks.tobytes()

    def timed(path: NDArray[np.float64]) -> TimedCheck:
        """The path timed on ``disks``; once per distinct path (its bytes) and coverage in
        the plan (the repair's accepted candidate is timed again as the answer, the next
        limit's attempt meets the same paths) unless :data:`REUSE` is off."""
        k = (cover_key, np.ascontiguousarray(path).tobytes())
        t = work.timings.get(k) if REUSE else None
        if t is None:
            t = time_check(check_path(path, disks, area), Clock.along(path, speed))
            if REUSE:
                work.timings[k] = t
        return t

    extra = 0.0  # the base plans on disks shrunk this much more, for the corners' sake
    need = math.inf
    for rnd in range(1, options.max_rounds + 1):
        inner = dataclasses.replace(
            _with_cover(problem, _shrunk(disks, extra)),
            max_disconnect_m=d_max,
            min_reconnect_m=reconnect_m,
        )
        try:
            pts, base_stats, why = base(inner)
        except PlanningError as exc:  # the base's search spent its budget: no path here
            pts, base_stats, why = None, {}, str(exc)
        if pts is None:  # the base's reason is in its own terms: metres, on the shrunk cover
            terms = "in metres" if problem.still else "in the forecast wind"
            shrunk = "map" if problem.raster is not None else "disks"
            why = f"the base plan, {terms} on the shrunk {shrunk}: {why}"
            return _Attempt(scale, None, None, rnd, base_stats, why, 0, 0.0, frac, need)
        # the rounded path through the base's bends, else the plain fillets: the shorter
        # that passes, else the first for the diagnosis
        tried = []
        for through in (True, False):
            rounded, tight = loosened(
                pts,
                radius,
                lambda r: not timed(r).violations(limit_s, reconnect_s),
                options.arc_step_deg,
                through,
                memo=work.rounding if REUSE else False,
            )
            timing = timed(rounded)
            problems = timing.violations(limit_s, reconnect_s)
            if tight:
                problems.append(f"{tight} bend(s) too tight to round with a {radius:.0f} m turn")
            tried.append((bool(problems), timing.check.length_m, rounded, tight, timing, problems))
            if not tight and not timing.violations(math.inf, reconnect_s):
                need = min(need, timing.longest_outage_s + scale * reserve_s)
            if radius <= 0.0:
                break
        passing = sorted((t for t in tried if not t[0]), key=lambda t: t[1])
        if passing:
            _, _, rounded, tight, timing, _ = passing[0]
            return _Attempt(scale, rounded, timing, rnd, base_stats, "", tight, extra, frac, need)
        _, _, rounded, tight, timing, problems = tried[0]
        reason = problems[0]
        if not timing.check.inside_area:
            break
        if timing.longest_outage_s > limit_s:
            sharp = timed(pts).longest_outage_s
            if sharp > limit_s:  # the base path itself, in seconds: the wind's doing
                d_max *= 0.995 * limit_s / sharp if math.isfinite(sharp) else 0.5
            else:  # the rounded corners lost coverage: bend deeper inside the disks
                extra += CORNER_SHRINK_M
        elif tight:
            extra += CORNER_SHRINK_M
        short = [
            d
            for s, d in zip(timing.check.connected, timing.connected_s, strict=True)
            if s.after_outage and not s.at_finish and d < reconnect_s
        ]
        if short:  # ask the base for the shortfall more (in its metres), and a little
            reconnect_m += 1.005 * (reconnect_s - min(short)) * per_s + RECONNECT_STEP_M
    return _Attempt(scale, None, None, options.max_rounds, base_stats, reason, 0, 0.0, frac, need)


def _stats(
    options: FlyableOptions,
    a: _Attempt,
    real: TimedCheck | None,
    speed: SpeedModel,
    problem: Problem,
    tau_max: float,
) -> dict[str, Any]:
    k = a.scale
    kdb = a.db_fraction
    margin_m, margin_db, reserve_s = _full(options)
    db = np.atleast_1d(margin_db)
    db_lo, db_hi = (float(db.min()), float(db.max())) if len(db) else (0.0, 0.0)
    stats: dict[str, Any] = {
        "margin_scale": k,
        "db_fraction": kdb,
        "margin_m": k * margin_m,
        # one number: that; per station: the largest and the smallest
        "margin_db": kdb * db_hi,
        "margin_db_min": kdb * db_lo,
        "reserve_s": k * reserve_s,
        "full_margin_m": margin_m,
        "full_margin_db": db_hi,
        "full_margin_db_min": db_lo,
        "station_margin_db": None if np.ndim(margin_db) == 0 else [float(x) for x in db],
        "full_reserve_s": reserve_s,
        "margins_from": options.source,
        "turn_radius_m": options.turn_radius_m,
        "min_contact_s": options.min_contact_s,
        "rounds": a.rounds,
        "tight_bends": a.tight_bends,
        "corner_shrink_m": a.extra_shrink_m,
        "wind_east_mps": float(speed.wind_mps[0]),
        "wind_north_mps": float(speed.wind_mps[1]),
        "airspeed_hold": speed.airspeed_hold,
        **{f"base_{key}": val for key, val in a.base_stats.items() if not isinstance(val, list)},
    }
    if real is not None:
        stats["predicted_pass_probability"] = pass_probability(
            real.outage_s, tau_max, options.excess_mean_s, options.excess_sd_s
        )
    return stats


def db_scale(scale: float, min_scale: float) -> float:
    """The dB margins' fraction at margin scale ``scale``: 1 at 1, 0 at ``min_scale``."""
    if min_scale >= 1.0:
        return 1.0
    return min(1.0, max(0.0, (scale - min_scale) / (1.0 - min_scale)))


def _full(options: FlyableOptions) -> tuple[float, float | NDArray[np.float64], float]:
    """The full margins ``(m, dB, s)`` of resolved options; the dB margin an array ``(K,)``
    when given per station (and no single ``margin_db`` overrides it)."""
    o = options.resolved()
    db: float | NDArray[np.float64] = float(o.margin_db or 0.0)
    if o.margin_db is None and o.station_margin_db is not None:
        db = np.asarray(o.station_margin_db, dtype=np.float64)
    return float(o.margin_m or 0.0), db, float(o.reserve_s or 0.0)


def _directions(n: int) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    a = np.linspace(0.0, 2.0 * math.pi, n, endpoint=False)
    return np.cos(a), np.sin(a)


def _with_cover(problem: Problem, cover: Any) -> Problem:
    """``problem`` on ``cover``: disks ``(K, 3)``, or a radio map's cells (``RasterCover``)."""
    if isinstance(cover, np.ndarray):
        return dataclasses.replace(problem, disks_m=cover)
    return dataclasses.replace(problem, raster=cover)


def _shrunk(disks_m: Any, by_m: float) -> Any:
    """The coverage shrunk by ``by_m``: every radius (disks), or the covered cells eroded
    (a radio map's ``RasterCover``)."""
    if not isinstance(disks_m, np.ndarray):
        return disks_m.shrunk(by_m)
    d = np.array(disks_m, dtype=np.float64, copy=True).reshape(-1, 3)
    d[:, 2] = np.maximum(d[:, 2] - by_m, 0.0)
    return d
