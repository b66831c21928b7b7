"""Sweeps: many plan -> fly -> measure runs, on one machine or on a Dask cluster.

A sweep is a list of :class:`SweepJob` (the cross product of scenarios, outage limits and
seeds); each job is one :func:`tether.run.run` and yields one :class:`SweepRow`. Jobs are
independent and carry only names and numbers, so they travel to worker processes or Dask
workers as they are; each worker loads its scenario itself. JSBSim holds the GIL, so local
parallelism uses processes, never threads.

The only module that imports ``dask`` (an optional extra: ``pip install 'tether[dask]'``).
"""

from __future__ import annotations

import csv
import dataclasses
import itertools
import json
import os
import time
from collections.abc import Callable, Iterable, Sequence
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from planning import PlanOptions
from scenarios import library
from scenarios.errors import InputError, TetherError


@dataclass(frozen=True)
class SweepJob:
    """One run of a sweep. ``None`` keeps the scenario's own value."""

    scenario: str
    max_disconnect_s: float | None = None
    seed: int | None = None
    method: str | None = None
    airframe: str | None = None
    log_dir: str | None = None

    @property
    def label(self) -> str:
        tau = "file" if self.max_disconnect_s is None else f"{self.max_disconnect_s:g}s"
        seed = "file" if self.seed is None else str(self.seed)
        return f"{self.scenario.replace('/', '_')}-tau{tau}-seed{seed}"


@dataclass(frozen=True)
class SweepRow:
    """The outcome of one job (``error`` set, and the figures ``None``, when its input was bad)."""

    scenario: str
    max_disconnect_s: float | None
    seed: int | None
    method: str | None
    airframe: str | None
    feasible: bool | None
    planned_length_m: float | None
    flown_length_m: float | None
    planned_longest_outage_s: float | None
    flown_longest_outage_s: float | None
    flight_status: str | None
    verdict: str | None
    reason: str
    wall_s: float
    error: str | None = None


def expand(
    scenarios: Sequence[str],
    limits_s: Sequence[float | None] = (None,),
    seeds: Sequence[int | None] = (None,),
    *,
    method: str | None = None,
    airframe: str | None = None,
    log_root: Path | None = None,
) -> list[SweepJob]:
    """The cross product ``scenarios x limits_s x seeds`` as jobs, in that order."""
    jobs = []
    for name, tau, seed in itertools.product(scenarios, limits_s, seeds):
        job = SweepJob(name, tau, seed, method, airframe)
        if log_root is not None:
            job = dataclasses.replace(job, log_dir=str(log_root / job.label))
        jobs.append(job)
    return jobs


def run_job(job: SweepJob) -> SweepRow:
    """Run one job (in whatever process it lands in). Bad input becomes a row with ``error``;
    anything else is a bug and propagates."""
    from tether.run import RunOptions, run  # heavy imports stay in the worker

    t0 = time.perf_counter()
    try:
        s = library.load(job.scenario)
        if job.max_disconnect_s is not None:
            s = s.with_mission(max_disconnect_s=job.max_disconnect_s)
        if job.seed is not None:
            if job.seed < 0:
                raise InputError(f"--seeds: must be >= 0, got {job.seed}")
            s = dataclasses.replace(s, seed=job.seed)
        opts = RunOptions(
            plan_options=PlanOptions(),
            airframe=job.airframe,
            out_dir=Path(job.log_dir) if job.log_dir else None,
        )
        if job.method is not None:
            opts = dataclasses.replace(opts, method=job.method)
        result = run(s, opts)
    except TetherError as exc:
        return SweepRow(
            job.scenario,
            job.max_disconnect_s,
            job.seed,
            job.method,
            job.airframe,
            None,
            None,
            None,
            None,
            None,
            None,
            None,
            "",
            time.perf_counter() - t0,
            error=str(exc),
        )
    summ = result.summary
    return SweepRow(
        scenario=job.scenario,
        max_disconnect_s=s.mission.max_disconnect_s,
        seed=s.seed,
        method=result.plan.method,
        airframe=result.airframe,
        feasible=result.plan.feasible,
        planned_length_m=summ.planned_length_m,
        flown_length_m=summ.flown_length_m,
        planned_longest_outage_s=summ.planned_longest_outage_s,
        flown_longest_outage_s=summ.flown_longest_outage_s,
        flight_status=summ.flight_status,
        verdict=summ.verdict,
        reason=summ.reason,
        wall_s=time.perf_counter() - t0,
    )


