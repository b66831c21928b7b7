"""``exact`` on a radio map with and without its reflex vertices, beside the disks (issue 22).

    .venv/bin/python benchmarks/planning_radiomap_nodes.py --repeat 5
    .venv/bin/python benchmarks/planning_radiomap_nodes.py --rows rural

The ``exact`` rows of ``benchmarks/planning_radiomap.py``, each planned on the stations'
disks, on the radio map with every boundary sample (``raster_exact.PRUNE_REFLEX`` off) and on
the map without the reflex vertices (on, ``LOCAL_WHEN_WIDE`` off) and without them on a local
graph where the area is wide (both on, the default), the four variants interleaved run by run
in one process; prints the medians of CPU seconds, the ratios to the disks (target 3x), the
graph's nodes, the search's work and the lengths.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path
from typing import Any

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from benchmarks.planning import alternated
from benchmarks.planning_radiomap import length_text, scenarios
from planning import raster_exact
from planning.api import plan
from telemetry.radiomap import radio_map_for


def _plan_map(sc: Any, rm: Any, prune: bool, local: bool = False) -> Any:
    old = raster_exact.PRUNE_REFLEX, raster_exact.LOCAL_WHEN_WIDE
    raster_exact.PRUNE_REFLEX, raster_exact.LOCAL_WHEN_WIDE = prune, local
    try:
        return plan(sc, "exact", radio_map=rm)
    finally:
        raster_exact.PRUNE_REFLEX, raster_exact.LOCAL_WHEN_WIDE = old


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=3, help="timed runs per variant [3]")
    ap.add_argument("--rows", default="", help="only rows whose label contains this text")
    args = ap.parse_args(argv)
    head = (
        f"{'row':<38} {'disks_s':>7} {'all_s':>6} {'pruned_s':>8} {'local_s':>7} {'all_x':>6} "
        f"{'pruned_x':>8} {'local_x':>7} {'nodes':>20} {'work':>29} {'disks_m':>8} "
        f"{'all_m':>8} {'pruned_m':>8} {'local_m':>8}"
    )
    print(head)
    print("-" * len(head))
    for label, make, method, cell in scenarios():
        if method != "exact" or args.rows not in label:
            continue
        sc = make()
        rm = radio_map_for(sc, cell)
        plan(sc, method)  # compile and warm every variant before timing
        _plan_map(sc, rm, False)
        _plan_map(sc, rm, True)
        _plan_map(sc, rm, True, True)
        med, out = alternated(
            {
                "disks": lambda sc=sc: plan(sc, "exact"),
                "all": lambda sc=sc, rm=rm: _plan_map(sc, rm, False),
                "pruned": lambda sc=sc, rm=rm: _plan_map(sc, rm, True),
                "local": lambda sc=sc, rm=rm: _plan_map(sc, rm, True, True),
            },
            args.repeat,
        )

        def stat(p: Any, key: str) -> int:
            return int((p.stats or {}).get(key, 0) or 0)

        variants = ("all", "pruned", "local")
        nodes = "/".join(str(stat(out[k], "graph_nodes")) for k in variants)
        work = "/".join(str(stat(out[k], "search_work")) for k in variants)
        x = {k: med[k] / med["disks"] for k in variants}
        print(
            f"{label:<38} {med['disks']:>7.3f} {med['all']:>6.3f} {med['pruned']:>8.3f} "
            f"{med['local']:>7.3f} {x['all']:>6.2f} {x['pruned']:>8.2f} {x['local']:>7.2f} "
            f"{nodes:>20} {work:>29} {length_text(out['disks']):>8} {length_text(out['all']):>8} "
            f"{length_text(out['pruned']):>8} {length_text(out['local']):>8}",
            flush=True,
        )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
