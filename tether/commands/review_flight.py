"""``tether review LOG --scenario SCENARIO``: a flight log of another tool (PX4 ULog, ArduPilot
DataFlash, MAVLink .tlog, GPX, MCAP with fixes) reviewed against a scenario's network, with the
same outputs as a run (``summary.json``, ``run.mcap`` + layout, ``run.rrd``) and
``review.json`` (what the log held: fixes, dropped records, gaps, time jumps)."""

from __future__ import annotations

import argparse
import json
from pathlib import Path

from planning.records import Plan
from scenarios.errors import InputError
from scenarios.model import read_regular_file
from telemetry.flightlogs import read_flight_log
from telemetry.flightlogs.review import FlightReview, check_placed, review_flight
from telemetry.layout import layout_path, lichtblick_path
from telemetry.report import outage_rows, planned_vs_flown, verdict_line
from tether import exits
from tether.commands._common import load_scenario, print_json, table, warn_problem
from tether.outputs import (
    LOG_FILE,
    PLAN_FILE,
    RRD_FILE,
    SUMMARY_FILE,
    RunLogs,
    check_not_input,
    check_writable,
    make_folder,
    output_folder,
    output_lock,
    write_json,
)

REVIEW_FILE = "review.json"


def read_plan(path: str) -> Plan:
    """A ``plan.json`` (``tether plan --json`` / ``tether run``'s), one line if it is not."""
    try:
        data = read_regular_file(path)
    except InputError as exc:
        raise InputError(f"--plan: {exc}") from None
    try:
        obj = json.loads(data.decode("utf-8"))
    except (UnicodeDecodeError, json.JSONDecodeError) as exc:
        raise InputError(f"--plan: {path}: not JSON: {exc}") from None
    return Plan.from_json(obj, f"--plan: {path}")


def run(args: argparse.Namespace) -> int:
    scenario = load_scenario(args.scenario)
    plan = read_plan(args.plan) if args.plan else None
    log = read_flight_log(args.log, args.topic)
    check_placed(log, scenario)  # before anything is written
    warn_problem("review", log.path, log.problem)
    out = Path(args.out) if args.out else output_folder(f"review-{Path(args.log).stem}")
    make_folder(out)
    inputs = [Path(args.log), Path(scenario.source)] + ([Path(args.plan)] if args.plan else [])
    with output_lock(out):
        for name in (SUMMARY_FILE, REVIEW_FILE):
            check_writable(out / name)
        targets = [out / n for n in (SUMMARY_FILE, REVIEW_FILE, PLAN_FILE, LOG_FILE, RRD_FILE)]
        check_not_input(
            "--out",
            [*targets, layout_path(out / LOG_FILE), lichtblick_path(out / LOG_FILE)],
            inputs,
        )
        logs = RunLogs(out, True, not args.no_rrd)
        try:
            r = review_flight(log, scenario, plan, logs.mcap_tmp, logs.rrd_tmp)
        except BaseException as exc:
            logs.settle()
            if isinstance(exc, InputError):
                raise InputError(logs.public(str(exc))) from None
            raise
        files = logs.settle()
        (out / PLAN_FILE).unlink(missing_ok=True)  # an earlier run's plan is not this flight's
        files["summary"] = write_json(out / SUMMARY_FILE, r.result.summary.to_json())
        files["review"] = write_json(out / REVIEW_FILE, r.to_json())
        if r.result.log_error:
            raise InputError(logs.public(r.result.log_error))
    if args.json:
        print_json(r.to_json() | {"files": {k: str(v) for k, v in files.items()}})
    else:
        print(human(r, files))
    return 0 if r.result.summary.passed else exits.FAILED


def human(r: FlightReview, files: dict[str, Path]) -> str:
    lg, s = r.log, r.result.summary
    dropped = ", ".join(f"{n} {why}" for why, n in lg.dropped.items()) or "none"
    gaps = "none"
    if lg.gaps:
        worst = max(lg.gaps, key=lambda g: g.duration_s)
        gaps = f"{len(lg.gaps)}, longest {worst.duration_s:.1f} s at t = {worst.start_s:.1f} s"
    rows = [
        ("log", f"{lg.path} ({lg.format}: {lg.source})"),
        ("fixes", f"{lg.fixes} of {lg.records} records; {lg.n} on the track"),
        ("dropped", dropped),
        ("span", f"{lg.span_s:.1f} s" + (f" from {lg.start_utc}" if lg.start_utc else "")),
        (
            "box",
            f"lat {lg.box_deg[0]:.6f}..{lg.box_deg[1]:.6f}, lon {lg.box_deg[2]:.6f}.."
            f"{lg.box_deg[3]:.6f}, alt {lg.alt_range_m[0]:.1f}..{lg.alt_range_m[1]:.1f} m",
        ),
        ("gaps", gaps),
        *([("file", lg.problem)] if lg.problem else []),
        *[("time jump", j) for j in lg.time_jumps[:5]],
        ("scenario", f"{r.scenario.name} ({r.scenario.source})"),
        ("link model", s.link_model),
        ("outage limit", f"{s.max_disconnect_s:g} s"),
        ("plan", r.plan.method if r.planned else "none (the flown track judged alone)"),
    ]
    if r.measured is not None:
        rows.append(("measured link", r.measured.line()))
    elif lg.link is None:
        rows.append(("measured link", "none in the log"))
    if r.outside_area:
        rows.append(("outside area", f"{r.outside_area} of {lg.n} fixes"))
    parts = [table(rows), "", planned_vs_flown(s)]
    if s.outages:
        parts += ["", "flown outages:", outage_rows(s)]
    parts += ["", verdict_line(s)]
    if files:
        folder = next(iter(files.values())).parent
        parts.append(f"wrote {folder}/: " + ", ".join(p.name for p in files.values()))
    return "\n".join(parts)
