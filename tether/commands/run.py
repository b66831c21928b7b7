"""``tether run``: the main job. Plan, fly, measure the link along the flown track, log."""

from __future__ import annotations

import argparse
import functools
import os
import sys
from pathlib import Path
from typing import get_args

from planning.records import Plan
from scenarios.errors import InputError
from scenarios.model import LinkModel, Scenario, seed_problem
from telemetry.report import outage_rows, planned_vs_flown, verdict_line
from tether import exits
from tether.commands._bars import FlightsBar
from tether.commands._common import (
    add_flight_options,
    add_scenario_argument,
    int_at_least,
    load_scenario,
    print_json,
    table,
    with_flight_overrides,
)
from tether.commands.plan import add_plan_options, plan_options_from_args
from tether.outputs import output_folder
from tether.run import IDEAL_AIRFRAME, Flyer, RunOptions, RunResult
from tether.run import run as run_job
from tether.verify import MAX_VERIFY, Flight, SeedPool, Verification, verify

HELP = "plan, fly and measure a mission; write plan.json, run.mcap, run.rrd, summary.json"

LINK_MODELS: tuple[LinkModel, ...] = get_args(LinkModel)


def add_arguments(p: argparse.ArgumentParser) -> None:
    add_scenario_argument(p, optional=True)
    add_plan_options(p)
    p.add_argument(
        "--airframe",
        metavar="NAME",
        help=f"airframe to fly (tether airframes), or '{IDEAL_AIRFRAME}' for a perfect flyer "
        "along the plan [default: the scenario's]",
    )
    add_flight_options(p)
    p.add_argument(
        "--link-model",
        choices=LINK_MODELS,
        metavar="MODEL",
        help="link model along the flown track, overriding the scenario "
        f"({', '.join(LINK_MODELS)}); planning uses free-space disks, which flyable shrinks "
        "per station on a 3GPP model",
    )
    p.add_argument(
        "--out", metavar="DIR", help="output folder [default: out/<the scenario's name as a slug>]"
    )
    p.add_argument("--no-rrd", action="store_true", help="skip the rerun recording")
    p.add_argument("--json", action="store_true", help="print summary.json instead of the table")
    p.add_argument(
        "--telemetry",
        choices=("auto", "worker", "inline"),
        default="auto",
        help="measure and log in a second process while the flight flies (worker), after it "
        "(inline), or the worker where there is a core to spare (auto) [default: auto]",
    )
    p.add_argument(
        "--verify",
        type=int_at_least(1, " flights", MAX_VERIFY),
        metavar="N",
        help="also fly the plan with seeds SEED..SEED+N-1 (the first is this run's flight) "
        "and report the pass rate, its 95%% Wilson interval and the worst flown outage "
        f"(at most {MAX_VERIFY})",
    )
    p.add_argument(
        "--workers",
        type=int_at_least(1, " workers", 256),
        default=_cpus(),
        metavar="W",
        help="processes --verify flies its seeds in (the sweeps' pool; the same results "
        "whatever W) [default: the CPUs this process may use]",
    )
    p.add_argument("--no-progress", action="store_true", help="no --verify progress bar")
    p.epilog = (
        f"exit status: 0 pass, {exits.INFEASIBLE} the plan is infeasible (nothing flown), "
        f"{exits.FAILED} the flight broke the outage rules or did not complete, 2 bad input"
    )


def _cpus() -> int:
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except AttributeError:  # not on Linux
        return max(1, os.cpu_count() or 1)


def scenario_from_args(args: argparse.Namespace) -> Scenario:
    """The scenario with the command line's overrides applied (each validated)."""
    sc = with_flight_overrides(load_scenario(args.scenario), args)
    if args.link_model is not None:
        sc = sc.with_changes("link", model=args.link_model)
    return sc


def options_from_args(args: argparse.Namespace, out_dir: Path) -> RunOptions:
    return RunOptions(
        method=args.method,
        plan_options=plan_options_from_args(args),
        airframe=args.airframe,
        out_dir=out_dir,
        write_rrd=not args.no_rrd,
        telemetry=args.telemetry,
    )


def run(args: argparse.Namespace) -> int:
    scenario = scenario_from_args(args)
    if args.verify and seed_problem(scenario.seed + args.verify - 1):
        raise InputError(
            f"--verify: {args.verify} flights from seed {scenario.seed} go past the last "
            "seed, 2**64 - 1 (a smaller N or --seed)"
        )
    pooled = bool(args.verify) and args.verify > 1 and args.workers > 1
    if pooled and args.telemetry == "auto":
        args.telemetry = "inline"  # no core to spare: the pool's workers fill them
    if args.telemetry != "inline" and (args.airframe or scenario.uav.airframe) != IDEAL_AIRFRAME:
        from tether import worker as telemetry_worker

        telemetry_worker.prestart()  # its imports overlap planning
    if pooled:
        from tether.sweep.pool import prestart
        from tether.verify import PRELOAD

        prestart(PRELOAD)  # its imports overlap this run's planning
    out = Path(args.out) if args.out else output_folder(scenario.name)
    warm = functools.partial(_import_logs, not args.no_rrd)
    with SeedPool(args.verify or 1, min(args.workers, args.verify or 1), None, warm) as pool:
        on_plan = functools.partial(_start_pool, pool) if pooled else None
        result = run_job(scenario, options_from_args(args, out), on_plan=on_plan)
        checked = None
        if args.verify and not result.flown:
            print(
                f"tether run: --verify {args.verify}: nothing verified: the plan is "
                "infeasible, so no seeded flight is flown",
                file=sys.stderr,
            )
        elif args.verify:
            checked = verify_run(
                result, args.verify, args.workers, not args.no_progress, pool if pooled else None
            )
    if args.json:
        print_json(result.summary.to_json() | ({"verify": checked.to_json()} if checked else {}))
    else:
        print(human(result) + (f"\n{checked.line()}" if checked else ""))
    if not result.flown:
        return exits.INFEASIBLE
    return 0 if result.summary.passed else exits.FAILED


