"""What measuring the link and logging cost beside the flight itself.

For each case: plan, fly (JSBSim, or the ideal flyer with ``--airframe ideal``), then time
the flight, the link measurement (``telemetry.link.evaluate`` + verdict), the MCAP log and the
rerun recording, ``--repeat`` rounds after a warm-up (numba compilation and the first imports
are one-time costs, reported separately). Each round runs the four stages back to back, so
load on a shared machine falls on all of them alike; each stage's figure is its median over
the rounds. The target is on wall time (the issue's measure), so the verdict uses wall-clock
medians; CPU time is printed beside it (rerun encodes and writes on threads of its own, so
its CPU time exceeds its wall time). Prints a table: overhead as % of the flight (target <=
25%) and MCAP bytes per simulated minute.

    .venv/bin/python benchmarks/telemetry.py [--repeat 9] [--airframe quad --speed-mps 20]

It also writes one case's messages with both MCAP writers side by side (the Foxglove SDK's,
which the log uses, and the ``mcap`` package's pure-Python one) and prints us per message.
"""

from __future__ import annotations

import os
import sys

# This file is named like the ``telemetry`` package: keep its folder off the import path and
# put the repository root first, so the packages import from the checkout.
_HERE = os.path.dirname(os.path.abspath(__file__))
sys.path[:] = [os.path.dirname(_HERE)] + [
    p for p in sys.path if os.path.abspath(p or os.curdir) != _HERE
]

import argparse  # noqa: E402
import statistics  # noqa: E402
import tempfile  # noqa: E402
import time  # noqa: E402
from collections.abc import Callable  # noqa: E402
from pathlib import Path  # noqa: E402
from typing import Any, NamedTuple  # noqa: E402

import numpy as np  # noqa: E402

from flightsim.track import FlownTrack  # noqa: E402
from planning import plan  # noqa: E402
from scenarios import library  # noqa: E402
from scenarios.errors import TetherError  # noqa: E402
from scenarios.model import Scenario  # noqa: E402
from scenarios.runner import (  # noqa: E402
    ideal_flight,
    rng_streams,
    track_arrays,
    write_run_log,
    write_run_recording,
)
from telemetry.link import evaluate  # noqa: E402
from telemetry.records import LinkTrace  # noqa: E402
from telemetry.verdict import judge_run, planned_outages, summary  # noqa: E402

TARGET_PCT = 25.0

#: (label, scenario, tau_max in s, link model)
CASES: list[tuple[str, str, float, str]] = [
    ("map2 tau=12 s", "paper/map2", 12.0, "free-space"),
    ("map2 tau=2 s (zigzag)", "paper/map2", 2.0, "free-space"),
    ("map2 tau=2 s, 3gpp-uma-av", "paper/map2", 2.0, "3gpp-uma-av"),
    ("map1 tau=2 s", "paper/map1", 2.0, "free-space"),
]


def _rounds(stages: dict[str, Callable[[], object]], repeat: int) -> dict[str, float]:
    """Run the stages in order ``repeat`` times; ``{stage: median wall s}`` and
    ``{stage + "_cpu": median CPU s}`` (process time: every thread of this process)."""
    wall: dict[str, list[float]] = {k: [] for k in stages}
    cpu: dict[str, list[float]] = {k: [] for k in stages}
    for _ in range(repeat):
        for name, fn in stages.items():
            w0, c0 = time.perf_counter(), time.process_time()
            fn()
            cpu[name].append(time.process_time() - c0)
            wall[name].append(time.perf_counter() - w0)
    out = {k: statistics.median(v) for k, v in wall.items()}
    return out | {f"{k}_cpu": statistics.median(v) for k, v in cpu.items()}


def cold_costs() -> dict[str, float]:
    """One-time costs in a fresh process: imports and JIT compilation (s)."""
    out: dict[str, float] = {}
    t0 = time.perf_counter()
    import mcap.stream_reader  # noqa: F401

    out["import mcap"] = time.perf_counter() - t0
    t0 = time.perf_counter()
    import foxglove  # noqa: F401

    out["import foxglove"] = time.perf_counter() - t0
    t0 = time.perf_counter()
    import rerun  # noqa: F401

    out["import rerun"] = time.perf_counter() - t0
    return out


class Flown(NamedTuple):
    """One case's run, kept for the writer comparison."""

    scenario: Scenario
    plan: Any
    track: FlownTrack
    trace: LinkTrace


