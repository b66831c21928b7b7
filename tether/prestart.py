"""The pool's fork server started as the command line is read, before the command's imports.

``tether run --verify N --workers W`` (``N``, ``W`` > 1) and ``tether calibrate`` fly their
seeds in processes forked from a server warmed for flights (:mod:`tether.sweep.warm_flight`:
JSBSim, numba and the flight's kernels, about 1 s of CPU). Nothing can fly before the plan,
and the plan comes after the command's own imports (numpy, numba, the planners), so the server
is started here, from a glance at the arguments (:func:`pool_wanted`, without importing
them), and warms on the second core while this process imports and plans.

A glance that is wrong costs a server started for nothing (it ends with the command), or one
started later by the command itself (``tether.sweep.pool.prestart``).
"""

from __future__ import annotations

import argparse
import os
import typing
from collections.abc import Sequence

#: What the fork server imports for seeded flights (``--verify``, calibration)
FLIGHT_PRELOAD = ("tether.sweep.warm_flight",)


def cpus() -> int:
    """The CPUs this process may use."""
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except AttributeError:  # not on Linux
        return max(1, os.cpu_count() or 1)


class _Quiet(argparse.ArgumentParser):
    """A parser that prints nothing: what it cannot read raises ``ValueError``."""

    def error(self, message: str) -> typing.NoReturn:
        raise ValueError(message)


def pool_wanted(argv: Sequence[str]) -> bool:
    """Whether ``argv`` (after ``tether``) reads as ``run ... --verify N --workers W`` with
    ``N`` and ``W`` (default: :func:`cpus`) above 1, or as ``calibrate`` on ``W`` above 1
    (its maps and flights are always several); anything unreadable, and ``--help``, is
    ``False`` (the command's own parser then says what is wrong)."""
    if not argv or argv[0] not in ("run", "calibrate") or {"-h", "--help"} & set(argv):
        return False
    ap = _Quiet(add_help=False, allow_abbrev=False)
    ap.add_argument("--verify", type=int, default=0)
    ap.add_argument("--workers", type=int, default=cpus())
    try:
        known, _ = ap.parse_known_args(list(argv[1:]))
    except (SystemExit, ValueError):  # a value that is no number: the parser says so
        return False
    several = argv[0] == "calibrate" or known.verify > 1
    return bool(several and known.workers > 1)


def start_flight_server(preload: Sequence[str] = FLIGHT_PRELOAD) -> None:
    """Start the fork server the pool will use, warming with ``preload``, now."""
    import multiprocessing
    from multiprocessing import forkserver

    multiprocessing.get_context("forkserver").set_forkserver_preload(list(preload))
    forkserver.ensure_running()


def early(argv: Sequence[str]) -> None:
    """:func:`start_flight_server` if ``argv`` wants the pool; never an error (the command
    then starts the server itself)."""
    if pool_wanted(argv):
        try:
            start_flight_server()
        except Exception:  # the command starts it later, or says why not
            return
