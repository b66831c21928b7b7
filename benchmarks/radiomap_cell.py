"""How much the planners' answers move when the radio map's cell is halved (issue 22).

For the bundled 3GPP examples and a few seeded random 3GPP maps: ``exact``'s smallest
feasible limit (``min_feasible_disconnect_s``, at the scenario's own limit) and its path length
at a limit that plans at every cell (1.25 x the largest of those smallest limits) on the map at
each cell size (``telemetry.radiomap.computed_map``), and their relative change from one cell
to the next finer one. The default cell (``telemetry.radiomap.DEFAULT_CELL_M``) is fine enough when
halving it moves both by under 1%.

``--regional`` measures instead where the automatic cell is coarser
(``telemetry.radiomap.default_cell_m``: areas over 400 km2): the 1000-station regional map
(``benchmarks/planning.py``'s, 1960 km2) on the channels ``--channel`` names (its free-space
disks, RMa-AV omni masts, UMa-AV 3-sector masts), each at its automatic cell and at half of
it, or at ``--cells`` when given. ``--uma-omni N`` adds ``N`` seeded random UMa-AV omni maps.

    .venv/bin/python benchmarks/radiomap_cell.py [--cells 20,10,5] [--random 4] [--uma-omni 0]
    .venv/bin/python benchmarks/radiomap_cell.py --regional [--channel free-space,rma,uma]
"""

from __future__ import annotations

import argparse
import dataclasses
import sys
import time
from pathlib import Path
from typing import Any

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

import numpy as np

from planning.api import plan
from scenarios.errors import PlanningError
from scenarios.library import load
from scenarios.model import Scenario, from_mapping
from telemetry import radiomap


def random_map(seed: int, uma_omni: bool = False) -> Scenario:
    """A seeded 4 km x 3 km map: 5-8 three-sector UMa-AV masts (or RMa-AV omni ones on odd
    seeds) at 16 dBm, corner to corner, the limit generous enough to plan; with ``uma_omni``
    UMa-AV omni masts on every seed (at 20 dBm: about the 3-sector maps' covered fraction)."""
    rng = np.random.default_rng(9_000 + seed)
    uma = seed % 2 == 0 or uma_omni
    masts = rng.uniform([300.0, 300.0], [3700.0, 2700.0], size=(int(rng.integers(5, 9)), 2))
    stations: list[dict[str, Any]] = []
    for i, (x, y) in enumerate(masts):
        azs = (0.0, 120.0, 240.0) if uma and not uma_omni else (0.0,)
        for az in azs:
            stations.append(
                {"x_m": float(x), "y_m": float(y), "height_m": 25.0, "azimuth_deg": az,
                 "name": f"m{i}-{int(az)}"}
            )  # fmt: skip
    return from_mapping(
        {
            "name": f"random-{seed}" + ("-uma-omni" if uma_omni else ""),
            "area": {"width_m": 4000.0, "height_m": 3000.0},
            "link": {
                "model": "3gpp-uma-av" if uma else "3gpp-rma-av",
                "ref_snr_db": 80.0,
                "min_snr_db": 16.0 if uma else -3.0,
                "tx_power_dbm": (20.0 if uma_omni else 16.0) if uma else 0.0,
                "antenna": "sector" if uma and not uma_omni else "omni",
            },
            "uav": {"altitude_m": 90.0, "speed_mps": 20.0},
            "mission": {
                "start_m": [150.0, 150.0],
                "finish_m": [3850.0, 2850.0],
                "max_disconnect_s": 60.0,
                "min_reconnect_s": 0.0,
            },
            "stations": stations,
        },
        f"<random:{seed}>",
    )


#: ``--channel``'s names: the regional map's own link, and :func:`random_map`'s two 3GPP ones
CHANNELS = ("free-space", "rma", "uma")


def regional_map(channel: str) -> Scenario:
    """The 1000-station regional map of ``benchmarks/planning.py`` (its limit 1.3x the disks'
    smallest), on its free-space link, on RMa-AV omni masts (``rma``: :func:`random_map`'s
    odd-seed link) or on UMa-AV 3-sector masts (``uma``: its even-seed link, each station a
    mast of three sectors)."""
    from benchmarks.planning import regional_limit_s, regional_mapping

    data = regional_mapping(1000, regional_limit_s(1000))
    if channel == "uma":
        data["name"] = "regional-1000-uma"
        data["link"] = {
            "model": "3gpp-uma-av",
            "ref_snr_db": 80.0,
            "min_snr_db": 16.0,
            "tx_power_dbm": 16.0,
            "antenna": "sector",
        }
        data["stations"] = [
            dict(st, height_m=25.0, azimuth_deg=az, name=f"{st.get('name', i)}-{int(az)}")
            for i, st in enumerate(data["stations"])
            for az in (0.0, 120.0, 240.0)
        ]
    if channel == "rma":
        data["name"] = "regional-1000-rma"
        data["link"] = {
            "model": "3gpp-rma-av",
            "ref_snr_db": 80.0,
            "min_snr_db": -3.0,
            "tx_power_dbm": 0.0,
            "antenna": "omni",
        }
        for st in data["stations"]:
            st["height_m"] = 25.0
    return from_mapping(data, f"<regional:{channel}>")