def bench_case(sc: Scenario, repeat: int, folder: Path) -> tuple[dict[str, float], Flown]:
    p = plan(sc)
    if len(p.waypoints_m) < 2:
        raise SystemExit(f"{sc.name}: no plan to fly ({p.reason})")

    def fly_once() -> FlownTrack:
        return fly_track(p, sc)

    track = fly_once()

    def measure() -> tuple[LinkTrace, dict[str, Any]]:
        trace = evaluate(track, sc, rng_streams(sc.seed)[1])
        verdict = judge_run(p, track, trace)
        return trace, summary(
            verdict,
            trace,
            scenario=sc.name,
            method=p.method,
            airframe=track.airframe,
            seed=sc.seed,
            planned_outages=planned_outages(p),
        )

    trace, summ = measure()
    arrays = track_arrays(sc, track)
    log = folder / f"{sc.name}.mcap"
    rrd = folder / f"{sc.name}.rrd"

    def mcap_once() -> None:
        write_run_log(log, sc, p, track, track_arrays(sc, track), trace, summ)

    def rrd_once() -> None:
        write_run_recording(rrd, sc, p, arrays, trace, summ)

    mcap_once()
    rrd_once()
    t = _rounds({"fly": fly_once, "measure": measure, "mcap": mcap_once, "rrd": rrd_once}, repeat)
    minutes = max(track.duration_s, 1e-9) / 60.0
    figures = {
        "sim_s": track.duration_s,
        "samples": float(track.n),
        "fly_s": t["fly"],
        "measure_s": t["measure"],
        "mcap_s": t["mcap"],
        "rrd_s": t["rrd"],
        "overhead_pct": 100.0 * (t["measure"] + t["mcap"] + t["rrd"]) / t["fly"],
        "overhead_cpu_pct": 100.0
        * (t["measure_cpu"] + t["mcap_cpu"] + t["rrd_cpu"])
        / t["fly_cpu"],
        "mcap_bytes_per_min": log.stat().st_size / minutes,
        "rrd_bytes_per_min": rrd.stat().st_size / minutes,
        "outages": float(len(trace.outages)),
    }
    return figures, Flown(sc, p, track, trace)


def compare_writers(run: Flown, repeat: int, folder: Path) -> dict[str, float]:
    """One case's messages (prebuilt) written by ``write_log`` (the Foxglove SDK's Rust
    writer) and by the ``mcap`` package's pure-Python ``Writer`` (what the log used before),
    alternating runs; us per message, medians."""
    from mcap.writer import CompressionType, Writer

    from scenarios.runner import fix_every, run_metadata
    from telemetry.mcap_log import write_log
    from telemetry.messages import run_messages, to_json

    sc, p, track, trace = run
    arrays = track_arrays(sc, track)
    msgs = [
        (t, topic, m if isinstance(m, bytes) else to_json(m))
        for t, topic, m in run_messages(sc, p.to_json(), arrays, trace, None, fix_every(sc, track))
    ]
    meta = run_metadata(sc, p, track, trace)

    def sdk() -> None:
        write_log(
            folder / "sdk.mcap",
            msgs,
            scenario_text=sc.text,
            metadata=meta,
            station_names=trace.station_names,
        )

    def python() -> None:  # the same records, chunks closed every simulated second
        with (folder / "py.mcap").open("wb") as f:
            w = Writer(f, compression=CompressionType.ZSTD)
            w.start(profile="", library="tether")
            w.add_attachment(0, 0, "scenario.toml", "application/toml", sc.text.encode())
            w.add_metadata("tether.run", meta)
            ids: dict[str, int] = {}
            seq: dict[str, int] = {}
            window = -1
            for t, topic, data in msgs:
                if topic not in ids:
                    sid = w.register_schema(topic, "jsonschema", b"{}")
                    ids[topic] = w.register_channel(topic, "json", sid)
                    seq[topic] = 0
                if t >= (window + 1) * 1_000_000_000:
                    if window >= 0:
                        w.flush()
                    window = t // 1_000_000_000
                seq[topic] += 1
                w.add_message(ids[topic], t, data, t, seq[topic])
            w.finish()

    sdk()
    python()
    times: dict[str, list[float]] = {"sdk": [], "python": []}
    for _ in range(repeat):
        for name, fn in (("sdk", sdk), ("python", python)):
            t0 = time.process_time()
            fn()
            times[name].append(time.process_time() - t0)
    n = len(msgs)
    return {k: 1e6 * statistics.median(v) / n for k, v in times.items()} | {"messages": n}


