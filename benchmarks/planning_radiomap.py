"""Planning on a radio map beside planning on the disks of the same scenario (issue 22).

    .venv/bin/python benchmarks/planning_radiomap.py            # every row, 3 repeats
    .venv/bin/python benchmarks/planning_radiomap.py --repeat 1 --rows uma

Each row plans one scenario with one method twice in one process: on the stations' disks and
on the radio map (``telemetry.radiomap.radio_map_for``; a free-space scenario's map is its disks
rasterised), and prints the medians (the two variants timed alternately, so that a shared
machine's drifting speed falls on both) and their ratio. Targets: the map at most 3x the
disks; the 1000-station regional map on a 25 m raster in at most 20 s. The map's own computation is
timed apart (``map_s``), not in the planning time; the timed plans reuse the map's cover
(``planning.raster.cover_of``: its clearance, graph nodes and bottlenecks), as the disks'
plans reuse their disk index. ``--old-search FILE`` adds a third variant, the map planned with
the search module ``FILE`` (a copy of ``planning/_raster_search.py`` from another commit, e.g.
``git show 43ee173:planning/_raster_search.py > /tmp/old_search.py``) in place of the tree's,
timed in turn with the other two. Times are the process's CPU seconds
(the planners run on one thread: on an idle machine the wall time; on a loaded one, what
is comparable between runs).
"""

from __future__ import annotations

import argparse
import contextlib
import dataclasses
import sys
import time
import types
from pathlib import Path
from typing import Any

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from benchmarks.planning import alternated
from planning.api import plan
from scenarios.library import load
from scenarios.model import Scenario, from_mapping
from telemetry.radiomap import radio_map_for

ROOT = Path(__file__).resolve().parent.parent


def _with(sc: Scenario, tau_max_s: float | None = None, tau_min_s: float | None = None) -> Scenario:
    m = sc.mission
    if tau_max_s is not None:
        m = dataclasses.replace(m, max_disconnect_s=tau_max_s)
    if tau_min_s is not None:
        m = dataclasses.replace(m, min_reconnect_s=tau_min_s)
    return dataclasses.replace(sc, mission=m)


def scenarios() -> list[tuple[str, Any, str, float | None]]:
    """``(label, scenario factory, method, cell)`` of every row."""
    paper = ROOT / "scenarios" / "paper" / "map2.toml"
    uma = ROOT / "scenarios" / "examples" / "map2-uma-sectors.toml"
    rural = ROOT / "scenarios" / "examples" / "rural-corridor.toml"

    def regional() -> Scenario:
        from benchmarks.planning import regional_limit_s, regional_mapping

        return from_mapping(regional_mapping(1000, regional_limit_s(1000)), "<regional:1000>")

    return [
        ("paper/map2 tau=12 exact", lambda: load(paper), "exact", None),
        ("paper/map2 tau=2 exact", lambda: _with(load(paper), 2.0), "exact", None),
        ("paper/map2 tau=2 grid-exact", lambda: _with(load(paper), 2.0), "grid-exact", None),
        ("map2-uma-sectors exact", lambda: load(uma), "exact", None),
        ("map2-uma-sectors grid-exact", lambda: load(uma), "grid-exact", None),
        (
            "rural-corridor tau=30 tau_min=0 exact",
            lambda: _with(load(rural), 30.0, 0.0),
            "exact",
            None,
        ),
        ("regional 1000 stations exact, 25 m map", regional, "exact", 25.0),
    ]


def length_text(p: Any) -> str:
    """A plan's checked length (m) for a table, or ``none``."""
    return f"{p.check.length_m:.1f}" if p.feasible and p.check else "none"


def _module(path: str) -> Any:
    """The module of the file ``path``, under a name of its own, its kernels compiled without
    numba's disk cache (a module made from a file numba cannot import again by name)."""
    try:
        src = Path(path).read_text()
    except OSError as exc:
        raise SystemExit(f"--old-search: cannot read {path}: {exc.strerror}") from None
    mod = types.ModuleType("_old_raster_search")
    mod.__file__ = path
    sys.modules[mod.__name__] = mod
    exec(compile(src.replace("cache=True", "cache=False"), path, "exec"), mod.__dict__)
    return mod


@contextlib.contextmanager
def _searching_with(mod: Any) -> Any:
    """``planning.raster_exact`` planning with the search module ``mod`` meanwhile."""
    from planning import raster_exact

    real = raster_exact.rs
    raster_exact.rs = mod
    try:
        yield
    finally:
        raster_exact.rs = real


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=3, help="timed runs per variant [3]")
    ap.add_argument("--rows", default="", help="only rows whose label contains this text")
    ap.add_argument("--old-search", default="", help="a search module to time beside [none]")
    args = ap.parse_args(argv)
    old = _module(args.old_search) if args.old_search else None
    head = (
        f"{'row':<42} {'map_s':>6} {'disks_s':>8} {'map_plan_s':>10} {'ratio':>6} "
        f"{'disks_len_m':>11} {'map_len_m':>10} {'disks_lim_s':>11} {'map_lim_s':>9}"
    )
    if old is not None:
        head += f" {'old_plan_s':>10} {'old_ratio':>9} {'old_len_m':>10}"
    print(head)
    print("-" * len(head))
    for label, make, method, cell in scenarios():
        if args.rows not in label:
            continue
        sc = make()
        t0 = time.perf_counter()
        rm = radio_map_for(sc, cell)
        map_s = time.perf_counter() - t0
        plan(sc, method)  # compile and warm both variants before timing
        plan(sc, method, radio_map=rm)
        variants = {
            "disks": lambda sc=sc, method=method: plan(sc, method),
            "map": lambda sc=sc, method=method, rm=rm: plan(sc, method, radio_map=rm),
        }
        if old is not None:

            def planned_old(sc: Scenario = sc, method: str = method, rm: Any = rm) -> Any:
                with _searching_with(old):
                    return plan(sc, method, radio_map=rm)

            planned_old()  # compile it
            variants["old"] = planned_old
        med, out = alternated(variants, args.repeat)
        td, tm, pd, pm = med["disks"], med["map"], out["disks"], out["map"]

        def lim(p: Any) -> str:
            v = p.min_feasible_disconnect_s
            return "-" if v is None else f"{v:.2f}"

        line = (
            f"{label:<42} {map_s:>6.2f} {td:>8.3f} {tm:>10.3f} {tm / td:>6.2f} "
            f"{length_text(pd):>11} {length_text(pm):>10} {lim(pd):>11} {lim(pm):>9}"
        )
        if old is not None:
            to = med["old"]
            line += f" {to:>10.3f} {to / td:>9.2f} {length_text(out['old']):>10}"
        print(line, flush=True)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
