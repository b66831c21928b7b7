"""Do flown plans keep their promise? Pass rates of each method's plans in wind and turbulence.

Random maps of the benchmark's own (``tether.studies.calibrate.random_scenario`` from seed 0; the
calibration's maps start at 10000), each flown by the c172x (50 m/s) and the quad (15 m/s),
the limit a random 1.2-2x above the map's smallest feasible one. Every method plans each map
once and the plan is flown with 30 seeds (``tether run --seed``'s flights), in a 5 m/s wind
in a random direction with moderate turbulence and 1.5 m GNSS noise (``disturbed``; the
baselines ``exact`` and ``paper-dp`` too, 30 by default: ``--baseline-flights 10`` shortens
the run, their rates being far from 99%), and with 3
seeds in calm air (``calm``: no wind, no turbulence, the same GNSS). Per condition,
airframe and method it prints the flown pass rate (with its 95% Wilson interval), the plans
returned, the length over ``exact``'s on the maps where both returned one, and the flight
time in the forecast wind over ``exact``'s, which is the wind optimum (``exact`` searches in
the forecast wind; target for ``flyable``: at most 5% on average, 10% at worst).

The 3GPP maps (``--channels 3gpp`` or ``both``): ``--maps-3gpp`` random maps per airframe
from seed 5000 (``random_scenario(..., channel=...)``), in turn on RMa-AV omni, UMa-AV omni
and UMa-AV with three 10-degree-downtilted sectors per site, shadowing on, 5 m/s wind and
moderate turbulence, ``tau_min`` 2 s on about half; ``tau_max`` 1.2-2x the smallest feasible
limit on the radio map in the forecast wind. Every method plans as the application does (on
the radio map, ``tether.coverage.planning_map``; the flown link declares outages as a modem
does) and each plan is flown with ``tether run --verify``'s flights, each flight in its
own world (its own shadowing/LoS field, ``[link] field_seed`` drawn from the flight seed:
the plan, made once on the map's marginal, promises something about a world it does not
know). It prints per channel the pass rates over flights and over maps (the share of maps
whose flights all pass: the maps are the independent units), and the targets: ``flyable``'s
flown pass rate with its Wilson interval (at least 99%), a ``flyable`` plan on at least 95%
of the maps on which some method's plan passes at least 90% of its flights, each refusal
with the smallest limit that would plan, and the maps with failed flights (a seed to replay
with ``tether run --seed``).

Usage: ``python benchmarks/fidelity.py [--channels both|free-space|3gpp] [--maps 20]
[--maps-3gpp 20] [--airframes c172x,quad] [--flights 30] [--baseline-flights 30]
[--calm-flights 3] [--workers 2] [--seeds 5006,5007] [--methods flyable] [--json FILE]``
(``--seeds``: only those 3GPP maps; ``--methods``: only those methods; each row has its plan's
CPU time, ``plan_cpu_s``); progress on stderr. The free-space part
takes about 10-15 minutes on 2 cores (3960 flights; 558 s measured on a quiet machine).
"""

from __future__ import annotations

import os
import sys

# benchmarks/planning.py is named like the ``planning`` package: keep this folder off the
# import path (the pool's workers inherit it) and put the repository root first.
_HERE = os.path.dirname(os.path.abspath(__file__))
sys.path[:] = [os.path.dirname(_HERE)] + [
    p for p in sys.path if os.path.abspath(p or os.curdir) != _HERE
]

import argparse  # noqa: E402
import json  # noqa: E402
import math  # noqa: E402
import time  # noqa: E402
from concurrent.futures import ProcessPoolExecutor, as_completed  # noqa: E402
from statistics import median  # noqa: E402
from typing import Any  # noqa: E402

import numpy as np  # noqa: E402

from planning import PlanOptions, plan  # noqa: E402
from scenarios.errors import TetherError  # noqa: E402
from scenarios.model import Scenario  # noqa: E402
from tether.coverage import planning_map  # noqa: E402
from tether.options import with_flight  # noqa: E402
from tether.studies.calibrate import random_scenario  # noqa: E402
from tether.verify import fly_once, wilson_interval  # noqa: E402

