"""``tether replay``: build the rerun recording of a run from its MCAP log alone."""

from __future__ import annotations

import argparse
from pathlib import Path

from telemetry.replay import replay
from tether.commands._common import check_output_file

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
    rrd = Path(args.rrd) if args.rrd else log.with_suffix(".replay.rrd")
    check_output_file("--rrd" if args.rrd else "the recording", rrd)
    r = replay(log, rrd)
    note = f" (log truncated: {r.messages_recovered} messages recovered)" if r.truncated else ""
    print(f"wrote {rrd} from {log}{note}")
    if args.spawn:
        from telemetry.rerun_log import open_viewer

        open_viewer(rrd)
    return 0
