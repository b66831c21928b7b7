"""Flight calibration (``tether calibrate``): seeded flights that rewrite the margins table.

The table is ``flightsim/calibration.json``.

For every airframe and turbulence level it plans ``flyable`` on random maps of its own
(:func:`random_scenario`, seeds from :data:`CALIBRATION_SEED`, apart from the fidelity
benchmark's), flies each plan with several seeds (a 5 m/s wind in a random direction, GNSS
noise of 1.5 m), measures the link along each track and records how the flight strayed from
the plan (see :mod:`flightsim.calibration` for what each figure is and how the planner uses
it). The plans are made with the table being replaced (or the planner's defaults without
one): run the command twice after a change to the flight or the planner so that the second
run measures plans made with the first's margins.

Usage: ``tether calibrate [--maps 8] [--flights 5] [--workers 2] [--out FILE]``; progress goes
to stderr. About a minute on 2 cores with the defaults (55 s measured).
"""

from __future__ import annotations

import json
import math
from collections.abc import Callable, Iterable, Iterator, Sequence
from dataclasses import dataclass
from typing import Any, Literal

import numpy as np

from flightsim.stats import project_to_polyline
from planning import PlanOptions, plan
from planning.api import min_feasible_disconnect_s, speed_model
from planning.checker import Clock, SpeedModel
from planning.problem import problem_from
from planning.records import Plan
from scenarios.model import Scenario, from_mapping
from tether.options import with_flight
from tether.verify import PRELOAD, QUEUE, Flight, fly_once

#: The seeds of the calibration maps start here (the fidelity benchmark's start at 0).
CALIBRATION_SEED = 10_000
#: Airframes and the V each is calibrated at (m/s).
SPEEDS = {"c172x": 50.0, "c310": 65.0, "quad": 15.0}
TURBULENCE = ("none", "light", "moderate", "severe")
WIND_MPS = 5.0
GNSS_SIGMA_M = 1.5
#: Window lengths of the pace figure (s of planned flight).
WINDOWS_S = (5.0, 10.0, 20.0, 40.0)

Channel = Literal["free-space", "rma-omni", "uma-omni", "uma-sector"]
#: The random maps' channels beyond the paper's: TR 36.777 aerial models, shadowing on. The
#: transmit powers put the line-of-sight edge of coverage at 90 m near the paper's ~500 m
#: disk: RMa 21.5 dBm omni (the free-space 80 dB at 1 m); UMa omni 23 dBm (0 dBi); UMa
#: sectors 16 dBm with 8 dBi peak, 10 degrees of downtilt (``examples/map2-uma-sectors``).
#: Heights are the site heights drawn (m).
CHANNELS: dict[str, dict[str, Any]] = {
    "free-space": {},
    "rma-omni": {
        "model": "3gpp-rma-av", "tx_power_dbm": 21.5, "antenna": "omni",
        "downtilt_deg": 10.0, "height_m": (25.0, 35.0),
    },
    "uma-omni": {
        "model": "3gpp-uma-av", "tx_power_dbm": 23.0, "antenna": "omni",
        "downtilt_deg": 10.0, "height_m": (20.0, 30.0),
    },
    "uma-sector": {
        "model": "3gpp-uma-av", "tx_power_dbm": 16.0, "antenna": "sector",
        "downtilt_deg": 10.0, "height_m": (12.5, 25.0),
    },
}  # fmt: skip


