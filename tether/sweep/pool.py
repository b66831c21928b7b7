"""Where a sweep's tasks run: this process, a pool of local worker processes, or Dask.

Every executor takes an iterator of :class:`~tether.sweep.Task` and yields one
:class:`~tether.sweep.Row` per task as tasks complete (not in order), holding at most a
bounded window of tasks in flight: a sweep of a million tasks never lists them, nor keeps
their results. A task that raises something other than bad input (a bug), or whose worker
died under it, is retried once; a second failure is a row with its error.

Local workers are processes (JSBSim holds the GIL) started from a fork server that has the
heavy modules imported; each takes one task at a time with one more queued. A worker that
dies (killed, out of memory) is replaced at once, its task retried and its queued task
handed to another; results it sent before dying are kept. On Dask the scheduler reruns a
dead worker's tasks elsewhere (``distributed.scheduler.allowed-failures``); a task it gives
up on (``KilledWorker``) counts as a failed attempt here.

The only module that imports ``dask`` (an optional extra: ``pip install 'tether[dask]'``).
"""

from __future__ import annotations

import collections
import contextlib
import functools
import itertools
import logging
import multiprocessing as mp
import signal
import threading
import time
import warnings
from collections.abc import Callable, Iterable, Iterator, Sequence
from dataclasses import dataclass, field
from multiprocessing.connection import Connection, wait
from typing import Any

from scenarios.errors import InputError
from telemetry.version import tether_version
from tether.prestart import cpus
from tether.sweep.tasks import MAX_ATTEMPTS, Failure, Row, Task, attempt, error_row

#: ``(task, pid_or_worker)`` when a task is handed to a worker (tests kill it by pid)
OnAssign = Callable[[Task, Any], None]
#: what a local worker does with a task: a sweep's :func:`~tether.sweep.tasks.attempt` by
#: default; another module-level function (picklable by name) for other kinds of task, such
#: as ``--verify``'s seeded flights. It returns a result, or a :class:`Failure` to retry.
Work = Callable[[Any], Any]
#: ``(task, error, attempts) -> result``: the result of a task that failed every attempt
GiveUp = Callable[[Any, str, int], Any]

#: what the fork server imports before it forks a worker (the last one warms the kernels)
PRELOAD = ["tether.sweep.tasks", "tether.run", "tether.sweep.warm"]


@dataclass
class Stats:
    """What the executor did besides running tasks."""

    retried: int = 0  # attempts repeated (a bug, or a dead worker)
    workers_lost: int = 0
    workers_started: int = 0
    failed: int = 0  # tasks recorded with their error after MAX_ATTEMPTS failures


def _failed_row(task: Task, error: str, attempts: int) -> Row:
    return error_row(task, f"failed {attempts} times; last: {error}", attempts=attempts)


@dataclass
class _Job:
    task: Task
    attempts: int = 0
    t0: float = field(default_factory=time.perf_counter)


def run_here(tasks: Iterable[Task], stats: Stats) -> Iterator[Row]:
    """In this process, one after another (a bug is retried once, then a row)."""
    for task in tasks:
        for n in range(1, MAX_ATTEMPTS + 1):
            out = attempt(task)
            if isinstance(out, Row):
                yield out if n == 1 else _with_attempts(out, n)
                break
            if n == MAX_ATTEMPTS:
                stats.failed += 1
                yield _failed_row(task, out.error, n)
            else:
                stats.retried += 1


def _with_attempts(row: Row, n: int) -> Row:
    import dataclasses

    return dataclasses.replace(row, attempts=n)


# ------------------------------------------------------------------------ local processes


