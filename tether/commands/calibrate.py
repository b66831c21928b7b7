"""``tether calibrate``: fly seeded flights; rewrite the table of ``flyable``'s margins."""

from __future__ import annotations

import argparse
import json
import sys
import time
from collections.abc import Callable, Iterable
from pathlib import Path

from flightsim.calibration import TABLE_PATH
from tether.atomic import write_atomic
from tether.commands._common import check_output_file, int_at_least
from tether.prestart import cpus
from tether.studies.calibrate import SPEEDS, TURBULENCE, calibrate

HELP = "fly seeded flights on random maps and rewrite flyable's calibration table"


def _names(option: str, known: Iterable[str]) -> Callable[[str], list[str]]:
    """An argparse type: comma-separated names from ``known``."""
    choices = list(known)

    def parse(text: str) -> list[str]:
        names = [n.strip() for n in text.split(",")]
        for name in names:
            if name not in choices:
                raise argparse.ArgumentTypeError(
                    f"unknown {option} {name!r} (choose from {', '.join(choices)})"
                )
        return names

    return parse


def add_arguments(p: argparse.ArgumentParser) -> None:
    count = int_at_least(1)
    p.add_argument("--maps", type=count, default=8, help="random maps per airframe and level")
    p.add_argument("--flights", type=count, default=5, help="seeded flights per map")
    p.add_argument(
        "--workers",
        type=count,
        default=cpus(),
        help="processes (the sweeps' pool) [default: the CPUs this process may use]",
    )
    p.add_argument(
        "--airframes",
        type=_names("airframe", SPEEDS),
        default=list(SPEEDS),
        help=f"comma-separated [default: {','.join(SPEEDS)}]",
    )
    p.add_argument(
        "--turbulence",
        type=_names("level", TURBULENCE),
        default=list(TURBULENCE),
        help=f"comma-separated [default: {','.join(TURBULENCE)}]",
    )
    p.add_argument("--out", default=str(TABLE_PATH), help=f"[default: {TABLE_PATH}]")


def run(args: argparse.Namespace) -> int:
    from tether.commands._bars import FlightsBar

    out = Path(args.out)
    check_output_file("--out", out)  # before the flights, not after
    t0 = time.perf_counter()
    bar: FlightsBar | None = None

    def progress(done: int, total: int, passed: int) -> None:
        nonlocal bar
        if bar is None:
            bar = FlightsBar(total, "calibrate")
        bar.set(done, passed)
        if bar.bar is None and (done == total or done % 10 == 0):  # not a terminal: lines
            elapsed = time.perf_counter() - t0
            print(
                f"calibrate: {done}/{total} flights, {FlightsBar.postfix(done, passed)}, "
                f"{elapsed:.0f} s",
                file=sys.stderr,
            )

    try:
        tab = calibrate(
            args.airframes, args.turbulence, args.maps, args.flights, args.workers, progress
        )
    finally:
        if bar is not None:
            bar.close()
    write_atomic(out, json.dumps(tab, indent=1, allow_nan=False) + "\n")
    print(f"wrote {out}")
    return 0