def random_scenario(
    seed: int,
    airframe: str,
    speed_mps: float,
    *,
    wind_mps: float = WIND_MPS,
    turbulence: str = "moderate",
    gnss_sigma_m: float = GNSS_SIGMA_M,
    limit_factor: tuple[float, float] = (1.2, 2.0),
    channel: Channel = "free-space",
) -> Scenario | None:
    """A random mission (seeded): 5-10 stations over 3-5 km by 2.5-4 km, start and finish
    near opposite edges, a wind of ``wind_mps`` in a random direction and ``tau_max`` a random
    ``limit_factor`` times the smallest feasible limit. ``None`` when the draw has no outage
    to plan around (the straight line is covered) or needs more than a minute of outage.

    ``channel`` (:data:`CHANNELS`): ``free-space`` is the paper's link and the disks' smallest
    limit in still air (these maps are the same whatever else is added). A 3GPP channel draws
    the same layout and then, from the same stream, its sites' heights, ``tau_min`` (2 s on
    half the maps, else 0) and the field seed; its limit is a factor of the smallest feasible
    one on the map the application plans on (:func:`tether.coverage.planning_map` at ``[plan]
    coverage_confidence``) in the forecast wind, with ``[link] outage = "modem"`` (the
    model's default)."""
    if channel not in CHANNELS:
        raise ValueError(f"channel must be one of {', '.join(CHANNELS)}, got {channel!r}")
    rng = np.random.default_rng(seed)
    w, h = float(rng.uniform(3000, 5000)), float(rng.uniform(2500, 4000))
    k = int(rng.integers(5, 11))
    stations = [
        {
            "x_m": float(rng.uniform(0, w)),
            "y_m": float(rng.uniform(0, h)),
            "height_m": float(rng.uniform(10.0, 30.0)),
            "name": f"gbs-{i + 1}",
        }
        for i in range(k)
    ]
    ys = rng.uniform(0.1 * h, 0.9 * h, size=2)
    start, finish = [0.05 * w, float(ys[0])], [0.95 * w, float(ys[1])]
    if rng.random() < 0.5:
        start, finish = finish, start
    az = float(rng.uniform(0.0, 2.0 * math.pi))
    data: dict[str, Any] = {
        "name": f"random-{seed}",
        "seed": seed,
        "area": {"width_m": w, "height_m": h},
        "link": {"ref_snr_db": float(rng.uniform(78.0, 82.0)), "min_snr_db": 26.02},
        "uav": {"altitude_m": 90.0, "speed_mps": speed_mps, "airframe": airframe},
        "mission": {"start_m": start, "finish_m": finish, "max_disconnect_s": 1.0},
        "flight": {
            "wind_mps": [wind_mps * math.sin(az), wind_mps * math.cos(az)],
            "turbulence": turbulence,
        },
        "gnss": {"sigma_h_m": gnss_sigma_m},
        "stations": stations,
    }
    if channel != "free-space":
        _on_channel(data, channel, rng)
    sc = from_mapping(data, f"<random {seed}>")
    if channel == "free-space":
        smallest = min_feasible_disconnect_s(problem_from(sc))
    else:
        smallest = _smallest_on_map(sc)
    if not (0.5 < smallest < 60.0):
        return None
    factor = float(rng.uniform(*limit_factor))
    return sc.with_mission(max_disconnect_s=round(factor * smallest, 2))


def _on_channel(data: dict[str, Any], channel: Channel, rng: np.random.Generator) -> None:
    """``data`` (a :func:`random_scenario` mapping) on the 3GPP ``channel``, drawn from
    ``rng``: the link of :data:`CHANNELS`, each site's height in its range (three sectors at
    0, 120 and 240 degrees for ``uma-sector``), ``tau_min`` and the field seed."""
    spec = CHANNELS[channel]
    lo, hi = spec["height_m"]
    sites_ = data["stations"]
    heights = rng.uniform(lo, hi, size=len(sites_))
    stations = []
    for st, h in zip(sites_, heights, strict=True):
        base = {**st, "height_m": float(h)}
        if spec["antenna"] == "sector":
            stations += [
                {**base, "name": f"{st['name']}{c}", "azimuth_deg": az}
                for c, az in zip("abc", (0.0, 120.0, 240.0), strict=True)
            ]
        else:
            stations.append(base)
    data["stations"] = stations
    data["link"] = {
        "model": spec["model"],
        "ref_snr_db": 80.0,
        "min_snr_db": 26.02,
        "carrier_ghz": 2.0,
        "tx_power_dbm": spec["tx_power_dbm"],
        "bandwidth_mhz": 10.0,
        "noise_figure_db": 7.0,
        "shadowing": True,
        "antenna": spec["antenna"],
        "downtilt_deg": spec["downtilt_deg"],
        "field_seed": int(rng.integers(0, 2**31)),
    }
    data["mission"]["min_reconnect_s"] = 2.0 if rng.random() < 0.5 else 0.0


