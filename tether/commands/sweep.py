"""``tether sweep``: scenarios x limits x methods x seeds, one row per task, resumable."""

from __future__ import annotations

import argparse
import math
import os
import sys
from pathlib import Path
from typing import Any

from flightsim.airframes import get_airframe
from flightsim.track import IDEAL_AIRFRAME
from scenarios.errors import InputError, TetherError
from scenarios.model import MAX_DISCONNECT_S, load_text, seed_problem
from tether import exits
from tether.commands._common import (
    add_disturbance_options,
    check_airframe_wind,
    int_at_least,
    print_json,
)
from tether.sweep.pool import cpu_count
from tether.sweep.runner import Group, SweepSpec, Tally, run_sweep
from tether.sweep.tasks import MAX_TASKS, Conditions, Method, ScenarioInput

HELP = "run scenarios x limits x methods x seeds (plans, or flights) locally or on Dask"
DEFAULT_METHODS = "exact"


def parse_limits(text: str) -> list[float]:
    """``2,4,8``, ``0:12:1`` (start:stop:step, stop included) or a mix; at most
    :data:`MAX_TASKS` values, each finite, >= 0 and within the scenario's bound."""
    out: list[float] = []
    for part in (p.strip() for p in text.split(",")):
        if not part and text.strip():
            raise argparse.ArgumentTypeError(f"an empty limit in {text!r} (a doubled comma?)")
        if not part:
            continue
        try:
            nums = [plain_float(x) for x in part.split(":")]
        except ValueError:
            raise argparse.ArgumentTypeError(
                f"not a number or start:stop:step range: {part!r}"
            ) from None
        if not all(math.isfinite(v) and v >= 0 for v in nums):
            raise argparse.ArgumentTypeError(f"limits must be finite and >= 0: {part!r}")
        if len(nums) == 1:
            out.append(nums[0])
            continue
        if len(nums) != 3 or nums[2] <= 0:
            raise argparse.ArgumentTypeError(f"a range is start:stop:step with step > 0: {part!r}")
        a, b, step = nums
        if step < LIMIT_RESOLUTION_S:
            raise argparse.ArgumentTypeError(
                f"{part!r}: the step must be at least {LIMIT_RESOLUTION_S:g} s (the limits are "
                "kept to that resolution)"
            )
        if b < a:
            raise argparse.ArgumentTypeError(
                f"{part!r} is a reversed range (start {a:g} is after stop {b:g})"
            )
        n = math.floor((b - a) / step + 1e-9) + 1
        if n + len(out) > MAX_TASKS:
            raise argparse.ArgumentTypeError(
                f"{part!r} makes {_count(n)} limits; the limit is {MAX_TASKS:,} tasks"
            )
        out.extend(round(a + k * step, 12) for k in range(n))  # 1e-12: LIMIT_RESOLUTION_S
    if not out:
        raise argparse.ArgumentTypeError(f"no limits in {text!r}")
    over = [v for v in out if v > MAX_DISCONNECT_S]
    if over:
        raise argparse.ArgumentTypeError(
            f"limits must be <= {MAX_DISCONNECT_S:g} s (mission.max_disconnect_s's bound), "
            f"got {over[0]:g} in {text!r}"
        )
    return list(dict.fromkeys(out))


#: The resolution the limits of a range are kept to (s): a finer step is refused, as its
#: values would collapse to fewer limits than asked.
LIMIT_RESOLUTION_S = 1e-12


def plain_float(text: str) -> float:
    """``float(text)`` for a plain decimal number (``1.5``, ``2e-3``); ``ValueError`` for
    Python's extras (``1_0``, surrounding spaces inside a list)."""
    if "_" in text or text != text.strip():
        raise ValueError(text)
    return float(text)


def _count(n: int) -> str:
    """``n`` for a message: with thousands separators, or its order of magnitude when it has
    more than 15 digits."""
    return f"{n:,}" if n < 10**15 else f"about {float(n):.3g}"