def _worker_main(conn: Connection, work: Work = attempt) -> None:
    """A local worker: tasks in, ``work(task)`` (rows, or failures) out, until told to
    stop."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)  # the parent handles Ctrl-C and stops us
    while True:
        try:
            msg = conn.recv()
        except (EOFError, OSError):
            return
        if msg is None:
            return
        seq, task = msg
        conn.send((seq, work(task)))


class _Slot:
    def __init__(self, ctx: Any, work: Work = attempt) -> None:
        parent, child = ctx.Pipe(duplex=True)
        self.conn: Connection = parent
        self.proc = ctx.Process(target=_worker_main, args=(child, work), daemon=True)
        self.proc.start()
        child.close()
        self.queue: collections.deque[tuple[int, _Job]] = collections.deque()

    def stop(self, kill: bool = False) -> None:
        with contextlib.suppress(OSError, ValueError):
            if kill:
                self.proc.kill()
            else:
                self.conn.send(None)
        self.proc.join(timeout=5)
        if self.proc.is_alive():
            self.proc.kill()
            self.proc.join()
        self.conn.close()


_CTX: Any = None
#: how often a pool given a ``stop`` event looks at it while its workers fly (s)
STOP_POLL_S = 0.05


def _context(preload: Sequence[str] = PRELOAD) -> Any:
    """The fork server's context; ``preload``: what it imports, set by the first pool of
    the process (the server is started once)."""
    global _CTX
    if _CTX is None:
        _CTX = mp.get_context("forkserver")
        _CTX.set_forkserver_preload(list(preload))
    return _CTX


def prestart(preload: Sequence[str] = PRELOAD) -> None:
    """Start the fork server now, so that its imports overlap whatever comes before the
    process's first pool (``run --verify`` plans and flies its own flight meanwhile)."""
    from multiprocessing import forkserver

    _context(preload)
    forkserver.ensure_running()


def run_local(
    tasks: Iterable[Any],
    workers: int,
    stats: Stats,
    on_assign: OnAssign | None = None,
    depth: int = 2,
    work: Work = attempt,
    give_up: GiveUp | None = None,
    preload: Sequence[str] = PRELOAD,
    stop: threading.Event | None = None,
) -> Iterator[Any]:
    """In ``workers`` local processes; rows as they complete. ``work`` and ``give_up``:
    what a worker does with a task and the result of one that failed every attempt (a
    sweep's rows by default); ``preload``: the modules the fork server imports, if this is
    the process's first pool (a sweep's warm every planner; seeded flights need less).
    ``stop``: set from another thread, the workers are killed and nothing more is yielded
    (within :data:`STOP_POLL_S`), for a pool driven from a thread of its own."""
    settle = functools.partial(_settle, give_up=give_up or _failed_row)
    source = iter(tasks)
    first = next(source, None)
    if first is None:
        return  # nothing to do: no workers started
    source = itertools.chain([first], source)
    ctx = _context(preload)
    retry: collections.deque[_Job] = collections.deque()
    slots = [_Slot(ctx, work) for _ in range(workers)]
    stats.workers_started += workers
    seq = 0
    exhausted = False
    try:
        while True:
            for slot in slots:  # keep every worker fed: one running, one queued
                while len(slot.queue) < depth:
                    if retry:
                        job = retry.popleft()
                    elif not exhausted:
                        task = next(source, None)
                        if task is None:
                            exhausted = True
                            break
                        job = _Job(task)
                    else:
                        break
                    seq += 1
                    slot.queue.append((seq, job))
                    try:
                        slot.conn.send((seq, job.task))
                    except OSError:
                        break  # it died: found below
                    if on_assign is not None and len(slot.queue) == 1:
                        on_assign(job.task, slot.proc.pid)
            if exhausted and not retry and not any(s.queue for s in slots):
                break
            timeout = None if stop is None else STOP_POLL_S
            ready = wait([s.conn for s in slots] + [s.proc.sentinel for s in slots], timeout)
            if stop is not None and stop.is_set():
                for slot in slots:
                    slot.stop(kill=True)
                return
            for i, slot in enumerate(list(slots)):
                if slot.conn in ready:
                    yield from _drain(slot, retry, stats, on_assign, settle)
                if slot.proc.sentinel in ready:  # it died: keep what it sent, retry the rest
                    yield from _drain(slot, retry, stats, on_assign, settle)
                    yield from _lost(slot, retry, stats, settle)
                    slot.stop(kill=True)
                    slots[i] = _Slot(ctx, work)
                    stats.workers_started += 1
    except BaseException:  # Ctrl-C, or the consumer stopped: do not wait for the tasks
        for slot in slots:
            slot.stop(kill=True)
        raise
    for slot in slots:
        slot.stop()


