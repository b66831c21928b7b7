"""Do ``flyable``'s per-station dB margins keep the promise on 3GPP links? Before and after.

Maps: the bundled ``examples/map2-uma-sectors`` and ``examples/rural-corridor`` and random
maps of the benchmark's own (``tether.studies.calibrate.random_scenario``, from seed 20000,
apart from the calibration's and the fidelity benchmark's; the c172x at 50 m/s, a 5 m/s wind in a
random direction, moderate turbulence, the limit 1.2-2x the map's smallest feasible one),
alternately on 3GPP UMa-AV and RMa-AV with a budget matched to free space (transmit power
chosen so that the 3GPP LoS SNR at 1 m equals ``ref_snr_db``, shadowing on: the case where
the free-space disks are optimistic). Each map is planned by ``flyable`` twice: ``0 dB``
(``--margin-db 0``, the margins before per-station dB margins) and ``per station`` (the
default: every station's radius at 95% coverage), and each plan is flown with the seeds
``tether run --method flyable --verify N`` flies (the scenario's seed + i).

Per map and variant it prints the plan (or why none), the dB margins kept, the length, the
flights that pass, how many had an outage over ``tau_max`` and how many had reconnections
under ``tau_min`` merged (the verdict's merged reading), the worst judged outage, the judged
outages per flight, and the flown SNR of the planned reconnections (per connected stretch
planned after an outage, the highest best-station SNR flown along it, less ``S_min``): its
5th percentile, median and the share at or above ``S_min``.

Usage: ``python benchmarks/link_margins.py [--maps 6] [--flights 10] [--workers 2]
[--json FILE]``; progress on stderr.
"""

from __future__ import annotations

import os
import sys

_HERE = os.path.dirname(os.path.abspath(__file__))
sys.path[:] = [os.path.dirname(_HERE)] + [
    p for p in sys.path if os.path.abspath(p or os.curdir) != _HERE
]

import argparse  # noqa: E402
import json  # noqa: E402
import math  # noqa: E402
import time  # noqa: E402
from concurrent.futures import ProcessPoolExecutor  # noqa: E402
from typing import Any  # noqa: E402

import numpy as np  # noqa: E402

from flightsim.stats import project_to_polyline  # noqa: E402
from planning import PlanOptions, plan  # noqa: E402
from planning.flyable import FlyableOptions  # noqa: E402
from planning.records import Plan  # noqa: E402
from scenarios import library  # noqa: E402
from scenarios.model import Scenario  # noqa: E402
from telemetry.channel import noise_dbm  # noqa: E402
from tether.options import with_flight  # noqa: E402
from tether.studies.calibrate import random_scenario  # noqa: E402
from tether.verify import Flight, fly_once  # noqa: E402

FIRST_SEED = 20_000
MODELS = ("3gpp-uma-av", "3gpp-rma-av")
VARIANTS = ("0 dB", "per station")


def matched(sc: Scenario, model: str) -> Scenario:
    """``sc`` on ``model`` with the transmit power that gives free space's SNR at 1 m (LoS,
    omni, 2 GHz, 10 MHz, 7 dB noise figure)."""
    fspl_1m = 20.0 * math.log10(4.0 * math.pi * 2e9 / 299_792_458.0)
    tx = sc.link.ref_snr_db + fspl_1m + noise_dbm(10.0, 7.0)
    return sc.with_changes(
        "link",
        model=model,
        tx_power_dbm=round(tx, 2),
        carrier_ghz=2.0,
        bandwidth_mhz=10.0,
        noise_figure_db=7.0,
        shadowing=True,
    )


def maps(n: int) -> list[Scenario]:
    out = [library.load("examples/map2-uma-sectors"), library.load("examples/rural-corridor")]
    seed = FIRST_SEED
    while len(out) < n + 2:
        sc = random_scenario(seed, "c172x", 50.0)
        seed += 1
        if sc is not None:
            out.append(matched(sc, MODELS[len(out) % 2]))
    return out


def reconnection_margins_db(f: Flight, p: Plan) -> list[float]:
    """Per planned reconnection (a connected stretch after an outage, but the last), the
    highest flown best SNR over the samples flown along it, less ``S_min``."""
    if p.check is None:
        return []
    xy = f.track.pos_enu_m[:, :2]
    _, prog = project_to_polyline(xy, np.asarray(p.waypoints_m))
    prog = np.maximum.accumulate(prog)
    out = []
    for st in p.check.connected:
        if not st.after_outage or st.at_finish:
            continue
        on = (prog >= st.start_m) & (prog <= st.start_m + st.length_m)
        if on.any():
            out.append(float(np.max(f.trace.best_snr_db[on]) - f.trace.min_snr_db))
    return out


