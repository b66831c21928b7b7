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


class WorkerError(RuntimeError):
    """The worker failed in a way that is not the user's input (a bug, or it died)."""


def can_stream() -> bool:
    """Whether a run here may use a worker: two CPUs or more, and allowed to have children."""
    try:
        cpus = len(os.sched_getaffinity(0))
    except AttributeError:  # pragma: no cover - not Linux
        cpus = os.cpu_count() or 1
    return cpus >= 2 and not multiprocessing.current_process().daemon


class TelemetryWorker:
    """The process and its connection; :meth:`begin`, :meth:`add` ... :meth:`finish` per run.

    The process is ``python -m scenarios.telemetry_worker`` on one end of a socket pair (not
    a ``multiprocessing`` child: those re-run the parent's main script, which a script
    without a main guard or a ``python -`` session cannot take)."""

    def __init__(self) -> None:
        ours, theirs = socket.socketpair()
        env = dict(os.environ, PYTHONPATH=os.pathsep.join(p or os.curdir for p in sys.path))
        with theirs:
            self._proc = subprocess.Popen(
                [sys.executable, "-m", "scenarios.telemetry_worker", str(theirs.fileno())],
                pass_fds=(theirs.fileno(),),
                stdin=subprocess.DEVNULL,
                env=env,
            )
        self._conn = multiprocessing.connection.Connection(ours.detach())
        self._busy = False

    @property
    def alive(self) -> bool:
        return self._proc.poll() is None

    def begin(self, setup: TelemetrySetup) -> None:
        """Start a run's telemetry (its logs are opened in the worker)."""
        if self._busy:
            raise RuntimeError("TelemetryWorker: a run is already in progress")
        self._busy = True
        self._send(("begin", setup))

    def add(self, block: TrackBlock) -> None:
        """The run's next samples (no reply: the flight goes on)."""
        self._send(("add", block))

    def finish(self, end: FlightEnd) -> TelemetryResult:
        """End the run and wait for its result (raises what the worker raised)."""
        self._send(("finish", end))
        self._busy = False
        kind, payload = self._recv()
        if kind == "ok":
            result: TelemetryResult = payload
            return result
        if kind == "input":
            raise InputError(payload)
        raise WorkerError(f"the telemetry worker failed:\n{payload}")

    def abort(self) -> None:
        """Drop the run in progress (its logs are closed as they are)."""
        if self._busy and self.alive:
            self._busy = False
            self._send(("abort", None))
            self._recv()

    def close(self) -> None:
        """Stop the process: a run in progress is aborted (its logs closed) first; between
        runs it holds nothing, so it is not waited for (it may still be importing)."""
        if self.alive:
            with contextlib.suppress(WorkerError):
                self.abort()
            self._proc.kill()
            self._proc.wait()
        self._conn.close()

    def _send(self, msg: tuple[str, Any]) -> None:
        try:
            self._conn.send(msg)
        except (BrokenPipeError, ConnectionResetError, EOFError):
            raise WorkerError(self._death()) from None

    def _recv(self) -> tuple[str, Any]:
        try:
            reply: tuple[str, Any] = self._conn.recv()
        except (EOFError, ConnectionResetError):
            raise WorkerError(self._death()) from None
        return reply

    def _death(self) -> str:
        try:
            code = self._proc.wait(timeout=1)
        except subprocess.TimeoutExpired:
            code = None
        return f"the telemetry worker died (exit code {code})"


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
    whatever comes before the first flight)."""
    if can_stream():
        shared()


def shutdown() -> None:
    """Stop this process's worker, if any."""
    global _shared
    if _shared is not None:
        _shared.close()
        _shared = None


def _serve(conn: multiprocessing.connection.Connection) -> None:
    """The worker's loop: one :class:`RunTelemetry` at a time."""
    # Lower priority than the flight: where the two share a core, the flight goes first (the
    # worker catches up while the run waits for it at the end, when nothing competes).
    with contextlib.suppress(OSError):
        os.nice(NICE)
    import telemetry.mcap_log  # noqa: F401 - the imports a run needs, before the first one
    import telemetry.rerun_log  # noqa: F401
    from telemetry import _kernels

    _kernels.warm_up()

    tel: RunTelemetry | None = None
    failed: tuple[str, str] | None = None  # (kind, text): the run's first failure
    while True:
        try:
            kind, payload = conn.recv()
        except (EOFError, OSError, KeyboardInterrupt):
            # the run's process is gone mid-run (it crashed, or was stopped): close the logs
            # as they are, with what was flown so far (no /summary, no tether.flight record)
            if tel is not None:
                with contextlib.suppress(Exception):
                    tel.abort()
            return
        try:
            if kind == "begin":
                tel, failed = None, None
                tel = RunTelemetry(payload)
            elif kind == "add":
                if failed is None and tel is not None:
                    tel.add(payload)
            elif kind == "finish":
                if failed is None and tel is not None:
                    result = tel.finish(payload)
                    tel = None
                    conn.send(("ok", result))
                    continue
                conn.send(failed or ("error", "finish without begin"))
                tel = None
            elif kind == "abort":
                if tel is not None:
                    tel.abort()
                tel, failed = None, None
                conn.send(("ok", None))
        except InputError as exc:
            failed = failed or ("input", str(exc))
        except OSError as exc:
            where = f" {exc.filename}" if exc.filename else ""
            failed = failed or ("input", f"--out: cannot write{where}: {exc.strerror or exc}")
        except Exception:  # noqa: BLE001 - reported to the run, which raises it
            failed = failed or ("error", traceback.format_exc())
        if failed is not None and kind == "finish":
            conn.send(failed)
            tel = None
        if failed is not None and tel is not None:
            # already failing: the first failure is the one reported
            with contextlib.suppress(Exception):
                tel.abort()
            tel = None


if __name__ == "__main__":
    _serve(multiprocessing.connection.Connection(int(sys.argv[1])))