def _drain(
    slot: _Slot,
    retry: collections.deque[_Job],
    stats: Stats,
    on_assign: OnAssign | None,
    settle: Callable[..., Iterator[Any]],
) -> Iterator[Any]:
    while True:
        try:
            if not slot.conn.poll():
                return
            seq, out = slot.conn.recv()
        except (EOFError, OSError):
            return
        if not slot.queue or slot.queue[0][0] != seq:  # cannot happen: one worker, in order
            raise RuntimeError(f"sweep worker answered task {seq} out of order")
        _, job = slot.queue.popleft()
        if slot.queue and on_assign is not None:
            on_assign(slot.queue[0][1].task, slot.proc.pid)
        job.attempts += 1
        yield from settle(job, out, retry, stats)


def _settle(
    job: _Job,
    out: Any,
    retry: collections.deque[_Job],
    stats: Stats,
    give_up: GiveUp = _failed_row,
) -> Iterator[Any]:
    if not isinstance(out, Failure):
        retried = isinstance(out, Row) and job.attempts > 1
        yield _with_attempts(out, job.attempts) if retried else out
    elif job.attempts >= MAX_ATTEMPTS:
        stats.failed += 1
        yield give_up(job.task, out.error, job.attempts)
    else:
        stats.retried += 1
        retry.append(job)


def _lost(
    slot: _Slot,
    retry: collections.deque[_Job],
    stats: Stats,
    settle: Callable[..., Iterator[Any]] = _settle,
) -> Iterator[Any]:
    """A worker died: the task it was running failed an attempt; its queued one goes back."""
    stats.workers_lost += 1
    code = slot.proc.exitcode
    how = f"signal {-code}" if code is not None and code < 0 else f"exit code {code}"
    queued = list(slot.queue)
    slot.queue.clear()
    for k, (_, job) in enumerate(queued):
        if k == 0:
            job.attempts += 1
            yield from settle(job, Failure(f"its worker process died ({how})"), retry, stats)
        else:
            retry.appendleft(job)


# ----------------------------------------------------------------------------------- Dask


def _warm() -> str:
    """Run on every Dask worker before the sweep's tasks: import the heavy modules, load
    (or, on a fresh machine, compile and cache) numba's kernels, and say which Tether the
    worker has."""
    import tether.sweep.warm  # noqa: F401  (warms on import)

    return tether_version()


#: Dask: tasks go in batches of about this many seconds of work (tiny plan-only tasks would
#: otherwise cost the scheduler more than they do), at most MAX_BATCH tasks
BATCH_S = 0.25
MAX_BATCH = 64


def attempt_many(tasks: list[Task]) -> list[Row | Failure]:
    """:func:`~tether.sweep.attempt` for each task of a batch, on a Dask worker."""
    return [attempt(t) for t in tasks]


def run_dask(
    tasks: Iterable[Task],
    scheduler: str,
    workers: int,
    stats: Stats,
    *,
    connect_timeout_s: float = 10.0,
    window: int | None = None,
    client_hook: Callable[[Any], None] | None = None,
) -> Iterator[Row]:
    """On a Dask cluster (``scheduler``: an address, or ``"local"`` for a LocalCluster of
    ``workers`` processes). At most ``window`` batches are submitted at a time (default: 4
    per worker thread, at least 16), each of one task at first, then of as many as make
    about :data:`BATCH_S` seconds of work (by the tasks' mean time so far); each result is
    released once its rows are out. A task that failed goes again alone."""
    client, cluster = _connect(scheduler, workers, connect_timeout_s)
    try:
        _check_workers(client)
        if client_hook is not None:
            client_hook(client)
        threads = sum(client.nthreads().values()) or 1
        yield from _Batches(client, tasks, window or max(16, 4 * threads), stats).rows()
    finally:
        client.close()
        if cluster is not None:
            cluster.close()


def _connect(scheduler: str, workers: int, connect_timeout_s: float) -> tuple[Any, Any]:
    """A Dask client of ``scheduler``, and the LocalCluster it runs on (``None`` for an
    address); one line when Dask is missing or the scheduler cannot be reached."""
    try:
        from dask.distributed import Client, LocalCluster
    except ImportError:
        raise InputError(
            "--scheduler: Dask is not installed (pip install 'tether[dask]')"
        ) from None
    if scheduler == "local":
        with warnings.catch_warnings():  # "Hosting the HTTP server on port ... instead"
            warnings.simplefilter("ignore", UserWarning)
            cluster = LocalCluster(
                n_workers=workers,
                threads_per_worker=1,
                processes=True,
                dashboard_address=None,
                silence_logs=logging.CRITICAL,  # its shutdown chatter is not the user's
            )
        return Client(cluster), cluster
    try:
        return Client(scheduler, timeout=f"{connect_timeout_s}s"), None
    except (OSError, TimeoutError) as exc:
        raise InputError(f"--scheduler: cannot reach {scheduler}: {exc}") from None
    except ValueError as exc:  # "missing port number in address 'host'"...
        raise InputError(
            f"--scheduler: {scheduler!r} is not a scheduler address ({exc}); "
            "give tcp://HOST:PORT or 'local'"
        ) from None


