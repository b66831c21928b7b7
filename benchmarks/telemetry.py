"""What measuring the link and logging add to the flight's wall time.

For each case: plan, then ``--repeat`` rounds (after a warm-up: the worker's start, numba
compilation and the first imports are one-time costs, reported separately), each running
back to back: the bare flight (JSBSim, or the ideal flyer with ``--airframe ideal``), a
``tether run`` with the telemetry after the flight (``inline``, as sweeps run it) and one with
it in the worker process beside the flight (``worker``, as ``tether run`` runs it where there
is a core to spare). Load on a shared machine falls on all three alike; each figure is a
median over the rounds. The target is on wall time, what a user waits for: what a run adds to
the bare flight, <= 25%. Prints a table with both modes, the worker's busy time beside the
flight, and MCAP and rrd bytes per simulated minute.

    .venv/bin/python benchmarks/telemetry.py [--repeat 9] [--airframe quad --speed-mps 20]

``--link``: the link measurement alone along (up to) 100 s of a flown track (the shadowing
field and the radio link monitoring machine, ``[link] outage = "modem"``, with and without a
50 ms interruption at each handover, fed in the flight's 3 s blocks as a run streams it,
beside ``threshold`` on the same field, free space, and the modem case with the field's plain
``math.cos`` kernel: the link before the vectorised cosine), against the flight's own time
for that span, both in CPU time (a shared machine's load falls on wall time unevenly); the
target is the same 25%. Then the split of the link's time by part (field, geometry and path
loss, SINR, crossings, L3 filter and A3, the modem machine, the rows), after and before.

    .venv/bin/python benchmarks/telemetry.py --link [--repeat 9]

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
from telemetry.geo import with_geodetic  # noqa: E402
from telemetry.records import LinkTrace  # noqa: E402
from tether.run import (  # noqa: E402
    RunOptions,
    RunResult,
    ideal_flight,
    rng_streams,
    run,
)
from tether.worker import shutdown  # noqa: E402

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
    """Per round: the bare flight, a ``tether run`` with the telemetry after the flight
    (``inline``) and one with it in the worker beside the flight (``worker``)."""
    p = plan(sc)
    if len(p.waypoints_m) < 2:
        raise SystemExit(f"{sc.name}: no plan to fly ({p.reason})")
    method = p.method
    runs: dict[str, list[RunResult]] = {"inline": [], "worker": []}

    def fly_once() -> FlownTrack:
        return fly_track(p, sc)

    def run_once(mode: str) -> Callable[[], None]:
        def go() -> None:
            options = RunOptions(method=method, out_dir=folder / mode, telemetry=mode)  # type: ignore[arg-type]
            runs[mode].append(run(sc, options))

        return go

    track = fly_once()
    for mode in runs:  # warm-up: the worker starts, the imports happen
        run_once(mode)()
        runs[mode].clear()
    t = _rounds(
        {"fly": fly_once, "inline": run_once("inline"), "worker": run_once("worker")}, repeat
    )
    inline, worker = runs["inline"], runs["worker"]

    def med(rs: list[RunResult], key: str) -> float:
        return statistics.median(getattr(r.timings, key) for r in rs)

    fly = t["fly"]
    trace = inline[-1].trace
    assert trace is not None
    minutes = max(track.duration_s, 1e-9) / 60.0
    figures = {
        "sim_s": track.duration_s,
        "samples": float(track.n),
        "fly_s": fly,
        "measure_s": med(inline, "measure_s"),
        "mcap_s": med(inline, "mcap_s"),
        "rrd_s": med(inline, "rrd_s"),
        "inline_pct": 100.0 * med(inline, "wait_s") / fly,
        "streamed_fly_s": med(worker, "fly_s"),
        "streamed_wait_s": med(worker, "wait_s"),
        "streamed_pct": 100.0
        * (statistics.median(r.timings.fly_s + r.timings.wait_s for r in worker) - fly)
        / fly,
        "worker_busy_s": statistics.median(
            r.timings.measure_s + r.timings.mcap_s + r.timings.rrd_s for r in worker
        ),
        "mcap_bytes_per_min": (folder / "inline" / "run.mcap").stat().st_size / minutes,
        "rrd_bytes_per_min": (folder / "inline" / "run.rrd").stat().st_size / minutes,
        "outages": float(len(trace.outages)),
        "same": float(inline[-1].summary == worker[-1].summary),
    }
    return figures, Flown(sc, p, track, trace)


def compare_writers(run: Flown, repeat: int, folder: Path) -> dict[str, float]:
    """One case's messages (prebuilt) written by ``write_log`` (the Foxglove SDK's Rust
    writer) and by the ``mcap`` package's pure-Python ``Writer`` (what the log used before),
    alternating runs; us per message, medians."""
    from mcap.writer import CompressionType, Writer

    from telemetry.encoding import epoch_ns
    from telemetry.mcap_log import write_log
    from telemetry.messages import run_messages
    from telemetry.stream import fix_every, run_metadata

    sc, p, track, trace = run
    arrays = with_geodetic(sc.area, track.block(0))
    epoch = epoch_ns(sc.mission.start_time)
    msgs = list(run_messages(sc, p.to_json(), arrays, trace, None, fix_every(sc), epoch))
    # the mcap package takes bytes: the SDK's messages encoded (protobuf) up front
    encoded = [(t, topic, m if isinstance(m, bytes) else m.encode()) for t, topic, m in msgs]
    meta = run_metadata(sc, p, track.airframe, trace.station_names)

    def sdk() -> None:
        write_log(folder / "sdk.mcap", msgs, scenario_text=sc.text, metadata=meta)

    def python() -> None:  # the same records, chunks closed every simulated second
        with (folder / "py.mcap").open("wb") as f:
            w = Writer(f, compression=CompressionType.ZSTD)
            w.start(profile="", library="tether")
            w.add_attachment(0, 0, "scenario.toml", "application/toml", sc.text.encode())
            w.add_metadata("tether.run", meta)
            ids: dict[str, int] = {}
            seq: dict[str, int] = {}
            window = -1
            for t, topic, data in encoded:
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


#: (label, scenario) of the link-only cases: the 3GPP examples (7 RMa sites; 9 UMa masts of
#: 3 sectors each)
LINK_CASES = [
    ("rural-corridor", "examples/rural-corridor"),
    ("map2-uma-sectors", "examples/map2-uma-sectors"),
]
LINK_SPAN_S = 100.0


#: The link's parts the ``--link`` split times: ``(part, [(module or class, attribute)])``,
#: filled in by :func:`_link_parts` (imports kept out of this module's top).
LinkParts = list[tuple[str, list[tuple[Any, str]]]]


def _link_parts() -> LinkParts:
    from telemetry import _field, _kernels, channel, link, modem

    return [
        ("field", [(_field, "evaluate_where"), (_field, "evaluate_where_plain")]),
        (
            "path loss",
            [
                (channel, "_distances"),
                (channel, "los_probability"),
                (channel, "path_loss_db"),
                (channel, "shadow_sigma_db"),
                (channel, "sector_gain_db"),
                (_kernels, "std_normal_cdf"),
            ],
        ),
        ("SINR/RSRP", [(channel, "sinr_db"), (channel, "rsrp_dbm")]),
        ("crossings", [(channel, "margin_intervals")]),
        ("L3/A3", [(_kernels, "serving_cells"), (_kernels, "l3_filter")]),
        (
            "modem",
            [(modem.Monitor, "add"), (modem.Monitor, "code_at"), (link.LinkMeter, "_modem_rows")],
        ),
        ("rows", [(link.LinkMeter, "_final_rows")]),
    ]


class _Split:
    """Exclusive CPU time per part while it is installed: each timed function's time less
    that of the timed functions it calls."""

    def __init__(self, parts: LinkParts) -> None:
        self.parts = parts
        self.cpu = {name: 0.0 for name, _ in parts}
        self._stack: list[float] = []  # per open call: the time of the timed calls inside
        self._saved: list[tuple[Any, str, Any]] = []

    def _wrap(self, part: str, fn: Callable[..., Any]) -> Callable[..., Any]:
        def timed(*args: Any, **kwargs: Any) -> Any:
            self._stack.append(0.0)
            t0 = time.process_time()
            try:
                return fn(*args, **kwargs)
            finally:
                spent = time.process_time() - t0
                inner = self._stack.pop()
                self.cpu[part] += spent - inner
                if self._stack:
                    self._stack[-1] += spent

        return timed

    def __enter__(self) -> _Split:
        for part, targets in self.parts:
            for owner, attr in targets:
                fn = owner.__dict__[attr]
                self._saved.append((owner, attr, fn))
                setattr(owner, attr, self._wrap(part, fn))
        return self

    def __exit__(self, *exc: object) -> None:
        for owner, attr, fn in reversed(self._saved):
            setattr(owner, attr, fn)
        self._saved.clear()


class _PlainField:
    """While installed, the link reads its fields with the plain kernel (``math.cos``, one
    running sum): the link as it was before the vectorised cosine, for the before/after."""

    def __enter__(self) -> None:
        from telemetry import _field

        self._fast = _field.evaluate_where
        _field.evaluate_where = _field.evaluate_where_plain

    def __exit__(self, *exc: object) -> None:
        from telemetry import _field

        _field.evaluate_where = self._fast


def link_costs(repeat: int) -> int:
    """The ``--link`` table (see the module docstring)."""
    import contextlib

    from flightsim.simulate import BLOCK_S
    from telemetry import _field
    from telemetry.link import LinkMeter, warm_up

    warm_up()
    z, one = np.zeros(1), np.zeros((1, 1))
    _field.evaluate_where_plain(z, z, one, one, one, np.ones((1, 1), dtype=np.bool_))
    head = (
        f"{'case':<18} {'variant':<36} {'samples':>7} {'fly CPU':>8} {'link CPU':>9} "
        f"{'% of fly':>8} {'us/sample':>9} {'outages':>7}"
    )
    print(head)
    print("-" * len(head))
    worst = 0.0
    splits: list[tuple[str, int, dict[str, float], float]] = []
    for label, name in LINK_CASES:
        sc = library.load(name)
        p = plan(sc, "exact")
        track = fly_track(p, sc)  # warm-up: JSBSim's first load of the airframe
        fly_cpu = []
        for _ in range(repeat):
            c0 = time.process_time()
            track = fly_track(p, sc)
            fly_cpu.append(time.process_time() - c0)
        fly_s = statistics.median(fly_cpu)
        sim_s = float(track.t_s[-1] - track.t_s[0])
        n = int(np.searchsorted(track.t_s, track.t_s[0] + LINK_SPAN_S))
        t_s, pos = track.t_s[:n], track.pos_enu_m[:n]
        fly_100 = fly_s * min(LINK_SPAN_S, sim_s) / sim_s
        modem = sc.with_changes("link", outage="modem")
        variants: list[tuple[str, Scenario, Any]] = [
            ("3GPP field, modem", modem, contextlib.nullcontext),
            ("3GPP field, modem, libm cos (before)", modem, _PlainField),
            (f"3GPP field, modem, {BLOCK_S:g} s blocks", modem, contextlib.nullcontext),
            (
                "3GPP field, modem, 50 ms HO",
                sc.with_changes("link", outage="modem", handover_interruption_s=0.05),
                contextlib.nullcontext,
            ),
            (
                "3GPP field, threshold",
                sc.with_changes("link", outage="threshold"),
                contextlib.nullcontext,
            ),
            (
                "free-space, threshold",
                sc.with_changes("link", model="free-space"),
                contextlib.nullcontext,
            ),
        ]

        # the cuts of the flight's blocks (every BLOCK_S simulated seconds, as a run streams)
        cuts = np.searchsorted(t_s, np.arange(t_s[0], t_s[-1], BLOCK_S)[1:])

        def measure(v: Scenario, t_s: Any = t_s, pos: Any = pos, blocks: Any = None) -> LinkTrace:
            meter = LinkMeter.for_scenario(v, np.random.default_rng(0))
            if blocks is None:
                meter.add(t_s, pos)
            else:
                for a, b in zip([0, *blocks], [*blocks, len(t_s)], strict=True):
                    meter.add(t_s[a:b], pos[a:b])
            return meter.finish()[1]

        times: dict[str, list[float]] = {vl: [] for vl, _, _ in variants}
        traces: dict[str, LinkTrace] = {}
        for _ in range(repeat):  # the variants side by side in each round
            for vlabel, v, ctx in variants:
                with ctx():
                    c0 = time.process_time()
                    traces[vlabel] = measure(v, blocks=cuts if "blocks" in vlabel else None)
                    times[vlabel].append(time.process_time() - c0)
        for vlabel, _, _ in variants:
            med = statistics.median(times[vlabel])
            pct = 100.0 * med / fly_100
            if "before" not in vlabel:
                worst = max(worst, pct)
            trace = traces[vlabel]
            print(
                f"{label:<18} {vlabel:<36} {trace.n:7d} {fly_100:7.2f}s {1e3 * med:7.1f}ms "
                f"{pct:7.1f}% {1e6 * med / trace.n:9.1f} {len(trace.outages):7d}"
            )
        before, after = traces["3GPP field, modem, libm cos (before)"], traces["3GPP field, modem"]
        diff = float(np.max(np.abs(before.snr_db - after.snr_db)))
        same = [o.start_s for o in before.outages] == [o.start_s for o in after.outages]
        print(
            f"{label:<18} fast vs libm cos: max |SNR difference| {diff:.1e} dB, outages "
            f"{'the same' if same else 'DIFFER'}; link CPU ratio "
            f"{statistics.median(times['3GPP field, modem, libm cos (before)']) / statistics.median(times['3GPP field, modem']):.2f}x"  # noqa: E501
        )
        for ctx_label, ctx in (("after", contextlib.nullcontext), ("before", _PlainField)):
            with ctx(), _Split(_link_parts()) as split:
                c0 = time.process_time()
                measure(modem)
                total = time.process_time() - c0
            splits.append((f"{label} ({ctx_label})", n, split.cpu, total))
    print(
        f"\nlink: CPU time (time.process_time), median of {repeat} rounds of "
        f"telemetry.link.LinkMeter on the first {LINK_SPAN_S:g} s of the flown track, the "
        f"variants side by side in each round;\nfly CPU: the JSBSim flight's for that span "
        f"(median of {repeat} warm flights, scaled to the span).\ntarget <= {TARGET_PCT:g}% "
        f"of the flight's own time: "
        + ("met" if worst <= TARGET_PCT else f"NOT met (worst {worst:.1f}%)")
        + " (the libm-cos row is the link before the vectorised cosine, not counted)"
    )
    names = [part for part, _ in _link_parts()] + ["other"]
    print(
        "\nwhere the link's time goes (3GPP field, modem; one timed pass; CPU us per sample, "
        "share): field: the LoS and shadowing fields; path loss: geometry, LoS probability, "
        "path loss,\nshadow spread, sector gain; SINR/RSRP; crossings: the covered "
        "intervals; L3/A3: the L3 filter and the handover kernel; modem: the radio link "
        "monitoring machine\nand its merging; rows: the rows and outages; other: the rest "
        "(the meter's Python)"
    )
    head = f"{'case':<26} " + " ".join(f"{nm:>13}" for nm in names) + f" {'total':>8}"
    print(head)
    print("-" * len(head))
    for case, n_s, cpu, total in splits:
        other = total - sum(cpu.values())
        cells = [cpu[nm] for nm in names[:-1]] + [other]
        print(
            f"{case:<26} "
            + " ".join(f"{1e6 * c / n_s:7.1f} {100 * c / total:4.0f}%" for c in cells)
            + f" {1e6 * total / n_s:8.1f}"
        )
    return 0


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--repeat", type=int, default=9, help="timed rounds [default: 9]")
    ap.add_argument("--link", action="store_true", help="the link measurement alone (see above)")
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
    if args.link:
        return link_costs(args.repeat)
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
        finally:
            shutdown()
    head = (
        f"{'case':<28} {'sim s':>6} {'samples':>7} {'fly':>7} {'measure':>8} {'mcap':>7} "
        f"{'rrd':>7} {'inline':>7} {'worker':>7} {'+fly':>5} {'wait':>5} {'busy':>6} "
        f"{'MCAP/min':>9} {'rrd/min':>9}"
    )
    if args.speed_mps:
        print(f"V = {args.speed_mps:g} m/s: each case's limit scaled to keep its outage distance")
    print(head)
    print("-" * len(head))
    worst = worst_inline = 0.0
    for label, r in rows:
        worst = max(worst, r["streamed_pct"])
        worst_inline = max(worst_inline, r["inline_pct"])
        print(
            f"{label:<28} {r['sim_s']:6.1f} {int(r['samples']):7d} {r['fly_s']:7.3f} "
            f"{r['measure_s']:8.4f} {r['mcap_s']:7.3f} {r['rrd_s']:7.3f} "
            f"{r['inline_pct']:6.1f}% {r['streamed_pct']:6.1f}% "
            f"{1e3 * (r['streamed_fly_s'] - r['fly_s']):5.1f} {1e3 * r['streamed_wait_s']:5.1f} "
            f"{r['worker_busy_s']:6.3f} "
            f"{r['mcap_bytes_per_min'] / 1e3:7.1f}kB "
            f"{r['rrd_bytes_per_min'] / 1e3:7.1f}kB"
        )
        if not r["same"]:
            print(f"  {label}: the worker's summary differs from the inline run's")
    print()
    verdict = "met" if worst <= TARGET_PCT else f"NOT met (worst {worst:.1f}%)"
    if args.airframe == "ideal":
        verdict = "not applicable (the ideal flyer costs next to nothing)"
    print(
        "wall seconds, medians of "
        f"{args.repeat} warm rounds; fly: the bare flight; measure, mcap, rrd: their time after "
        "the flight (inline);\ninline: what measuring and logging after the flight add to it; "
        "worker: what the run adds to the bare flight\n(its flight, handing every 3 simulated "
        "seconds to the worker: +fly, plus the wait for the logs after it: wait, both ms); "
        "busy: the worker's time beside the flight.\n"
        f"target <= {TARGET_PCT:g}% of the flight's wall time, as "
        f"`tether run` runs (worker): {verdict} (inline, as sweeps run: worst {worst_inline:.1f}%)"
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
        "MCAP/min of earlier log formats on these cases: 240-290 kB all JSON (no /tf, "
        "/flight/state, /events, /map; the flown path in pieces); 381-428 kB the typed Foxglove "
        "log before\n/gnss/fix and /nav/estimate (/link/state at every sample, /scene/flown every "
        "simulated second)"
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