METHODS = ("exact", "paper-dp", "flyable")
AIRFRAMES = {"c172x": 50.0, "quad": 15.0}
#: the 3GPP channels (``tether.studies.calibrate.CHANNELS``), map ``i`` on the ``i % 3``-th
CHANNELS_3GPP = ("rma-omni", "uma-omni", "uma-sector")
#: the 3GPP maps' seeds start here (apart from the free-space maps' and the calibration's)
SEED_3GPP = 5000
#: a map counts as plannable when some method's plan passes at least this share of its flights
PLANNABLE_PASS = 0.90
#: on at least this share of the plannable maps ``flyable`` must return a plan
TARGET_PLANNED = 0.95
#: the target: pass rate, extra length mean / worst, the slack under which a refusal counts
TARGET_PASS = 0.99
TARGET_MEAN_EXTRA = 0.05
TARGET_WORST_EXTRA = 0.10
#: flyable's flight time over the wind optimum: mean / worst
TARGET_MEAN_TIME = 0.05
TARGET_WORST_TIME = 0.10
SLACK = 1.10
#: the stream of the flights' worlds (:func:`world_seed`): ``SeedSequence([this, flight seed])``
WORLD_STREAM = 0x3B0D


def maps(n: int, airframe: str, calm: bool) -> list[Scenario]:
    out, seed = [], 0
    while len(out) < n:
        sc = random_scenario(
            seed,
            airframe,
            AIRFRAMES[airframe],
            wind_mps=0.0 if calm else 5.0,
            turbulence="none" if calm else "moderate",
        )
        seed += 1
        if sc is not None:
            out.append(sc)
    return out


def maps_3gpp(n: int, airframe: str) -> list[tuple[str, Scenario]]:
    """``n`` random maps on the 3GPP channels (map ``i`` on ``CHANNELS_3GPP[i % 3]``), each
    ``(channel, scenario)``: 5 m/s wind, moderate turbulence, seeds from :data:`SEED_3GPP`."""
    out: list[tuple[str, Scenario]] = []
    seed = SEED_3GPP
    while len(out) < n:
        channel = CHANNELS_3GPP[len(out) % len(CHANNELS_3GPP)]
        sc = random_scenario(seed, airframe, AIRFRAMES[airframe], channel=channel)  # type: ignore[arg-type]
        seed += 1
        if sc is not None:
            out.append((channel, sc))
    return out


def job(args: tuple[str, str, Scenario, int]) -> dict[str, Any]:
    condition, method, sc, flights = args
    airframe = sc.uav.airframe
    t0 = time.perf_counter()
    c0 = time.process_time()
    try:  # as the application plans: on the radio map for a 3GPP link (tether/coverage.py)
        p = plan(sc, method, with_flight(PlanOptions(), sc, airframe), radio_map=planning_map(sc))
    except TetherError as exc:  # a method that does not take this mission (paper-dp, tau_min)
        return _unplanned(condition, method, sc, str(exc))
    except Exception as exc:  # a bug: reported in the table, the other maps still run
        return _unplanned(condition, method, sc, f"ERROR {type(exc).__name__}: {exc}")
    row: dict[str, Any] = {
        "condition": condition,
        "channel": _channel(sc),
        "seed": sc.seed,
        "tau_min_s": sc.mission.min_reconnect_s,
        "airframe": airframe,
        "map": sc.name,
        "method": method,
        "limit_s": sc.mission.max_disconnect_s,
        "returned": len(p.waypoints_m) >= 2,
        "feasible": p.feasible,
        "length_m": p.length_m,
        "flight_s": p.flight_time_s,
        "planned_longest_s": p.longest_outage_s,
        "plan_s": time.perf_counter() - t0,
        "plan_cpu_s": time.process_time() - c0,
        "reason": p.reason,
        "stats": {k: v for k, v in p.stats.items() if isinstance(v, int | float | str)},
        "passed": 0,
        "flown": 0,
        "worst_outage_s": 0.0,
        "planned_outages": len(p.check.outages) if p.check is not None else 0,
        "failures": [],
    }
    row["worlds"] = "per flight" if has_field(sc) else "none"
    row["merged_reconnects"] = 0
    row["shortest_merged_s"] = None
    row["flight_passed"] = []
    if not row["returned"]:
        return row
    for i in range(flights):
        seed = sc.seed * 1000 + i
        f = fly_once(p, world(sc, seed), seed, airframe)
        v = f.verdict
        row["flown"] += 1
        row["passed"] += int(v.passed)
        row["flight_passed"].append(bool(v.passed))
        row["worst_outage_s"] = max(row["worst_outage_s"], v.flown_longest_outage_s)
        if v.merged_reconnects:
            row["merged_reconnects"] += len(v.merged_reconnects)
            shortest = min(r.duration_s for r in v.merged_reconnects)
            prev = row["shortest_merged_s"]
            row["shortest_merged_s"] = shortest if prev is None else min(prev, shortest)
        if not v.passed:
            row["failures"].append(
                {
                    "flight_seed": seed,
                    "reason": v.reason,
                    "outages": len(v.outages),
                    "longest_s": v.flown_longest_outage_s,
                }
            )
    return row


