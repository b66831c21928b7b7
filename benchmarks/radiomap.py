"""Computing the radio map (``telemetry.radiomap``): time per map, variants side by side.

For each case and cell size: the map over every station at every cell (``cull=False``), the
map as computed now (without interference: each tile from the stations whose reach bound
comes within it), their ratio and largest difference, and the covered fraction at the
scenario's confidence; with ``--first``, the first version's per-station numpy evaluation too
(the best station's ``coverage_probability``, a lower bound of ``p_up``). Medians over
``--repeats`` runs after one warm-up (numba compiled, caches cleared between runs).

The regional rows: ``benchmarks/planning.py``'s 1000-station map (free space, 44 km square)
at 25 m, the map alone (the full map only with ``--full``: about 870 s), then the whole case
once: the map (uncached) plus ``exact`` planning on it. Target: at most 20 s.

``--channels rma,uma`` adds the same regional map on RMa-AV omni and UMa-AV 3-sector masts
(``benchmarks/radiomap_cell.py``'s ``regional_map``), once each: its south-west 11 km corner
with every station (the full map and the map now, side by side), and with ``--whole`` the
whole area at its automatic cell (``telemetry.radiomap.default_cell_m``; the map now only),
in CPU seconds.

    .venv/bin/python benchmarks/radiomap.py [--repeats 5] [--cells 10,5] [--first] [--full]
                                            [--channels rma,uma] [--whole]
"""

from __future__ import annotations

import os
import sys

# benchmarks/ holds files named like the packages (planning.py, telemetry.py): keep it off the
# import path and put the repository root first, so the packages import from the checkout.
_HERE = os.path.dirname(os.path.abspath(__file__))
sys.path[:] = [os.path.dirname(_HERE)] + [
    p for p in sys.path if os.path.abspath(p or os.curdir) != _HERE
]

import argparse  # noqa: E402
import math  # noqa: E402
import statistics  # noqa: E402
import time  # noqa: E402
from collections.abc import Callable  # noqa: E402

import numpy as np  # noqa: E402

from planning.api import plan  # noqa: E402
from scenarios import library  # noqa: E402
from scenarios.model import Scenario, from_mapping  # noqa: E402
from scenarios.radiomap import RadioMap  # noqa: E402
from telemetry import radiomap  # noqa: E402
from telemetry.channel import model_for  # noqa: E402

#: ``(label, scenario, [link] changes)``.
CASES: list[tuple[str, str, dict[str, float]]] = [
    ("map2-uma-sectors", "examples/map2-uma-sectors", {}),
    ("map2-uma-sectors load 0.1", "examples/map2-uma-sectors", {"load": 0.1}),
    ("rural-corridor", "examples/rural-corridor", {}),
]


def first_version(scenario: Scenario, cell_m: float) -> np.ndarray:
    """The map as first written: per block, the best station's ``coverage_probability``."""
    nx = max(1, math.ceil(scenario.area.width_m / cell_m))
    ny = max(1, math.ceil(scenario.area.height_m / cell_m))
    model = model_for(scenario)
    gx, gy = np.meshgrid((np.arange(nx) + 0.5) * cell_m, (np.arange(ny) + 0.5) * cell_m)
    pts = np.column_stack([gx.ravel(), gy.ravel(), np.full(gx.size, scenario.uav.altitude_m)])
    p = np.zeros(len(pts))
    for a in range(0, len(pts), 65_536):
        block = pts[a : a + 65_536]
        p[a : a + len(block)] = model.coverage_probability(block).max(axis=1)  # type: ignore[attr-defined]
    return p.reshape(ny, nx)


def median_s(fn: Callable[[], object], repeats: int) -> float:
    fn()
    times = []
    for _ in range(repeats):
        t = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t)
    return statistics.median(times)


def regional() -> Scenario:
    """``benchmarks/planning.py``'s regional map with 1000 stations (its limit: 1.3x the
    smallest feasible one)."""
    from benchmarks.planning import regional_limit_s, regional_mapping

    return from_mapping(regional_mapping(1000, regional_limit_s(1000)), "<regional:1000>")


def cpu_s(fn: Callable[[], object]) -> tuple[float, object]:
    t = time.process_time()
    out = fn()
    return time.process_time() - t, out


