"""``tether airframes``: the airframes a flight can use, with speed range and turn radius."""

from __future__ import annotations

import argparse
import math

from tether.commands._common import finite_float, load_scenario, print_json

HELP = "list the airframes (speed range, turn radius at V)"


def add_arguments(p: argparse.ArgumentParser) -> None:
    g = p.add_mutually_exclusive_group()
    g.add_argument(
        "--speed-mps",
        type=finite_float("--speed-mps"),
        metavar="V",
        help="speed for the turn radius (m/s) [default: 50, the paper's V]",
    )
    g.add_argument("--scenario", metavar="SCENARIO", help="take V from this scenario")
    p.add_argument("--json", action="store_true", help="print a JSON array")


def run(args: argparse.Namespace) -> int:
    from flightsim.airframes import AIRFRAMES
    from flightsim.pilots import planned_turn_radius_m
    from scenarios.errors import InputError

    if args.scenario is not None:
        v = load_scenario(args.scenario).uav.speed_mps
    else:
        v = 50.0 if args.speed_mps is None else args.speed_mps
    if not v > 0:
        raise InputError(f"--speed-mps: must be > 0, got {v:g}")
    rows = []
    for a in AIRFRAMES.values():
        flies = a.min_speed_mps <= v <= a.max_speed_mps
        planned = planned_turn_radius_m(a, v) if a.kind == "fixed-wing" else 0.0
        rows.append(
            {
                "name": a.name,
                "kind": a.kind,
                "model": a.model,
                "min_speed_mps": a.min_speed_mps,
                "max_speed_mps": a.max_speed_mps,
                "limit_deg": math.degrees(a.bank_limit_rad),
                "speed_mps": v,
                "flies_at_speed": flies,
                "turn_radius_m": a.turn_radius_m(v) if flies else None,
                "planned_turn_radius_m": planned if flies else None,
                "description": a.description,
            }
        )
    if args.json:
        print_json(rows)
        return 0
    turn = f"turn r @ {v:g} m/s"
    head = (
        f"{'name':<7} {'kind':<11} {'speed range':>14} {'limit':>11} {turn:>17} "
        f"{'flown r':>8}  description"
    )
    print(head)
    for r in rows:
        lim = ("bank " if r["kind"] == "fixed-wing" else "tilt ") + f"{r['limit_deg']:.0f} deg"
        if r["turn_radius_m"] is None:
            rad, flown = "cannot fly V", "-"
        else:
            rad = f"{r['turn_radius_m']:.0f} m"
            flown = f"{r['planned_turn_radius_m']:.0f} m" if r["kind"] == "fixed-wing" else "0 m"
        rng = f"{r['min_speed_mps']:g}-{r['max_speed_mps']:g} m/s"
        print(
            f"{r['name']:<7} {r['kind']:<11} {rng:>14} {lim:>11} {rad:>17} {flown:>8}  "
            f"{r['description']}"
        )
    print(
        "turn r: the tightest level turn, V^2 / (g tan bank) for a fixed-wing, V^2 / a (its "
        "corner acceleration budget) for a multirotor.\nflown r: the radius guidance plans "
        "its corners for (80% of the bank limit); a multirotor slows and turns on the spot."
    )
    return 0