def parse_seeds(text: str) -> range | list[int]:
    """``0-29``, ``1,5,7`` or a mix; a single range stays a ``range`` (never listed out)."""
    parts: list[range] = []
    total = 0
    for part in (p.strip() for p in text.split(",")):
        if not part and text.strip():
            raise argparse.ArgumentTypeError(f"an empty seed in {text!r} (a doubled comma?)")
        if not part:
            continue
        a, sep, b = part.partition("-")
        if "_" in part:
            raise argparse.ArgumentTypeError(f"seeds are plain integers: {part!r}")
        try:
            lo, hi = int(a), int(b) if sep else int(a)
        except ValueError:
            raise argparse.ArgumentTypeError(
                f"seeds are N, N-M or a comma list of them (>= 0): {part!r}"
            ) from None
        for seed in (lo, hi):
            problem = seed_problem(seed)
            if problem:
                raise argparse.ArgumentTypeError(f"seed {part!r}: {problem}")
        if hi < lo:
            raise argparse.ArgumentTypeError(
                f"{part!r} is a reversed range (the first seed must not exceed the last: {hi}-{lo})"
            )
        total += hi - lo + 1
        if total > MAX_TASKS:
            raise argparse.ArgumentTypeError(
                f"{text!r} makes {total:,} seeds; the limit is {MAX_TASKS:,} tasks"
            )
        parts.append(range(lo, hi + 1))
    if not parts:
        raise argparse.ArgumentTypeError(f"no seeds in {text!r}")
    if len(parts) == 1:
        return parts[0]
    return list(dict.fromkeys(s for r in parts for s in r))


def parse_methods(text: str) -> list[Method]:
    try:
        methods = [Method.parse(t) for t in text.split(",") if t.strip()]
    except InputError as exc:
        raise argparse.ArgumentTypeError(str(exc).removeprefix("--methods: ")) from None
    if not methods:
        raise argparse.ArgumentTypeError(f"no methods in {text!r}")
    return list(dict.fromkeys(methods))


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument(
        "scenarios", nargs="+", metavar="SCENARIO", help="scenario files or bundled names"
    )
    p.add_argument(
        "--max-disconnect-s",
        type=parse_limits,
        metavar="T1,T2|A:B:STEP",
        help="outage limits, e.g. 2,4,8 or 0:12:1 [default: each scenario's own]",
    )
    p.add_argument(
        "--seeds",
        type=parse_seeds,
        metavar="N-M",
        help="seeds, e.g. 0-29 or 1,5,7 [default: each scenario's own]",
    )
    p.add_argument(
        "--methods",
        "--method",
        type=parse_methods,
        default=parse_methods(DEFAULT_METHODS),
        metavar="M1,M2",
        help="planners, e.g. exact,grid-exact,paper-dp,paper-dp:6,flyable (a grid method's "
        f"neighbour range after a colon) [default: {DEFAULT_METHODS}]",
    )
    p.add_argument("--airframe", help="airframe for every run (ideal = the perfect flyer)")
    add_disturbance_options(p)
    p.add_argument("--plan-only", action="store_true", help="plan without flying")
    p.add_argument(
        "--workers",
        type=int_at_least(1),
        default=cpu_count(),
        metavar="N",
        help="worker processes (or LocalCluster workers) [default: the CPUs this process may use]",
    )
    p.add_argument(
        "--scheduler",
        metavar="ADDR",
        help="a Dask scheduler (tcp://host:8786), or 'local' for a Dask LocalCluster "
        "[default: local worker processes]",
    )
    p.add_argument(
        "--out",
        type=Path,
        default=Path("out/sweep"),
        metavar="DIR",
        help="rows.parquet, rows.csv, sweep.json and the figures; the same command with the "
        "same DIR resumes [default: out/sweep]",
    )
    p.add_argument(
        "--logs",
        action="store_true",
        help="also write each run's plan, summary, MCAP log and rerun recording under DIR/runs/",
    )
    p.add_argument("--no-figures", action="store_true", help="skip the PNG figures")
    p.add_argument("--json", action="store_true", help="print the per-group counts as JSON")
    p.epilog = (
        f"exit status: 0 every plan feasible and every flight passed; {exits.INFEASIBLE} some "
        f"plan infeasible; {exits.FAILED} some flight broke the rules; 2 bad input (a task "
        "with bad input is a row with its error; the sweep goes on)"
    )


