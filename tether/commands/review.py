"""``tether review``: re-measure a run from its MCAP log alone and set planned beside flown."""

from __future__ import annotations

import argparse
from pathlib import Path

from scenarios.errors import InputError
from telemetry.report import outage_rows, planned_vs_flown, verdict_line
from telemetry.review import AGREE_TOL_S, Review, review_log
from tether import exits
from tether.commands._common import check_output_file, check_run_log, print_json, table

HELP = "read a run's MCAP log (a truncated one too), recompute its outages, print planned vs flown"


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument(
        "log",
        metavar="LOG",
        help="a log written by tether run; with --scenario, any drone's flight log (PX4 .ulg, "
        "ArduPilot .bin/.log, MAVLink .tlog, GPX, MCAP with fixes), recognised by content",
    )
    p.add_argument(
        "--scenario",
        metavar="SCENARIO",
        help="review the log's flown track against this scenario's stations and link model "
        "(writes summary.json, review.json, run.mcap, run.rrd into --out)",
    )
    p.add_argument("--plan", metavar="PLAN.json", help="with --scenario: the plan it flew")
    p.add_argument("--topic", metavar="TOPIC", help="with --scenario: the MCAP topic of fixes")
    p.add_argument(
        "--out", metavar="DIR", help="with --scenario: output folder [default: out/review-<log>]"
    )
    p.add_argument("--no-rrd", action="store_true", help="with --scenario: no rerun recording")
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.add_argument(
        "--plot",
        metavar="FILE.png",
        help="save SNR against time (threshold, outages shaded) beside the map",
    )
    p.epilog = (
        f"exit status: 0 pass, {exits.FAILED} the recomputed verdict fails, 2 bad or missing log"
    )


def human(r: Review) -> str:
    s = r.summary
    if r.damaged:
        state = f"DAMAGED ({r.problem}); covers t = {s.duration_s:.1f} s of flight before it"
    elif r.truncated:
        state = f"TRUNCATED ({r.problem or 'no footer'}); covers t = {s.duration_s:.1f} s of flight"
    else:
        state = "complete" if r.complete else f"INCOMPLETE: covers t = {s.duration_s:.1f} s"
    rows = [
        ("log", r.path),
        ("messages recovered", f"{r.messages_recovered} ({state})"),
        *(
            [("skipped (wrong shape)", ", ".join(f"{n} on {t}" for t, n in r.skipped.items()))]
            if r.skipped
            else []
        ),
        (
            "scenario",
            s.scenario + ("" if r.scenario is not None else " (scenario text missing)"),
        ),
        ("method", s.method),
        ("airframe", s.airframe),
        ("link model", s.link_model),
        ("flight (logged)", s.flight_status),
        ("outage limit", f"{s.max_disconnect_s:g} s"),
    ]
    parts = [table(rows), "", "recomputed from /link/snr:", planned_vs_flown(s)]
    if s.outages:
        parts += ["", "flown outages:", outage_rows(s)]
    parts += ["", verdict_line(s)]
    if not r.complete:
        parts.append("(a review of less than the whole flight never passes)")
    if r.logged_summary is None:
        cut = " (damaged before the end)" if r.damaged else " (cut before the end)"
        parts.append("/summary: not in the log" + (cut if r.truncated else ""))
    elif r.disagreements:
        parts.append("/summary DISAGREES with the recomputation: " + "; ".join(r.disagreements))
    else:
        parts.append(f"/summary agrees with the recomputation (within {AGREE_TOL_S:g} s)")
    return "\n".join(parts)


def plot_path(text: str) -> Path:
    """The file ``--plot`` writes: ``text`` as given when its suffix names a format matplotlib
    writes, ``text.png`` when it has none (matplotlib's default); one line otherwise."""
    if not text.strip():
        raise InputError("--plot: an empty file name")
    path = Path(text)
    if path.is_dir():
        raise InputError(f"--plot: {text} is a folder, not a file")
    if path.exists() and not path.is_file():
        raise InputError(f"--plot: {text} is not a regular file (a device, a FIFO or a socket)")
    if not path.suffix:
        path = path.with_name(path.name + ".png")
    from matplotlib.backend_bases import FigureCanvasBase

    formats = FigureCanvasBase.get_supported_filetypes()
    if path.suffix[1:].lower() not in formats:
        raise InputError(
            f"--plot: {text}: unknown image format {path.suffix!r} "
            f"(one of {', '.join('.' + f for f in sorted(formats))})"
        )
    check_output_file("--plot", path)
    return path


def run(args: argparse.Namespace) -> int:
    if args.scenario is not None:
        from tether.commands import review_flight

        if args.plot:
            raise InputError("--plot: not with --scenario (open run.rrd or run.mcap instead)")
        return review_flight.run(args)
    for opt in ("plan", "topic", "out"):
        if getattr(args, opt) is not None:
            raise InputError(f"--{opt}: only with --scenario (a log of another tool)")
    check_run_log(
        args.log,
        "review it against a network with --scenario SCENARIO "
        f"(tether scenario around {args.log} --out FILE.toml writes one)",
    )
    plot = plot_path(args.plot) if args.plot is not None else None
    r = review_log(args.log)
    if plot is not None:
        from telemetry.plot import save_review_plot

        try:
            save_review_plot(r, plot)
        except OSError as exc:
            raise InputError(f"--plot: cannot write {plot}: {exc.strerror or exc}") from None
    if args.json:
        print_json(r.to_json())
    else:
        print(human(r))
        if plot is not None:
            print(f"wrote {plot}")
    return 0 if r.summary.passed else exits.FAILED