def _smallest_on_map(sc: Scenario) -> float:
    """The smallest feasible ``tau_max`` (s) of ``sc`` on the radio map it plans on, in its
    forecast wind."""
    from planning.api import on_radio_map, searched_problem
    from planning.raster import cover_of
    from tether.coverage import planning_map

    rmap = planning_map(sc)
    assert rmap is not None  # a 3GPP link plans on its map
    options = with_flight(PlanOptions(), sc, sc.uav.airframe)
    problem = searched_problem(sc, "exact", options)
    cover = cover_of(rmap, float(sc.plan.coverage_confidence))
    return float(min_feasible_disconnect_s(on_radio_map(problem, cover)))


def scenarios_for(
    airframe: str, turbulence: str, n: int, first_seed: int, **kw: Any
) -> list[Scenario]:
    """The first ``n`` usable random scenarios from ``first_seed`` on."""
    out: list[Scenario] = []
    seed = first_seed
    while len(out) < n:
        sc = random_scenario(seed, airframe, SPEEDS[airframe], turbulence=turbulence, **kw)
        seed += 1
        if sc is not None:
            out.append(sc)
    return out


# ---------------------------------------------------------------------------- measuring


def measure(flight: Flight, p: Plan, speed: SpeedModel) -> dict[str, Any]:
    """The calibration figures of one flight of ``p``."""
    track = flight.track
    pts = np.asarray(p.waypoints_m)
    xy = track.pos_enu_m[:, :2]
    dist, prog = project_to_polyline(xy, pts)
    prog = np.maximum.accumulate(prog)
    clock = Clock.along(pts, speed)
    total = float(clock.s_m[-1])
    # the release transient (first 3 s) and the finish's acceptance circle are not the path
    flying = (track.t_s >= 3.0) & (prog < total - 40.0)
    out: dict[str, Any] = {
        "completed": track.status == "completed",
        "passed": flight.verdict.passed,
        "cross_track_m": dist[flying].tolist(),
    }
    # pace: time beyond the plan to cover stretches planned to last W seconds
    t_f = track.t_s
    ok = np.concatenate([[True], np.diff(prog) > 0])
    pf, tf = prog[ok], t_f[ok]
    pace: dict[str, list[float]] = {}
    starts = np.arange(pf[0] + 1.0, total, max(p.speed_mps, 1.0))
    for w in WINDOWS_S:
        tp0 = clock.time_at(starts)
        s1 = np.interp(tp0 + w, clock.t_s, clock.s_m)
        keep = (tp0 >= 3.0) & (s1 < min(total - 40.0, pf[-1]))
        if not keep.any():
            pace[str(w)] = []
            continue
        took = np.interp(s1[keep], pf, tf) - np.interp(starts[keep], pf, tf)
        pace[str(w)] = (took - w).tolist()
    out["pace_excess_s"] = pace
    # outages: each planned one against the flown ones that belong to it (in planned arclength)
    excess: list[float] = []
    if p.check is not None:
        spans = []
        last = track.n - 1
        for fo in flight.verdict.outages:  # as judged: joined across short reconnections
            i0 = min(int(np.searchsorted(track.t_s, fo.start_s)), last)
            i1 = min(int(np.searchsorted(track.t_s, fo.end_s)), last)
            spans.append((float(prog[i0]), float(prog[i1]), fo.duration_s))
        planned = [(o.start_m, o.end_m) for o in p.check.outages]
        excess = outage_excess_s(planned, p.outage_durations_s(), spans)
    out["outage_excess_s"] = excess
    return out


#: How far (m of planned arclength) a flown outage may lie outside the planned one it belongs to.
MATCH_TOLERANCE_M = 20.0


