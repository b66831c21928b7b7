"""Long numba kernels run where Ctrl-C and SIGTERM are still seen.

A numba kernel holds the thread that calls it until it returns, and Python runs a signal's
handler only in the main thread, between bytecodes: a search of minutes ignored SIGTERM for
minutes. :func:`call` runs such a kernel (compiled ``nogil=True``) on a worker thread while the
main thread waits in steps of :data:`POLL_S`; a signal handler then runs within that step and
its exception (``KeyboardInterrupt``, the CLI's ``Terminated``) propagates from :func:`call`
as from any Python code. The interrupted kernel is left to finish on its daemon thread, which
ends with the process (the CLI exits on a signal). The worker threads are kept for the next
calls (a thread's start costs more than a small search). ``grid-exact`` returns to Python at bounded
intervals instead (:mod:`planning.grid_exact`).
"""

from __future__ import annotations

import os
import queue
import threading
from collections.abc import Callable
from typing import Any

#: How often (s) the waiting main thread wakes to let a signal's handler run.
POLL_S = 0.05


class _Job:
    """One kernel call handed to a worker: its result or exception, and when it is done."""

    def __init__(self, kernel: Callable[..., Any], args: tuple[Any, ...]) -> None:
        self.kernel = kernel
        self.args = args
        self.out: Any = None
        self.err: BaseException | None = None
        self.done = threading.Event()


class _Worker:
    """A daemon thread that runs the jobs put to it, one at a time, and goes back to the
    idle workers before it says a job is done (so the next call finds it idle)."""

    def __init__(self) -> None:
        self.todo: queue.SimpleQueue[_Job] = queue.SimpleQueue()
        threading.Thread(target=self._run, name="tether-kernel", daemon=True).start()

    def _run(self) -> None:
        while True:
            job = self.todo.get()
            try:
                job.out = job.kernel(*job.args)
            except BaseException as exc:  # handed to the caller
                job.err = exc
            job.kernel = job.args = None  # type: ignore[assignment]
            with _LOCK:
                _IDLE.append(self)
            job.done.set()


_LOCK = threading.Lock()
_IDLE: list[_Worker] = []


def _forget_workers() -> None:
    """In a forked child: the parent's workers' threads do not exist there (and the lock
    may have been held by one of them at the fork)."""
    global _LOCK
    _LOCK = threading.Lock()
    _IDLE.clear()


os.register_at_fork(after_in_child=_forget_workers)


def call(kernel: Callable[..., Any], *args: Any) -> Any:
    """``kernel(*args)``, on a worker thread when called from the main thread (directly
    otherwise: only the main thread runs signal handlers). The kernel's result, or its
    exception, is this function's. Workers are kept between calls (starting a thread costs
    more than a small kernel); a worker whose kernel was interrupted finishes it, then
    serves again."""
    if threading.current_thread() is not threading.main_thread():
        return kernel(*args)
    with _LOCK:
        worker = _IDLE.pop() if _IDLE else None
    if worker is None:
        worker = _Worker()
    job = _Job(kernel, args)
    worker.todo.put(job)
    while not job.done.wait(POLL_S):
        pass
    if job.err is not None:
        raise job.err
    return job.out
