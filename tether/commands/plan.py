"""``tether plan``: the shortest path under the outage limit."""

from __future__ import annotations

import argparse
import math
import sys
from collections.abc import Mapping
from pathlib import Path
from typing import Any, cast

from flightsim.mission_export import FORMATS, SUFFIXES, ExportFormat, export_text
from planning import PLANNERS, PlanOptions, plan
from planning.api import DEFAULT_METHOD
from planning.flyable import FlyableOptions
from planning.records import Plan
from scenarios.errors import InputError
from scenarios.model import Scenario
from tether import exits
from tether.atomic import write_atomic
from tether.commands._common import (
    add_disturbance_options,
    add_scenario_argument,
    finite_float,
    load_scenario,
    table,
    warn_problem,
    with_flight_overrides,
)
from tether.options import with_flight
from tether.outputs import check_not_input

HELP = "plan the shortest path that keeps every outage within the limit"


def add_plan_options(p: argparse.ArgumentParser) -> None:
    p.add_argument(
        "--coverage",
        choices=("auto", "disks", "radio-map"),
        help="plan on the stations' disks or on the scenario's radio map [default: [plan] "
        "coverage, auto: the map for a 3GPP link model or a [plan] radio_map file, else the "
        "disks]",
    )
    """Options shared by every command that plans (plan, fly, run)."""
    p.add_argument(
        "--method",
        choices=list(PLANNERS),
        default=DEFAULT_METHOD,
        help=f"planner [default: {DEFAULT_METHOD}]",
    )
    p.add_argument(
        "--max-disconnect-s",
        type=finite_float("--max-disconnect-s"),
        metavar="T",
        help="outage limit tau_max (s), overriding the scenario",
    )
    p.add_argument(
        "--min-reconnect-s",
        type=finite_float("--min-reconnect-s"),
        metavar="T",
        help="tau_min (s): least connected time after an outage, overriding the scenario",
    )
    p.add_argument(
        "--cell-m",
        type=finite_float("--cell-m"),
        metavar="C",
        help="grid spacing of the grid methods (m) [default: V x 1 s]",
    )
    p.add_argument(
        "--neighbor-range",
        type=int,
        default=3,
        metavar="N",
        help="grid neighbour range n_r in cells [default: 3]",
    )
    p.add_argument(
        "--samples-per-circle",
        type=int,
        metavar="M",
        help="exact: samples on each coverage circle in its graph "
        "[default: 16 per circle; with tau_min 2000 / circles, within 16-32 per circle]",
    )
    p.add_argument(
        "--no-polish",
        action="store_true",
        help="exact: return the graph path without sliding its bends",
    )
    d = FlyableOptions()  # defaults shown in --help
    p.add_argument(
        "--turn-radius-m",
        type=finite_float("--turn-radius-m"),
        metavar="R",
        help="flyable: corner radius (m) [default: what the airframe's guidance flies at V]",
    )
    p.add_argument(
        "--margin-m",
        type=finite_float("--margin-m"),
        metavar="M",
        help="flyable: full lateral margin inside every disk (m) [default: the airframe's "
        "calibration at the scenario's turbulence]",
    )
    p.add_argument(
        "--margin-db",
        type=finite_float("--margin-db"),
        metavar="DB",
        help="flyable: full SNR margin (dB), one for every station: disks at S_min + DB "
        "[default: 0 for free space; for a 3GPP model, per station, the margin that keeps "
        "its disk where the link holds with 95%% probability]",
    )
    p.add_argument(
        "--reserve-s",
        type=finite_float("--reserve-s"),
        metavar="T",
        help="flyable: full time reserve per outage (s) [default: the calibration's at the limit]",
    )
    p.add_argument(
        "--min-contact-s",
        type=finite_float("--min-contact-s"),
        default=d.min_contact_s,
        metavar="T",
        help=f"flyable: least time in coverage between outages (s) [default: {d.min_contact_s:g}]",
    )


