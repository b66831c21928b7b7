"""``tether fly``: plan the scenario, fly the plan with a JSBSim airframe, write the track."""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path
from typing import Any

import numpy as np

from scenarios.errors import InputError
from scenarios.model import Scenario
from tether import exits
from tether.commands._common import (
    add_flight_options,
    add_scenario_argument,
    load_scenario,
    table,
    with_flight_overrides,
)
from tether.commands.plan import add_plan_options, plan_options_from_args

HELP = "plan the scenario and fly the plan with a simulated airframe (JSBSim)"


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.epilog = (
        "exit status: 0 the flight completed; 2 bad input; 3 no feasible plan; "
        f"{exits.FAILED} the flight failed (crashed, stalled, diverged, left the area "
        "or timed out; the track so far is still written)"
    )
    add_scenario_argument(p)
    add_plan_options(p)
    p.add_argument(
        "--airframe", metavar="NAME", help="airframe (tether airframes) [default: the scenario's]"
    )
    add_flight_options(p)
    p.add_argument("--out", metavar="DIR", help="write DIR/track.npz")
    p.add_argument("--no-progress", action="store_true", help="no progress bar")


def scenario_from_args(args: argparse.Namespace) -> Scenario:
    """The scenario with the command line's overrides applied (each validated)."""
    return with_flight_overrides(load_scenario(args.scenario), args)


class _Progress:
    """A tqdm bar on stderr that appears only once a flight has run for a second."""

    def __init__(self, enabled: bool) -> None:
        self.bar: Any = None
        self.enabled = enabled

    def __call__(self, t_s: float, limit_s: float) -> None:
        if not self.enabled:
            return
        if self.bar is None:
            from tqdm import tqdm

            self.bar = tqdm(
                total=round(limit_s),
                unit="sim s",
                delay=1.0,
                file=sys.stderr,
                leave=False,
                desc="flying",
            )
        self.bar.update(max(0, round(t_s) - self.bar.n))

    def close(self) -> None:
        if self.bar is not None:
            self.bar.close()


def summary(track: Any, wall_s: float) -> list[tuple[str, str]]:
    """Rows of the printed report (the track's figures)."""
    from flightsim.stats import track_stats

    s = track_stats(track)
    rows = [
        ("airframe", track.airframe),
        ("status", track.status + (f" ({track.reason})" if track.reason else "")),
        ("flown length", f"{s.length_m:.1f} m"),
        ("duration", f"{s.duration_s:.1f} s"),
        (
            "ground speed",
            f"mean {s.ground_speed_mean_mps:.2f}, min {s.ground_speed_min_mps:.2f}, "
            f"max {s.ground_speed_max_mps:.2f} m/s",
        ),
        (
            "airspeed",
            f"mean {s.airspeed_mean_mps:.2f}, min {s.airspeed_min_mps:.2f}, "
            f"max {s.airspeed_max_mps:.2f} m/s",
        ),
        (
            "altitude",
            f"mean {s.altitude_mean_m:.1f}, min {s.altitude_min_m:.1f}, "
            f"max {s.altitude_max_m:.1f} m",
        ),
        ("cross-track error", f"mean {s.cross_track_mean_m:.2f}, max {s.cross_track_max_m:.2f} m"),
        ("off the plan (max)", f"{s.plan_distance_max_m:.1f} m (corners cut by the turn radius)"),
        ("nav error (RMS)", f"{s.nav_error_rms_m:.2f} m horizontal"),
        (
            "wall time",
            f"{wall_s:.2f} s ({s.duration_s / wall_s:.0f}x real time)" if wall_s > 0 else "-",
        ),
    ]
    return rows


def run(args: argparse.Namespace) -> int:
    from flightsim.airframes import get_airframe

    sc = scenario_from_args(args)
    # refuse what cannot fly before planning and loading JSBSim
    if args.airframe is not None:
        airframe = get_airframe(args.airframe, "--airframe")
    else:
        airframe = get_airframe(sc.uav.airframe, f"{sc.source}: uav.airframe")
    airframe.check_speed(sc.uav.speed_mps)
    if args.out and Path(args.out).exists() and not Path(args.out).is_dir():
        raise InputError(f"--out: {args.out!r} exists and is not a directory")

    from flightsim.simulate import FlyOptions, fly
    from flightsim.trackio import save_track
    from planning import plan
    from tether.options import with_flight
    from tether.run import check_flight_size

    options = FlyOptions(airframe=args.airframe)
    plan_options = with_flight(plan_options_from_args(args), sc, airframe.name)
    p = plan(sc, args.method, plan_options)
    if not p.feasible or len(p.waypoints_m) < 2:
        print(f"infeasible: {p.reason or 'no feasible path'}; nothing to fly", file=sys.stderr)
        return exits.INFEASIBLE
    check_flight_size(p, sc)
    progress = _Progress(not args.no_progress)
    t0 = time.perf_counter()
    try:
        track = fly(p, sc, options, np.random.default_rng(sc.seed), progress=progress)
    finally:
        progress.close()
    wall = time.perf_counter() - t0
    rows = [
        ("scenario", sc.name),
        ("plan", f"{p.method}, {p.length_m or 0.0:.1f} m, {len(p.waypoints_m)} waypoints"),
    ]
    rows += summary(track, wall)
    if args.out:
        try:
            path = save_track(track, Path(args.out) / "track.npz")
        except OSError as exc:
            raise InputError(f"--out: cannot write {args.out!r}: {exc.strerror or exc}") from None
        rows.append(("track", str(path)))
    print(table(rows))
    return 0 if track.status == "completed" else exits.FAILED
