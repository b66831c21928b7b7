"""``tether``: a thin command line over typed functions.

Each subcommand lives in ``tether/commands/<name>.py`` and exposes ``HELP``,
``add_arguments(parser)`` and ``run(args) -> int``. A :class:`TetherError` becomes one line on
stderr and its exit code (2 for bad input); nothing else is caught, so a bug still shows.
Ctrl-C and SIGTERM are one line too (``interrupted``, ``terminated``; exits 130 and 143).
"""

from __future__ import annotations

import argparse
import importlib
import importlib.util
import signal
import sys
import typing
import warnings
from collections.abc import Sequence

from scenarios.errors import TetherError
from tether import exits

#: Subcommands, in the order ``tether --help`` lists them.
COMMANDS = [
    "run",
    "plan",
    "fly",
    "review",
    "replay",
    "sweep",
    "reproduce",
    "scenario",
    "airframes",
]


def _available() -> list[str]:
    return [name for name in COMMANDS if importlib.util.find_spec(f"tether.commands.{name}")]


class _Parser(argparse.ArgumentParser):
    """argparse with a one-line error (no usage dump) and exit code 2."""

    def error(self, message: str) -> typing.NoReturn:
        self.exit(2, f"{self.prog}: error: {message} (see {self.prog} --help)\n")


def build_parser(only: str | None = None) -> argparse.ArgumentParser:
    """The command line; with ``only``, just that subcommand (a command imports only what it
    uses: ``tether plan`` loads no JSBSim, rerun or MCAP code)."""
    parser = _Parser(
        prog="tether",
        description="Plan and validate flights of cellular-connected drones.",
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


def _terminate(signum: int, frame: object) -> None:
    raise Terminated("terminated (SIGTERM)")


def main(argv: Sequence[str] | None = None) -> int:
    """Run one command; its exit code (:mod:`tether.exits`).

    SIGTERM is handled like Ctrl-C for the duration (one line, logs closed; exit 143 rather
    than 130), also while the commands are still importing, and warnings are held back: a
    failing command prints its one error line alone, a succeeding one its warnings after
    its output, one line each.
    """
    previous = signal.signal(signal.SIGTERM, _terminate)
    args = list(sys.argv[1:] if argv is None else argv)
    command = f"tether {args[0]}" if args and args[0] in COMMANDS else "tether"
    try:
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("default")
            code, command = _main(args)
        if code == exits.OK or code in (exits.INFEASIBLE, exits.FAILED):
            for w in caught:
                print(f"{command}: warning: {_one_line(str(w.message))}", file=sys.stderr)
        return code
    except BaseException as exc:
        if _caused_by(exc, Terminated):
            print(f"{command}: terminated", file=sys.stderr)
            return exits.TERMINATED
        if _caused_by(exc, KeyboardInterrupt):
            # also Ctrl-C inside a numba kernel ("returned a result with an exception set") or
            # an import (whatever the importer wrapped it in)
            print(f"{command}: interrupted", file=sys.stderr)
            return exits.INTERRUPTED
        raise
    finally:
        signal.signal(signal.SIGTERM, previous)


def _main(argv: Sequence[str]) -> tuple[int, str]:
    """``(exit code, "tether COMMAND")``; interrupts propagate to :func:`main`."""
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
