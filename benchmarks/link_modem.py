"""Flown outages under the two outage definitions against the planned count.

For each 3GPP example: the plan ``tether run`` makes (``exact`` on the scenario's radio map,
:func:`tether.coverage.planning_map`, with the airframe's options), at the scenario's own
limit, or, where the map refuses it, at the smallest feasible limit x ``--slack`` (or at
``--max-disconnect-s``); the limit used is printed. Then ``--flights`` seeded flights
(JSBSim, as ``tether run --verify`` flies them: seeds ``seed, seed + 1, ...``, the flight and
the link drawn from :func:`tether.run.rng_streams`), each measured under ``[link] outage =
"modem"`` (the 3GPP models' default, what ``--verify`` reports) and ``"threshold"`` on the
same track and the same shadowing world. Prints per example the limit and the planned
outages, and per definition the median and range of the flown outages, the worst ratio to the
planned count, the flights whose count is within 2x the planned one, the longest outage, the
shortest reconnection of any flight, the median degraded time and the passes.
``--reestablish-s 0.1,0.15,1.5`` measures ``modem`` once per value of ``[link]
reestablish_s`` on the same tracks (the definition column then reads ``modem@0.15``).

    .venv/bin/python benchmarks/link_modem.py [--flights 10] [--slack 1.05]
        [--max-disconnect-s S] [--case examples/rural-corridor] [--reestablish-s A,B,...]
"""

from __future__ import annotations

import os
import sys

# benchmarks/ holds files named like the packages (planning.py, telemetry.py): keep it off the
# import path and put the repository root first, so the packages import from the checkout.
_HERE = os.path.dirname(os.path.abspath(__file__))
sys.path[:] = [os.path.dirname(_HERE)] + [
    p for p in sys.path if os.path.abspath(p or os.curdir) != _HERE
]

import argparse  # noqa: E402
import dataclasses  # noqa: E402
import math  # noqa: E402
import statistics  # noqa: E402

from planning import PlanOptions, plan  # noqa: E402
from planning.records import Plan  # noqa: E402
from scenarios import library  # noqa: E402
from scenarios.errors import TetherError  # noqa: E402
from scenarios.model import Scenario  # noqa: E402
from telemetry.link import evaluate  # noqa: E402
from telemetry.records import LinkTrace  # noqa: E402
from telemetry.verdict import judge_plan  # noqa: E402

CASES = ["examples/rural-corridor", "examples/map2-uma-sectors"]


def plan_as_run(sc: Scenario, slack: float, limit_s: float | None) -> tuple[Scenario, Plan]:
    """The scenario at the limit used and the plan ``tether run`` makes of it: at
    ``limit_s`` when given, else at the scenario's own limit, or at the smallest feasible
    one x ``slack`` where the radio map refuses that."""
    from tether.coverage import planning_map
    from tether.options import with_flight

    rmap = planning_map(sc)
    options = with_flight(PlanOptions(), sc)
    if limit_s is not None:
        sc = sc.with_changes("mission", max_disconnect_s=float(limit_s))
    p = plan(sc, "exact", options, radio_map=rmap)
    if not p.feasible and limit_s is None:
        smallest = p.min_feasible_disconnect_s
        if smallest is None or not math.isfinite(smallest):
            raise TetherError(f"{sc.source}: no feasible limit on the radio map")
        sc = sc.with_changes("mission", max_disconnect_s=round(smallest * slack, 1))
        p = plan(sc, "exact", options, radio_map=rmap)
    return sc, p