def fly_track(p: Any, sc: Scenario) -> FlownTrack:
    if sc.uav.airframe == "ideal":
        return ideal_flight(p, sc)
    from flightsim.simulate import fly

    return fly(p, sc, None, rng_streams(sc.seed)[0])


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--repeat", type=int, default=9, help="timed rounds [default: 9]")
    ap.add_argument(
        "--airframe", default="", help="override the scenarios' airframe (e.g. ideal, quad)"
    )
    ap.add_argument(
        "--speed-mps",
        type=float,
        default=0.0,
        help="override V, scaling each case's limit to keep its outage distance (the quad needs "
        "<= 22 m/s)",
    )
    args = ap.parse_args(argv)
    cold = cold_costs()
    rows = []
    runs: list[Flown] = []
    with tempfile.TemporaryDirectory() as tmp:
        try:
            for label, name, tau, model in CASES:
                sc = library.load(name)
                if args.speed_mps:  # the same outage distance at the new speed: the same plan
                    tau *= sc.uav.speed_mps / args.speed_mps
                    sc = sc.with_changes("uav", speed_mps=args.speed_mps)
                sc = sc.with_mission(max_disconnect_s=tau).with_changes("link", model=model)
                if args.airframe:
                    sc = sc.with_changes("uav", airframe=args.airframe)
                figures, flown = bench_case(sc, args.repeat, Path(tmp))
                rows.append((label, figures))
                runs.append(flown)
            writers = compare_writers(runs[1], args.repeat, Path(tmp))
        except TetherError as exc:
            print(f"benchmarks/telemetry.py: {exc}", file=sys.stderr)
            return exc.exit_code
    head = (
        f"{'case':<28} {'sim s':>6} {'samples':>7} {'fly':>7} {'measure':>8} {'mcap':>7} "
        f"{'rrd':>7} {'overhead':>9} {'(CPU)':>7} {'MCAP/min':>10} {'rrd/min':>10}"
    )
    if args.speed_mps:
        print(f"V = {args.speed_mps:g} m/s: each case's limit scaled to keep its outage distance")
    print(head)
    print("-" * len(head))
    worst = 0.0
    for label, r in rows:
        worst = max(worst, r["overhead_pct"])
        print(
            f"{label:<28} {r['sim_s']:6.1f} {int(r['samples']):7d} {r['fly_s']:7.3f} "
            f"{r['measure_s']:8.4f} {r['mcap_s']:7.3f} {r['rrd_s']:7.3f} "
            f"{r['overhead_pct']:8.1f}% {r['overhead_cpu_pct']:6.1f}% "
            f"{r['mcap_bytes_per_min'] / 1e3:8.1f}kB "
            f"{r['rrd_bytes_per_min'] / 1e3:8.1f}kB"
        )
    print()
    verdict = "met" if worst <= TARGET_PCT else f"NOT met (worst {worst:.1f}%)"
    if args.airframe == "ideal":
        verdict = "not applicable (the ideal flyer costs next to nothing)"
    print(
        "wall seconds; overhead = (measure + mcap + rrd) / fly, each the median of "
        f"{args.repeat} warm rounds (CPU: the same in process time); target <= {TARGET_PCT:g}% "
        f"of wall time: {verdict}"
    )
    longest = max(rows, key=lambda row: row[1]["samples"])[1]
    per = {k: 1e6 * longest[k] / longest["samples"] for k in ("fly_s", "mcap_s", "rrd_s")}
    print(
        f"per sample (longest case): fly {per['fly_s']:.0f} us, MCAP {per['mcap_s']:.0f} us, "
        f"rrd {per['rrd_s']:.0f} us"
    )
    print(
        f"MCAP writer, {CASES[1][0]} ({int(writers['messages'])} messages, prebuilt): "
        f"Foxglove SDK {writers['sdk']:.2f} us/message, mcap package {writers['python']:.2f} "
        f"us/message ({writers['python'] / writers['sdk']:.1f}x)"
    )
    print(
        "one-time costs per process (not in the overhead): "
        + ", ".join(f"{k} {v:.2f} s" for k, v in cold.items())
        + ", numba compilation of the link kernels on a fresh clone ~1-2 s (cached after)"
    )
    return 0


if __name__ == "__main__":
    np.seterr(all="ignore")
    sys.exit(main())