def outage_excess_s(
    planned_m: Sequence[tuple[float, float]],
    planned_s: Sequence[float],
    flown: Sequence[tuple[float, float, float]],
) -> list[float]:
    """Per planned outage ``(start_m, end_m)`` lasting ``planned_s``, the longest flown outage
    ``(start_m, end_m, duration_s)`` that belongs to it, less its planned duration (planned
    outages no flown one belongs to give nothing).

    A flown outage belongs to the planned one it overlaps most, each widened by
    :data:`MATCH_TOLERANCE_M`: never to two. (Matching every planned outage within the
    tolerance counted a long flown outage against a short planned neighbour across a
    reconnection under 20 m: a quad's calibration saw a 56.6 s outage as 48.7 s late for
    the 7.9 s one beyond a 13 m reconnection, and its time reserve came out 48 s.) A flown
    outage that swallows a missed reconnection belongs to the planned one it overlaps most,
    and counts its whole length against it."""
    longest: dict[int, float] = {}
    for a, b, d in flown:
        best, best_overlap = -1, 0.0
        for j, (s0, s1) in enumerate(planned_m):
            overlap = min(b, s1 + MATCH_TOLERANCE_M) - max(a, s0 - MATCH_TOLERANCE_M)
            if overlap > best_overlap:
                best, best_overlap = j, overlap
        if best >= 0:
            longest[best] = max(longest.get(best, 0.0), d)
    return [longest[j] - planned_s[j] for j in sorted(longest)]


@dataclass(frozen=True)
class MapTask:
    """Plan map ``index`` (``airframe`` at ``turbulence``) for calibration: a pool task."""

    index: int
    airframe: str
    turbulence: str
    scenario: Scenario

    @property
    def task_id(self) -> str:
        return f"calibrate-map-{self.index}"


@dataclass(frozen=True)
class FlightTask:
    """Flight ``k`` of map ``index``'s plan (seed ``scenario.seed * 100 + k``): a pool
    task."""

    index: int
    k: int
    airframe: str
    plan: Plan
    scenario: Scenario
    speed: SpeedModel

    @property
    def task_id(self) -> str:
        return f"calibrate-map-{self.index}-flight-{self.k}"


def plan_map(task: MapTask) -> tuple[int, Plan, SpeedModel]:
    """The ``flyable`` plan of a calibration map and its time rule."""
    sc = task.scenario
    options = with_flight(PlanOptions(), sc, task.airframe)
    return task.index, plan(sc, "flyable", options), speed_model(sc, options)


def fly_map_flight(task: FlightTask) -> tuple[int, int, dict[str, Any]]:
    """The calibration figures of one flight (:func:`measure`)."""
    seed = task.scenario.seed * 100 + task.k
    f = fly_once(task.plan, task.scenario, seed, task.airframe)
    return task.index, task.k, measure(f, task.plan, task.speed)


def attempt_plan_map(task: MapTask) -> Any:
    """:func:`plan_map` in a pool worker, a bug caught as a ``Failure``."""
    from tether.sweep.tasks import Failure

    try:
        return plan_map(task)
    except Exception as exc:
        return Failure(f"{type(exc).__name__}: {exc}")


def attempt_map_flight(task: FlightTask) -> Any:
    """:func:`fly_map_flight` in a pool worker, a bug caught as a ``Failure``."""
    from tether.sweep.tasks import Failure

    try:
        return fly_map_flight(task)
    except Exception as exc:
        return Failure(f"{type(exc).__name__}: {exc}")


def _give_up(task: Any, error: str, attempts: int) -> Any:
    raise RuntimeError(f"calibrate: {task.task_id} failed {attempts} times: {error}")


def _each(
    tasks: Sequence[Any],
    here: Callable[[Any], Any],
    there: Callable[[Any], Any],
    workers: int,
) -> Iterator[Any]:
    """``here(task)`` for every task, in this process (``workers`` 1) or through the sweeps'
    pool (``there``, in ``workers`` processes forked from the server warmed for flights, one
    task at a time each), in completion order."""
    if workers <= 1 or len(tasks) <= 1:
        for t in tasks:
            yield here(t)
        return
    from tether.sweep.pool import Stats, run_local

    yield from run_local(
        tasks, workers, Stats(), depth=QUEUE, work=there, give_up=_give_up, preload=PRELOAD
    )


def _quantiles(x: Iterable[float], qs: tuple[float, ...]) -> dict[str, float]:
    a = np.asarray(list(x), dtype=np.float64)
    if len(a) == 0:
        return {f"q{q:g}": math.nan for q in qs}
    return {f"q{q:g}": float(np.quantile(a, q / 100.0)) for q in qs}