def job(args: tuple[Scenario, str, int]) -> dict[str, Any]:
    sc, variant, flights = args
    fl = FlyableOptions(margin_db=0.0) if variant == "0 dB" else FlyableOptions()
    options = with_flight(PlanOptions(flyable=fl), sc)
    p = plan(sc, "flyable", options)
    row: dict[str, Any] = {
        "map": sc.name,
        "model": sc.link.model,
        "variant": variant,
        "tau_max_s": sc.mission.max_disconnect_s,
        "feasible": p.feasible,
        "reason": p.reason,
        "length_m": p.length_m if p.feasible else None,
        "margin_scale": p.stats.get("margin_scale"),
        "margin_db": [p.stats.get("margin_db_min"), p.stats.get("margin_db")],
        "smallest_flyable_disconnect_s": p.stats.get("smallest_flyable_disconnect_s"),
    }
    if not p.feasible:
        return row
    passed, over, short, outages, snr, worst = 0, 0, 0, [], [], 0.0
    for i in range(flights):
        f = fly_once(p, sc, sc.seed + i, sc.uav.airframe)
        passed += f.verdict.passed
        over += f.verdict.flown_longest_outage_s > sc.mission.max_disconnect_s
        short += bool(f.verdict.merged_reconnects)  # a short reconnection, merged
        outages.append(len(f.verdict.outages))
        worst = max(worst, f.verdict.flown_longest_outage_s)
        snr.extend(reconnection_margins_db(f, p))
    row.update(
        flights=flights,
        passed=passed,
        over_tau_max=over,
        merged_tau_min=short,
        outages_per_flight=float(np.mean(outages)),
        worst_outage_s=worst,
        reconnect_snr_db=snr,
    )
    return row


def fmt(r: dict[str, Any], base_len: float | None) -> str:
    head = f"| {r['map']} | {r['model'][5:]} | {r['tau_max_s']:g} | {r['variant']} |"
    if not r["feasible"]:
        tau = r.get("smallest_flyable_disconnect_s")
        return head + f" refused (from {tau} s) | | | | | |"
    k, (lo, hi) = r["margin_scale"], r["margin_db"]
    db = f"{k:.0%}: {lo:.1f}-{hi:.1f} dB"
    cost = f"{r['length_m'] / base_len - 1:+.1%}" if base_len else "-"
    s = np.asarray(r["reconnect_snr_db"])
    recon = (
        f"{np.quantile(s, 0.05):+.1f} / {np.median(s):+.1f} dB, {np.mean(s >= 0):.0%} of {len(s)}"
        if len(s)
        else "none"
    )
    fails = (
        f"{r['over_tau_max']} over tau_max, {r['merged_tau_min']} with reconnections under "
        f"tau_min merged; {r['worst_outage_s']:.1f} s"
    )
    return (
        head + f" {db} | {r['length_m']:.0f} m ({cost}) | {r['passed']}/{r['flights']} | "
        f"{fails} | {r['outages_per_flight']:.0f} | {recon} |"
    )


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--maps", type=int, default=6, help="random maps besides the examples")
    ap.add_argument("--flights", type=int, default=10)
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--json", metavar="FILE")
    a = ap.parse_args()
    jobs = [(sc, v, a.flights) for sc in maps(a.maps) for v in VARIANTS]
    rows = []
    t0 = time.perf_counter()
    with ProcessPoolExecutor(a.workers) as pool:
        for i, r in enumerate(pool.map(job, jobs), 1):
            rows.append(r)
            print(
                f"\r{i}/{len(jobs)} plans flown, {time.perf_counter() - t0:.0f} s",
                end="",
                file=sys.stderr,
            )
    print(file=sys.stderr)
    print(
        "| map | model | tau_max (s) | variant | margins kept | length (vs 0 dB) | pass "
        "| failures; worst outage | outages/flight "
        "| reconnection SNR - S_min: q5 / median, share >= 0 |"
    )
    print("|---|---|---|---|---|---|---|---|---|---|")
    base: dict[str, float | None] = {}
    for r in rows:
        if r["variant"] == "0 dB":
            base[r["map"]] = r["length_m"]
        print(fmt(r, base.get(r["map"]) if r["variant"] != "0 dB" else None))
    for v in VARIANTS:
        got = [r for r in rows if r["variant"] == v and r["feasible"]]
        s = np.asarray([x for r in got for x in r["reconnect_snr_db"]])
        print(
            f"{v}: {len(got)} of {sum(r['variant'] == v for r in rows)} plans, "
            f"{sum(r['passed'] for r in got)}/{sum(r['flights'] for r in got)} flights pass; "
            f"reconnections >= S_min: {np.mean(s >= 0):.1%} of {len(s)}"
        )
    print(f"total {time.perf_counter() - t0:.0f} s")
    if a.json:
        with open(a.json, "w", encoding="utf-8") as fh:
            json.dump(rows, fh, indent=1)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