def _import_logs(rrd: bool) -> None:
    """Import the run's log libraries (MCAP; rerun with ``rrd``) before they are needed."""
    import telemetry.layout
    import telemetry.mcap_log

    if rrd:
        import telemetry.rerun_log  # noqa: F401


def _start_pool(pool: SeedPool, plan: Plan, scenario: Scenario, airframe: str) -> Flyer:
    """``run``'s ``on_plan`` for ``--verify`` on several workers: refused up front when the
    flights would not fit in memory, else the pool started on every seed, the run's own
    flight among them (its flyer: the one handed back)."""
    _check_memory(plan, scenario, airframe, pool.n, pool.workers + 1)
    pool.start(plan, scenario, airframe)
    return pool.flyer


def _check_memory(plan: Plan, scenario: Scenario, airframe: str, n: int, flights: int) -> None:
    """One line when ``n`` kept results and ``flights`` flights at once would not fit."""
    from tether.run import check_flight_size
    from tether.verify import available_memory_bytes, check_verify_memory

    samples = check_flight_size(plan, scenario, ideal=airframe == IDEAL_AIRFRAME)
    check_verify_memory(n, samples, flights, available_memory_bytes())


def verify_run(
    result: RunResult,
    n: int,
    workers: int = 1,
    progress: bool = False,
    pool: SeedPool | None = None,
) -> Verification:
    """``--verify N``: the run's flight and N - 1 more seeded flights of its plan, on
    ``workers`` processes, refused up front when they would not fit in memory. ``pool``:
    the seeds flying already (the run's own flight among them: :class:`SeedPool`), whose
    results are collected. A progress bar on a terminal; stopped (Ctrl-C, SIGTERM), the
    result so far is printed."""
    assert result.track is not None and result.trace is not None and result.verdict is not None
    workers = min(workers, max(1, n - 1))
    if pool is None:
        _check_memory(result.plan, result.scenario, result.airframe, n, workers)
    first = Flight(result.scenario.seed, result.track, result.trace, result.verdict, result.summary)
    bar = FlightsBar(n, "verify", enabled=progress)
    bar.set(1, int(result.verdict.passed))

    def stopped(so_far: Verification) -> None:
        bar.close()
        print(so_far.line(), file=sys.stderr)

    try:
        return verify(
            result.plan,
            result.scenario,
            n,
            result.airframe,
            first=first,
            workers=workers,
            progress=bar.set,
            on_stop=stopped,
            results=pool.results() if pool is not None else None,
        )
    finally:
        bar.close()


def _definition(name: str, degraded_s: float | None) -> str:
    """The outage definition's line (docs/problem.md, "The link a modem sees");
    ``degraded_s`` ``None``: nothing was flown."""
    if name == "modem":
        if degraded_s is None:
            return "modem (radio link failure)"
        return f"modem (radio link failure; {degraded_s:.2f} s degraded, not outages)"
    return "threshold (below S_min)"


def human(r: RunResult) -> str:
    s = r.summary
    rows = [
        ("scenario", f"{r.scenario.name} ({r.scenario.source})"),
        ("method", r.plan.method),
        ("airframe", r.airframe),
        ("link model", s.link_model),
        (
            "outages as",
            _definition(s.outage_definition, s.degraded_s)
            if r.flown
            else _definition(r.scenario.link.outage_definition, None),
        ),
        (
            "outage limit",
            f"{r.plan.max_disconnect_s:g} s"
            + (
                f", min reconnect {r.plan.min_reconnect_s:g} s"
                if r.plan.min_reconnect_s > 0
                else ""
            ),
        ),
    ]
    if r.flown:
        reason = f" ({s.flight_reason})" if s.flight_reason else ""
        rows.append(("flight", f"{s.flight_status}, {s.duration_s:.1f} s{reason}"))
    if not r.flown:
        parts = [table(rows), "", f"nothing flown: {r.plan.reason or 'the plan has no path'}"]
        parts += [f"wrote {p}" for p in r.files.values()]
        return "\n".join(parts)
    parts = [table(rows), "", planned_vs_flown(s)]
    if s.outages:
        parts += ["", "flown outages:", outage_rows(s)]
    parts += ["", verdict_line(s)]
    if r.files:
        folder = next(iter(r.files.values())).parent
        parts.append(f"wrote {folder}/: " + ", ".join(p.name for p in r.files.values()))
    t = r.timings
    work = f"measure {t.measure_s:.3f} s, log {t.mcap_s + t.rrd_s:.2f} s"
    parts.append(
        f"time: plan {t.plan_s:.2f} s, fly {t.fly_s:.2f} s, then {t.wait_s:.2f} s to finish "
        + (f"the logs ({work} beside the flight)" if t.streamed else f"({work})")
    )
    return "\n".join(parts)
