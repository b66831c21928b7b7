"""A second process that measures and logs a run while it flies.

The flight hands its samples, a few simulated seconds at a time (``flightsim.simulate.
BLOCK_S``), to :meth:`TelemetryWorker.add`; the worker, a fresh Python process at a lower
priority than the flight, feeds them to a :class:`telemetry.stream.RunTelemetry` as they
come, so when the flight ends only its last block is left to measure, and the logs to close.
The worker imports the log libraries (rerun takes about 0.3 s) as soon as it starts, which
:func:`prestart` lets ``tether run`` do before it loads the scenario and plans. One worker
serves the runs of a process one after another.

Used where a run has a core to spare: ``RunOptions.telemetry = "auto"`` (``tether run``'s
default) picks it on two CPUs or more, outside a daemonic pool worker; sweeps keep their runs
inline, since their workers already fill the cores.
"""

from __future__ import annotations

import atexit
import contextlib
import multiprocessing
import multiprocessing.connection
import os
import socket
import subprocess
import sys
import traceback
from typing import Any

from flightsim.track import TrackBlock
from scenarios.errors import InputError
from telemetry.stream import FlightEnd, RunTelemetry, TelemetryResult, TelemetrySetup

#: The worker's niceness above the flight's process (its threads, rerun's among them, too).
NICE = 10
#: How long a run waits for a worker that closes an aborted run's logs and makes no progress
#: (uses no CPU) before killing it (s). A worker that is working is waited for: on a loaded
#: machine closing the logs takes many times what it takes on a quiet one.
ABORT_TIMEOUT_S = 10.0
#: how long an interrupted run waits for a worker closing its logs that makes no progress (s)
END_GRACE_S = 2.0
#: however busy the worker, an interrupted or aborted run waits for it at most this long (s)
MAX_WAIT_S = 120.0


#: The worker's bootstrap: ``python -I`` (no current folder, no ``PYTHON*`` variables, no
#: user site) puts only the interpreter's own paths on ``sys.path``; the folders
#: :func:`import_paths` gives follow, and nothing else.
_BOOTSTRAP = (
    "import sys; sys.path[:0] = [p for p in sys.argv[2:] if p not in sys.path]; "
    "from tether.worker import main; main(int(sys.argv[1]))"
)


def worker_command() -> list[str]:
    """The worker's command line before its arguments (the socket's file descriptor, then
    :func:`import_paths`)."""
    return [sys.executable, "-I", "-c", _BOOTSTRAP]


def import_paths() -> list[str]:
    """Where the worker imports from beyond the interpreter's own paths: the folder this
    Tether was imported from (its checkout, or site-packages) first, then this process's
    absolute ``sys.path`` entries except the current folder (a ``concurrent.py`` or
    ``numpy.py`` there must never run in the worker, as it did when ``python -m`` put the
    current folder first)."""
    here = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
    cwd = os.getcwd()
    paths = [here]
    for p in sys.path:
        usable = p and os.path.isabs(p) and os.path.realpath(p) != os.path.realpath(cwd)
        if usable and p not in paths:
            paths.append(p)
    return paths


class WorkerError(RuntimeError):
    """The worker failed in a way that is not the user's input (a bug, or it died)."""


def can_stream() -> bool:
    """Whether a run here may use a worker: two CPUs or more, and allowed to have children."""
    from tether.prestart import cpus

    return cpus() >= 2 and not multiprocessing.current_process().daemon


