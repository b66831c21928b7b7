"""``tether``: a thin command line over typed functions.

Each subcommand lives in ``tether/commands/<name>.py`` and exposes ``HELP``,
``add_arguments(parser)`` and ``run(args) -> int``. A :class:`TetherError` becomes one line on
stderr and its exit code (2 for bad input); nothing else is caught, so a bug still shows.
Ctrl-C and SIGTERM are one line too (``interrupted``, ``terminated``; exits 130 and 143).
"""

from __future__ import annotations

import _thread
import argparse
import importlib
import importlib.util
import re
import signal
import sys
import threading
import typing
import warnings
from collections.abc import Sequence

from scenarios.errors import TetherError
from tether import exits

#: Subcommands, in the order ``tether --help`` lists them.
COMMANDS = [
    "run",
    "plan",
    "radiomap",
    "fly",
    "review",
    "replay",
    "sweep",
    "reproduce",
    "calibrate",
    "scenario",
    "airframes",
]


def _available() -> list[str]:
    return [name for name in COMMANDS if importlib.util.find_spec(f"tether.commands.{name}")]


#: A value argparse would take for an option: a list starting with a negative number
#: (``--wind-mps -8,0``; it only knows a lone ``-8`` as a number).
_NEGATIVE_LIST = re.compile(r"-[0-9.][0-9.eE+-]*(\s*,\s*[-+]?[0-9.][0-9.eE+-]*)+")


def join_negative_values(argv: Sequence[str]) -> list[str]:
    """``argv`` with every ``--option -8,0`` written ``--option=-8,0``."""
    out: list[str] = []
    for tok in argv:
        prev = out[-1] if out else ""
        if _NEGATIVE_LIST.fullmatch(tok) and prev.startswith("--") and "=" not in prev:
            out[-1] = f"{prev}={tok}"
        else:
            out.append(tok)
    return out


class _Parser(argparse.ArgumentParser):
    """argparse with a one-line error (no usage dump) and exit code 2, which reads
    ``--wind-mps -8,0`` as the value it is (:func:`join_negative_values`)."""

    def error(self, message: str) -> typing.NoReturn:
        self.exit(2, f"{self.prog}: error: {message} (see {self.prog} --help)\n")

    def parse_known_args(self, args: typing.Any = None, namespace: typing.Any = None) -> typing.Any:
        if args is not None:
            args = join_negative_values(args)
        return super().parse_known_args(args, namespace)


class _Version(argparse.Action):
    """``tether --version``: the installed package's version, read only when asked."""

    def __call__(self, parser: typing.Any, *_args: typing.Any, **_kw: typing.Any) -> None:
        from importlib.metadata import PackageNotFoundError, version

        try:
            text = version("tether")
        except PackageNotFoundError:  # pragma: no cover - running from a bare checkout
            text = "unknown (not installed)"
        print(f"tether {text}")
        parser.exit(0)


def build_parser(only: str | None = None) -> argparse.ArgumentParser:
    """The command line; with ``only``, just that subcommand (a command imports only what it
    uses: ``tether plan`` loads no JSBSim, rerun or MCAP code)."""
    parser = _Parser(
        prog="tether",
        description="Plan and validate flights of cellular-connected drones.",
    )
    parser.add_argument(
        "--version", action=_Version, nargs=0, help="print the version of tether and exit"
    )
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")
    for name in _available():
        if only is not None and name != only:
            continue
        mod = importlib.import_module(f"tether.commands.{name}")
        p = sub.add_parser(name, help=mod.HELP, description=mod.HELP)
        mod.add_arguments(p)
        p.set_defaults(_run=mod.run)
    return parser


class Terminated(BaseException):
    """SIGTERM, raised where the program is (like Ctrl-C's KeyboardInterrupt), so the run
    unwinds: its logs are closed and its output folder unlocked."""


#: how soon a signal whose exception may have been swallowed is delivered again (s)
REDELIVER_S = 0.05

#: The exception each signal raises in the main thread.
_RAISES: dict[signal.Signals, type[BaseException]] = {
    signal.SIGINT: KeyboardInterrupt,
    signal.SIGTERM: Terminated,
}


def _in_flight(kind: type[BaseException]) -> bool:
    """Whether a ``kind`` is being handled in this thread (an ``except``, ``finally`` or
    ``__exit__`` running for it, or for an exception it led to)."""
    seen: set[int] = set()
    cur = sys.exc_info()[1]
    while cur is not None and id(cur) not in seen:
        if isinstance(cur, kind):
            return True
        seen.add(id(cur))
        cur = cur.__context__
    return False


