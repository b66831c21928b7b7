"""``tether radiomap``: the scenario's radio map, written to a file, with its coverage."""

from __future__ import annotations

import argparse
import math
from pathlib import Path
from typing import Any

from tether.commands._common import (
    add_scenario_argument,
    check_output_file,
    finite_float,
    load_scenario,
    print_json,
    table,
)

HELP = "the radio map (p_up at the flight altitude): write it, print its coverage and gaps"

#: What ``--out`` may end with.
OUT_SUFFIXES = (".tif", ".tiff", ".png", ".npy", ".npz")
#: Most cells ``--cell-m`` may ask for over the area.
MAX_CELLS = 50_000_000


def add_arguments(p: argparse.ArgumentParser) -> None:
    add_scenario_argument(p)
    p.add_argument(
        "--out",
        metavar="FILE",
        type=Path,
        help="write the map: .tif (GeoTIFF in the local frame), .png (a picture with the "
        "stations, start, finish and a colour bar), .npy (with a .json grid sidecar) or .npz",
    )
    p.add_argument(
        "--cell-m",
        type=finite_float("--cell-m"),
        metavar="M",
        help="cell size of the computed map (m) [default: [plan] radio_map_cell_m, else 10]",
    )
    p.add_argument(
        "--confidence",
        type=finite_float("--confidence"),
        metavar="Q",
        help="covered where p_up >= Q [default: [plan] coverage_confidence, 0.95]",
    )
    p.add_argument(
        "--level",
        choices=("auto", "qout", "qin"),
        default="auto",
        help="the quality counted as up under outage = modem: Qin = S_min + qin_margin_db "
        "(auto) or Qout = S_min; threshold outages use S_min [default: auto]",
    )
    p.add_argument(
        "--model",
        action="store_true",
        help="compute the map from [link] even where [plan] radio_map names a file",
    )
    p.add_argument("--json", action="store_true", help="print the statistics as JSON")


def _check(args: argparse.Namespace, scenario: Any) -> None:
    from scenarios.errors import InputError

    q = args.confidence
    if q is not None and not 0.0 < q <= 1.0:
        raise InputError(f"--confidence: must be > 0 and <= 1, got {q:g}")
    c = args.cell_m
    if c is not None:
        if not c > 0.0:
            raise InputError(f"--cell-m: must be > 0, got {c:g}")
        cells = math.ceil(scenario.area.width_m / c) * math.ceil(scenario.area.height_m / c)
        if cells > MAX_CELLS:
            raise InputError(
                f"--cell-m: {c:g} m makes {cells:,} cells over the area, at most {MAX_CELLS:,}"
            )
        if scenario.plan.radio_map and not args.model:
            raise InputError(
                f"--cell-m: the map is the file {scenario.plan.radio_map!r} ([plan] radio_map); "
                "add --model to compute one"
            )
    if args.out is not None:
        if args.out.suffix.lower() not in OUT_SUFFIXES:
            raise InputError(f"--out: {args.out} must end with one of {', '.join(OUT_SUFFIXES)}")
        check_output_file("--out", args.out)
        from telemetry.radiomap import map_file
        from tether.outputs import check_not_input

        the_map = map_file(scenario)  # the file [plan] radio_map names: an input too
        check_not_input("--out", [args.out], [Path(scenario.source), *filter(None, [the_map])])


def run(args: argparse.Namespace) -> int:
    from telemetry.radiomap import coverage_stats, map_file, radio_map_for, threshold_db

    sc = load_scenario(args.scenario)
    _check(args, sc)
    q = sc.plan.coverage_confidence if args.confidence is None else args.confidence
    from tether.coverage import map_file_errors

    with map_file_errors(sc):
        rmap = radio_map_for(sc, args.cell_m, level=args.level, use_file=not args.model)
    stats = coverage_stats(rmap, q, sc.mission.start_m, sc.mission.finish_m)
    if args.out is not None:
        _write(args.out, sc, rmap, q)
    v = sc.uav.speed_mps
    file = None if args.model else map_file(sc)
    info: dict[str, Any] = {
        "scenario": sc.name,
        "source": str(file) if file is not None else rmap.source,
        "threshold_db": threshold_db(sc.link, args.level),
        "cell_m": rmap.cell_m,
        "shape": list(rmap.shape),
        "confidence": q,
        "covered_fraction": stats.covered_fraction,
        "gap_count": stats.gap_count,
        "largest_gaps": [
            {
                "area_m2": g.area_m2,
                "bbox_m": list(g.bbox_m),
                "cells": g.cells,
                "depth_m": g.depth_m if math.isfinite(g.depth_m) else None,  # None: no coverage
            }
            for g in stats.gaps
        ],
        "line_m": stats.line_m,
        "line_uncovered_m": stats.line_uncovered_m,
        "line_longest_gap_m": stats.line_longest_gap_m,
        "line_longest_gap_s": stats.line_longest_gap_m / v,
        "max_disconnect_s": sc.mission.max_disconnect_s,
        "out": None if args.out is None else str(args.out),
    }
    if args.json:
        print_json(info)
        return 0
    rows = [
        ("map", f"{info['source']} ({rmap.shape[1]} x {rmap.shape[0]} cells of {rmap.cell_m:g} m)"),
        ("up means", f"quality >= {info['threshold_db']:.2f} dB"),
        ("covered", f"{stats.covered_fraction:.1%} of the area at p_up >= {q:g}"),
        (
            "regions",
            f"{stats.island_count} covered (8-connected cells), {stats.gap_count} uncovered"
            " (4-connected)",
        ),
    ]
    for i, g in enumerate(stats.gaps, start=1):
        x0, y0, x1, y1 = g.bbox_m
        deep = (
            f"{g.depth_m:.0f} m from coverage at its deepest"
            if math.isfinite(g.depth_m)
            else "no coverage anywhere"
        )
        rows.append(
            (
                f"  gap {i}",
                f"{g.area_m2 / 1e6:.3f} km2, east {x0:.0f}-{x1:.0f} m, north {y0:.0f}-{y1:.0f} m, "
                + deep,
            )
        )
    rows.append(
        (
            "start-finish line",
            f"{stats.line_m:.0f} m, {stats.line_uncovered_m:.0f} m uncovered, longest gap "
            f"{stats.line_longest_gap_m:.0f} m = {stats.line_longest_gap_m / v:.1f} s at "
            f"{v:g} m/s (tau_max {sc.mission.max_disconnect_s:g} s)",
        )
    )
    if args.out is not None:
        rows.append(("written", str(args.out)))
    print(table(rows))
    return 0


def _write(path: Path, sc: Any, rmap: Any, q: float) -> None:
    from scenarios.errors import InputError

    if path.suffix.lower() == ".png":
        from telemetry.plot import save_radio_map_plot

        save_radio_map_plot(sc, rmap, q, path)
        return
    from scenarios.raster_files import write_radio_map

    try:
        write_radio_map(path, rmap, sc.area)
    except OSError as exc:
        raise InputError(f"--out: cannot write {path}: {exc}") from None