def plan_options_from_args(args: argparse.Namespace) -> PlanOptions:
    """The :class:`PlanOptions` of the options :func:`add_plan_options` added (the flyable
    turn radius and margins stay unset unless given: the airframe and its calibration fill
    them, see ``tether.options.with_flight``)."""
    return PlanOptions(
        cell_m=args.cell_m,
        neighbor_range=args.neighbor_range,
        samples_per_circle=args.samples_per_circle,
        polish=not args.no_polish,
        flyable=FlyableOptions(
            turn_radius_m=args.turn_radius_m,
            margin_m=args.margin_m,
            margin_db=args.margin_db,
            reserve_s=args.reserve_s,
            min_contact_s=args.min_contact_s,
        ),
    )


def add_arguments(p: argparse.ArgumentParser) -> None:
    add_scenario_argument(p)
    add_plan_options(p)
    # the forecast the plan budgets for (wind: the time rule; turbulence, GNSS: flyable's
    # calibrated margins), as run and fly take them
    add_disturbance_options(p)
    p.add_argument(
        "--from-log",
        metavar="LOG",
        help="start and finish at a flight log's first and last fix (see tether review)",
    )
    p.add_argument("--json", action="store_true", help="print one JSON object (= --format json)")
    p.add_argument(
        "--format",
        choices=FORMATS,
        help="write the plan as json (the --json object), geojson (path, start, finish, "
        "stations), qgc (a QGroundControl .plan mission for PX4/ArduPilot) or kml "
        "[default: a table; json with --json; from the suffix of --out]",
    )
    p.add_argument(
        "--out",
        metavar="FILE",
        help="write the --format output to FILE instead of stdout (and print the table)",
    )


def plan_from_args(args: argparse.Namespace) -> tuple[Scenario, Plan]:
    scenario = with_flight_overrides(load_scenario(args.scenario), args)
    if getattr(args, "from_log", None):  # the flight log's first and last fix: the mission
        from telemetry.flightlogs import read_flight_log
        from telemetry.flightlogs.review import mission_from_log

        log = read_flight_log(args.from_log)
        warn_problem("plan", log.path, log.problem)  # its last fix is the finish
        scenario = mission_from_log(scenario, log)
    where = f"{scenario.source}: uav.airframe"
    options = with_flight(plan_options_from_args(args), scenario, where=where)
    from tether.coverage import planning_map

    return scenario, plan(scenario, args.method, options, radio_map=planning_map(scenario))


def human(p: Plan) -> str:
    rows = [("scenario", p.scenario), ("method", p.method)]
    d_max = p.max_disconnect_s * p.speed_mps
    limit = f"{p.max_disconnect_s:g} s ({d_max:.0f} m at {p.speed_mps:g} m/s)"
    rows.append(("outage limit", limit))
    if p.min_reconnect_s > 0:
        rows.append(("min reconnect", f"{p.min_reconnect_s:g} s"))
    rows.append(("feasible", "yes" if p.feasible else "NO"))
    rmap = p.stats.get("radio_map")
    if isinstance(rmap, Mapping):
        q = p.stats.get("coverage_confidence", rmap.get("coverage_confidence"))
        rows.append(
            (
                "coverage",
                f"radio map {rmap.get('source')} ({rmap.get('cell_m'):g} m cells), "
                f"covered where p_up >= {q:g}",
            )
        )
    if p.check is not None:
        rows += [
            ("length", f"{p.check.length_m:.1f} m"),
            ("flight time", _flight_time(p)),
            ("waypoints", str(len(p.waypoints_m))),
            ("outages", str(len(p.check.outages))),
            (
                "longest outage",
                f"{p.check.longest_outage_m:.1f} m ({p.longest_outage_s or 0.0:.2f} s)",
            ),
            (
                "V is",
                ("airspeed" if p.airspeed_hold else "ground speed")
                + (
                    f" (within {p.max_airspeed_mps:g} m/s of airspeed)"
                    if p.max_airspeed_mps is not None
                    else ""
                )
                + (f", wind {p.wind_mps[0]:g},{p.wind_mps[1]:g} m/s" if any(p.wind_mps) else ""),
            ),
        ]
        if p.check.grazing_m:
            rows.append(("grazing contacts", str(len(p.check.grazing_m))))
    # the smallest limit in the forecast wind, and in still air beside it when they differ
    windy = (
        p.min_feasible_disconnect_still_s is not None
        and p.min_feasible_disconnect_still_s != p.min_feasible_disconnect_s
    )
    still = " in the wind" if windy else ""
    if p.min_feasible_disconnect_s is not None:
        rows.append(("smallest feasible limit", f"{p.min_feasible_disconnect_s:.3f} s{still}"))
    if windy:
        rows.append(("... in still air", f"{p.min_feasible_disconnect_still_s:.3f} s"))
    if p.method == "flyable" and "margin_scale" in p.stats:
        st = p.stats
        rows.append(
            (
                "margins kept",
                f"{st['margin_scale']:.0%}: {st['margin_m']:.1f} m, {_db(st)}, "
                f"{st['reserve_s']:.2f} s ({st['margins_from']})"
                + (
                    f"; {st['margin_scale_refused']:.0%} admits none"
                    if st.get("margin_scale_refused") is not None
                    else ""
                ),
            )
        )
        if "predicted_pass_probability" in st:
            rows.append(("predicted pass", f"{st['predicted_pass_probability']:.1%}"))
    for key in ("sweeps", "iteration_bound_X", "labels"):
        if key in p.stats:
            v = p.stats[key]
            rows.append((key, f"{v:.2f}" if isinstance(v, float) else str(v)))
    rows.append(("plan time", f"{p.plan_time_s * 1000:.1f} ms"))
    out = table(rows)
    if not p.feasible:
        line = p.reason or "no feasible path"
        if p.min_feasible_disconnect_s is not None:
            line += f"; the smallest feasible limit{still} is {p.min_feasible_disconnect_s:.3f} s"
        out += "\n" + f"infeasible: {line}"
    return out