def has_field(sc: Scenario) -> bool:
    """Whether the flown link draws a world from ``[link] field_seed`` (the 3GPP channels'
    shadowing and LoS fields); the free-space channel has none."""
    return sc.link.model != "free-space"


def world_seed(flight_seed: int) -> int:
    """The ``[link] field_seed`` of the world flight ``flight_seed`` flies in: drawn from the
    flight seed alone (:data:`WORLD_STREAM`), so a rerun flies the same worlds."""
    return int(np.random.SeedSequence([WORLD_STREAM, flight_seed]).generate_state(1)[0])


def world(sc: Scenario, flight_seed: int) -> Scenario:
    """The map ``sc`` in the world of flight ``flight_seed``: the same stations, mission and
    weather, its own shadowing/LoS field (:func:`world_seed`). The map's plan is made once on
    ``sc``'s radio map, the ensemble's marginal, which promises something about a world it
    does not know; the free-space channel has no field and flies ``sc`` itself."""
    if not has_field(sc):
        return sc
    return sc.with_changes("link", field_seed=world_seed(flight_seed))


def _channel(sc: Scenario) -> str:
    return sc.link.model if sc.link.antenna == "omni" else f"{sc.link.model}-sector"


def _unplanned(condition: str, method: str, sc: Scenario, reason: str) -> dict[str, Any]:
    """The row of a method that refused the mission's input (no plan, nothing flown)."""
    return {
        "condition": condition,
        "channel": _channel(sc),
        "seed": sc.seed,
        "tau_min_s": sc.mission.min_reconnect_s,
        "airframe": sc.uav.airframe,
        "map": sc.name,
        "method": method,
        "limit_s": sc.mission.max_disconnect_s,
        "returned": False,
        "feasible": False,
        "length_m": math.nan,
        "flight_s": None,
        "planned_longest_s": None,
        "plan_s": 0.0,
        "plan_cpu_s": 0.0,
        "reason": reason,
        "stats": {},
        "passed": 0,
        "flown": 0,
        "worst_outage_s": 0.0,
        "planned_outages": 0,
        "failures": [],
        "worlds": "per flight" if has_field(sc) else "none",
        "merged_reconnects": 0,
        "shortest_merged_s": None,
        "flight_passed": [],
    }


