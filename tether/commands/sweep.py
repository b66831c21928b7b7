"""``tether sweep``: many missions (scenarios x outage limits x seeds), in parallel."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from tqdm import tqdm

from planning import PLANNERS
from scenarios import library
from scenarios.errors import InputError
from tether.commands._common import print_json
from tether.sweep import default_workers, expand, run_sweep, summarise, write_rows

HELP = "run many missions (scenarios x limits x seeds) locally or on a Dask cluster"


def _floats(text: str) -> list[float]:
    try:
        values = [float(t) for t in text.split(",") if t.strip()]
    except ValueError:
        raise argparse.ArgumentTypeError(
            f"not a comma-separated list of numbers: {text!r}"
        ) from None
    if not values or any(not (v >= 0 and v < float("inf")) for v in values):
        raise argparse.ArgumentTypeError(f"limits must be finite and >= 0: {text!r}")
    return values


def _seeds(text: str) -> list[int]:
    out: list[int] = []
    try:
        for part in text.split(","):
            if "-" in part.strip()[1:]:
                a, b = part.split("-", 1)
                out.extend(range(int(a), int(b) + 1))
            elif part.strip():
                out.append(int(part))
    except ValueError:
        raise argparse.ArgumentTypeError(f"seeds are N, N-M or a comma list: {text!r}") from None
    if not out or min(out) < 0:
        raise argparse.ArgumentTypeError(f"seeds must be >= 0: {text!r}")
    return out


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument(
        "scenarios", nargs="+", metavar="SCENARIO", help="scenario files or bundled names"
    )
    p.add_argument(
        "--max-disconnect-s",
        type=_floats,
        metavar="T1,T2,...",
        help="outage limits to sweep [default: each scenario's own]",
    )
    p.add_argument(
        "--seeds",
        type=_seeds,
        metavar="N-M",
        help="seeds to sweep, e.g. 0-9 or 1,5,7 [default: each scenario's own]",
    )
    p.add_argument("--method", choices=list(PLANNERS), help="planner [default: tether plan's]")
    p.add_argument("--airframe", help="airframe for every run (ideal = the perfect flyer)")
    p.add_argument(
        "--workers",
        type=int,
        default=default_workers(),
        metavar="N",
        help="parallel worker processes [default: CPU count]",
    )
    p.add_argument(
        "--scheduler",
        metavar="ADDR",
        help="Dask scheduler address (tcp://host:8786), or 'local' for a local Dask "
        "cluster [default: a plain process pool]",
    )
    p.add_argument(
        "--out",
        type=Path,
        default=Path("out/sweep"),
        metavar="DIR",
        help="where sweep.csv and sweep.json go [default: out/sweep]",
    )
    p.add_argument(
        "--logs",
        action="store_true",
        help="also write each run's plan, summary, MCAP log and rerun recording",
    )
    p.add_argument("--json", action="store_true", help="print the rows as JSON")


def run(args: argparse.Namespace) -> int:
    for name in args.scenarios:  # bad files fail here, before any work starts
        library.load(name)
    jobs = expand(
        args.scenarios,
        args.max_disconnect_s or [None],
        args.seeds or [None],
        method=args.method,
        airframe=args.airframe,
        log_root=args.out / "runs" if args.logs else None,
    )
    with tqdm(total=len(jobs), desc="sweep", unit="run", file=sys.stderr, disable=None) as bar:
        rows = run_sweep(
            jobs,
            workers=args.workers,
            scheduler=args.scheduler,
            on_done=lambda k: bar.update(k - bar.n),
        )
    files = write_rows(rows, args.out)
    if args.json:
        print_json([r.__dict__ for r in rows])
    else:
        print(
            f"{'scenario':<22} {'tau_s':>6} {'seed':>5} {'plan':>5} {'planned_m':>10} "
            f"{'flown_out_s':>11} {'verdict':>8}"
        )
        for r in rows:
            tau = "-" if r.max_disconnect_s is None else f"{r.max_disconnect_s:g}"
            if r.error:
                print(f"{r.scenario:<22} {tau:>6} {r.seed!s:>5}  error: {r.error}")
                continue
            planned = "-" if r.planned_length_m is None else f"{r.planned_length_m:.0f}"
            flown = "-" if r.flown_longest_outage_s is None else f"{r.flown_longest_outage_s:.2f}"
            print(
                f"{r.scenario:<22} {tau:>6} {r.seed!s:>5} {'yes' if r.feasible else 'no':>5} "
                f"{planned:>10} {flown:>11} {r.verdict or '-':>8}"
            )
        print()
        for g in summarise(rows):
            tau = "-" if g["max_disconnect_s"] is None else f"{g['max_disconnect_s']:g} s"
            print(
                f"{g['scenario']} at {tau}: {g['runs']} runs, {g['feasible']} feasible plans, "
                f"{g['passed']} passed in flight"
            )
        print(f"wrote {files['csv']} and {files['json']}")
    errors = [r for r in rows if r.error]
    if errors:
        raise InputError(
            f"{len(errors)} of {len(rows)} runs had bad input; first: {errors[0].error}"
        )
    return 0
