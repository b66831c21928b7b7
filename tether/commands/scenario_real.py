"""``tether scenario from-cells`` and ``tether scenario around``: scenarios in latitude and
longitude from a cell export or around a flight log."""

from __future__ import annotations

import argparse
import math
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from scenarios.errors import InputError
from scenarios.model import MIN_SPEED_MPS, load_text
from scenarios.realworld import parse_box, read_cells, scenario_toml
from tether.commands._common import check_output_file, warn_problem
from tether.outputs import check_not_input

if TYPE_CHECKING:  # a log is read only by 'around'
    from telemetry.flightlogs import FlightLog

#: Metres in a degree of latitude (the margin of ``around`` only; conversions use pymap3d).
M_PER_DEG = 111_320.0


def add_arguments(sub: Any) -> None:
    cells = sub.add_parser(
        "from-cells",
        help="write a scenario whose stations are the cells of an OpenCellID/MLS export",
        description="write a scenario whose stations are the cell sites of an OpenCellID or "
        "Mozilla Location Service CSV export inside a latitude/longitude box. The export's "
        "'range' is a position uncertainty, not a coverage radius: coverage comes from the "
        "scenario's [link]",
    )
    cells.add_argument("cells", metavar="CELLS.csv", help="the cell export (CSV)")
    cells.add_argument("--box", required=True, metavar="S,W,N,E", help="the area (degrees)")
    cells.add_argument("--radio", metavar="LTE,NR", help="keep these radios only")
    cells.add_argument("--mcc", metavar="N,..", help="keep these mobile country codes only")
    cells.add_argument("--net", metavar="N,..", help="keep these network codes (MNC) only")
    cells.add_argument(
        "--height-m", type=float, default=30.0, help="antenna height above ground [default: 30]"
    )
    cells.add_argument("--name", help="the scenario's name [default: the file's stem]")
    cells.add_argument("--out", required=True, metavar="FILE.toml", help="the scenario to write")
    around = sub.add_parser(
        "around",
        help="write a scenario whose area covers a flight log's track",
        description="write a scenario whose area covers a flight log's track (start and "
        "finish its first and last fix, altitude and speed its median ones), for you to add "
        "stations to",
    )
    around.add_argument("log", metavar="LOG", help="a flight log (see tether review --help)")
    around.add_argument("--topic", metavar="TOPIC", help="the MCAP topic of fixes")
    around.add_argument(
        "--margin-m", type=float, default=200.0, help="margin around the track [default: 200]"
    )
    around.add_argument("--out", required=True, metavar="FILE.toml", help="the scenario to write")


def _ints(option: str, text: str | None) -> list[int]:
    if not text:
        return []
    try:
        return [int(v) for v in text.split(",")]
    except ValueError:
        raise InputError(f"{option}: expected integers separated by commas, got {text!r}") from None


def _write(path: Path, text: str) -> None:
    load_text(text, str(path))  # what is written reads back
    try:
        path.write_text(text, encoding="utf-8")
    except OSError as exc:
        raise InputError(f"--out: cannot write {path}: {exc.strerror or exc}") from None


def _distinct_names(
    stations: list[tuple[str, float, float, float]],
) -> list[tuple[str, float, float, float]]:
    """``stations`` with a repeated name (one cell at two sites of an export) followed by
    `` (2)``, `` (3)``...: a scenario's stations have distinct names."""
    seen: dict[str, int] = {}
    out = []
    for name, lat, lon, height in stations:
        seen[name] = seen.get(name, 0) + 1
        out.append((name if seen[name] == 1 else f"{name} ({seen[name]})", lat, lon, height))
    return out


