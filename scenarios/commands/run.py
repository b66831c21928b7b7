"""``tether run``: the main job. Plan, fly, measure the link along the flown track, log."""

from __future__ import annotations

import argparse
import dataclasses
import importlib
from pathlib import Path
from typing import Any

from planning import PlanOptions
from scenarios.commands._common import (
    add_scenario_argument,
    load_scenario,
    print_json,
    table,
    with_mission_overrides,
)
from scenarios.commands.plan import add_plan_options
from scenarios.errors import InputError
from scenarios.model import LinkModel
from scenarios.runner import IDEAL_AIRFRAME, RunOptions, RunResult
from scenarios.runner import run as run_job
from telemetry.report import outage_rows, planned_vs_flown, verdict_line

HELP = "plan, fly and measure a mission; write plan.json, run.mcap, run.rrd, summary.json"

EXIT_INFEASIBLE = 3
EXIT_FAIL = 4
LINK_MODELS: tuple[LinkModel, ...] = ("free-space", "3gpp-rma-av", "3gpp-uma-av")


def _flight_cli() -> Any:
    """The flight command's option helpers, when the flight simulation provides them."""
    try:
        mod = importlib.import_module("scenarios.commands.fly")
    except ImportError:
        return None
    if hasattr(mod, "add_flight_options") and hasattr(mod, "flight_options_from_args"):
        return mod
    return None


def add_arguments(p: argparse.ArgumentParser) -> None:
    add_scenario_argument(p, optional=True)
    add_plan_options(p)
    flight = _flight_cli()
    if flight is not None:
        flight.add_flight_options(p)
    if not any("--airframe" in a.option_strings for a in p._actions):
        p.add_argument(
            "--airframe",
            metavar="NAME",
            help=f"airframe to fly (tether airframes), or '{IDEAL_AIRFRAME}' for a perfect "
            "flyer [default: the scenario's]",
        )
    p.add_argument(
        "--link-model",
        choices=LINK_MODELS,
        metavar="MODEL",
        help="link model along the flown track, overriding the scenario "
        f"({', '.join(LINK_MODELS)}); planning always uses free-space disks",
    )
    p.add_argument("--seed", type=int, metavar="N", help="random seed, overriding the scenario")
    p.add_argument("--out", metavar="DIR", help="output folder [default: out/<scenario name>]")
    p.add_argument("--no-rrd", action="store_true", help="skip the rerun recording")
    p.add_argument("--json", action="store_true", help="print summary.json instead of the table")
    p.epilog = (
        f"exit status: 0 pass, {EXIT_INFEASIBLE} the plan is infeasible (nothing flown), "
        f"{EXIT_FAIL} the flight broke the outage rules, 2 bad input"
    )


def options_from_args(args: argparse.Namespace, out_dir: Path) -> RunOptions:
    flight = _flight_cli()
    flight_options = flight.flight_options_from_args(args) if flight is not None else None
    return RunOptions(
        method=args.method,
        plan_options=PlanOptions(cell_m=args.cell_m, neighbor_range=args.neighbor_range),
        airframe=getattr(args, "airframe", None),
        out_dir=out_dir,
        write_rrd=not args.no_rrd,
        flight_options=flight_options,
    )


def run(args: argparse.Namespace) -> int:
    scenario = with_mission_overrides(load_scenario(args.scenario), args)
    if args.link_model is not None:
        scenario = scenario.with_changes("link", model=args.link_model)
    if args.seed is not None:
        if args.seed < 0:
            raise InputError(f"--seed: must be >= 0, got {args.seed}")
        scenario = dataclasses.replace(scenario, seed=args.seed)
    out = Path(args.out) if args.out else Path("out") / scenario.name
    result = run_job(scenario, options_from_args(args, out))
    if args.json:
        print_json(result.summary)
    else:
        print(human(result))
    if not result.flown:
        return EXIT_INFEASIBLE
    return 0 if result.summary["verdict"] == "pass" else EXIT_FAIL


def human(r: RunResult) -> str:
    s = r.summary
    rows = [
        ("scenario", f"{r.scenario.name} ({r.scenario.source})"),
        ("method", r.plan.method),
        ("airframe", r.airframe),
        ("link model", str(s.get("link_model"))),
        (
            "outage limit",
            f"{r.plan.max_disconnect_s:g} s"
            + (
                f", min reconnect {r.plan.min_reconnect_s:g} s"
                if r.plan.min_reconnect_s > 0
                else ""
            ),
        ),
        (
            "flight",
            f"{s['flight_status']}, {s['duration_s']:.1f} s"
            + (f" ({s['flight_reason']})" if s.get("flight_reason") else ""),
        ),
    ]
    parts = [table(rows), "", planned_vs_flown(s)]
    if s.get("outages"):
        parts += ["", "flown outages:", outage_rows(s)]
    parts += ["", verdict_line(s)]
    if r.files:
        folder = next(iter(r.files.values())).parent
        parts.append(f"wrote {folder}/: " + ", ".join(p.name for p in r.files.values()))
    t = r.timings
    parts.append(
        f"time: plan {t.plan_s:.2f} s, fly {t.fly_s:.2f} s, measure {t.measure_s:.3f} s, "
        f"log {t.logging_s:.2f} s"
    )
    return "\n".join(parts)