def regional_3gpp(channel: str, whole: bool) -> None:
    """The regional map on ``channel``: its 11 km corner (every station) full and now, and
    with ``whole`` the whole area now at its automatic cell, in CPU seconds."""
    import dataclasses

    from benchmarks.radiomap_cell import regional_map

    sc = regional_map(channel)
    cell = radiomap.default_cell_m(sc)
    side = sc.area.width_m / 4.0
    corner = dataclasses.replace(sc, area=dataclasses.replace(sc.area, width_m=side, height_m=side))
    radiomap.computed_map(corner, 1000.0)  # compile
    radiomap.computed_map(corner, 1000.0, cull=False)
    t_full, full = cpu_s(lambda: radiomap.computed_map(corner, 22.1, cull=False))
    t_now, now = cpu_s(lambda: radiomap.computed_map(corner, 22.1))
    assert isinstance(full, RadioMap) and isinstance(now, RadioMap)
    diff = float(np.abs(full.p_up - now.p_up).max())
    cov = float(now.covered(sc.plan.coverage_confidence).mean())
    print(
        f"{'regional ' + channel + ' 11 km corner':<27} {22.1:>6.1f} {now.p_up.size:>8} "
        f"{math.nan:>8.3f} {t_full:>8.3f} {t_now:>7.3f} {t_full / t_now:>6.1f} {diff:>9.1e} "
        f"{cov:>8.3f}   (CPU s)",
        flush=True,
    )
    if not whole:
        return
    t_now, rmap = cpu_s(lambda: radiomap.computed_map(sc, cell))
    assert isinstance(rmap, RadioMap)
    cov = float(rmap.covered(sc.plan.coverage_confidence).mean())
    print(
        f"{'regional ' + channel + ' 1000 masts':<27} {cell:>6.1f} {rmap.p_up.size:>8} "
        f"{math.nan:>8.3f} {math.nan:>8.3f} {t_now:>7.3f} {math.nan:>6.1f} {math.nan:>9.1e} "
        f"{cov:>8.3f}   (CPU s)",
        flush=True,
    )


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--repeats", type=int, default=5, help="timed runs per variant [default: 5]")
    ap.add_argument("--cells", default="10,5", help="cell sizes (m) [default: 10,5]")
    ap.add_argument("--first", action="store_true", help="also time the first version")
    ap.add_argument("--full", action="store_true", help="also the regional map uncapped")
    ap.add_argument(
        "--channels", default="", help="the regional map on 3GPP links too: rma, uma [none]"
    )
    ap.add_argument(
        "--whole", action="store_true", help="--channels: the whole area at its automatic cell"
    )
    args = ap.parse_args(argv)
    cells = tuple(float(c) for c in args.cells.split(","))
    head = (
        f"{'case':<27} {'cell m':>6} {'cells':>8} {'first s':>8} {'full s':>8} {'now s':>7} "
        f"{'ratio':>6} {'max diff':>9} {'covered':>8}"
    )
    print(head)
    print("-" * len(head))
    rows: list[tuple[str, Scenario, float, int]] = []
    for label, name, changes in CASES:
        sc = library.load(name)
        if changes:
            sc = sc.with_changes("link", **changes)
        rows += [(label, sc, cell, args.repeats) for cell in cells]
    big = regional()
    rows.append(("regional 1000 stations", big, 25.0, 1))
    for label, sc, cell, repeats in rows:
        t_first = math.nan
        if args.first and sc is not big:
            t_first = median_s(lambda sc=sc, cell=cell: first_version(sc, cell), repeats)
        rmap = radiomap.computed_map(sc, cell)
        t_now = median_s(lambda sc=sc, cell=cell: radiomap.computed_map(sc, cell), repeats)
        t_full, diff = math.nan, math.nan
        if sc is not big or args.full:
            t_full = median_s(
                lambda sc=sc, cell=cell: radiomap.computed_map(sc, cell, cull=False), repeats
            )
            full = radiomap.computed_map(sc, cell, cull=False)
            diff = float(np.abs(full.p_up - rmap.p_up).max())
        cov = float(rmap.covered(sc.plan.coverage_confidence).mean())
        print(
            f"{label:<27} {cell:>6.1f} {rmap.p_up.size:>8} {t_first:>8.3f} {t_full:>8.3f} "
            f"{t_now:>7.3f} {t_full / t_now:>6.1f} {diff:>9.1e} {cov:>8.3f}",
            flush=True,
        )
    for ch in [c.strip() for c in args.channels.split(",") if c.strip()]:
        regional_3gpp(ch, args.whole)
    plan(big, "exact", radio_map=radiomap.computed_map(big, 100.0))  # compile the planner
    t0 = time.perf_counter()
    rmap = radiomap.computed_map(big, 25.0)
    t_map = time.perf_counter() - t0
    p = plan(big, "exact", radio_map=rmap)
    t_all = time.perf_counter() - t0
    print(
        f"\nregional 1000 stations, 25 m map + exact: map {t_map:.2f} s, plan "
        f"{t_all - t_map:.2f} s, total {t_all:.2f} s (target 20 s); "
        f"feasible {p.feasible}, length {p.check.length_m if p.check else math.nan:.1f} m"
    )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
