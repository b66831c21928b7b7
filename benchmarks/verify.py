"""``--verify`` on every core: its seeds flown on 1 worker beside 2 (or more).

Usage: ``.venv/bin/python benchmarks/verify.py [--flights 20] [--workers 2] [--repeat 5]
[--end-to-end 5]``

Map 2 as bundled (the c172x at 50 m/s): its plan is made once, then the seeds
``S .. S + N - 1`` are flown as ``tether run --verify N`` flies them
(:func:`tether.verify.seed_results`, every seed: no run's own flight is handed in), in this
process (``workers`` 1: one flight after another) and through the sweeps' pool (seeds as
tasks), alternating the two, after a warm-up that also starts the pool's fork server
(``tether run --verify`` starts it while it plans). Each
run's result (pass count, Wilson interval, every flown outage of every seed) is compared with
the first one's: a difference is reported as an error. Target: at least 1.8x on 2 cores for
``--flights 20``.

Wall time alone cannot show that target on a shared machine (other processes take cores
away from the workers; with ``kernel.sched_autogroup_enabled`` = 1 a session's processes
share one CPU share however many cores are idle). So every process's CPU time is accounted
for separately (medians of ``--repeat``):

- *1 worker*: this process's CPU (``time.process_time``) over the whole run, the flights and
  everything around them;
- *the pool*: this process's CPU (handing tasks out, taking results in), each worker's
  (each result carries the CPU its worker had spent when that flight ended: its start-up
  before the first flight, then the flights), the fork server's own (forking) and every
  worker's whole CPU, its exit included (the fork server's reaped children's, from
  ``/proc``);
- *CPU-bound speed-up*: the 1-worker CPU over the wall time that accounting implies on
  ``workers`` idle cores of their own: the longer of the critical path (the busiest
  worker's CPU to its last result, plus the workers' exit and this process's CPU, as if none
  of it overlapped) and all of the CPU shared out evenly over the cores; and the same with
  N times the pool's median flight CPU in place of the 1-worker CPU (on a loaded machine the
  same flights' CPU differs from one run to the next by 10-30%, so this one shows the pool's
  overheads alone, a worker's costlier first flight among them).

End to end (``--end-to-end R``, the rows a user sees): ``tether run paper/map2 --verify N
--workers W`` as a subprocess, ``W`` 1 and the pool's alternating, ``R`` times each, wall
medians; the same accounting per process, read as each command exits (:data:`_CLI`): the
command's own CPU (its imports, the plan, the run's logs, driving the pool), the fork
server's own (its warm-up, forking), the pool workers' (reaped by the fork server) and the
telemetry worker's (a child of the command). Its *implied wall s* is the least wall time that
CPU allows on ``W`` idle cores: the longer of the command's own CPU and all of it shared out
evenly (the serial start, imports and plan before any flight, makes the real critical path
longer than either).
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from planning import plan
from scenarios import library
from tether.sweep.pool import cpu_count
from tether.verify import SeedResult, Verification, seed_results

_TICK_S = 1.0 / os.sysconf("SC_CLK_TCK")


def _forkserver_cpu() -> tuple[float, float]:
    """``(its own CPU s, its reaped children's CPU s)`` of this process's fork server
    (``/proc/<pid>/stat``: utime + stime, cutime + cstime), or NaNs where there is none."""
    from multiprocessing import forkserver

    pid = getattr(forkserver._forkserver, "_forkserver_pid", None)
    try:
        with open(f"/proc/{pid}/stat", encoding="ascii") as fh:
            f = fh.read().rsplit(")", 1)[1].split()
    except (OSError, TypeError, IndexError):
        return float("nan"), float("nan")
    # after the command: state (fields[0]), ppid, ... utime, stime, cutime, cstime (11-14)
    return (int(f[11]) + int(f[12])) * _TICK_S, (int(f[13]) + int(f[14])) * _TICK_S


@dataclass(frozen=True)
class PoolRun:
    """One run through the pool, its CPU accounted for (s)."""

    wall_s: float
    parent_s: float  # this process's CPU over the run
    workers_s: tuple[float, ...]  # each worker's CPU at its last result
    setup_s: tuple[float, ...]  # each worker's CPU before its first flight
    counts: tuple[int, ...]  # each worker's flights
    flights_s: float  # the flights' own CPU, summed
    typical_s: float  # the median flight's CPU (a worker's first flight pays its warm-up)
    server_s: float  # the fork server's own CPU (forking)
    reaped_s: float  # every worker's whole CPU, its exit included

    @property
    def exit_s(self) -> float:
        """The workers' CPU after their last result (their exit), summed."""
        return max(0.0, self.reaped_s - sum(self.workers_s))

    def implied_wall_s(self, cores: int) -> float:
        w = len(self.workers_s) or 1
        serial = max(self.workers_s, default=0.0) + self.exit_s / w + self.parent_s
        total = self.reaped_s + self.server_s + self.parent_s
        return max(serial, total / max(1, cores))


def pool_run(
    results: Sequence[SeedResult],
    wall_s: float,
    parent_s: float,
    server: tuple[float, float],
    reaped: tuple[float, float],
) -> PoolRun:
    by_pid: dict[int, list[SeedResult]] = {}
    for r in results:
        by_pid.setdefault(r.pid, []).append(r)
    return PoolRun(
        wall_s=wall_s,
        parent_s=parent_s,
        workers_s=tuple(max(r.process_cpu_s for r in rs) for rs in by_pid.values()),
        setup_s=tuple(min(r.process_cpu_s - r.cpu_s for r in rs) for rs in by_pid.values()),
        counts=tuple(len(rs) for rs in by_pid.values()),
        flights_s=sum(r.cpu_s for r in results),
        typical_s=statistics.median(r.cpu_s for r in results),
        server_s=reaped[0] - server[0],
        reaped_s=reaped[1] - server[1],
    )


#: The CLI as the end-to-end rows run it: ``tether.cli.main``, and at its exit (the last exit
#: handler, after the pool's and the telemetry worker's) its CPU accounting written as JSON to
#: the file named by ``argv[1]``: its own, its reaped children's (the telemetry worker; the
#: fork server is never reaped before the command exits) and the fork server's own and its
#: reaped children's (the pool's workers), from ``/proc``.
_CLI = """
import atexit, json, os, resource, sys
def _account(path=sys.argv[1]):
    from multiprocessing import forkserver
    own = resource.getrusage(resource.RUSAGE_SELF)
    kids = resource.getrusage(resource.RUSAGE_CHILDREN)
    out = {"self_s": own.ru_utime + own.ru_stime, "children_s": kids.ru_utime + kids.ru_stime,
           "server_s": 0.0, "pool_s": 0.0}
    pid = getattr(forkserver._forkserver, "_forkserver_pid", None)
    if pid:
        tick = 1.0 / os.sysconf("SC_CLK_TCK")
        with open(f"/proc/{pid}/stat", encoding="ascii") as fh:
            f = fh.read().rsplit(")", 1)[1].split()
        out["server_s"] = (int(f[11]) + int(f[12])) * tick
        out["pool_s"] = (int(f[13]) + int(f[14])) * tick
    with open(path, "w", encoding="ascii") as fh:
        json.dump(out, fh)
atexit.register(_account)
from tether.cli import main
sys.exit(main(sys.argv[2:]))
"""


@dataclass(frozen=True)
class CliRun:
    """One ``tether run --verify`` end to end, its CPU accounted for per process (s)."""

    wall_s: float
    self_s: float  # the command's own
    telemetry_s: float  # its reaped children's: the telemetry worker
    server_s: float  # the fork server's own
    pool_s: float  # the pool's workers'
    verify: dict[str, object]

    @property
    def total_s(self) -> float:
        return self.self_s + self.telemetry_s + self.server_s + self.pool_s

    def implied_wall_s(self, cores: int) -> float:
        return max(self.self_s, self.total_s / max(1, cores))


def cli_run(flights: int, workers: int, where: Path) -> CliRun:
    """``tether run paper/map2 --verify flights --workers workers`` in a subprocess."""
    acct = where / f"cpu-{workers}.json"
    argv = ["run", "paper/map2", "--verify", str(flights), "--workers", str(workers)]
    argv += ["--out", str(where / f"out-{workers}"), "--json", "--no-progress"]
    root = Path(__file__).resolve().parent.parent
    t0 = time.perf_counter()
    done = subprocess.run(
        [sys.executable, "-c", _CLI, str(acct), *argv], capture_output=True, text=True, cwd=root
    )
    wall = time.perf_counter() - t0
    if done.returncode not in (0, 4):
        raise RuntimeError(f"tether run failed ({done.returncode}): {done.stderr}")
    cpu = json.loads(acct.read_text())
    return CliRun(
        wall,
        cpu["self_s"],
        cpu["children_s"],
        cpu["server_s"],
        cpu["pool_s"],
        json.loads(done.stdout)["verify"],
    )


def end_to_end(flights: int, workers: int, repeat: int) -> bool:
    """The end-to-end rows; whether every run's verification was the first one's."""
    runs: dict[int, list[CliRun]] = {1: [], workers: []}
    with tempfile.TemporaryDirectory() as tmp:
        cli_run(flights, workers, Path(tmp))  # warm-up: the file cache, numba's cache
        load0 = os.getloadavg()
        for _ in range(max(1, repeat)):
            for w in runs:
                runs[w].append(cli_run(flights, w, Path(tmp)))
        load1 = os.getloadavg()
    med = statistics.median
    first = runs[1][0].verify
    same = all(r.verify == first for rs in runs.values() for r in rs)
    print(
        f"\nend to end: tether run paper/map2 --verify {flights} --workers 1 | {workers}, a "
        f"subprocess each, alternating, median of {repeat} (load average {load0[0]:.1f} "
        f"before, {load1[0]:.1f} after)"
    )
    print(
        f"{'workers':>8} {'wall s':>8} {'wall speed-up':>14} {'CPU s':>7} {'command':>8} "
        f"{'telemetry':>10} {'server':>7} {'pool':>7} {'implied wall s':>15} "
        f"{'CPU-bound speed-up':>19}"
    )
    base_wall = med(r.wall_s for r in runs[1])
    base_implied = med(r.implied_wall_s(2) for r in runs[1])
    for w, rs in runs.items():
        wall = med(r.wall_s for r in rs)
        implied = med(r.implied_wall_s(max(2, w)) for r in rs)
        print(
            f"{w:>8} {wall:>8.2f} {base_wall / wall:>13.2f}x {med(r.total_s for r in rs):>7.2f} "
            f"{med(r.self_s for r in rs):>8.2f} {med(r.telemetry_s for r in rs):>10.2f} "
            f"{med(r.server_s for r in rs):>7.2f} {med(r.pool_s for r in rs):>7.2f} "
            f"{implied:>15.2f} {base_implied / implied:>18.2f}x"
        )
    print(
        "CPU s per process: the command's own (imports, plan, the run's logs, driving the "
        "pool; on 1 worker every flight too), the telemetry worker's, the fork server's own "
        "(warm-up, forking) and the pool's workers'; implied wall s: the longer of the "
        "command's own CPU and all of it over the cores (2 for 1 worker: its telemetry "
        "worker has the second); target: at least 1.8x on 2 cores"
    )
    print(f"end-to-end results identical across worker counts: {'yes' if same else 'NO'}")
    return same


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--flights", type=int, default=20)
    ap.add_argument("--workers", type=int, default=max(2, cpu_count()))
    ap.add_argument("--repeat", type=int, default=5)
    ap.add_argument(
        "--end-to-end",
        type=int,
        default=5,
        metavar="R",
        help="tether run end to end, R times per worker count (0: not run) [default: 5]",
    )
    ap.add_argument("--no-step", action="store_true", help="only the end-to-end rows")
    args = ap.parse_args(argv)
    same_e2e = True
    if args.end_to_end > 0:
        same_e2e = end_to_end(args.flights, args.workers, args.end_to_end)
    if args.no_step:
        return 0 if same_e2e else 1
    sc = library.load("paper/map2")
    p = plan(sc)
    airframe = sc.uav.airframe
    w = args.workers
    seeds = range(sc.seed, sc.seed + args.flights)
    one_wall: list[float] = []
    one_cpu: list[float] = []  # this process's CPU over a 1-worker run
    one_flights: list[float] = []  # the flights' own CPU, summed
    runs: list[PoolRun] = []
    first: Verification | None = None
    same = True
    # warm-up: imports, numba's cache load, the pool's fork server (``tether run`` starts it
    # while it flies the run's own flight)
    list(seed_results(p, sc, seeds[:1], airframe))
    list(seed_results(p, sc, seeds[:2], airframe, workers=w))
    load0 = os.getloadavg()
    for _ in range(max(1, args.repeat)):
        c0, t0 = time.process_time(), time.perf_counter()
        done = list(seed_results(p, sc, seeds, airframe, workers=1))
        one_wall.append(time.perf_counter() - t0)
        one_cpu.append(time.process_time() - c0)
        one_flights.append(sum(r.cpu_s for r in done))
        v = Verification.of(done, args.flights)
        first = first or v
        same = same and v == first
        fs0 = _forkserver_cpu()
        c0, t0 = time.process_time(), time.perf_counter()
        done = list(seed_results(p, sc, seeds, airframe, workers=w))
        wall = time.perf_counter() - t0
        parent = time.process_time() - c0
        runs.append(pool_run(done, wall, parent, fs0, _forkserver_cpu()))
        same = same and Verification.of(done, args.flights) == first
        same = same and all(r.pid != os.getpid() for r in done)
    load1 = os.getloadavg()
    med = statistics.median

    def m(get: Callable[[PoolRun], float]) -> float:
        return med(get(r) for r in runs)

    one, many = med(one_wall), m(lambda r: r.wall_s)
    s_one = med(one_cpu)
    implied = m(lambda r: r.implied_wall_s(w))
    try:
        autogroup = Path("/proc/sys/kernel/sched_autogroup_enabled").read_text().strip()
    except OSError:
        autogroup = "?"
    print(
        f"verify {args.flights} flights of Map 2 (c172x), median of {args.repeat} "
        f"({cpu_count()} CPUs here; load average {load0[0]:.1f} before, {load1[0]:.1f} after; "
        f"sched_autogroup_enabled = {autogroup})"
    )
    print(
        f"{'workers':>8} {'wall s':>8} {'wall speed-up':>14} {'CPU s':>7} {'cores given':>12} "
        f"{'implied wall s':>15} {'CPU-bound speed-up':>19}"
    )
    print(
        f"{1:>8} {one:>8.2f} {1.0:>13.2f}x {s_one:>7.2f} {s_one / one:>12.2f} {s_one:>15.2f} "
        f"{1.0:>18.2f}x"
    )
    total = m(lambda r: r.reaped_s + r.server_s + r.parent_s)
    print(
        f"{w:>8} {many:>8.2f} {one / many:>13.2f}x {total:>7.2f} {total / many:>12.2f} "
        f"{implied:>15.2f} {s_one / implied:>18.2f}x"
    )
    print(
        f"CPU s on 1 worker: {s_one:.3f} (the flights' own {med(one_flights):.3f}, "
        f"{med(one_flights) / args.flights:.3f} a flight)"
    )
    mid = sorted(runs, key=lambda r: r.implied_wall_s(w))[len(runs) // 2]
    each = "; ".join(
        f"{n} flights, {c:.3f} (start-up {u:.3f})"
        for n, c, u in zip(mid.counts, mid.workers_s, mid.setup_s, strict=True)
    )
    print(
        f"CPU s on {w} workers: this process {m(lambda r: r.parent_s):.3f}; the flights' own "
        f"{m(lambda r: r.flights_s):.3f} in all; the workers' exit {m(lambda r: r.exit_s):.3f}; "
        f"the fork server {m(lambda r: r.server_s):.3f}; each worker to its last result (the "
        f"median run): {each}"
    )
    same_work = m(lambda r: args.flights * r.typical_s / r.implied_wall_s(w))
    print(
        f"CPU-bound speed-up on the pool's own flights: {same_work:.2f}x ({args.flights} times "
        "the workers' median flight CPU over the implied wall time: the pool's overheads "
        "alone, a worker's first-flight warm-up among them, without the difference a loaded "
        "machine makes between the same flights' CPU in two runs)"
    )
    print(
        "implied wall s: the longer of the critical path (busiest worker + exit + this process) "
        f"and all CPU over {w} cores; target: CPU-bound speed-up >= 1.8x on 2 cores"
    )
    assert first is not None
    print(
        f"results identical across worker counts: {'yes' if same else 'NO'} "
        f"({first.passed} of {first.flights} passed, interval {first.interval[0]:.3f}-"
        f"{first.interval[1]:.3f})"
    )
    return 0 if same and same_e2e else 1


if __name__ == "__main__":
    sys.exit(main())