class _Signals:
    """Ctrl-C and SIGTERM while :func:`main` runs: SIGTERM raises :class:`Terminated`,
    Ctrl-C :class:`KeyboardInterrupt`, and neither is lost when its exception is swallowed.

    Python runs a signal's handler wherever the main thread next checks for signals, and
    some places drop what it raises: CPython's parser, compiling a module being imported
    (seen: a SIGTERM during ``tether run``'s import of the flight code, and the run flew on
    and exited 4), C or Rust code that checks for signals, or a library's
    ``except BaseException``. Others report it through ``sys.unraisablehook`` and go on (a
    ctypes callback such as llvmlite's object-cache hook while numba compiles, a
    ``__del__``). So every raise is checked again :data:`REDELIVER_S` later, in the main
    thread: if its exception is not being handled there it was lost, and is raised again
    (and checked again); an unraisable one is raised again, quietly. Should the command
    still end first, :meth:`check` raises it then. A second signal from outside always
    raises (a second Ctrl-C cuts a run's wait for its logs short)."""

    def __init__(self) -> None:
        self.swallowed: signal.Signals | None = None
        self._checking: set[signal.Signals] = set()  # redeliveries under way
        self._timers: list[threading.Timer] = []
        self._lock = threading.Lock()
        self._active = False
        self._armed = False  # raising: see :meth:`arm`
        self._held: signal.Signals | None = None

    def __enter__(self) -> _Signals:
        # SIGINT's first: Python's own handler would raise in here, and the tests take
        # SIGTERM's handler as the sign that both are in
        self._previous = {
            sig: signal.signal(sig, self._handle) for sig in (signal.SIGINT, signal.SIGTERM)
        }
        self._hook = sys.unraisablehook
        sys.unraisablehook = self._unraisable
        self._active = True
        return self

    def arm(self) -> None:
        """Raise from here on; a signal that came since :meth:`__enter__` (held: raised there,
        before the caller's ``try``, it would be a traceback) is raised now."""
        self._armed = True
        if self._held is not None:
            sig, self._held = self._held, None
            self._handle(sig, None)

    def __exit__(self, *exc: object) -> None:
        with self._lock:  # no check is sent from here on; one already sent is ignored
            self._active = False
        for t in self._timers:
            t.cancel()
        sys.unraisablehook = self._hook
        for sig, previous in self._previous.items():
            signal.signal(sig, previous)

    def _handle(self, signum: int, frame: object) -> None:
        sig = signal.Signals(signum)
        if not self._armed:
            self._held = sig
            return
        kind = _RAISES[sig]
        if sig in self._checking:  # our own check, not a signal from outside
            self._checking.discard(sig)
            if not self._active or _in_flight(kind):
                self.swallowed = None
                return  # raised, and being handled: let the clean-up go on
        self.swallowed = sig
        self._deliver_again(sig)
        raise kind("terminated (SIGTERM)") if kind is Terminated else kind()

    def _deliver_again(self, sig: signal.Signals) -> None:
        def again() -> None:
            with self._lock:
                if self._active:
                    self._checking.add(sig)
                    _thread.interrupt_main(sig)  # the handler runs in the main thread

        timer = threading.Timer(REDELIVER_S, again)
        timer.daemon = True
        timer.start()
        self._timers.append(timer)

    def _unraisable(self, unraisable: typing.Any) -> None:
        exc = unraisable.exc_value
        if not isinstance(exc, (KeyboardInterrupt, Terminated)):
            self._hook(unraisable)
            return
        sig = signal.SIGTERM if isinstance(exc, Terminated) else signal.SIGINT
        self.swallowed = sig
        self._deliver_again(sig)  # found not in flight, it is raised again

    def check(self) -> None:
        """Raise a swallowed signal that was not delivered again before the command ended."""
        if self.swallowed == signal.SIGTERM:
            raise Terminated("terminated (SIGTERM)")
        if self.swallowed == signal.SIGINT:
            raise KeyboardInterrupt


def main(argv: Sequence[str] | None = None) -> int:
    """Run one command; its exit code (:mod:`tether.exits`).

    SIGTERM is handled like Ctrl-C for the duration (one line, logs closed; exit 143 rather
    than 130), also while the commands are still importing, neither is lost when a library
    swallows its exception (:class:`_Signals`), and warnings are held back: a failing
    command prints its one error line alone, a succeeding one its warnings after its
    output, one line each.
    """
    args = list(sys.argv[1:] if argv is None else argv)
    command = f"tether {args[0]}" if args and args[0] in COMMANDS else "tether"
    with _Signals() as signals:
        try:
            signals.arm()
            with warnings.catch_warnings(record=True) as caught:
                warnings.simplefilter("default")
                code, command = _main(args)
            if code not in (exits.INTERRUPTED, exits.TERMINATED):
                signals.check()
            if code == exits.OK or code in (exits.INFEASIBLE, exits.FAILED):
                for w in caught:
                    print(f"{command}: warning: {_one_line(str(w.message))}", file=sys.stderr)
            return code
        except BaseException as exc:
            if _caused_by(exc, Terminated):
                print(f"{command}: terminated", file=sys.stderr)
                return exits.TERMINATED
            if _caused_by(exc, KeyboardInterrupt):
                # also Ctrl-C inside a numba kernel ("returned a result with an exception
                # set") or an import (whatever the importer wrapped it in)
                print(f"{command}: interrupted", file=sys.stderr)
                return exits.INTERRUPTED
            raise


def _main(argv: Sequence[str]) -> tuple[int, str]:
    """``(exit code, "tether COMMAND")``; interrupts propagate to :func:`main`."""
    from tether.prestart import early

    early(argv)  # --verify's fork server warms while the command imports and plans
    parser = build_parser(argv[0] if argv and argv[0] in COMMANDS else None)
    try:
        args = parser.parse_args(argv)
    except SystemExit as exc:  # --help, or a usage error already printed on one line
        return int(exc.code or 0), "tether"
    command = f"tether {args.command}"
    try:
        return int(args._run(args)), command
    except TetherError as exc:
        print(f"{command}: error: {_one_line(str(exc))}", file=sys.stderr)
        return exc.exit_code, command
    except BrokenPipeError:  # e.g. `tether plan --json | head`
        sys.stderr.close()
        return 0, command


def _one_line(text: str) -> str:
    """``text`` on one line (a message quoting a file's text could hold a newline)."""
    return " ".join(text.split("\n")).strip()


def _caused_by(exc: BaseException, kind: type[BaseException]) -> bool:
    """Whether ``exc`` or an exception anywhere in its chain of causes is a ``kind``."""
    seen: set[int] = set()
    cur: BaseException | None = exc
    while cur is not None and id(cur) not in seen:
        if isinstance(cur, kind):
            return True
        seen.add(id(cur))
        cur = cur.__cause__ or cur.__context__
    return False


if __name__ == "__main__":
    sys.exit(main())