def spec_from_args(args: argparse.Namespace) -> SweepSpec:
    scenarios = tuple(dict.fromkeys(ScenarioInput.read(n) for n in args.scenarios))
    if args.gnss_sigma_m is not None and args.gnss_sigma_m < 0:
        raise InputError(f"--gnss-sigma-m: must be >= 0, got {args.gnss_sigma_m:g}")
    if args.airframe is not None and args.airframe != IDEAL_AIRFRAME:
        get_airframe(args.airframe, "--airframe")  # one line now, not a row per task
    conditions = Conditions(
        airframe=args.airframe,
        wind_mps=args.wind_mps,
        wind_error_mps=args.wind_error_mps,
        turbulence=args.turbulence,
        gnss_sigma_m=args.gnss_sigma_m,
        plan_only=args.plan_only,
        log_root=str(args.out / "runs") if args.logs else None,
    )
    spec = SweepSpec(
        scenarios=scenarios,
        limits_s=tuple(args.max_disconnect_s or [None]),
        methods=tuple(args.methods),
        seeds=args.seeds if args.seeds is not None else (None,),
        conditions=conditions,
    )
    _ = spec.size  # over the limit: one line, before anything is written
    check_sweep_wind(spec, args)
    return spec


def check_sweep_wind(spec: SweepSpec, args: argparse.Namespace) -> None:
    """Refuse, before any task, a ``--wind-mps`` / ``--wind-error-mps`` / ``--airframe``
    that makes a scenario's wind one its airframe cannot make way against
    (:func:`scenarios.wind.check_wind`, the rule every task's plan holds): one line naming
    the option and the scenario, not a row of that error per task. A scenario that does not
    parse is left to its tasks (rows with the error)."""
    c = spec.conditions
    if c.wind_mps is None and c.wind_error_mps is None and c.airframe is None:
        return
    for si in spec.scenarios:
        try:
            s = c.apply(load_text(si.text, si.source))
        except TetherError:
            continue
        name = c.airframe or s.uav.airframe
        if name == IDEAL_AIRFRAME:
            continue
        try:
            airframe = get_airframe(name, "--airframe" if c.airframe else "uav.airframe")
        except TetherError:
            continue  # an unknown airframe of the file's own: its tasks say so
        where = "--wind-mps" if c.wind_mps is not None else f"{si.source}: flight.wind_mps"
        if c.airframe is not None:
            where += f" with --airframe {c.airframe}"
        check_airframe_wind(
            s,
            airframe,
            f"{where} ({si.name})",
            "flight.wind_error_mps" if c.wind_error_mps is None else "--wind-error-mps",
        )


def describe(spec: SweepSpec) -> str:
    """The sweep's shared conditions in a few words, for the figures' titles."""
    c = spec.conditions
    if c.plan_only:
        return "plans only"
    parts = [c.airframe or "each scenario's airframe"]
    if c.turbulence is not None:
        parts.append("calm air" if c.turbulence == "none" else f"{c.turbulence} turbulence")
    if c.wind_mps is not None:
        parts.append(f"wind {c.wind_mps[0]:g},{c.wind_mps[1]:g} m/s (E,N)")
    if c.gnss_sigma_m is not None:
        parts.append(f"GNSS sigma {c.gnss_sigma_m:g} m")
    return ", ".join(parts)


def progress(total: int, skipped: int) -> Any:
    """A tqdm bar on a terminal (done/total, rate, ETA); ``None`` elsewhere."""
    if not sys.stderr.isatty():
        return None
    from tqdm import tqdm

    try:  # a terminal that reports no size (some ptys: script, CI) gets an empty bar
        sized = os.get_terminal_size(sys.stderr.fileno()).columns > 0
    except OSError:
        sized = False
    shape = {} if sized else {"ncols": 80, "nrows": 24}
    return tqdm(total=total, initial=skipped, desc="sweep", unit="task", file=sys.stderr, **shape)