def run_sweep(
    jobs: Sequence[SweepJob],
    *,
    workers: int = 1,
    scheduler: str | None = None,
    on_done: Callable[[int], None] | None = None,
    connect_timeout_s: float = 10.0,
) -> list[SweepRow]:
    """Run ``jobs``; rows come back in job order.

    ``scheduler``: a Dask scheduler address (``tcp://host:8786``) or ``"local"`` for a Dask
    cluster of ``workers`` processes on this machine; ``None`` uses a plain process pool
    (``workers > 1``) or this process (``workers == 1``). ``on_done(k)`` is called as jobs
    finish (k = how many so far), for progress bars. ``connect_timeout_s`` bounds the wait
    for a remote scheduler.
    """
    if workers < 1:
        raise InputError(f"--workers: must be >= 1, got {workers}")
    done = 0

    def tick() -> None:
        nonlocal done
        done += 1
        if on_done is not None:
            on_done(done)

    if scheduler is not None:
        return _run_dask(jobs, workers, scheduler, tick, connect_timeout_s)
    if workers == 1 or len(jobs) <= 1:
        rows = []
        for job in jobs:
            rows.append(run_job(job))
            tick()
        return rows
    with ProcessPoolExecutor(max_workers=min(workers, len(jobs))) as pool:
        futures = [pool.submit(run_job, job) for job in jobs]
        for f in futures:
            f.add_done_callback(lambda _f: tick())
        return [f.result() for f in futures]


def _run_dask(
    jobs: Sequence[SweepJob],
    workers: int,
    scheduler: str,
    tick: Callable[[], None],
    timeout_s: float,
) -> list[SweepRow]:
    try:
        from dask.distributed import Client, LocalCluster, as_completed
    except ImportError:
        raise InputError(
            "--scheduler: Dask is not installed (pip install 'tether[dask]')"
        ) from None
    cluster = None
    if scheduler == "local":
        cluster = LocalCluster(
            n_workers=workers, threads_per_worker=1, processes=True, dashboard_address=None
        )
        client = Client(cluster)
    else:
        try:
            client = Client(scheduler, timeout=f"{timeout_s}s")
        except (OSError, TimeoutError) as exc:
            raise InputError(f"--scheduler: cannot reach {scheduler}: {exc}") from None
    try:
        futures = client.map(run_job, list(jobs), pure=False)
        for _ in as_completed(futures):
            tick()
        return list(client.gather(futures))
    finally:
        client.close()
        if cluster is not None:
            cluster.close()


def write_rows(rows: Iterable[SweepRow], out_dir: Path) -> dict[str, Path]:
    """``sweep.csv`` and ``sweep.json`` in ``out_dir``."""
    out_dir.mkdir(parents=True, exist_ok=True)
    rows = list(rows)
    names = [f.name for f in dataclasses.fields(SweepRow)]
    csv_path = out_dir / "sweep.csv"
    with csv_path.open("w", newline="", encoding="utf-8") as fh:
        w = csv.DictWriter(fh, fieldnames=names)
        w.writeheader()
        for r in rows:
            w.writerow(dataclasses.asdict(r))
    json_path = out_dir / "sweep.json"
    json_path.write_text(
        json.dumps([dataclasses.asdict(r) for r in rows], indent=2) + "\n", encoding="utf-8"
    )
    return {"csv": csv_path, "json": json_path}


def default_workers() -> int:
    return max(1, (os.cpu_count() or 1))


def summarise(rows: Sequence[SweepRow]) -> list[dict[str, Any]]:
    """Per (scenario, limit): runs, feasible plans, flown passes, worst flown outage."""
    groups: dict[tuple[str, float | None], list[SweepRow]] = {}
    for r in rows:
        groups.setdefault((r.scenario, r.max_disconnect_s), []).append(r)
    out = []
    for (name, tau), rs in groups.items():
        flown = [r.flown_longest_outage_s for r in rs if r.flown_longest_outage_s is not None]
        out.append(
            {
                "scenario": name,
                "max_disconnect_s": tau,
                "runs": len(rs),
                "errors": sum(r.error is not None for r in rs),
                "feasible": sum(bool(r.feasible) for r in rs),
                "passed": sum(r.verdict == "pass" for r in rs),
                "worst_flown_outage_s": max(flown) if flown else None,
            }
        )
    return out
