"""Argument helpers shared by subcommands."""

from __future__ import annotations

import argparse
import json
import math
import sys
from typing import Any

from scenarios import library
from scenarios.errors import InputError
from scenarios.model import Scenario


def add_scenario_argument(p: argparse.ArgumentParser, optional: bool = False) -> None:
    kw: dict[str, Any] = {"nargs": "?", "default": "paper/map2"} if optional else {}
    p.add_argument(
        "scenario",
        metavar="SCENARIO",
        help="a scenario file, or a bundled name such as paper/map2 (tether scenario list)"
        + (" [default: paper/map2]" if optional else ""),
        **kw,
    )


def finite_float(option: str) -> Any:
    """argparse ``type=`` for a finite float; the error names the option."""

    def parse(text: str) -> float:
        try:
            v = float(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"{option}: not a number: {text!r}") from None
        if not math.isfinite(v):
            raise argparse.ArgumentTypeError(f"{option}: must be finite, got {text!r}")
        return v

    return parse


def load_scenario(name_or_path: str) -> Scenario:
    return library.load(name_or_path)


def with_mission_overrides(scenario: Scenario, args: argparse.Namespace) -> Scenario:
    """Apply ``--max-disconnect-s`` / ``--min-reconnect-s`` if given (validated)."""
    changes = {}
    for opt, key in (
        ("max_disconnect_s", "max_disconnect_s"),
        ("min_reconnect_s", "min_reconnect_s"),
    ):
        v = getattr(args, opt, None)
        if v is not None:
            if v < 0:
                raise InputError(f"--{opt.replace('_', '-')}: must be >= 0, got {v:g}")
            changes[key] = v
    return scenario.with_mission(**changes) if changes else scenario


def print_json(obj: Any) -> None:
    json.dump(obj, sys.stdout, indent=2, allow_nan=False)
    sys.stdout.write("\n")


def table(rows: list[tuple[str, str]]) -> str:
    """Two-column key/value table."""
    width = max((len(k) for k, _ in rows), default=0)
    return "\n".join(f"  {k.ljust(width)}  {v}" for k, v in rows)
