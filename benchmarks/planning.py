"""Planner benchmark: one table, every variant side by side, warm numba.

Each row runs in a fresh process: the kernels are loaded and warmed on a tiny problem, the
resident set is read, the row's planner runs once untimed (warm-up) and then ``--repeat``
times timed; the row reports the median wall time, the median CPU time of the process (what
the other work on a shared machine inflates least) and the peak resident memory above that
baseline (the arrays numba allocates are invisible to ``tracemalloc``, so RSS is used).

    .venv/bin/python benchmarks/planning.py            # the full table
    .venv/bin/python benchmarks/planning.py --quick    # fewer rows and repeats
    .venv/bin/python benchmarks/planning.py --regional # only the regional-scale commands
    .venv/bin/python benchmarks/planning.py --rows "map2 tau=2 " --no-regional  # some rows
    .venv/bin/python benchmarks/planning.py --country  # 1000 to 10,000 stations
    .venv/bin/python benchmarks/planning.py --country --wind  # the same, still air and wind
    .venv/bin/python benchmarks/planning.py --parts    # exact's CPU time by part, 1000 stations
    .venv/bin/python benchmarks/planning.py --alternate --repeat 41  # wind pairs, alternated
    .venv/bin/python benchmarks/planning.py --bounds   # what A*, bidirectional would settle
    .venv/bin/python benchmarks/planning.py --parts --parts-map paper/map2 --parts-tau-s 12
    .venv/bin/python benchmarks/planning.py --parts --parts-map paper/map2 --parts-tau-s 12 \
        --parts-against /tmp/old    # beside another checkout (git archive REV | tar -x -C ...)

Regional scale: seeded maps with one station per 1.4 km x 1.4 km (coverage radius
494 m) on a square of ``sqrt(K) x 1.4`` km, corner to corner, the limit at 1.3x the smallest
feasible one; each row times the whole ``tether plan FILE --json`` command in a fresh process
(imports and numba's cache loading included) and reads its peak resident memory. Targets: 1.5 s,
4 s and 10 s for 100, 400 and 1000 stations, a log-log slope of time against stations of at
most 1.3, and with ``tau_min`` within 3x of those times. The ``before`` columns are the figures
of ``exact`` at commit cf875b1, measured with this same command (constants below).

Wind: the rows marked ``wind`` plan the same map with ``V`` the airspeed in a
steady forecast wind of :data:`WIND_MPS` (exact and grid-exact then search in flight time),
beside the still-air rows in one run: Map 2 at 2 s and 12 s and the 1000-station regional map
(in process, ``--rows "(" --no-regional`` for them alone). Target: the wind costs at most
2x the still-air planning time; the summary prints the ratios. The 1000-station wind row keeps
the still-air limit in seconds (1.14x its smallest feasible limit in the wind, against 1.3x in
still air); the row ``(wind, 1.3x own limit)`` plans it at 1.3x its limit in the wind.
Rows run one after the other, so on a machine whose speed drifts their ratios drift too;
``--alternate`` times each wind row and its still-air row in turn in one process instead.

Targets: ``exact`` on Map 2 under 0.2 s and at least 10x faster than ``paper-dp``
with ``n_r = 6`` while shorter; ``exact`` with 50 stations over 10 km x 10 km under 3 s.
"""

from __future__ import annotations

import argparse
import json
import math
import multiprocessing as mp
import os
import resource
import statistics
import subprocess
import sys
import tempfile
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))


@dataclass(frozen=True)
class Row:
    label: str
    scenario: str  # bundled name, or "random:K" (K stations over 10 km x 10 km)
    method: str
    tau_max_s: float | None = None
    tau_min_s: float | None = None
    cell_m: float | None = None
    neighbor_range: int = 3
    samples: int | None = None
    polish: bool = True
    #: the forecast wind (east, north) m/s with ``V`` the airspeed; ``None``: still air
    wind: tuple[float, float] | None = None


#: The wind rows' forecast (m/s): 8 m/s from the east-north-east, at Map 2's V = 50 m/s.
WIND_MPS = (-7.4, -3.0)
#: The 1000-station map in the wind at 1.3x its own smallest feasible limit in that wind,
#: compared with the still-air row (each at 1.3x its own limit).
OWN_LIMIT_ROW = "regional 1000 exact (wind, 1.3x own limit)"


def alternated(
    variants: dict[str, Callable[[], Any]], repeat: int
) -> tuple[dict[str, float], dict[str, Any]]:
    """Each variant's median of ``repeat`` CPU timings and its answer, the variants taken in
    turn run by run (a shared machine's speed drifts: every variant sees the same drift)."""
    times: dict[str, list[float]] = {k: [] for k in variants}
    out: dict[str, Any] = {}
    for _ in range(repeat):
        for name, fn in variants.items():
            t0 = time.process_time()
            out[name] = fn()
            times[name].append(time.process_time() - t0)
    return {k: statistics.median(v) for k, v in times.items()}, out


