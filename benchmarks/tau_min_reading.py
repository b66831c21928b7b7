"""One map's seeded flights judged under the strict and the merged reading of tau_min.

Plans ``flyable`` on the radio map of the fidelity benchmark's random map ``--seed`` (its
:func:`tether.studies.calibrate.random_scenario`, the c172x at 50 m/s on ``--channel``),
flies ``--flights`` seeds ``seed * 1000 + i`` as ``tether run --verify`` does
(:func:`tether.verify.fly_once`, every flight in the scenario's one shadowing world), and
judges each track twice: *strict*, the rule before the merged reading (every outage the link
declared within ``tau_max`` and every reconnection after an outage, but the last, at least
``tau_min``), and *merged*, the verdict Tether gives (``docs/problem.md``, "tau_min in
flight: the merged reading"). Prints the passes under each, the short reconnections and the
longest outage as declared and as judged.

    .venv/bin/python benchmarks/tau_min_reading.py [--seed 5004] [--channel uma-omni]
        [--flights 30]
"""

from __future__ import annotations

import os
import sys

_HERE = os.path.dirname(os.path.abspath(__file__))
sys.path[:] = [os.path.dirname(_HERE)] + [
    p for p in sys.path if os.path.abspath(p or os.curdir) != _HERE
]

import argparse  # noqa: E402


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--seed", type=int, default=5004, help="the map's seed [default: 5004]")
    ap.add_argument("--channel", default="uma-omni", help="its channel [default: uma-omni]")
    ap.add_argument("--flights", type=int, default=30, help="seeded flights [default: 30]")
    args = ap.parse_args(argv)
    from planning import PlanOptions, plan
    from telemetry.records import TIME_TOL_S
    from tether.coverage import planning_map
    from tether.options import with_flight
    from tether.studies.calibrate import random_scenario
    from tether.verify import fly_once

    sc = random_scenario(args.seed, "c172x", 50.0, channel=args.channel)
    p = plan(sc, "flyable", with_flight(PlanOptions(), sc, "c172x"), radio_map=planning_map(sc))
    tau_max, tau_min = sc.mission.max_disconnect_s, sc.mission.min_reconnect_s
    print(
        f"map {sc.name} ({args.channel}): tau_max {tau_max:g} s, tau_min {tau_min:g} s, "
        f"flyable's plan: {len(p.check.outages)} outages, longest {p.longest_outage_s:.2f} s"
    )
    if not p.feasible:
        print(f"no plan: {p.reason}")
        return 1
    strict = merged = flights_merged = n_merged = 0
    declared: list[float] = []
    judged: list[float] = []
    shortest = float("inf")
    for i in range(args.flights):
        f = fly_once(p, sc, sc.seed * 1000 + i, "c172x")
        v, trace = f.verdict, f.trace
        short = trace.short_reconnects(tau_min)
        ok = v.flight_status == "completed" and p.feasible
        strict += ok and not short and trace.longest_outage_s <= tau_max + TIME_TOL_S
        merged += v.passed
        flights_merged += bool(v.merged_reconnects)
        n_merged += len(v.merged_reconnects)
        shortest = min([shortest, *(s.duration_s for s in v.merged_reconnects)])
        declared.append(trace.longest_outage_s)
        judged.append(v.flown_longest_outage_s)
    n = args.flights
    print(f"{'reading':<8} {'passed':>8}  longest outage s (min-max over the flights)")
    print(f"{'strict':<8} {f'{strict}/{n}':>8}  {min(declared):.1f}-{max(declared):.1f} (declared)")
    print(f"{'merged':<8} {f'{merged}/{n}':>8}  {min(judged):.1f}-{max(judged):.1f} (judged)")
    if n_merged:
        print(
            f"merged: {n_merged} reconnection(s) shorter than {tau_min:g} s in "
            f"{flights_merged} flight(s), the shortest {shortest * 1e3:.2g} ms"
        )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