def table(rows: list[dict[str, Any]], condition: str) -> list[str]:
    out = [
        f"== {condition} ==",
        "| airframe | method | flown plans that pass (95% Wilson) | plans returned "
        "| length over exact: mean, worst | time over the wind optimum: mean, worst |",
        "|---|---|---|---|---|---|",
    ]
    for airframe in AIRFRAMES:
        sub = [r for r in rows if r["condition"] == condition and r["airframe"] == airframe]
        exact = {r["map"]: r for r in sub if r["method"] == "exact"}
        for method in METHODS:
            mine = [r for r in sub if r["method"] == method]
            passed = sum(r["passed"] for r in mine)
            flown = sum(r["flown"] for r in mine)
            lo, hi = wilson_interval(passed, flown)
            returned = sum(r["returned"] for r in mine)
            extra = [
                r["length_m"] / exact[r["map"]]["length_m"] - 1.0
                for r in mine
                if r["returned"] and exact.get(r["map"], {}).get("returned")
            ]
            ext = (
                f"{100 * sum(extra) / len(extra):+.1f}%, {100 * max(extra):+.1f}%"
                if extra and method != "exact"
                else ("0" if extra else "-")
            )
            slow = _time_over(mine, exact)
            tim = (
                f"{100 * sum(slow) / len(slow):+.1f}%, {100 * max(slow):+.1f}%"
                if slow and method != "exact"
                else ("0" if slow else "-")
            )
            rate = f"{100 * passed / flown:.1f}% ({lo:.1%}-{hi:.1%})" if flown else "-"
            out.append(
                f"| {airframe} | {method} | {passed}/{flown} = {rate} | {returned} of {len(mine)} "
                f"| {ext} | {tim} |"
            )
    return out


def _time_over(mine: list[dict[str, Any]], exact: dict[str, dict[str, Any]]) -> list[float]:
    """Each plan's flight time over ``exact``'s on its map (both returned, both finite)."""
    out = []
    for r in mine:
        e = exact.get(r["map"], {})
        if r["returned"] and e.get("returned") and r.get("flight_s") and e.get("flight_s"):
            out.append(r["flight_s"] / e["flight_s"] - 1.0)
    return out


def targets(rows: list[dict[str, Any]]) -> list[str]:
    fl = [r for r in rows if r["condition"] == "disturbed" and r["method"] == "flyable"]
    ex = {
        (r["airframe"], r["map"]): r
        for r in rows
        if r["condition"] == "disturbed" and r["method"] == "exact"
    }
    passed, flown = sum(r["passed"] for r in fl), sum(r["flown"] for r in fl)
    rate = passed / flown if flown else 0.0
    refused = [r for r in fl if not r["returned"] and ex[(r["airframe"], r["map"])]["returned"]]
    extra = [
        r["length_m"] / ex[(r["airframe"], r["map"])]["length_m"] - 1.0
        for r in fl
        if r["returned"] and ex[(r["airframe"], r["map"])]["returned"]
    ]
    mean = sum(extra) / len(extra) if extra else math.nan
    worst = max(extra, default=math.nan)
    slow: list[float] = []
    for r in fl:
        e = ex[(r["airframe"], r["map"])]
        if r["returned"] and e["returned"] and r.get("flight_s") and e.get("flight_s"):
            slow.append(r["flight_s"] / e["flight_s"] - 1.0)
    t_mean = sum(slow) / len(slow) if slow else math.nan
    t_worst = max(slow, default=math.nan)
    failing = sorted(
        (
            (r["flown"] - r["passed"], r["airframe"], r["map"])
            for r in fl
            if r["passed"] < r["flown"]
        ),
        reverse=True,
    )

    def met(ok: bool) -> str:
        return "met" if ok else "NOT met"

    lines = [
        "targets (disturbed, flyable):",
        f"  pass rate {rate:.2%} (>= {TARGET_PASS:.0%}): {met(rate >= TARGET_PASS)}",
        f"  refused where exact has a plan (limit >= {SLACK:g}x the smallest): {len(refused)}: "
        f"{met(not refused)}",
        f"  extra length mean {mean:+.2%} (<= {TARGET_MEAN_EXTRA:.0%}): "
        f"{met(mean <= TARGET_MEAN_EXTRA)}; worst {worst:+.2%} (<= {TARGET_WORST_EXTRA:.0%}): "
        f"{met(worst <= TARGET_WORST_EXTRA)}",
        f"  flight time over the wind optimum mean {t_mean:+.2%} (<= {TARGET_MEAN_TIME:.0%}): "
        f"{met(t_mean <= TARGET_MEAN_TIME)}; worst {t_worst:+.2%} (<= {TARGET_WORST_TIME:.0%}): "
        f"{met(t_worst <= TARGET_WORST_TIME)}",
    ]
    for r in refused:
        lines.append(f"  refused: {r['airframe']} {r['map']}: {r['reason']}")
    for fails, af, name in failing[:8]:
        lines.append(f"  failed flights: {af} {name}: {fails}")
    return lines


