"""Argument helpers shared by subcommands."""

from __future__ import annotations

import argparse
import dataclasses
import json
import math
import sys
from pathlib import Path
from typing import Any, get_args

from scenarios import library
from scenarios.errors import InputError, ScenarioError
from scenarios.fields import integer_of_digits
from scenarios.model import Scenario, Turbulence, check_station_names, seed_problem
from scenarios.wind import check_wind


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
    """argparse ``type=`` for a finite float (argparse's error line names ``option``: the
    message does not repeat it)."""

    def parse(text: str) -> float:
        try:
            if "_" in text:  # Python reads 1_0 as 10: not a number a user means
                raise ValueError(text)
            v = float(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"not a number: {text!r}") from None
        if not math.isfinite(v):
            raise argparse.ArgumentTypeError(f"must be finite, got {text!r}")
        return v

    parse.__name__ = option  # what argparse calls the type in its own messages

    return parse


def load_scenario(name_or_path: str) -> Scenario:
    """The scenario file or bundled scenario named, with the checks a scenario to plan or
    fly gets beyond the file's own (:func:`scenarios.model.check_station_names`)."""
    s = library.load(name_or_path)
    check_station_names(s)
    return s


def with_mission_overrides(scenario: Scenario, args: argparse.Namespace) -> Scenario:
    """Apply ``--max-disconnect-s`` / ``--min-reconnect-s`` if given (validated)."""
    sc = scenario
    for key in ("max_disconnect_s", "min_reconnect_s"):
        v = getattr(args, key, None)
        if v is not None:
            sc = override(sc, "mission", key, v)
    return sc


def override(scenario: Scenario, table: str, key: str, value: Any) -> Scenario:
    """``scenario`` with ``[table] key`` set from the command line option of that name
    (``--key-name``), checked like the file's value; a problem names the option."""
    try:
        if table == "mission":
            return scenario.with_mission(**{key: value})
        return scenario.with_changes(table, **{key: value})
    except ScenarioError as exc:
        if exc.key != f"{table}.{key}":
            raise
        raise InputError(f"--{key.replace('_', '-')}: {exc.problem}") from None


def check_output_file(option: str, path: Path) -> None:
    """One line naming ``option`` unless ``path`` can be written as a file: its folder must
    exist (nothing is created unasked), and what stands at its name, if anything, must be a
    regular file (not a folder, a device such as ``/dev/null``, a FIFO)."""
    parent = path.parent if str(path.parent) else Path(".")
    if path.is_dir():
        raise InputError(f"{option}: {path} is a folder, not a file")
    if path.exists() and not path.is_file():
        raise InputError(f"{option}: {path} is not a regular file (a device, a FIFO or a socket)")
    if not parent.is_dir():
        what = "is not a folder" if parent.exists() else "does not exist"
        raise InputError(f"{option}: cannot write {path}: the folder {parent} {what}")


#: What ``tether review`` and ``replay`` call the logs of other tools they can tell apart.
OTHER_LOGS = {
    "ulog": "a PX4 ULog",
    "dataflash": "an ArduPilot DataFlash log",
    "dataflash-text": "an ArduPilot DataFlash log (text)",
    "tlog": "a MAVLink telemetry log",
    "gpx": "a GPX track",
}


def check_run_log(path: str, then: str) -> None:
    """One line when the file at ``path`` is a flight log of another tool (ULog, DataFlash,
    tlog, GPX) rather than a Tether run's MCAP log: its format and ``then``, what reads it.
    Anything else (an MCAP, a file that cannot be read, a FIFO or a device, which opening
    could block on) is left to the MCAP reader."""
    if not Path(path).is_file():
        return
    try:
        with open(path, "rb") as f:
            head = f.read(64 * 1024)
    except OSError:
        return
    from telemetry.flightlogs import detect_format

    kind = OTHER_LOGS.get(detect_format(head) or "")
    if kind is not None:
        raise InputError(f"{path}: {kind}, not a Tether run's MCAP log: {then}")


def print_json(obj: Any) -> None:
    json.dump(obj, sys.stdout, indent=2, allow_nan=False)
    sys.stdout.write("\n")


def table(rows: list[tuple[str, str]]) -> str:
    """Two-column key/value table."""
    width = max((len(k) for k, _ in rows), default=0)
    return "\n".join(f"  {k.ljust(width)}  {v}" for k, v in rows)


