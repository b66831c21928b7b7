"""``tether reproduce``: the paper's experiments, its claims checked, in one command."""

from __future__ import annotations

import argparse
import os
import re
import sys
from pathlib import Path

from scenarios.errors import InputError
from tether.commands._common import int_at_least
from tether.outputs import make_folder, output_lock
from tether.studies.reproduce import Setup, claims_table, reproduce
from tether.sweep.pool import cpu_count
from tether.sweep.runner import SweepSpec

HELP = "rerun the paper's experiments on Map 1 and Map 2; write DIR/report.md with its claims"


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument(
        "--out",
        type=Path,
        metavar="DIR",
        help="where report.md, the figures and the sweeps go "
        "[default: out/reproduce, or out/reproduce-quick with --quick]",
    )
    p.add_argument(
        "--quick",
        action="store_true",
        help="fewer flights (3 seeds, 2 limits): under a minute; the claims are the same",
    )
    p.add_argument(
        "--workers",
        type=int_at_least(1),
        default=cpu_count(),
        metavar="N",
        help="worker processes [default: the CPUs this process may use]",
    )
    p.add_argument("--scheduler", metavar="ADDR", help="a Dask scheduler, as for tether sweep")


#: What ``--scheduler`` may be: ``local``, or a Dask address (``tcp://host:8786``,
#: ``host:8786``).
SCHEDULER = re.compile(r"local|[a-z][a-z0-9+]*://[^\s/]+|[^\s/:]+:\d+")


def check_scheduler(addr: str | None) -> None:
    """One line unless ``addr`` (``--scheduler``) is ``None``, ``local`` or a Dask address
    and Dask is installed: checked before anything is printed or made."""
    if addr is None:
        return
    if not SCHEDULER.fullmatch(addr):
        raise InputError(
            f"--scheduler: {addr!r} is not a Dask scheduler address (tcp://host:8786) or 'local'"
        )
    import importlib.util

    if importlib.util.find_spec("distributed") is None:
        raise InputError("--scheduler: Dask is not installed (pip install 'tether[dask]')")


def check_out(out: Path) -> None:
    """One line unless ``out`` can hold the report: an existing folder must be writable, and
    nothing but a folder may stand there."""
    if out.exists() and not out.is_dir():
        raise InputError(f"--out: {out} exists and is not a folder")
    if out.is_dir() and not os.access(out, os.W_OK | os.X_OK):
        raise InputError(f"--out: cannot write in {out}: permission denied")


def run(args: argparse.Namespace) -> int:
    setup = Setup.quick() if args.quick else Setup.full()
    out = args.out or Path("out/reproduce-quick" if args.quick else "out/reproduce")
    check_scheduler(args.scheduler)  # bad input first: the error line stands alone
    check_out(out)

    def announce(name: str, spec: SweepSpec) -> None:
        print(f"tether reproduce: {name}: {spec.size} tasks", file=sys.stderr)

    make_folder(out)
    try:
        with output_lock(out):  # a run, sweep or reproduce writing there keeps this one out
            result = reproduce(
                out, setup, workers=args.workers, scheduler=args.scheduler, on_sweep=announce
            )
    except OSError as exc:  # the folder made read-only on the way, a full disk
        where = exc.filename or out
        raise InputError(f"--out: cannot write {where}: {exc.strerror or exc}") from None
    print("\n".join(claims_table(result.claims)))
    held = sum(c.held for c in result.claims)
    print(
        f"\n{held} of {len(result.claims)} claims held; wrote {result.report} "
        f"({result.wall_s:.0f} s)"
    )
    return 0