def _limit(sc: Scenario, method: str, rmap: radiomap.RadioMap) -> float | None:
    """``method``'s smallest feasible limit on ``rmap``, ``None`` where its search stops."""
    try:
        return plan(sc, method, radio_map=rmap).min_feasible_disconnect_s
    except PlanningError as e:
        print(f"{sc.name}: {e}", flush=True)
        return None


def rel(a: float | None, b: float | None) -> str:
    if a is None or b is None:
        return "-"
    return f"{100.0 * abs(a - b) / max(abs(b), 1e-9):.2f}%"


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument(
        "--cells",
        default=None,
        help="cell sizes (m), coarse to fine [20,10,5; --regional: its automatic cell and half]",
    )
    ap.add_argument("--random", type=int, default=4, help="seeded random maps [4]")
    ap.add_argument(
        "--uma-omni", type=int, default=0, help="seeded random UMa-AV omni maps besides [0]"
    )
    ap.add_argument("--method", default="exact", help="planner [exact]")
    ap.add_argument(
        "--regional",
        action="store_true",
        help="the 1000-station regional map at its automatic cell and half of it",
    )
    ap.add_argument(
        "--channel",
        default="free-space,rma",
        help=f"--regional's channels, comma-separated, of {', '.join(CHANNELS)} [free-space,rma]",
    )
    args = ap.parse_args(argv)
    channels = [c.strip() for c in args.channel.split(",") if c.strip()]
    if bad := [c for c in channels if c not in CHANNELS]:
        ap.error(f"--channel: {', '.join(bad)} not one of {', '.join(CHANNELS)}")
    cells = [float(c) for c in (args.cells or "20,10,5").split(",")]
    cases: list[tuple[str, Any]] = [
        ("map2-uma-sectors", lambda: load("examples/map2-uma-sectors")),
        ("rural-corridor", lambda: load("examples/rural-corridor")),
    ] + [(f"random-{s}", lambda s=s: random_map(s)) for s in range(args.random)]
    cases += [
        (f"random-{s}-uma-omni", lambda s=s: random_map(s, uma_omni=True))
        for s in range(args.uma_omni)
    ]
    if args.regional:
        names = {"free-space": "regional-1000", "rma": "regional-1000-rma"}
        cases = [
            (names.get(c, f"regional-1000-{c}"), lambda c=c: regional_map(c)) for c in channels
        ]
    head = (
        f"{'case':<18} {'cell m':>6} {'covered':>8} {'length m':>10} {'min lim s':>9} "
        f"{'d length':>9} {'d limit':>8} {'plan cpu s':>10}"
    )
    print(head)
    print("-" * len(head))
    for label, make in cases:
        sc = make()
        if args.regional and args.cells is None:
            auto = radiomap.default_cell_m(sc)
            cells = [auto, auto / 2.0]
        maps = []
        for cell in cells:
            t0 = time.process_time()
            maps.append(radiomap.computed_map(sc, cell))
            print(
                f"{label}: map at {cell:.2f} m ({maps[-1].p_up.size} cells) in "
                f"{time.process_time() - t0:.1f} s CPU",
                flush=True,
            )
        limits = [_limit(sc, args.method, m) for m in maps]
        known = [v for v in limits if v is not None]
        tau = 1.25 * max(known) if known else sc.mission.max_disconnect_s
        feasible = dataclasses.replace(
            sc, mission=dataclasses.replace(sc.mission, max_disconnect_s=max(tau, 1.0))
        )
        prev: tuple[float | None, float | None] | None = None
        for cell, rmap, limit in zip(cells, maps, limits, strict=True):
            t0 = time.process_time()
            try:
                p = plan(feasible, args.method, radio_map=rmap)
                length = p.check.length_m if p.feasible and p.check else None
            except PlanningError as e:  # a search budget spent: no length at this cell
                print(f"{label} at {cell:.1f} m: {e}", flush=True)
                length = None
            dt = time.process_time() - t0
            d_len = rel(length, prev[0]) if prev else ""
            d_lim = rel(limit, prev[1]) if prev else ""
            cov = float(rmap.covered(sc.plan.coverage_confidence).mean())
            ls = "none" if length is None else f"{length:.1f}"
            lim = "-" if limit is None else f"{limit:.2f}"
            print(
                f"{label:<18} {cell:>6.1f} {cov:>8.3f} {ls:>10} {lim:>9} {d_len:>9} "
                f"{d_lim:>8} {dt:>10.2f}",
                flush=True,
            )
            prev = (length, limit)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