def _db(st: Mapping[str, Any]) -> str:
    """The dB margin kept: one number, or the stations' range."""
    if st.get("station_margin_db") is None:
        return f"{st['margin_db']:.1f} dB" + (
            " (cut: it lengthens the path)" if st.get("db_capped_by_length") else ""
        )
    lo, hi = f"{st['margin_db_min']:.1f}", f"{st['margin_db']:.1f}"
    text = f"{hi} dB at every station" if lo == hi else f"{lo}-{hi} dB by station"
    if st.get("db_capped_by_length"):
        text += f" (cut to {st['db_fraction']:.0%} of theirs: the full ones lengthen the path)"
    return text


def _flight_time(p: Plan) -> str:
    """The path's duration under the plan's time rule (in the wind, for a fixed-wing)."""
    t = p.timing.duration_s if p.timing is not None else p.length_m / p.speed_mps  # type: ignore[operator]
    return f"{t:.1f} s" if math.isfinite(t) else "cannot be flown in this wind"


def export_format(args: argparse.Namespace) -> ExportFormat | None:
    """The format asked for: ``--format``, else json for ``--json``, else the suffix of
    ``--out`` (one line for a suffix of no format); ``None``: the table only."""
    if args.json and args.format not in (None, "json"):
        raise InputError(f"--json and --format {args.format}: choose one")
    if args.format is not None:
        return cast(ExportFormat, args.format)
    if args.json:
        return "json"
    if args.out is not None:
        suffix = Path(args.out).suffix
        if suffix.lower() not in SUFFIXES:
            raise InputError(
                f"--out: {args.out}: {f'the suffix {suffix!r}' if suffix else 'no suffix'} "
                f"names no format: end it in {', '.join(SUFFIXES)} or give --format"
            )
        return SUFFIXES[suffix.lower()]
    return None


def run(args: argparse.Namespace) -> int:
    fmt = export_format(args)
    if args.out is not None:
        inputs = [Path(args.scenario)] + ([Path(args.from_log)] if args.from_log else [])
        check_not_input("--out", [Path(args.out)], inputs)
    scenario, p = plan_from_args(args)
    if fmt is None:
        print(human(p))
    else:
        text = export_text(fmt, scenario, p)
        if args.out is None:
            sys.stdout.write(text)
        else:
            write_atomic(Path(args.out), text)
            print(human(p))
    return 0 if p.feasible else exits.INFEASIBLE
