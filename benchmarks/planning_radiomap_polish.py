"""The radio-map polish beside the whole-path reference polish, on the graph paths of
``benchmarks/planning_radiomap.py``'s ``exact`` rows.

    .venv/bin/python benchmarks/planning_radiomap_polish.py --repeat 11
    .venv/bin/python benchmarks/planning_radiomap_polish.py --rows rural

Each row builds the problem as ``planning.api.plan`` does for ``exact`` on the radio map (the
forecast wind's time rule, the search's limits), takes the search's unpolished path
(``raster_exact.solve(..., polish=False)``) and polishes it with
:func:`planning._raster_polish.polish` (each trial walks the legs it changes, ``new``) and with
``tests.planning.test_raster_polish.reference_polish`` (each trial path walked whole, ``old``),
timed in turn (``benchmarks.planning.alternated``: medians of CPU seconds), with the whole plan
beside them (``plan_old_s``: ``plan`` with the reference polish in ``exact``'s place,
``plan_s``: with the new one). ``same`` says whether the two polishes returned the
same waypoints, cost and rounds bit for bit, and the two plans the same checked length.
Target: the new polish at least 3x cheaper.
"""

from __future__ import annotations

import argparse
import dataclasses
import sys
import types
from pathlib import Path
from typing import Any

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from benchmarks.planning import alternated
from benchmarks.planning_radiomap import length_text, scenarios
from planning import raster_exact
from planning._raster_kernels import point_covered
from planning._raster_polish import polish
from planning.api import PlanOptions, on_radio_map, plan, speed_model, wind_error
from planning.prepare import for_search
from planning.problem import problem_from, time_rule
from planning.raster import cover_of
from telemetry.radiomap import radio_map_for
from tests.planning.test_raster_polish import reference_polish


def polish_args(sc: Any, rm: Any) -> tuple[Any, ...] | None:
    """The polish's arguments for ``exact`` on ``rm`` as ``plan`` makes them (the search's
    unpolished path first), ``None`` when the search has no path with bends."""
    opts = PlanOptions()
    cover = cover_of(rm, float(sc.plan.coverage_confidence))
    p = on_radio_map(problem_from(sc), cover)
    p = for_search(
        dataclasses.replace(p, time_rule=time_rule(speed_model(sc, opts), wind_error(sc, opts)))
    )
    pts, _, _ = raster_exact.solve(p, polish=False)
    if pts is None or len(pts) <= 2:
        return None
    mask, x0, y0, cell = cover.args
    cov0 = bool(point_covered(*p.start_m, mask, x0, y0, cell))
    return (
        np.ascontiguousarray(pts[:, 0]), np.ascontiguousarray(pts[:, 1]), mask, x0, y0, cell,
        cov0, p.max_disconnect_m, p.min_reconnect_m, p.time_rule, p.width_m, p.height_m,
        raster_exact.POLISH_TOL_M, cover.clearance,
    )  # fmt: skip


def old_plan(sc: Any, rm: Any) -> Any:
    """``plan(sc, "exact", radio_map=rm)`` with the reference polish in ``exact``'s place."""
    kept = raster_exact.rp
    raster_exact.rp = types.SimpleNamespace(polish=reference_polish)  # type: ignore[assignment]
    try:
        return plan(sc, "exact", radio_map=rm)
    finally:
        raster_exact.rp = kept


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=11, help="timed runs per variant [11]")
    ap.add_argument("--rows", default="", help="only rows whose label contains this text")
    args = ap.parse_args(argv)
    head = (
        f"{'row':<40} {'plan_old_s':>10} {'plan_s':>7} {'old_s':>8} {'new_s':>8} {'ratio':>6} "
        f"{'rounds':>6} {'bends':>9} {'length_m':>9} {'same':>5}"
    )
    print(head)
    print("-" * len(head))
    for label, make, method, cell in scenarios():
        if method != "exact" or args.rows not in label or "regional" in label and not args.rows:
            continue
        sc = make()
        rm = radio_map_for(sc, cell)
        pa = polish_args(sc, rm)
        if pa is None:
            print(f"{label:<40} (no bends to polish)")
            continue
        polish(*pa)  # compile and warm
        reference_polish(*pa)
        plan(sc, method, radio_map=rm)
        old_plan(sc, rm)
        med, out = alternated(
            {
                "plan_old": lambda sc=sc, rm=rm: old_plan(sc, rm),
                "plan": lambda sc=sc, rm=rm: plan(sc, "exact", radio_map=rm),
                "old": lambda pa=pa: reference_polish(*pa),
                "new": lambda pa=pa: polish(*pa),
            },
            args.repeat,
        )
        new, old = out["new"], out["old"]
        lens = {length_text(out["plan_old"]), length_text(out["plan"])}
        same = (
            len(lens) == 1
            and np.array_equal(new[0], old[0])
            and np.array_equal(new[1], old[1])
            and new[2] == old[2]
            and new[3] == old[3]
        )
        bends = f"{len(pa[0]) - 2}>{len(new[0]) - 2}"
        length = float(np.sum(np.hypot(np.diff(new[0]), np.diff(new[1]))))
        print(
            f"{label:<40} {med['plan_old']:>10.4f} {med['plan']:>7.4f} {med['old']:>8.5f} "
            f"{med['new']:>8.5f} {med['old'] / med['new']:>6.2f} {new[3]:>6d} {bends:>9} "
            f"{length:>9.1f} {'yes' if same else 'NO':>5}",
            flush=True,
        )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