class TelemetryWorker:
    """The process and its connection; :meth:`begin`, :meth:`add` ... :meth:`finish` (or
    :meth:`abort`) per run.

    The process is ``python -I`` running :func:`main` (:func:`worker_command`: nothing is
    imported from the current folder) on one end of a socket pair (not
    a ``multiprocessing`` child: those re-run the parent's main script, which a script
    without a main guard or a ``python -`` session cannot take), in a process group of its
    own, so a Ctrl-C at the terminal reaches only the run, which then aborts the worker's run
    (not a session of its own: with the kernel's autogroup scheduling that would make it an
    equal of the flight, whatever its niceness). Every
    message carries its run's number and the worker answers each ``finish`` and ``abort``
    once, with that number; an answer to an earlier run (one given up on) is skipped. A
    worker that fails to answer as it should is killed, and :func:`shared` starts another.
    """

    def __init__(self) -> None:
        ours, theirs = socket.socketpair()
        with theirs:
            try:
                self._proc = subprocess.Popen(
                    [*worker_command(), str(theirs.fileno()), *import_paths()],
                    pass_fds=(theirs.fileno(),),
                    stdin=subprocess.DEVNULL,
                    process_group=0,  # not the terminal's: Ctrl-C goes to the run alone
                )
            except OSError as exc:  # no permission, no process left, no memory to fork
                ours.close()
                raise WorkerError(f"the telemetry worker could not start: {exc}") from exc
        self._conn = multiprocessing.connection.Connection(ours.detach())
        self._runs = 0  # runs begun
        self._run: int | None = None  # the run in progress

    @property
    def alive(self) -> bool:
        return self._proc.poll() is None

    def begin(self, setup: TelemetrySetup) -> None:
        """Start a run's telemetry (its logs are opened in the worker)."""
        if self._run is not None:
            raise RuntimeError("TelemetryWorker: a run is already in progress")
        self._runs += 1
        self._run = self._runs
        self._send(("begin", self._run, setup))

    def add(self, block: TrackBlock) -> None:
        """The run's next samples (no answer: the flight goes on)."""
        self._send(("add", self._run, block))

    def finish(self, end: FlightEnd) -> TelemetryResult:
        """End the run and wait for its result (raises what the worker raised)."""
        run, self._run = self._run, None
        self._send(("finish", run, end))
        kind, payload = self._answer(run)
        if kind == "ok":
            result: TelemetryResult = payload
            return result
        if kind == "input":
            raise InputError(payload)
        raise WorkerError(f"the telemetry worker failed:\n{payload}")

    def abort(self, end: FlightEnd | None = None) -> None:
        """Drop the run in progress (the worker closes its logs as they are, with ``end`` as
        their ``tether.flight`` record)."""
        run, self._run = self._run, None
        if run is not None and self.alive:
            self._send(("abort", run, end))
            self._answer(run, timeout_s=ABORT_TIMEOUT_S)

    def close(self) -> None:
        """Stop the process: a run in progress is aborted (its logs closed) first; between
        runs it holds nothing, so it is not waited for (it may still be importing)."""
        if self.alive:
            with contextlib.suppress(WorkerError):
                self.abort()
        self._kill()

    def _kill(self) -> None:
        if self.alive:
            self._proc.kill()
        self._proc.wait()
        self._conn.close()

    def _send(self, msg: tuple[str, int | None, Any]) -> None:
        try:
            self._conn.send(msg)
        except (OSError, EOFError):
            raise WorkerError(self._death()) from None

    def _answer(self, run: int | None, timeout_s: float | None = None) -> tuple[str, Any]:
        """The worker's answer for ``run``; anything going wrong meanwhile (the worker dies,
        makes no progress for ``timeout_s``, or the wait is interrupted) kills the worker."""
        idle = _Idle(self._proc.pid, timeout_s)
        try:
            while True:
                if not self._conn.poll(0.25):
                    if not self.alive:
                        raise WorkerError(self._death())
                    if idle.over(0.25):
                        raise WorkerError(
                            f"the telemetry worker did not answer in {timeout_s:g} s of no progress"
                        )
                    continue
                kind, answered, payload = self._conn.recv()
                if answered == run:
                    return kind, payload
                # an answer to a run given up on earlier: not this one's
        except (OSError, EOFError):
            self._kill()
            raise WorkerError(self._death()) from None
        except BaseException:
            # interrupted (Ctrl-C, SIGTERM) while the worker ends or drops its run: let it
            # close the logs whole first (a log cut mid-write would be renamed into place),
            # while it makes progress, or for END_GRACE_S of none; a second interrupt cuts
            # that short
            with contextlib.suppress(BaseException):
                grace = _Idle(self._proc.pid, END_GRACE_S)
                while not self._conn.poll(0.1) and self.alive and not grace.over(0.1):
                    pass
                if self._conn.poll(0):
                    self._conn.recv()
            self._kill()
            raise

    def _death(self) -> str:
        try:
            code = self._proc.wait(timeout=1)
        except subprocess.TimeoutExpired:
            code = None
        return f"the telemetry worker died (exit code {code})"


class _Idle:
    """How long a process has made no progress (used no CPU and was not waiting for one),
    against a limit: a wait for a worker measured in its idleness rather than in wall time,
    so a loaded machine, where the worker gets the CPU in slices or waits its turn for one,
    does not cut it off. At most :data:`MAX_WAIT_S` in all."""

    def __init__(self, pid: int, limit_s: float | None) -> None:
        self._stat = f"/proc/{pid}/stat"
        self._limit_s = limit_s
        self._cpu = self._sample()[0]
        self._idle_s = 0.0
        self._total_s = 0.0

    def _sample(self) -> tuple[float | None, bool]:
        """``(CPU seconds used, whether it is runnable)`` from ``/proc``."""
        try:
            with open(self._stat, encoding="ascii") as f:
                fields = f.read().rsplit(")", 1)[1].split()
        except (OSError, IndexError):
            return None, False  # gone, or no /proc: every interval counts as idle
        cpu = (int(fields[11]) + int(fields[12])) / os.sysconf("SC_CLK_TCK")
        return cpu, fields[0] == "R"

    def over(self, interval_s: float) -> bool:
        """After another ``interval_s`` of waiting: whether the limit is reached."""
        if self._limit_s is None:
            return False
        cpu, runnable = self._sample()
        used = cpu is not None and self._cpu is not None and cpu > self._cpu
        progressed = used or runnable
        self._cpu = cpu
        self._idle_s = 0.0 if progressed else self._idle_s + interval_s
        self._total_s += interval_s
        return self._idle_s >= self._limit_s or self._total_s >= MAX_WAIT_S