def wind_pairs(repeat: int, only: str = "") -> None:
    """The wind rows beside their still-air rows, each pair in this one process with the two
    timed alternately (:func:`alternated`; the regional pair a fifth as often, at least 3):
    CPU medians and their ratio (target <= 2x)."""
    from planning import plan

    by = {r.label: r for r in rows(False)}
    print(f"{'rows':<36} {'still_s':>8} {'wind_s':>8} {'ratio':>6} {'runs':>5}")
    for label in by:
        if not label.endswith("(wind)") or only not in label:
            continue
        base = label.removesuffix(" (wind)")
        calls = {}
        for tag, row in (("still", by[f"{base} (still air)"]), ("wind", by[label])):
            sc = _scenario(row)
            opts = _options(row)
            plan(sc, row.method, opts)  # warm-up, untimed
            calls[tag] = lambda sc=sc, m=row.method, o=opts: plan(sc, m, o)
        n = max(3, repeat // 5) if base.startswith("regional") else repeat
        med, _ = alternated(calls, n)
        print(
            f"{base:<36} {med['still']:>8.4f} {med['wind']:>8.4f} "
            f"{med['wind'] / med['still']:>5.2f}x {n:>5}",
            flush=True,
        )


def _options(row: Row) -> Any:
    """The row's planner options (a :class:`planning.api.PlanOptions`)."""
    from planning.api import PlanOptions

    return PlanOptions(
        cell_m=row.cell_m,
        neighbor_range=row.neighbor_range,
        samples_per_circle=row.samples,
        polish=row.polish,
        airspeed_hold=row.wind is not None,
        wind_mps=row.wind,
    )


def _scenario(row: Row) -> Any:
    from scenarios import library

    if row.scenario.startswith("random:"):
        return _random_scenario(int(row.scenario.split(":")[1]))
    if row.scenario.startswith(("regional:", "regional-wind:")):
        from scenarios.model import from_mapping

        k = int(row.scenario.split(":")[1])
        # the limit 1.3x the smallest feasible one in still air, or in the wind's own
        own = WIND_MPS if row.scenario.startswith("regional-wind:") else None
        return from_mapping(regional_mapping(k, round(regional_limit_s(k, own), 3)), "<bench>")
    sc = library.load(row.scenario)
    changes = {}
    if row.tau_max_s is not None:
        changes["max_disconnect_s"] = row.tau_max_s
    if row.tau_min_s is not None:
        changes["min_reconnect_s"] = row.tau_min_s
    return sc.with_mission(**changes) if changes else sc


def _random_scenario(k: int) -> Any:
    """K stations (r = 494 m) uniformly over 10 km x 10 km, corner to corner, tau_max at 1.3x
    the smallest feasible limit (seeded: the same map every run)."""
    import numpy as np

    from planning import bottleneck
    from planning.problem import problem_from
    from scenarios.model import from_mapping

    rng = np.random.default_rng(1000 + k)
    data = {
        "name": f"random-{k}",
        "area": {"width_m": 10_000.0, "height_m": 10_000.0},
        "link": {"ref_snr_db": 80.0, "min_snr_db": 26.02},
        "uav": {"altitude_m": 90.0, "speed_mps": 50.0},
        "mission": {
            "start_m": [500.0, 500.0],
            "finish_m": [9500.0, 9500.0],
            "max_disconnect_s": 1000.0,
        },
        "stations": [
            {"x_m": float(x), "y_m": float(y), "height_m": 12.5}
            for x, y in rng.uniform(0.0, 10_000.0, size=(k, 2))
        ],
    }
    sc = from_mapping(data, "<bench>")
    limit = bottleneck.solve(problem_from(sc)).value_m / 50.0
    return sc.with_mission(max_disconnect_s=1.3 * limit)


#: Area per station at regional scale (m^2): one station per 1.4 km x 1.4 km.
REGIONAL_M2_PER_STATION = 1400.0 * 1400.0
REGIONAL_STATIONS = (100, 400, 1000)
REGIONAL_TAU_MIN_S = 2.0
#: ``exact`` at commit cf875b1 on these maps, with this benchmark's command
#: (``--repeat 1``): wall s, peak MB, length m, keyed by (stations, tau_min_s). Wall times on a
#: shared 2-core machine: the 100-station rows at a load average near 2, the others near 10
#: (44 s for 400 and 185 s for 1000 on a quieter machine); 1000 stations
#: with tau_min was not run (hours).
BEFORE: dict[tuple[int, float], tuple[float, float, float] | None] = {
    (100, 0.0): (3.01, 230.9, 18639.9),
    (100, 2.0): (4.82, 236.0, 18659.5),
    (400, 0.0): (97.04, 249.9, 40100.1),
    (400, 2.0): (695.49, 280.0, 40145.0),
    (1000, 0.0): (1595.74, 307.4, 64403.8),
}


def regional_mapping(
    k: int,
    tau_max_s: float = 1000.0,
    tau_min_s: float = 0.0,
    wind: tuple[float, float] | None = None,
) -> dict[str, Any]:
    """``k`` stations uniformly over a square of ``k`` x 1.96 km^2 (seeded by ``k``), r = 494 m,
    from 500 m inside the south-west corner to 500 m inside the north-east one; with ``wind``
    (m/s) the forecast wind of the flight (the default airframe holds its airspeed)."""
    import numpy as np

    side = math.sqrt(k * REGIONAL_M2_PER_STATION)
    rng = np.random.default_rng(15_000 + k)
    out: dict[str, Any] = {
        "name": f"regional-{k}",
        "description": f"{k} stations, one per 1.4 km x 1.4 km",
        "seed": k,
        "area": {"width_m": side, "height_m": side},
        "link": {"ref_snr_db": 80.0, "min_snr_db": 26.02},
        "uav": {"altitude_m": 90.0, "speed_mps": 50.0},
        "mission": {
            "start_m": [500.0, 500.0],
            "finish_m": [side - 500.0, side - 500.0],
            "max_disconnect_s": tau_max_s,
            "min_reconnect_s": tau_min_s,
        },
        "stations": [
            {"x_m": float(x), "y_m": float(y), "height_m": 12.5, "name": f"s{i}"}
            for i, (x, y) in enumerate(rng.uniform(0.0, side, size=(k, 2)))
        ],
    }
    if wind is not None:
        out["flight"] = {"wind_mps": [float(wind[0]), float(wind[1])]}
    return out


def regional_limit_s(k: int, wind: tuple[float, float] | None = None) -> float:
    """1.3x the smallest feasible limit (s) of the regional map with ``k`` stations (in the
    forecast ``wind`` with ``V`` the airspeed, when given)."""
    import dataclasses

    from planning import bottleneck
    from planning.checker import SpeedModel
    from planning.problem import problem_from, time_rule
    from scenarios.model import from_mapping

    sc = from_mapping(regional_mapping(k), "<bench>")
    p = problem_from(sc)
    if wind is not None:
        p = dataclasses.replace(p, time_rule=time_rule(SpeedModel(p.speed_mps, wind, True)))
    return 1.3 * bottleneck.solve(p).value_m / sc.uav.speed_mps


def _toml(data: dict[str, Any]) -> str:
    """The few TOML shapes :func:`regional_mapping` uses (tables, arrays of tables)."""

    def val(v: Any) -> str:
        if isinstance(v, str):
            return json.dumps(v)
        if isinstance(v, list):
            return "[" + ", ".join(val(x) for x in v) + "]"
        return repr(v)

    lines = [f"{k} = {val(v)}" for k, v in data.items() if not isinstance(v, dict | list)]
    for k, v in data.items():
        if isinstance(v, dict):
            lines += [f"[{k}]"] + [f"{a} = {val(b)}" for a, b in v.items()]
    for st in data["stations"]:
        lines += ["[[stations]]"] + [f"{a} = {val(b)}" for a, b in st.items()]
    return "\n".join(lines) + "\n"


def run_command(args: list[str], repeat: int) -> dict[str, Any]:
    """Median wall time, median CPU time (user + system: what a shared machine's load does not
    inflate) and peak RSS of ``python -m tether ARGS`` (this checkout's code), and the JSON it
    printed, over ``repeat`` fresh processes after one untimed (cache-warming) run."""
    root = Path(__file__).resolve().parents[1]
    env = dict(os.environ, PYTHONPATH=str(root))
    cmd = [sys.executable, "-m", "tether", *args]
    times, cpus, peaks = [], [], []
    out = ""
    with tempfile.TemporaryFile() as fo, tempfile.TemporaryFile() as fe:
        for i in range(repeat + 1):
            fo.seek(0)
            fo.truncate()
            fe.seek(0)
            fe.truncate()
            t0 = time.perf_counter()
            proc = subprocess.Popen(cmd, env=env, stdout=fo, stderr=fe)
            _, status, usage = os.wait4(proc.pid, 0)
            dt = time.perf_counter() - t0
            proc.returncode = os.waitstatus_to_exitcode(status)
            if proc.returncode not in (0, 3):
                fe.seek(0)
                err = fe.read().decode()[-500:]
                raise RuntimeError(f"{' '.join(args)}: exit {proc.returncode}: {err}")
            fo.seek(0)
            out = fo.read().decode()
            if i:
                times.append(dt)
                cpus.append(usage.ru_utime + usage.ru_stime)
                peaks.append(usage.ru_maxrss / 1024.0)
    return {
        "median_s": statistics.median(times),
        "cpu_s": statistics.median(cpus),
        "peak_mb": max(peaks),
        "plan": json.loads(out),
    }


def _rss_mb() -> float:
    with open("/proc/self/statm") as f:
        return int(f.read().split()[1]) * os.sysconf("SC_PAGE_SIZE") / 2**20


def _measure(row: Row, repeat: int, out: Any) -> None:
    from planning import plan
    from planning.api import PlanOptions

    # load and warm every kernel on a tiny problem, then take the baseline
    tiny = _random_scenario(3)
    for m in ("exact", "grid-exact", "paper-dp"):
        plan(tiny, m, PlanOptions(cell_m=500.0))
    base = _rss_mb()
    sc = _scenario(row)
    opts = _options(row)
    p = plan(sc, row.method, opts)  # warm-up, untimed
    times, cpus = [], []
    for _ in range(repeat):
        t0, c0 = time.perf_counter(), time.process_time()
        p = plan(sc, row.method, opts)
        times.append(time.perf_counter() - t0)
        cpus.append(time.process_time() - c0)
    peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0
    out.put(
        {
            "median_s": statistics.median(times),
            "cpu_s": statistics.median(cpus),
            "plan_s": p.plan_time_s,
            "length_m": p.length_m,
            "flight_s": p.flight_time_s,
            "feasible": p.feasible,
            "min_limit_s": p.min_feasible_disconnect_s,
            "peak_mb": max(peak - base, 0.0),
            "tau_s": sc.mission.max_disconnect_s,
            "stats": dict(p.stats),
        }
    )


def run_row(row: Row, repeat: int) -> dict[str, Any]:
    ctx = mp.get_context("spawn")
    q = ctx.Queue()
    proc = ctx.Process(target=_measure, args=(row, repeat, q))
    proc.start()
    res = q.get()
    proc.join()
    return dict(res)


def rows(quick: bool) -> list[Row]:
    out: list[Row] = []
    for name, tau in (("paper/map1", None), ("paper/map2", None), ("paper/map2", 2.0)):
        t = "" if tau is None else f" tau={tau:g}"
        for n_r in (3, 6):
            out.append(
                Row(f"{name}{t} paper-dp n_r={n_r}", name, "paper-dp", tau, neighbor_range=n_r)
            )
            out.append(
                Row(f"{name}{t} grid-exact n_r={n_r}", name, "grid-exact", tau, neighbor_range=n_r)
            )
        out.append(Row(f"{name}{t} exact", name, "exact", tau))
        out.append(Row(f"{name}{t} exact no polish", name, "exact", tau, polish=False))
        if not quick:
            out.append(Row(f"{name}{t} exact M=256", name, "exact", tau, samples=256))
    out.append(Row("paper/map2 tau=3 tau_min=5 exact", "paper/map2", "exact", 3.0, 5.0))
    out.append(Row("paper/map2 tau=3 tau_min=5 grid-exact", "paper/map2", "grid-exact", 3.0, 5.0))
    # the wind beside still air: Map 2 at 2 s and 12 s, the 1000-station regional map
    for tau in (2.0, 12.0):
        for m in ("exact", "grid-exact"):
            for w in (None, WIND_MPS):
                tag = "(wind)" if w else "(still air)"
                out.append(Row(f"map2 tau={tau:g} {m} {tag}", "paper/map2", m, tau, wind=w))
    for w in (None, WIND_MPS):
        tag = "(wind)" if w else "(still air)"
        out.append(Row(f"regional 1000 stations exact {tag}", "regional:1000", "exact", wind=w))
    # the same map in the wind at 1.3x its smallest feasible limit in that wind (the row
    # above keeps the still-air limit in seconds: a map 1.14x its limit in the wind)
    out.append(Row(OWN_LIMIT_ROW, "regional-wind:1000", "exact", wind=WIND_MPS))
    for k in (5, 10, 20, 50) if quick else (5, 10, 20, 50, 100):
        out.append(Row(f"10x10 km, {k} stations, exact", f"random:{k}", "exact"))
    for cell in (100.0, 50.0) if quick else (100.0, 50.0, 25.0, 12.5):
        out.append(
            Row(
                f"paper/map2 grid-exact cell={cell:g} m n_r=3",
                "paper/map2",
                "grid-exact",
                cell_m=cell,
            )
        )
    return out


def regional(
    repeat: int,
    stations: tuple[int, ...],
    tau_mins: tuple[float, ...],
    target_slope: float = 1.3,
    wind: tuple[float, float] | None = None,
) -> None:
    """The regional-scale table: the whole ``tether plan --json`` command per map (in the
    forecast ``wind``, its limit 1.3x the smallest feasible one in that wind, when given)."""
    if wind is not None:
        print(f"in the forecast wind {wind[0]:g},{wind[1]:g} m/s (V the airspeed):")
    head = f"{'stations':>8} {'tau_min_s':>9} {'tau_s':>7} {'median_s':>9} {'cpu_s':>7} "
    head += f"{'peak_MB':>8} "
    head += f"{'length_m':>10} {'feasible':>8} {'before_s':>9} {'before_MB':>9} {'before_m':>10}"
    print(head)
    print("-" * len(head))
    times: dict[float, list[tuple[int, float, float]]] = {}
    with tempfile.TemporaryDirectory() as tmp:
        for tau_min in tau_mins:
            for k in stations:
                tau = round(regional_limit_s(k, wind), 3)
                path = Path(tmp) / f"regional-{k}.toml"
                path.write_text(_toml(regional_mapping(k, tau, tau_min, wind)))
                r = run_command(["plan", str(path), "--json"], repeat)
                p = r["plan"]
                b = BEFORE.get((k, tau_min))
                before = "-" * 9 + " " + "-" * 9 + " " + "-" * 10
                if b is not None:
                    before = f"{b[0]:>9.2f} {b[1]:>9.1f} {b[2]:>10.1f}"
                length = "-" if p["length_m"] is None else f"{p['length_m']:.1f}"
                print(
                    f"{k:>8} {tau_min:>9g} {tau:>7g} {r['median_s']:>9.2f} {r['cpu_s']:>7.2f} "
                    f"{r['peak_mb']:>8.1f} "
                    f"{length:>10} {str(p['feasible']):>8} {before}",
                    flush=True,
                )
                times.setdefault(tau_min, []).append((k, r["median_s"], r["cpu_s"]))
    for tau_min, pts in times.items():
        if len(pts) >= 2:
            wall = _slope([(k, t) for k, t, _ in pts])
            cpu = _slope([(k, c) for k, _, c in pts])
            print(
                f"tau_min={tau_min:g} s: log-log slope of time against stations {wall:.2f} "
                f"(CPU time: {cpu:.2f}; target <= {target_slope:g})"
            )


#: Country scale: the regional density up to 10,000 stations (a 140 km square).
#: Targets: 10,000 stations in at most 10 s and 2 GB for the whole command, a log-log slope
#: of at most 1.2 from 1000, with tau_min within 3x. With dense matrices and every pair a
#: candidate (``docs/country-scale.md``), 10,000 stations with tau_max = 1e5 s ran for 5.5
#: CPU-minutes and grew past 10 GB before it was stopped, and 1000 stations on one point
#: took 41 s.
COUNTRY_STATIONS = (1000, 3000, 10000)


def country(repeat: int, wind: bool = False) -> None:
    """The country-scale table: the regional rows up to 10,000 stations, then the inputs that
    broke it (a limit at which the straight line is feasible; stations on one point). With
    ``wind``: the regional rows in still air and in the forecast wind :data:`WIND_MPS`, one
    table after the other in one run."""
    if wind:
        regional(repeat, COUNTRY_STATIONS, (0.0,), target_slope=1.2)
        print()
        regional(repeat, COUNTRY_STATIONS, (0.0,), target_slope=1.2, wind=WIND_MPS)
        return
    regional(repeat, COUNTRY_STATIONS, (0.0, REGIONAL_TAU_MIN_S), target_slope=1.2)
    print()
    head = (
        f"{'case':<40} {'median_s':>9} {'cpu_s':>7} {'peak_MB':>8} {'length_m':>10} {'feasible':>8}"
    )
    print(head)
    print("-" * len(head))
    cases: list[tuple[str, dict[str, Any]]] = [
        ("10000 stations, tau_max = 1e5 s", regional_mapping(10000, 1e5))
    ]
    for k in (1000, 3000):
        one = regional_mapping(k, 10.0)
        one["area"] = {"width_m": 4000.0, "height_m": 3000.0}
        one["mission"]["start_m"] = [1700.0, 1500.0]
        one["mission"]["finish_m"] = [2600.0, 1500.0]
        one["stations"] = [
            {"x_m": 2000.0, "y_m": 1500.0, "height_m": (12.5, 20.0, 30.0)[i % 3], "name": f"s{i}"}
            for i in range(k)
        ]
        cases.append((f"{k} stations on one point", one))
    with tempfile.TemporaryDirectory() as tmp:
        for label, data in cases:
            path = Path(tmp) / "case.toml"
            path.write_text(_toml(data))
            r = run_command(["plan", str(path), "--json"], repeat)
            p = r["plan"]
            length = "-" if p["length_m"] is None else f"{p['length_m']:.1f}"
            print(
                f"{label:<40} {r['median_s']:>9.2f} {r['cpu_s']:>7.2f} {r['peak_mb']:>8.1f} "
                f"{length:>10} {str(p['feasible']):>8}",
                flush=True,
            )


#: The parts :func:`parts` times: ``(module, attribute, label)``, each wrapped so that its
#: CPU time excludes the wrapped parts it calls.
PARTS = (
    ("planning.api", "plan", "plan: the rest"),
    ("planning.api", "_finish", "judging the path (checker, wind timing)"),
    ("planning.api", "_limits", "smallest feasible limits"),
    ("planning.exact", "solve", "exact.solve: the rest"),
    ("planning.bottleneck", "solve", "bottleneck (cached per problem)"),
    ("planning.exact", "_line_feasible", "straight-line check"),
    ("planning.exact", "build_nodes", "graph nodes"),
    ("planning.exact", "search", "stage-1 search"),
    ("planning.exact", "tube_pass", "tube pass and polish: the rest"),
    ("planning.polish", "search", "tube pass and polish: searches"),
    ("planning.exact", "polish_path", "polish without a tube"),
    ("planning.exact", "_refused", "final check"),
)


def _parts_worker(row: Row, repeat: int, out: Any) -> None:
    import importlib
    from collections import Counter

    from planning.api import PlanOptions

    acc: Counter[str] = Counter()
    stack: list[float] = []

    def wrapped(f: Any, label: str) -> Any:
        def g(*a: Any, **k: Any) -> Any:
            c0 = time.process_time()
            stack.append(0.0)
            try:
                return f(*a, **k)
            finally:
                dt = time.process_time() - c0
                acc[label] += dt - stack.pop()
                if stack:
                    stack[-1] += dt

        return g

    for mod, name, label in PARTS:
        m = importlib.import_module(mod)
        setattr(m, name, wrapped(getattr(m, name), label))
    from planning import api

    tiny = _random_scenario(3)
    api.plan(tiny, "exact", PlanOptions(cell_m=500.0))
    sc = _scenario(row)
    opts = PlanOptions(airspeed_hold=row.wind is not None, wind_mps=row.wind)
    api.plan(sc, row.method, opts)  # warm-up, untimed
    per: dict[str, list[float]] = {label: [] for _, _, label in PARTS}
    total = []
    for _ in range(repeat):
        acc.clear()
        c0 = time.process_time()
        api.plan(sc, row.method, opts)
        total.append(time.process_time() - c0)
        for label in per:
            per[label].append(acc[label])
    med = {k: statistics.median(v) for k, v in per.items()}
    out.put({"parts": med, "total": statistics.median(total)})


def parts(repeat: int, scenario: str = "regional:1000", tau_s: float | None = None) -> None:
    """CPU time per part of ``exact`` (medians over ``repeat`` plans after a warm-up), in
    still air and in the wind :data:`WIND_MPS` side by side, each in a fresh process."""
    res: dict[bool, dict[str, Any]] = {}
    for w in (None, WIND_MPS):
        row = Row("parts", scenario, "exact", tau_s, wind=w)
        ctx = mp.get_context("spawn")
        q = ctx.Queue()
        proc = ctx.Process(target=_parts_worker, args=(row, repeat, q))
        proc.start()
        res[w is not None] = q.get()
        proc.join()
    head = (
        f"{'part (CPU s, median of ' + str(repeat) + ')':<42} {'still':>8} {'wind':>8} {'ratio':>6}"
    )
    print(head)
    print("-" * len(head))
    for _, _, label in PARTS:
        a, b = res[False]["parts"][label], res[True]["parts"][label]
        if a == 0.0 and b == 0.0:
            continue
        ratio = f"{b / a:6.2f}" if a > 0.0 else f"{'-':>6}"
        print(f"{label:<42} {a:8.4f} {b:8.4f} {ratio}")
    a, b = res[False]["total"], res[True]["total"]
    print(f"{'the whole plan':<42} {a:8.4f} {b:8.4f} {b / a:6.2f}")


# -- the stage-1 search's reach: what a heuristic or a second direction could save ---------


def _stage1_graph(row: Row) -> tuple[Any, Any, Any, float]:
    """The stage-1 search's problem, points and edge radius when ``exact`` plans ``row``
    (``planning.exact.search`` wrapped for one plan to keep its first call's arguments)."""
    from planning import api, exact

    got: list[Any] = []
    orig = exact.search

    def keep(problem: Any, x: Any, y: Any, *a: Any, **k: Any) -> Any:
        if not got:
            got.append((problem, x.copy(), y.copy(), a[6] if len(a) > 6 else k["radius_m"]))
        return orig(problem, x, y, *a, **k)

    exact.search = keep
    try:
        api.plan(_scenario(row), row.method, _options(row))
    finally:
        exact.search = orig
    return got[0]


def search_bounds(only: str = "regional 1000") -> None:
    """How many points each way of searching the stage-1 graph must settle, from the exact
    distances of every point from the start (``g``) and to the finish (``h*``), two Dijkstras
    (:func:`planning._searches.all_distances`; from the start in the wind reversed, a leg
    A->B in the wind ``w`` taking what B->A takes in ``-w``), ``C`` the optimum and ``hf``,
    ``hb`` the straight line's own time to the finish and from the start: A* on ``hf``
    (``g + hf < C``), A* backwards on ``hb``, a bidirectional A* on the average potentials
    (Ikeda; Goldberg and Harrelson) with its optimum's reduced length ``C - L`` split
    ``a : 1 - a`` between the sides, the least any front-to-end bidirectional search on
    ``hf`` and ``hb`` must settle (the smallest cover of the pairs it must expand, over
    splits of ``C`` at ``x``: ``g < x`` forwards, ``h* <= C - x`` backwards), and A* on
    ``h*`` within a reverse Dijkstra's ball of ``R`` metres and ``max(R, hf)`` beyond it."""
    import numpy as np

    from planning._searches import all_distances
    from planning._wind import leg_scale
    from planning.exact_graph import disk_index

    by = {r.label: r for r in rows(False)}
    for label in by:
        if only not in label or not label.startswith("regional") or "own" in label:
            continue
        problem, x, y, radius = _stage1_graph(by[label])
        gp = np.asarray(problem.time_rule, dtype=np.float64)
        back = gp.copy()
        if back.shape[0]:
            back[1:3] = -back[1:3]
        index = disk_index(problem)
        d = problem.max_disconnect_m
        h = all_distances(x, y, 1, index, radius, d, gp)
        g = all_distances(x, y, 0, index, radius, d, back)

        hf, hb = (
            np.array([math.hypot(a, b) * leg_scale(gp, a, b) for a, b in zip(dx, dy, strict=True)])
            for dx, dy in ((x[1] - x, y[1] - y), (x - x[0], y - y[0]))
        )
        c, el = float(g[1]), float(hf[0])
        fwd, bwd = g + hf < c, h + hb < c
        print(f"{label}: {len(x)} points, optimum {c:.1f} m at V, the line {el:.1f}")
        print(f"  A* on the line's time (g + hf < C)         {int(fwd.sum()):>7}")
        dead = int((fwd & ~np.isfinite(h)).sum())
        print(f"  ... of them no path to the finish          {dead:>7}")
        print(f"  A* backwards on hb (h* + hb < C)           {int(bwd.sum()):>7}")
        pf, pb = 2.0 * g + hf - hb, 2.0 * h + hb - hf
        for a in (0.3, 0.5, 0.7, 0.8, 0.9):
            n = int(((pf < el + 2 * a * (c - el)) | (pb < el + 2 * (1 - a) * (c - el))).sum())
            print(f"  bidirectional, average potentials, a={a:<4}  {n:>7}")
        cover = min(
            (int((fwd & (g < t)).sum() + (bwd & (h <= c - t)).sum()), t / c)
            for t in np.linspace(0.0, c, 41)
        )
        print(f"  front-to-end bidirectional, least cover    {cover[0]:>7} (x = {cover[1]:.3f} C)")
        for rr in (4000.0, 8000.0, 16000.0):
            ball = h <= rr
            hr = np.where(ball, h, np.maximum(rr, hf))
            n1, n2 = int(ball.sum()), int((g + hr < c).sum())
            print(f"  reverse ball R={rr:<7.0f} + A* on it       {n1:>7} + {n2} = {n1 + n2}")


# -- wt-wsmall: --parts against another checkout, side by side in one run ----------------


def _parts_worker_in(tree: str, row: Row, repeat: int, out: Any) -> None:
    """:func:`_parts_worker` on the code of the checkout ``tree`` (put first on the path
    before anything of it is imported; a part the checkout lacks is not timed)."""
    sys.path.insert(0, tree)
    import planning

    assert str(Path(planning.__file__).resolve()).startswith(str(Path(tree).resolve()))
    _parts_worker(row, repeat, out)


def parts_against(
    repeat: int, scenario: str, tau_s: float | None, other: str, rounds: int = 3
) -> None:
    """:func:`parts` for the checkout ``other`` (its columns first) and this one, still air
    and wind, each a fresh process, the four taken in turn ``rounds`` times (a shared
    machine's drift falls on all alike); each cell the median over the rounds of each
    process's median of ``repeat`` plans, in CPU ms."""
    here = str(Path(__file__).resolve().parents[1])
    ctx = mp.get_context("spawn")
    res: dict[tuple[str, bool], list[dict[str, Any]]] = {}
    for _ in range(rounds):
        for tag, tree in (("other", other), ("this", here)):
            for w in (None, WIND_MPS):
                q = ctx.Queue()
                row = Row("parts", scenario, "exact", tau_s, wind=w)
                proc = ctx.Process(target=_parts_worker_in, args=(tree, row, repeat, q))
                proc.start()
                res.setdefault((tag, w is not None), []).append(q.get())
                proc.join()
    cols = [(t, w) for w in (False, True) for t in ("other", "this")]
    print(f"other: {other}; this: {here}; CPU ms, median of {repeat} plans, of {rounds} runs")
    names = ("still other", "still this", "wind other", "wind this")
    head = f"{'part':<42} " + " ".join(f"{n:>11}" for n in names)
    print(head)
    print("-" * len(head))
    for _, _, label in PARTS:
        v = [1e3 * statistics.median(r["parts"].get(label, 0.0) for r in res[c]) for c in cols]
        if max(v) > 0.0:
            print(f"{label:<42} " + " ".join(f"{x:11.3f}" for x in v))
    v = [1e3 * statistics.median(r["total"] for r in res[c]) for c in cols]
    print(f"{'the whole plan':<42} " + " ".join(f"{x:11.3f}" for x in v))
    print(f"wind / still: other {v[2] / v[0]:.2f}x, this {v[3] / v[1]:.2f}x")


def _slope(pts: list[tuple[int, float]]) -> float:
    """Least-squares slope of log(time) against log(stations)."""
    xs = [math.log(k) for k, _ in pts]
    ys = [math.log(t) for _, t in pts]
    mx, my = statistics.fmean(xs), statistics.fmean(ys)
    return sum((x - mx) * (y - my) for x, y in zip(xs, ys, strict=True)) / sum(
        (x - mx) ** 2 for x in xs
    )


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="fewer rows and repeats")
    ap.add_argument("--repeat", type=int, default=None, help="timed runs per row [5; quick 3]")
    ap.add_argument("--regional", action="store_true", help="only the regional-scale table")
    ap.add_argument(
        "--rows", default="", help="only the rows whose label contains this text [every row]"
    )
    ap.add_argument("--no-regional", action="store_true", help="skip the regional-scale table")
    ap.add_argument(
        "--country", action="store_true", help="only the country-scale table (up to 10,000)"
    )
    ap.add_argument(
        "--wind",
        action="store_true",
        help="with --country: the regional rows in still air and in the forecast wind",
    )
    ap.add_argument(
        "--parts",
        action="store_true",
        help="only the CPU time per part of exact on the 1000-station map, still air and wind",
    )
    ap.add_argument(
        "--bounds",
        action="store_true",
        help="only what each way of searching the 1000-station stage-1 graph must settle",
    )
    ap.add_argument(
        "--alternate",
        action="store_true",
        help="only the wind rows beside their still-air rows, timed in turn in one process",
    )
    ap.add_argument(
        "--parts-map",
        default="regional:1000",
        help="with --parts: the map (a bundled name or regional:K) [%(default)s]",
    )
    ap.add_argument(
        "--parts-tau-s",
        type=float,
        default=None,
        help="with --parts: tau_max (s) [the map's own]",
    )
    ap.add_argument(
        "--parts-against",
        default=None,
        metavar="DIR",
        help="with --parts: also time the checkout DIR (e.g. `git archive REV | tar -x -C "
        "DIR`), its columns beside this one's, taken in turn",
    )
    ap.add_argument(
        "--stations",
        default=",".join(map(str, REGIONAL_STATIONS)),
        help="regional maps' station counts [%(default)s]",
    )
    ap.add_argument(
        "--tau-min-s",
        default=f"0,{REGIONAL_TAU_MIN_S:g}",
        help="regional rows' tau_min values (s) [%(default)s]",
    )
    args = ap.parse_args(argv)
    repeat = args.repeat or (3 if args.quick else 5)
    stations = tuple(int(k) for k in args.stations.split(","))
    tau_mins = tuple(float(t) for t in args.tau_min_s.split(","))
    if args.regional:
        regional(args.repeat or 3, stations, tau_mins)
        return 0
    if args.country:
        country(args.repeat or 1, args.wind)
        return 0
    if args.parts and args.parts_against:
        parts_against(repeat, args.parts_map, args.parts_tau_s, args.parts_against)
        return 0
    if args.parts:
        parts(repeat, args.parts_map, args.parts_tau_s)
        return 0
    if args.bounds:
        search_bounds(args.rows or "regional 1000")
        return 0
    if args.alternate:
        wind_pairs(repeat, args.rows)
        return 0
    results: dict[str, dict[str, Any]] = {}
    head = (
        f"{'row':<44} {'tau_s':>6} {'median_s':>9} {'cpu_s':>8} {'length_m':>10} {'feasible':>8} "
    )
    head += f"{'flight_s':>9} {'min_lim_s':>9} {'peak_MB':>8}  notes"
    print(head)
    print("-" * len(head))
    for row in rows(args.quick):
        if args.rows not in row.label:
            continue
        r = run_row(row, repeat)
        results[row.label] = r
        length = "-" if r["length_m"] is None else f"{r['length_m']:.1f}"
        st = r["stats"]
        notes = " ".join(
            f"{k}={st[k]}"
            for k in ("labels", "graph_nodes", "graph_edges", "grid_nodes", "sweeps")
            if k in st
        )
        lim = "-" if r["min_limit_s"] is None else f"{r['min_limit_s']:.3f}"
        fl = "-" if r["flight_s"] is None else f"{r['flight_s']:.1f}"
        print(
            f"{row.label:<44} {r['tau_s']:>6g} {r['median_s']:>9.4f} {r['cpu_s']:>8.4f} "
            f"{length:>10} {str(r['feasible']):>8} {fl:>9} {lim:>9} {r['peak_mb']:>8.1f}  "
            f"{notes}",
            flush=True,
        )
    print()
    for tau in ("", " tau=2"):
        ex = results.get(f"paper/map2{tau} exact")
        dp = results.get(f"paper/map2{tau} paper-dp n_r=6")
        if ex and dp:
            speed = dp["median_s"] / ex["median_s"]
            cpu = dp["cpu_s"] / ex["cpu_s"]
            shorter = dp["length_m"] is None or (
                ex["length_m"] is not None and ex["length_m"] < dp["length_m"]
            )
            print(
                f"Map 2{tau}: exact {ex['median_s']:.4f} s (target < 0.2 s), "
                f"{speed:.1f}x faster than paper-dp n_r=6 (CPU time: {cpu:.1f}x; target >= 10x), "
                f"shorter: {shorter}"
            )
    for label, r in results.items():
        calm = results.get(label.replace("(wind)", "(still air)"))
        if label.endswith("(wind)") and calm:
            print(
                f"{label}: {r['median_s'] / calm['median_s']:.2f}x the still-air time "
                f"(CPU time: {r['cpu_s'] / calm['cpu_s']:.2f}x; target <= 2x)"
            )
    own, calm = results.get(OWN_LIMIT_ROW), results.get("regional 1000 stations exact (still air)")
    if own and calm:
        print(
            f"{OWN_LIMIT_ROW}: {own['median_s'] / calm['median_s']:.2f}x the still-air time "
            f"(CPU time: {own['cpu_s'] / calm['cpu_s']:.2f}x), each map at 1.3x its own limit"
        )
    big = results.get("10x10 km, 50 stations, exact")
    if big:
        print(f"50 stations over 10 x 10 km: exact {big['median_s']:.3f} s (target < 3 s)")
    dp3 = results.get("paper/map2 paper-dp n_r=3")
    if dp3:
        print(f"Map 2: paper-dp n_r=3 {dp3['median_s']:.4f} s (target < 0.5 s)")
    if not args.no_regional:
        print()
        regional(args.repeat or (1 if args.quick else 3), stations, tau_mins)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