def _wind(text: str) -> tuple[float, float]:
    try:
        e, n = (float(x) for x in text.split(","))
    except ValueError:
        raise argparse.ArgumentTypeError(
            f"expected EAST,NORTH in m/s (e.g. 3,-1.5), got {text!r}"
        ) from None
    if not (math.isfinite(e) and math.isfinite(n)):
        raise argparse.ArgumentTypeError(f"must be finite, got {text!r}")
    return e, n


def int_at_least(low: int, unit: str = "", high: int | None = None) -> Any:
    """argparse ``type=`` for an integer of at least ``low`` (and at most ``high``, if
    given; ``unit`` names what it counts in the message)."""

    def parse(text: str) -> int:
        try:
            if "_" in text:
                raise ValueError(text)
            v = int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"not an integer: {text!r}") from None
        if v < low or (high is not None and v > high):
            bound = f">= {low}" if high is None else f">= {low} and <= {high}"
            shown = v if len(text) < 30 else integer_of_digits(v)
            raise argparse.ArgumentTypeError(f"must be {bound}{unit}, got {shown}")
        return v

    return parse


def _seed(text: str) -> int:
    try:
        v = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"not an integer: {text!r}") from None
    problem = seed_problem(v)
    if problem:
        raise argparse.ArgumentTypeError(problem)
    return v


def add_flight_options(p: argparse.ArgumentParser) -> None:
    """Disturbance and seed options shared by ``fly`` and ``run``."""
    add_disturbance_options(p)
    p.add_argument("--seed", type=_seed, metavar="N", help="random seed [default: the scenario's]")


def add_disturbance_options(p: argparse.ArgumentParser) -> None:
    """Wind, turbulence and GNSS noise (``fly``, ``run``, ``sweep``)."""
    p.add_argument("--wind-mps", type=_wind, metavar="E,N", help="steady wind east,north (m/s)")
    p.add_argument(
        "--wind-error-mps",
        type=finite_float("--wind-error-mps"),
        metavar="E",
        help="the forecast's error: plan for any steady wind within E m/s of it",
    )
    p.add_argument("--turbulence", choices=get_args(Turbulence), help="JSBSim turbulence level")
    p.add_argument(
        "--gnss-sigma-m",
        type=finite_float("--gnss-sigma-m"),
        metavar="S",
        help="horizontal GNSS noise, 1 sigma (m)",
    )


def with_flight_overrides(scenario: Scenario, args: argparse.Namespace) -> Scenario:
    """Apply the mission and :func:`add_flight_options` overrides (each validated)."""
    sc = with_mission_overrides(scenario, args)
    if args.wind_mps is not None:
        sc = override(sc, "flight", "wind_mps", args.wind_mps)
    if getattr(args, "wind_error_mps", None) is not None:
        sc = override(sc, "flight", "wind_error_mps", args.wind_error_mps)
    if args.turbulence is not None:
        sc = sc.with_changes("flight", turbulence=args.turbulence)
    if args.gnss_sigma_m is not None:
        try:
            sc = sc.with_changes("gnss", sigma_h_m=args.gnss_sigma_m)
        except ScenarioError as exc:
            raise InputError(f"--gnss-sigma-m: {exc.problem}") from None
    if getattr(args, "coverage", None) is not None:
        sc = sc.with_changes("plan", coverage=args.coverage)
    if getattr(args, "seed", None) is not None:  # tether plan has no --seed
        sc = dataclasses.replace(sc, seed=args.seed)
    return sc


def warn_problem(command: str, path: str, problem: str) -> None:
    """The warning line ``tether COMMAND`` prints on stderr for a flight log read with a
    ``problem`` (cut short, damaged): what can be read is used, and the user is told."""
    if problem:
        print(f"tether {command}: warning: {path}: {problem}", file=sys.stderr)


def check_airframe_wind(s: Scenario, airframe: Any, where_wind: str, where_error: str) -> None:
    """:func:`scenarios.wind.check_wind` for scenario ``s`` flown by ``airframe`` (a
    :class:`flightsim.airframes.Airframe`: a fixed-wing holds ``V`` as its airspeed, a
    multirotor holds it over the ground up to its top airspeed); one line naming
    ``where_wind`` (and ``where_error`` with a forecast error) otherwise."""
    fixed_wing = airframe.kind == "fixed-wing"
    check_wind(
        s.uav.speed_mps,
        s.flight.wind_mps,
        s.flight.wind_error_mps,
        fixed_wing,
        None if fixed_wing else airframe.max_speed_mps,
        where_wind,
        where_error,
    )