def _check_workers(client: Any) -> None:
    """Warm every worker (:func:`_warm`); one line unless each runs this Tether version."""
    try:
        versions = set(client.run(_warm).values())
    except Exception as exc:  # a worker without Tether, or a broken install
        raise InputError(
            f"--scheduler: a worker cannot run Tether ({type(exc).__name__}: {exc}); "
            "install 'tether[dask]' on every worker"
        ) from None
    mine = tether_version()
    if versions - {mine}:
        raise InputError(
            f"--scheduler: the workers run Tether {', '.join(sorted(versions))}, "
            f"this client {mine}: install the same version on every worker"
        )


class _Batches:
    """The tasks submitted to ``client`` in batches, at most ``limit`` out at a time: one
    task per batch until a row has come back, and while a failed task waits to go again
    alone; then as many as make about :data:`BATCH_S` seconds by the tasks' mean wall time."""

    def __init__(self, client: Any, tasks: Iterable[Task], limit: int, stats: Stats) -> None:
        from dask.distributed import as_completed

        self.client = client
        self.source = iter(tasks)
        self.limit = limit
        self.stats = stats
        self.batches: dict[str, list[_Job]] = {}
        self.ac = as_completed()
        self.retry: collections.deque[_Job] = collections.deque()
        self.per_task_s = 0.0  # a running mean of the tasks' wall time, to size the batches
        self.done = 0
        self.seen: set[str] = set()  # the workers the scheduler listed

    def rows(self) -> Iterator[Row]:
        """Every task's row, as the batches complete (a failed task retried alone)."""
        self.watch()
        self.fill()
        while self.batches:
            fut = next(self.ac)
            self.watch()
            jobs = self.batches.pop(str(fut.key))
            try:
                outs: list[Row | Failure] = fut.result()
            except Exception as exc:  # KilledWorker, a lost connection...
                outs = [Failure(f"{type(exc).__name__}: {exc}")] * len(jobs)
            fut.release()
            for job, out in zip(jobs, outs, strict=True):
                job.attempts += 1
                if isinstance(out, Row):
                    self.done += 1
                    self.per_task_s += (out.wall_s - self.per_task_s) / min(self.done, 50)
                yield from _settle(job, out, self.retry, self.stats)
            self.fill()

    def batch_size(self) -> int:
        if not self.done or self.retry:
            return 1
        return max(1, min(MAX_BATCH, round(BATCH_S / max(self.per_task_s, 1e-6))))

    def submit(self, jobs: list[_Job]) -> None:
        key = f"tether-{jobs[0].task.task_id}-{jobs[0].attempts}-{len(jobs)}"
        fut = self.client.submit(attempt_many, [j.task for j in jobs], key=key, pure=False)
        self.batches[key] = jobs
        self.ac.add(fut)

    def fill(self) -> None:
        while len(self.batches) < self.limit:
            if self.retry:
                self.submit([self.retry.popleft()])  # alone: it failed once
                continue
            jobs = [_Job(t) for t in itertools.islice(self.source, self.batch_size())]
            if not jobs:
                return
            self.submit(jobs)

    def watch(self) -> None:
        """Count the workers that left the cluster since the last look (killed, or their
        machine gone: the scheduler reruns their tasks elsewhere, so no result says so)."""
        try:
            now = set(self.client.scheduler_info().get("workers", {}))
        except Exception:  # the scheduler is going: the results will say
            return
        self.stats.workers_lost += len(self.seen - now)
        self.seen.intersection_update(now)
        self.seen.update(now)


def cpu_count() -> int:
    """The CPUs this process may use (:func:`tether.prestart.cpus`)."""
    return cpus()