def table_3gpp(rows: list[dict[str, Any]]) -> list[str]:
    """Per channel, airframe and method on the 3GPP maps: flown passes, plans returned and the
    maps on which that method's plan passes at least :data:`PLANNABLE_PASS` of its flights."""
    sub = [r for r in rows if r["condition"] == "3gpp"]
    out = [
        "== 3gpp (planned on the radio map; outage = modem; 5 m/s wind, moderate turbulence) ==",
        "| channel | airframe | method | flown plans that pass (95% Wilson over flights) "
        f"| plans returned | maps passing >= {PLANNABLE_PASS:.0%} "
        "| maps whose flights all pass (95% Wilson over maps) | per-map pass rate: min, median "
        "| short reconnections merged (shortest) |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    for channel in sorted({r["channel"] for r in sub}):
        for airframe in AIRFRAMES:
            for method in METHODS:
                mine = [
                    r
                    for r in sub
                    if r["channel"] == channel
                    and r["airframe"] == airframe
                    and r["method"] == method
                ]
                if not mine:
                    continue
                out.append(f"| {channel} | {airframe} | {method} | " + _tallies(mine) + " |")
    for method in METHODS:
        mine = [r for r in sub if r["method"] == method]
        if mine:
            out.append(f"| all | all | {method} | " + _tallies(mine) + " |")
    return out


def _good(r: dict[str, Any]) -> bool:
    return bool(r["flown"]) and r["passed"] >= PLANNABLE_PASS * r["flown"]


def _tallies(mine: list[dict[str, Any]]) -> str:
    passed = sum(r["passed"] for r in mine)
    flown = sum(r["flown"] for r in mine)
    lo, hi = wilson_interval(passed, flown)
    rate = f"{passed}/{flown} = {100 * passed / flown:.1f}% ({lo:.1%}-{hi:.1%})" if flown else "-"
    returned = sum(r["returned"] for r in mine)
    good = sum(_good(r) for r in mine)
    return (
        f"{rate} | {returned} of {len(mine)} | {good} of {len(mine)} | {_over_maps(mine)} "
        f"| {_merged(mine)}"
    )


def over_maps(mine: list[dict[str, Any]]) -> tuple[int, int, list[float]]:
    """The maps flown, as the unit of a world: how many had every flight pass, of how many,
    and each map's pass rate. With a world per flight (:func:`world`) the flights of a map
    are independent draws of the unknown world given the plan, but the maps are the
    independent units of the promise: a plan that fails in some worlds fails on its map."""
    flown = [r for r in mine if r["flown"]]
    return (
        sum(r["passed"] == r["flown"] for r in flown),
        len(flown),
        [r["passed"] / r["flown"] for r in flown],
    )


def _over_maps(mine: list[dict[str, Any]]) -> str:
    k, n, rates = over_maps(mine)
    if not n:
        return "- | -"
    lo, hi = wilson_interval(k, n)
    return f"{k}/{n} = {k / n:.0%} ({lo:.0%}-{hi:.0%}) | {min(rates):.0%}, {median(rates):.0%}"


def _merged(mine: list[dict[str, Any]]) -> str:
    n = sum(r.get("merged_reconnects", 0) for r in mine)
    short = [r["shortest_merged_s"] for r in mine if r.get("shortest_merged_s") is not None]
    return f"{n} ({1e3 * min(short):.3g} ms)" if short else str(n)


def targets_3gpp(rows: list[dict[str, Any]]) -> list[str]:
    """The 3GPP targets: ``flyable``'s flown pass rate, its plans on the maps some method's
    plan flies well, and each refusal with the smallest limit that would plan."""
    sub = [r for r in rows if r["condition"] == "3gpp"]
    fl = [r for r in sub if r["method"] == "flyable"]
    passed, flown = sum(r["passed"] for r in fl), sum(r["flown"] for r in fl)
    lo, hi = wilson_interval(passed, flown)
    rate = passed / flown if flown else 0.0
    by_map: dict[tuple[str, str], list[dict[str, Any]]] = {}
    for r in sub:
        by_map.setdefault((r["airframe"], r["map"]), []).append(r)
    plannable = [k for k, rs in by_map.items() if any(_good(r) for r in rs)]
    mine = {(r["airframe"], r["map"]): r for r in fl}
    planned = [k for k in plannable if mine[k]["returned"]]
    share = len(planned) / len(plannable) if plannable else 1.0

    def met(ok: bool) -> str:
        return "met" if ok else "NOT met"

    lines = [
        "targets (3gpp, flyable):",
        f"  pass rate {passed}/{flown} = {rate:.2%} (95% Wilson {lo:.2%}-{hi:.2%}; "
        f">= {TARGET_PASS:.0%}): {met(rate >= TARGET_PASS)}",
        f"  a plan on {len(planned)} of the {len(plannable)} maps where some method's plan passes "
        f">= {PLANNABLE_PASS:.0%} of its flights = {share:.0%} (>= {TARGET_PLANNED:.0%}): "
        f"{met(share >= TARGET_PLANNED)}",
    ]
    k, n, _ = over_maps(fl)
    if n:
        mlo, mhi = wilson_interval(k, n)
        lines.append(
            f"  over maps (the independent unit; a world per flight): every flight passes on {k} "
            f"of the {n} maps flown = {k / n:.0%} (95% Wilson {mlo:.0%}-{mhi:.0%})"
        )
    cpu = sorted((r.get("plan_cpu_s", 0.0), r["map"]) for r in fl)
    if cpu:
        lines.append(
            f"  flyable's planning CPU per map: median {median(c for c, _ in cpu):.1f} s, "
            f"most {cpu[-1][0]:.1f} s ({cpu[-1][1]})"
        )
    for r in fl:
        if not r["returned"]:
            tau = r["stats"].get("smallest_flyable_disconnect_s")
            at = f"plans at tau_max >= {tau:.1f} s" if isinstance(tau, float) else "no limit plans"
            lines.append(
                f"  refused: {r['airframe']} {r['map']} ({r['channel']}, tau_max "
                f"{r['limit_s']:g} s, tau_min {r['tau_min_s']:g} s): {at}; {r['reason']}"
            )
    for r in sorted(fl, key=lambda r: r["passed"] - r["flown"]):
        if r["passed"] < r["flown"]:
            f0 = r["failures"][0]
            lines.append(
                f"  failed flights: {r['airframe']} {r['map']} ({r['channel']}, tau_max "
                f"{r['limit_s']:g} s, tau_min {r['tau_min_s']:g} s, q "
                f"{r['stats'].get('coverage_confidence', float('nan')):.3f}, "
                f"{r['planned_outages']} planned outages, longest {r['planned_longest_s']:.1f} s): "
                f"{r['flown'] - r['passed']} of {r['flown']}; e.g. seed {f0['flight_seed']}: "
                f"{f0['outages']} outages, longest {f0['longest_s']:.1f} s: {f0['reason']}"
            )
    return lines


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--maps", type=int, default=20)
    ap.add_argument("--flights", type=int, default=30)
    ap.add_argument("--baseline-flights", type=int, default=30, help="exact, paper-dp")
    ap.add_argument("--calm-flights", type=int, default=3)
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument(
        "--channels",
        choices=("free-space", "3gpp", "both"),
        default="both",
        help="the paper's free-space maps (disturbed and calm), the 3GPP maps, or both",
    )
    ap.add_argument("--maps-3gpp", type=int, default=20, help="3GPP maps per airframe")
    ap.add_argument(
        "--airframes", default=",".join(AIRFRAMES), help="comma-separated, of: c172x, quad"
    )
    ap.add_argument(
        "--seeds",
        default="",
        help="comma-separated: only the 3GPP maps of these seeds (of the --maps-3gpp drawn)",
    )
    ap.add_argument(
        "--methods", default=",".join(METHODS), help=f"comma-separated, of: {', '.join(METHODS)}"
    )
    ap.add_argument("--json", metavar="FILE", help="also write every row (as they come)")
    ap.add_argument("--report", metavar="FILE", help="only print the tables of a --json file")
    a = ap.parse_args()
    if a.report:
        with open(a.report, encoding="utf-8") as fh:
            _print_tables(json.load(fh))
        return 0
    airframes = [x for x in a.airframes.split(",") if x]
    for x in airframes:
        if x not in AIRFRAMES:
            ap.error(f"--airframes: unknown airframe {x!r} (choose from {', '.join(AIRFRAMES)})")
    methods = [x for x in a.methods.split(",") if x]
    for x in methods:
        if x not in METHODS:
            ap.error(f"--methods: unknown method {x!r} (choose from {', '.join(METHODS)})")
    try:
        seeds = {int(x) for x in a.seeds.split(",") if x.strip()}
    except ValueError:
        ap.error(f"--seeds: comma-separated integers, got {a.seeds!r}")
    jobs = []
    conditions = (
        [] if a.channels == "3gpp" else [("disturbed", a.flights), ("calm", a.calm_flights)]
    )
    for condition, flights in conditions:
        if flights <= 0:
            continue
        base = a.baseline_flights if condition == "disturbed" else flights
        for airframe in airframes:
            for sc in maps(a.maps, airframe, condition == "calm"):
                jobs += [(condition, m, sc, flights if m == "flyable" else base) for m in methods]
    if a.channels != "free-space" and a.flights > 0:
        drawn: set[int] = set()
        for airframe in airframes:
            for _, sc in maps_3gpp(a.maps_3gpp, airframe):
                drawn.add(sc.seed)
                if seeds and sc.seed not in seeds:
                    continue
                jobs += [
                    ("3gpp", m, sc, a.flights if m == "flyable" else a.baseline_flights)
                    for m in methods
                ]
        if seeds - drawn:
            ap.error(
                f"--seeds: {', '.join(map(str, sorted(seeds - drawn)))} not among the 3GPP "
                f"maps drawn (--maps-3gpp {a.maps_3gpp} per airframe: seeds "
                f"{', '.join(map(str, sorted(drawn)))})"
            )
    elif seeds:
        ap.error("--seeds: selects 3GPP maps, and this run flies none (--channels, --flights)")
    # the longest first (the most flights, the quad's), for balance
    jobs.sort(key=lambda j: (-j[3], j[2].uav.airframe != "quad"))
    rows: list[dict[str, Any]] = []
    t0 = time.perf_counter()
    with ProcessPoolExecutor(a.workers) as pool:
        futures = [pool.submit(job, j) for j in jobs]
        for i, fut in enumerate(as_completed(futures), 1):
            rows.append(fut.result())
            if a.json:  # as it goes: a run cut short keeps its rows
                _write(a.json, rows)
            el = time.perf_counter() - t0
            print(
                f"\rfidelity: {i}/{len(jobs)} plans flown, {el:.0f} s, "
                f"about {el / i * (len(jobs) - i):.0f} s left   ",
                end="",
                file=sys.stderr,
                flush=True,
            )
    print(file=sys.stderr)
    _print_tables(rows)
    print(f"wall time {time.perf_counter() - t0:.0f} s on {a.workers} workers")
    if a.json:
        _write(a.json, rows)
    return 0


def _print_tables(rows: list[dict[str, Any]]) -> None:
    for condition in ("disturbed", "calm"):
        if any(r["condition"] == condition for r in rows):
            print("\n".join(table(rows, condition)))
            print()
    if any(r["condition"] == "disturbed" for r in rows):
        print("\n".join(targets(rows)))
    if any(r["condition"] == "3gpp" for r in rows):
        print()
        print("\n".join(table_3gpp(rows)))
        print()
        print("\n".join(targets_3gpp(rows)))


def _write(path: str, rows: list[dict[str, Any]]) -> None:
    with open(path, "w", encoding="utf-8") as fh:
        json.dump(rows, fh, indent=1, default=str)


if __name__ == "__main__":
    raise SystemExit(main())