def capped_workers(asked: int, tasks: int, scheduler: str | None) -> tuple[int, str]:
    """The worker processes a sweep of ``tasks`` tasks starts for ``--workers asked``, and a
    line saying so when it is fewer (empty otherwise): at most one per task and per CPU this
    process may use (more only wait their turn: ``--workers 1000`` started ~880 processes for
    one task). A remote scheduler's workers are its own: ``asked`` goes to it unchanged."""
    if scheduler is not None and scheduler != "local":
        return asked, ""
    cpus = cpu_count()
    cap = max(1, min(tasks, cpus))
    if asked <= cap:
        return asked, ""
    why = f"{tasks} task{'s' if tasks != 1 else ''}" if tasks <= cpus else f"{cpus} CPUs"
    return cap, f"tether sweep: --workers {asked} capped at {cap} (the {why})"


def run(args: argparse.Namespace) -> int:
    spec = spec_from_args(args)
    bar: Any = None

    def started(skipped: int, total: int) -> None:
        nonlocal bar
        if capped:  # once the folder is open: an error line before it stands alone
            print(capped, file=sys.stderr)
        if skipped:
            print(
                f"tether sweep: resuming {args.out}: {skipped} of {total} tasks done before, "
                "skipped",
                file=sys.stderr,
            )
        bar = progress(total, skipped)

    workers, capped = capped_workers(args.workers, spec.size, args.scheduler)
    try:
        tally = run_sweep(
            spec,
            args.out,
            workers=workers,
            scheduler=args.scheduler,
            on_start=started,
            on_row=lambda _row: bar.update(1) if bar is not None else None,
        )
    finally:
        if bar is not None:
            bar.close()
    print(tally.line(), file=sys.stderr)
    report(tally, args.json)
    written = []
    if not args.no_figures:
        from tether.sweep import figures
        from tether.sweep.store import read_rows

        written = figures.write_all(read_rows(args.out), args.out, note=describe(spec))
    print(
        f"wrote {args.out}/rows.parquet, rows.csv" + "".join(f", {p.name}" for p in written),
        file=sys.stderr,
    )
    code = tally.exit_code()
    if code == exits.BAD_INPUT:
        errors = sum(g.errors for g in tally.groups.values())
        raise InputError(
            f"{errors} of {tally.rows} tasks had bad input; first: {tally.first_error}"
        )
    return code


def _in_order(tally: Tally) -> list[tuple[tuple[str, float | None, str], Group]]:
    """The groups by scenario and method (in the order they first came), each method's
    limits ascending (the scenario's own limit, ``None``, first)."""
    scenarios: dict[str, int] = {}
    methods: dict[str, int] = {}
    for name, _, method in tally.groups:
        scenarios.setdefault(name, len(scenarios))
        methods.setdefault(method, len(methods))
    return sorted(
        tally.groups.items(),
        key=lambda kv: (
            scenarios[kv[0][0]],
            methods[kv[0][2]],
            -math.inf if kv[0][1] is None else kv[0][1],
        ),
    )


def report(tally: Tally, as_json: bool) -> None:
    rows = [
        {
            "scenario": name,
            "max_disconnect_s": tau,
            "method": method,
            "runs": g.runs,
            "errors": g.errors,
            "feasible": g.feasible,
            "flown": g.flown,
            "passed": g.passed,
            "worst_flown_outage_s": g.worst_flown_outage_s,
        }
        for (name, tau, method), g in _in_order(tally)
    ]
    if as_json:
        print_json(rows)
        return
    print(
        f"{'scenario':<22} {'tau_s':>7} {'method':<12} {'runs':>5} {'feasible':>8} "
        f"{'passed':>9} {'worst_s':>8} {'errors':>6}"
    )
    for r in rows:
        tau = "-" if r["max_disconnect_s"] is None else f"{r['max_disconnect_s']:g}"
        passed = f"{r['passed']}/{r['flown']}" if r["flown"] else "-"
        worst = r["worst_flown_outage_s"]
        print(
            f"{r['scenario']:<22} {tau:>7} {r['method']:<12} {r['runs']:>5} {r['feasible']:>8} "
            f"{passed:>9} {'-' if worst is None else f'{worst:.2f}':>8} {r['errors']:>6}"
        )
