"""``tether scenario``: list the bundled scenarios, check a scenario file."""

from __future__ import annotations

import argparse
from typing import Any

from scenarios import library
from scenarios.coverage import coverage_disks, covered_fraction
from scenarios.errors import InputError
from tether.commands._common import check_airframe_wind, load_scenario, print_json, table

HELP = "list bundled scenarios, check a scenario file, or write one from cells or a log"


def add_arguments(p: argparse.ArgumentParser) -> None:
    sub = p.add_subparsers(dest="action", required=True, metavar="ACTION")
    sub.add_parser(
        "list", help="list the bundled scenarios", description="list the bundled scenarios"
    )
    chk = sub.add_parser(
        "check",
        help="validate a scenario and report its coverage",
        description="validate a scenario and report its coverage",
    )
    chk.add_argument("scenario", metavar="SCENARIO", help="a scenario file or bundled name")
    chk.add_argument("--json", action="store_true", help="print one JSON object")
    from tether.commands import scenario_real

    scenario_real.add_arguments(sub)


def check_airframe(s: Any) -> None:
    """The checks ``plan`` and ``run`` make of ``[uav] airframe`` beyond the file's own: a
    known airframe (or ``ideal``) that flies the scenario's ``V`` and makes way against the
    scenario's ``[flight] wind_mps`` (:func:`scenarios.wind.check_wind`, the rule ``plan``
    holds); one line otherwise."""
    from flightsim.airframes import get_airframe

    if s.uav.airframe == "ideal":  # tether.run.IDEAL_AIRFRAME, the perfect flyer
        return
    where = f"{s.source}: uav.airframe"
    airframe = get_airframe(s.uav.airframe, where)
    airframe.check_speed(s.uav.speed_mps, f"{s.source}: uav.speed_mps")
    check_airframe_wind(s, airframe, f"{s.source}: flight.wind_mps", "flight.wind_error_mps")


def run(args: argparse.Namespace) -> int:
    if args.action == "list":
        for name in library.bundled_names():
            s = library.load(name)
            print(f"{name:<24} {s.description}")
        return 0
    if args.action in ("from-cells", "around"):
        from tether.commands import scenario_real

        return (
            scenario_real.from_cells(args)
            if args.action == "from-cells"
            else scenario_real.around(args)
        )
    s = load_scenario(args.scenario)
    check_airframe(s)
    if s.plan.radio_map:  # the file plan and run read must be there
        from telemetry.radiomap import map_file

        path = map_file(s)
        if path is not None and not path.is_file():
            what = "no such file" if not path.exists() else "not a regular file"
            raise InputError(f"{s.source}: plan.radio_map: {path}: {what}")
    disks = coverage_disks(s)
    w, h = s.area.width_m, s.area.height_m
    stations: list[dict[str, Any]] = []
    for i, (st, (_, _, r)) in enumerate(zip(s.stations, disks, strict=True)):
        notes = []
        if not (0 <= st.x_m <= w and 0 <= st.y_m <= h):
            notes.append("outside the area")
        if r <= 0:
            notes.append("no coverage at the flight altitude")
        stations.append(
            {
                "index": i,
                "name": st.name or f"GBS{i + 1}",  # as telemetry.link.station_names names it
                "x_m": st.x_m,
                "y_m": st.y_m,
                "height_m": st.height_m,
                "coverage_radius_m": float(r),
                "notes": notes,
            }
        )
    frac = covered_fraction(disks, w, h)
    if args.json:
        print_json(
            {
                "scenario": s.name,
                "source": s.source,
                "valid": True,
                "covered_fraction": frac,
                "stations": stations,
            }
        )
        return 0
    print(f"{s.source}: valid scenario '{s.name}'")
    print(
        table(
            [
                ("area", f"{w:g} x {h:g} m"),
                ("altitude, speed", f"{s.uav.altitude_m:g} m, {s.uav.speed_mps:g} m/s"),
                ("outage limit", f"{s.mission.max_disconnect_s:g} s ({s.max_disconnect_m:g} m)"),
                ("stations", str(len(s.stations))),
                ("area covered", f"{100 * frac:.1f}%"),
            ]
        )
    )
    for row in stations:
        note = f"  ({'; '.join(row['notes'])})" if row["notes"] else ""
        print(
            f"  {row['name']:<10} at ({row['x_m']:8.1f}, {row['y_m']:8.1f}) m  "
            f"radius {row['coverage_radius_m']:6.1f} m{note}"
        )
    return 0