def shortest_reconnection_s(trace: LinkTrace) -> float:
    """The shortest connected stretch between two flown outages (``inf`` if none)."""
    o = trace.outages
    return min((b.start_s - a.end_s for a, b in zip(o, o[1:], strict=False)), default=math.inf)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--flights", type=int, default=10, help="seeded flights [default: 10]")
    ap.add_argument(
        "--slack", type=float, default=1.05,
        help="the limit where the map refuses the scenario's: smallest x this [default: 1.05]",
    )  # fmt: skip
    ap.add_argument("--max-disconnect-s", type=float, default=None, help="plan at this limit")
    ap.add_argument("--case", action="append", help="a scenario [default: the two examples]")
    ap.add_argument(
        "--reestablish-s", default=None,
        help="comma-separated [link] reestablish_s values for modem [default: the scenario's]",
    )  # fmt: skip
    args = ap.parse_args(argv)
    try:
        values = [float(x) for x in (args.reestablish_s or "").split(",") if x.strip()]
    except ValueError:
        ap.error(f"--reestablish-s: not a list of numbers: {args.reestablish_s!r}")
    if any(not (0.0 <= v < 3600.0) for v in values):
        ap.error("--reestablish-s: each value must be in [0, 3600) s")
    #: (label, outage definition, reestablish_s or None for the scenario's)
    variants: list[tuple[str, str, float | None]] = [
        (f"modem@{v:g}", "modem", v) for v in values
    ] or [("modem", "modem", None)]
    variants.append(("threshold", "threshold", None))
    from flightsim.simulate import FlyOptions, fly
    from tether.run import rng_streams

    head = (
        f"{'case':<18} {'limit s':>7} {'planned':>7} {'definition':<10} "
        f"{'outages med [min-max]':>22} {'worst/plan':>10} {'<= 2x':>6} {'longest s':>9} "
        f"{'min recon s':>11} {'degraded s':>10} {'passed':>6}"
    )
    print(head)
    print("-" * len(head))
    try:
        for name in args.case or CASES:
            sc, p = plan_as_run(library.load(name), args.slack, args.max_disconnect_s)
            if not p.feasible:
                print(f"{name.split('/')[-1]:<18} {sc.mission.max_disconnect_s:7.1f} infeasible")
                continue
            planned = len(p.check.outages)
            labels = [lab for lab, _, _ in variants]
            counts: dict[str, list[int]] = {d: [] for d in labels}
            degraded: dict[str, list[float]] = {d: [] for d in labels}
            longest: dict[str, list[float]] = {d: [] for d in labels}
            recon: dict[str, list[float]] = {d: [] for d in labels}
            passed = dict.fromkeys(labels, 0)
            for i in range(args.flights):
                seed = sc.seed + i
                s = dataclasses.replace(sc, seed=seed)
                fly_rng, _ = rng_streams(seed)
                track = fly(p, s, FlyOptions(), fly_rng)
                for d, definition, reestablish in variants:
                    v = s.with_changes("link", outage=definition)
                    if reestablish is not None:
                        v = v.with_changes("link", reestablish_s=reestablish)
                    trace = evaluate(track, v, rng_streams(seed)[1])
                    counts[d].append(len(trace.outages))
                    degraded[d].append(trace.degraded_s)
                    longest[d].append(max((o.duration_s for o in trace.outages), default=0.0))
                    recon[d].append(shortest_reconnection_s(trace))
                    passed[d] += judge_plan(p, track.status, track.reason, trace).passed
            for d, c in counts.items():
                within = sum(n <= 2 * planned for n in c)
                print(
                    f"{name.split('/')[-1]:<18} {sc.mission.max_disconnect_s:7.1f} {planned:7d} "
                    f"{d:<10} {statistics.median(c):8.1f} [{min(c):4d}-{max(c):4d}]     "
                    f"{max(c) / max(planned, 1):9.1f}x {within:3d}/{len(c):<2d} "
                    f"{max(longest[d]):9.1f} {min(recon[d]):11.4f} "
                    f"{statistics.median(degraded[d]):10.2f} {passed[d]:3d}/{len(c):<2d}"
                )
    except TetherError as exc:
        print(f"benchmarks/link_modem.py: {exc}", file=sys.stderr)
        return exc.exit_code
    print(
        "\nlimit s: the limit planned at (the scenario's, or its smallest feasible one on the "
        "radio map x --slack);\noutages: flown outages per flight (JSBSim, the scenario's wind "
        "and turbulence, field_seed 0); <= 2x: flights with at most twice the planned count;\n"
        "longest s: the longest flown outage of any flight; min recon s: the shortest "
        "reconnection of any flight;\ndegraded s: median time below S_min that the definition "
        "did not count as an outage"
    )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