def from_cells(args: argparse.Namespace) -> int:
    box = parse_box(args.box)
    out = Path(args.out)
    check_output_file("--out", out)
    check_not_input("--out", [out], [Path(args.cells)])
    if not (math.isfinite(args.height_m) and 0 <= args.height_m < 100_000):
        raise InputError(f"--height-m: must be >= 0 and < 100000, got {args.height_m:g}")
    radios = [r.strip() for r in args.radio.split(",")] if args.radio else []
    sites, rows = read_cells(
        args.cells, box, radios, _ints("--mcc", args.mcc), _ints("--net", args.net)
    )
    if not rows:
        raise InputError(f"{args.cells}: no cell rows (an OpenCellID or MLS export's columns)")
    if not sites:  # a scenario of no station: a box or a filter that missed
        asked = " and ".join(
            f"{o} {v}" for o, v in (("--radio", args.radio), ("--mcc", args.mcc),
                                   ("--net", args.net)) if v
        )  # fmt: skip
        raise InputError(
            f"--box: none of the {rows} cells of {args.cells} lies in {args.box}"
            + (f" with {asked}" if asked else "")
            + " (the box is south,west,north,east in degrees)"
        )
    s, w, n, e = box
    inset_lat, inset_lon = 0.05 * (n - s), 0.05 * (e - w)
    stations = [
        (site.cells[0] + (f" +{len(site.cells) - 1}" if len(site.cells) > 1 else ""),
         site.lat_deg, site.lon_deg, args.height_m)
        for site in sites
    ]  # fmt: skip
    stations = _distinct_names(stations)
    name = args.name or Path(args.cells).stem
    text = scenario_toml(
        name,
        f"{len(sites)} cell sites of {Path(args.cells).name} in {args.box}",
        box,
        (s + inset_lat, w + inset_lon),
        (n - inset_lat, e - inset_lon),
        stations=stations,
        comment=(
            f"Written by tether scenario from-cells from {Path(args.cells).name}: {len(sites)} "
            f"sites ({rows} rows read).\nThe export's 'range' is a position uncertainty, not a "
            "coverage radius: coverage is [link]'s.\nEdit [link], [uav] and the mission's "
            "start_deg/finish_deg to your flight."
        ),
    )
    _write(out, text)
    print(f"wrote {out}: {len(sites)} stations from {rows} rows")
    return 0


def around(args: argparse.Namespace) -> int:
    from telemetry.flightlogs import read_flight_log

    out = Path(args.out)
    check_output_file("--out", out)
    check_not_input("--out", [out], [Path(args.log)])
    if not (math.isfinite(args.margin_m) and 0 <= args.margin_m <= 100_000):
        raise InputError(f"--margin-m: must be >= 0 and <= 100000, got {args.margin_m:g}")
    log = read_flight_log(args.log, args.topic)
    warn_problem("scenario", log.path, log.problem)  # the box holds what could be read
    lat0, lat1, lon0, lon1 = log.box_deg
    dlat = args.margin_m / M_PER_DEG + 1e-6
    dlon = args.margin_m / (M_PER_DEG * max(0.01, math.cos(math.radians((lat0 + lat1) / 2)))) + 1e-6
    box = (max(-90.0, lat0 - dlat), max(-180.0, lon0 - dlon),
           min(90.0, lat1 + dlat), min(180.0, lon1 + dlon))  # fmt: skip
    ground = float(np.min(log.alt_m))
    height = max(1.0, float(np.median(log.alt_m - ground)))
    first = (float(log.lat_deg[0]), float(log.lon_deg[0]))
    moved = np.flatnonzero((log.lat_deg != first[0]) | (log.lon_deg != first[1]))
    if not len(moved):
        raise InputError(f"{log.path}: every fix is at the same point: no track to cover")
    last = int(moved[-1])
    finish = (float(log.lat_deg[last]), float(log.lon_deg[last]))
    speed = _median_speed(log)
    text = scenario_toml(
        f"around-{Path(args.log).stem}",
        f"the area around the track of {Path(args.log).name}",
        box,
        first,
        finish,
        origin_alt_m=ground,
        altitude_m=height,
        speed_mps=speed,
        start_time=_rfc3339(log.start_utc),
        comment=(
            f"Written by tether scenario around from {Path(args.log).name} ({log.format}, "
            f"{log.n} fixes over {log.span_s:.1f} s).\nThe ground (origin_alt_m) is the lowest "
            "fix's altitude. Add [[stations]] (lat_deg, lon_deg, height_m) and set [link]."
        ),
    )
    _write(out, text)
    print(
        f"wrote {out}: {box[2] - box[0]:.6f} x {box[3] - box[1]:.6f} degrees around {log.n} fixes"
    )
    return 0


def _median_speed(log: FlightLog) -> float:
    """The median ground speed between fixes (m/s), within the scenario's bounds."""
    from scenarios.geodesy import geodetic_to_enu_at

    if log.n < 2:
        return 1.0
    e, n, _ = geodetic_to_enu_at(
        (float(log.lat_deg[0]), float(log.lon_deg[0]), 0.0), log.lat_deg, log.lon_deg, log.alt_m
    )
    v = np.hypot(np.diff(e), np.diff(n)) / np.diff(log.t_s)
    return float(min(300.0, max(1.0, MIN_SPEED_MPS, float(np.median(v)))))


def _rfc3339(text: str | None) -> str | None:
    if text is None:
        return None
    return text[:19] + "Z"