_shared: TelemetryWorker | None = None


def shared() -> TelemetryWorker:
    """This process's worker, started on first use (or again if it died)."""
    global _shared
    if _shared is None or not _shared.alive:
        if _shared is not None:
            _shared.close()
        _shared = TelemetryWorker()
        atexit.register(shutdown)
    return _shared


def prestart() -> None:
    """Start this process's worker now if runs here will use one (its imports then overlap
    whatever comes before the first flight). A worker that cannot start is left for the run
    to find (it then measures in its own process)."""
    if can_stream():
        with contextlib.suppress(WorkerError):
            shared()


def shutdown() -> None:
    """Stop this process's worker, if any."""
    global _shared
    if _shared is not None:
        _shared.close()
        _shared = None


def _serve(conn: multiprocessing.connection.Connection) -> None:
    """The worker's loop: one :class:`RunTelemetry` at a time, one answer to each ``finish``
    and ``abort``."""
    # First the plan's kernels that the run's own process leaves to this one, at the run's
    # priority: on a fresh install the run compiles exact's search meanwhile, then loads these
    # from numba's cache (planning.warm); the flight starts after both.
    from planning.warm import warm_setup

    warm_setup()
    # Lower priority than the flight: where the two share a core, the flight goes first (the
    # worker catches up while the run waits for it at the end, when nothing competes).
    with contextlib.suppress(OSError):
        os.nice(NICE)
    import telemetry.mcap_log  # the imports a run needs, before the first one
    import telemetry.rerun_log  # noqa: F401
    from telemetry.link import warm_up

    warm_up()

    run: int | None = None  # the run in progress
    tel: RunTelemetry | None = None
    failed: tuple[str, str] | None = None  # (kind, text): the run's first failure
    while True:
        try:
            kind, rid, payload = conn.recv()
        except (EOFError, OSError):
            # the run's process is gone mid-run (it crashed, or was killed): close the logs
            # as they are, with what was flown so far (no /summary, no tether.flight record)
            _abort(tel)
            return
        if kind == "begin":
            _abort(tel)
            run, tel, failed = rid, None, None
            try:
                tel = RunTelemetry(payload)
            except Exception as exc:  # the run is told at its finish
                failed = _failure(exc)
            continue
        if rid != run:
            continue  # a message of a run given up on
        answer: tuple[str, Any] | None = None
        if kind == "add":
            if tel is not None:
                try:
                    tel.add(payload)
                except Exception as exc:  # the run is told at its finish
                    failed = _failure(exc)
                    _abort(tel)
                    tel = None
        elif kind == "finish":
            answer = failed or ("error", "finish without a run")
            if tel is not None:
                try:
                    answer = ("ok", tel.finish(payload))
                except Exception as exc:  # reported to the run
                    answer = _failure(exc)
                    _abort(tel)
            run, tel, failed = None, None, None
        elif kind == "abort":
            _abort(tel, payload)
            run, tel, failed = None, None, None
            answer = ("ok", None)
        if answer is not None:
            try:
                conn.send((answer[0], rid, answer[1]))
            except OSError:
                return  # the run's process is gone


def _abort(tel: RunTelemetry | None, end: FlightEnd | None = None) -> None:
    """Close a run's logs as they are (``end``: their ``tether.flight`` record); already
    failing, so quietly."""
    if tel is not None:
        with contextlib.suppress(Exception):
            tel.abort(end)


def _failure(exc: BaseException) -> tuple[str, str]:
    """How a failure is told to the run: ``("input", one line)`` for the user's input (the
    run raises it as an ``InputError``), ``("error", traceback)`` for anything else."""
    if isinstance(exc, InputError):
        return "input", str(exc)
    if isinstance(exc, OSError):
        where = f" {exc.filename}" if exc.filename else ""
        return "input", f"--out: cannot write{where}: {exc.strerror or exc}"
    return "error", "".join(traceback.format_exception(exc))


def main(fd: int) -> None:
    """The worker process's entry point (see :func:`worker_command`): serve on socket ``fd``."""
    _serve(multiprocessing.connection.Connection(fd))
