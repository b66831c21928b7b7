"""``tether replay``: build the rerun recording of a run from its MCAP log alone."""

from __future__ import annotations

import argparse
import os
from pathlib import Path

from scenarios.errors import InputError
from telemetry.replay import replay
from tether.commands._common import check_output_file, check_run_log
from tether.outputs import check_not_input

HELP = "build a rerun recording (.rrd) from a run's MCAP log alone"


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("log", metavar="LOG.mcap", help="a log written by tether run")
    p.add_argument(
        "--rrd",
        metavar="FILE",
        help="output recording [default: LOG with the suffix .replay.rrd, beside it]",
    )
    p.add_argument("--spawn", action="store_true", help="open the recording in the rerun viewer")


def run(args: argparse.Namespace) -> int:
    log = Path(args.log)
    check_run_log(args.log, f"tether review {args.log} --scenario SCENARIO writes its run.rrd")
    if args.rrd is not None and not args.rrd.strip():
        raise InputError("--rrd: an empty file name")
    rrd = Path(args.rrd) if args.rrd else log.with_suffix(".replay.rrd")
    option = "--rrd" if args.rrd else "the recording"
    check_output_file(option, rrd)
    check_not_input(option, [rrd], [log])
    # written whole under a temporary name beside it, then renamed: stopped on the way (Ctrl-C,
    # a full disk), the recording that was there stays as it was
    tmp = rrd.with_name(f".{rrd.name}.{os.getpid()}.tmp")
    try:
        r = replay(log, tmp)
        os.replace(tmp, rrd)
    except OSError as exc:
        raise InputError(f"{option}: cannot write {rrd}: {exc.strerror or exc}") from None
    except InputError as exc:
        raise InputError(str(exc).replace(str(tmp), str(rrd))) from None
    finally:
        tmp.unlink(missing_ok=True)
    how = "damaged" if r.damaged else "truncated"
    note = f" (log {how}: {r.messages_recovered} messages recovered)" if r.truncated else ""
    print(f"wrote {rrd} from {log}{note}")
    if args.spawn:
        from telemetry.rerun_log import open_viewer

        open_viewer(rrd)
    return 0
