"""``tether``: a thin command line over typed functions.

Each subcommand lives in ``tether/commands/<name>.py`` and exposes ``HELP``,
``add_arguments(parser)`` and ``run(args) -> int``. A :class:`TetherError` becomes one line on
stderr and its exit code (2 for bad input); nothing else is caught, so a bug still shows.
"""

from __future__ import annotations

import argparse
import importlib
import importlib.util
import sys
import typing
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


def main(argv: Sequence[str] | None = None) -> int:
    argv = list(sys.argv[1:] if argv is None else argv)
    parser = build_parser(argv[0] if argv and argv[0] in COMMANDS else None)
    try:
        args = parser.parse_args(argv)
    except SystemExit as exc:  # --help, or a usage error already printed on one line
        return int(exc.code or 0)
    try:
        return int(args._run(args))
    except TetherError as exc:
        print(f"tether {args.command}: error: {exc}", file=sys.stderr)
        return exc.exit_code
    except BrokenPipeError:  # e.g. `tether plan --json | head`
        sys.stderr.close()
        return 0
    except KeyboardInterrupt:
        print(f"tether {args.command}: interrupted", file=sys.stderr)
        return exits.INTERRUPTED
    except SystemError as exc:
        # Ctrl-C inside a numba kernel surfaces as "returned a result with an exception set"
        if not _caused_by(exc, KeyboardInterrupt):
            raise
        print(f"tether {args.command}: interrupted", file=sys.stderr)
        return exits.INTERRUPTED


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