def build_table(results: list[dict[str, Any]], maps: int, flights: int) -> dict[str, Any]:
    """The calibration table from the jobs' figures."""
    airframes: dict[str, Any] = {}
    keys = sorted({(r["airframe"], r["turbulence"]) for r in results})
    for af, turb in keys:
        rows = [
            f
            for r in results
            if (r["airframe"], r["turbulence"]) == (af, turb)
            for f in r["flights"]
        ]
        xt = [x for f in rows for x in f["cross_track_m"]]
        exc = np.asarray([x for f in rows for x in f["outage_excess_s"]], dtype=np.float64)
        q99 = []
        for w in WINDOWS_S:
            vals = [x for f in rows for x in f["pace_excess_s"].get(str(w), [])]
            q99.append(float(np.quantile(vals, 0.99)) if vals else 0.0)
        xq = _quantiles(xt, (50, 90, 99, 99.9))
        entry = {
            "flights": len(rows),
            "completed": sum(f["completed"] for f in rows),
            "passed": sum(f["passed"] for f in rows),
            "cross_track_m": xq,
            "margin_m": round(xq["q99.9"], 2) if math.isfinite(xq["q99.9"]) else 15.0,
            "reserve_s": round(max(0.0, float(np.quantile(exc, 0.99))), 3) if len(exc) else 0.5,
            "pace_excess_s": {"window_s": list(WINDOWS_S), "q99": [round(x, 3) for x in q99]},
            "outage_excess_s": {
                "n": len(exc),
                "mean": float(exc.mean()) if len(exc) else 0.0,
                "sd": float(exc.std(ddof=1)) if len(exc) > 1 else 0.25,
                **_quantiles(exc, (50, 99)),
            },
        }
        airframes.setdefault(af, {"speed_mps": SPEEDS[af], "turbulence": {}})
        airframes[af]["turbulence"][turb] = entry
    return {
        "about": (
            "flyable margins measured by flying; regenerate with tether calibrate "
            "(see flightsim/calibration.py for each figure)"
        ),
        "conditions": {
            "maps_per_entry": maps,
            "flights_per_map": flights,
            "wind_mps": WIND_MPS,
            "wind_direction": "random per map",
            "gnss_sigma_m": GNSS_SIGMA_M,
            "first_map_seed": CALIBRATION_SEED,
        },
        "airframes": airframes,
    }


#: ``progress(flights_done, flights_total, passed_so_far)``
CalibrationProgress = Callable[[int, int, int], None]


def calibrate(
    airframes: Sequence[str],
    levels: Sequence[str],
    maps: int,
    flights: int,
    workers: int,
    progress: CalibrationProgress | None = None,
) -> dict[str, Any]:
    """The calibration table for ``airframes`` x turbulence ``levels``: ``maps`` random maps
    each, ``flights`` seeded flights a map, on ``workers`` processes (the sweeps' pool: the
    maps' plans, then every flight, are its tasks); ``progress(done, total, passed)`` after
    each flight. The table is the same whatever ``workers`` (results are put in map and
    flight order before they are summed)."""
    maps_: list[MapTask] = []
    for af in airframes:
        for turb in levels:
            for sc in scenarios_for(af, turb, maps, CALIBRATION_SEED):
                maps_.append(MapTask(len(maps_), af, turb, sc))
    plans = dict(
        (i, (p, speed)) for i, p, speed in _each(maps_, plan_map, attempt_plan_map, workers)
    )
    flight_tasks = [
        FlightTask(m.index, k, m.airframe, plans[m.index][0], m.scenario, plans[m.index][1])
        for m in maps_
        if len(plans[m.index][0].waypoints_m) >= 2
        for k in range(flights)
    ]
    figures: dict[tuple[int, int], dict[str, Any]] = {}
    passed = 0
    for i, k, fig in _each(flight_tasks, fly_map_flight, attempt_map_flight, workers):
        figures[(i, k)] = fig
        passed += bool(fig["passed"])
        if progress is not None:
            progress(len(figures), len(flight_tasks), passed)
    results = [
        {
            "airframe": m.airframe,
            "turbulence": m.turbulence,
            "flights": [figures[(m.index, k)] for k in range(flights) if (m.index, k) in figures],
        }
        for m in maps_
    ]
    tab = build_table(results, maps, flights)
    out: dict[str, Any] = json.loads(json.dumps(tab).replace("NaN", "null"))
    return out
