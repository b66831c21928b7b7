"""``tether fly``: plan the scenario, fly the plan with a JSBSim airframe, write the track."""

from __future__ import annotations

import argparse
import contextlib
import os
import sys
import time
from pathlib import Path
from typing import IO, Any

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
from tether.outputs import (
    LOCK_FILE,
    check_not_input,
    check_writable,
    make_folder,
    output_lock,
    partial_name,
    remove_partials,
)

#: The file ``fly --out DIR`` writes.
TRACK_FILE = "track.npz"


def _is_file_source(sc: Scenario) -> bool:
    """The scenario was read from a file (not a bundled one, not built in memory)."""
    return bool(sc.source) and not sc.source.startswith(("bundled:", "<"))


def _fly(
    fly: Any,
    p: Any,
    sc: Scenario,
    options: Any,
    args: argparse.Namespace,
    file: _TrackFile | None,
) -> tuple[Any, float]:
    """Fly ``p``; ``(track, wall_s)``. Stopped on the way (Ctrl-C, SIGTERM, an error), the
    samples flown so far are saved to ``file`` (if given) as an ``interrupted`` track, and a
    line on stderr says so, before the stop goes on."""
    blocks: list[Any] = []
    progress = _Progress(not args.no_progress)
    t0 = time.perf_counter()
    try:
        track = fly(
            p,
            sc,
            options,
            np.random.default_rng(sc.seed),
            progress=progress,
            on_samples=blocks.append if file is not None else None,
        )
    except BaseException as exc:
        if file is not None and blocks:
            airframe = getattr(options, "airframe", None) or sc.uav.airframe
            kept = file.save(_partial(blocks, sc, p, exc, airframe))
            n = sum(b.n for b in blocks)
            print(f"kept the {n} samples flown before the stop in {kept}", file=sys.stderr)
        raise
    finally:
        progress.close()
    return track, time.perf_counter() - t0


def _partial(blocks: list[Any], sc: Scenario, p: Any, exc: BaseException, airframe: str) -> Any:
    """The samples of ``blocks`` as a :class:`~flightsim.track.FlownTrack` with the status
    ``interrupted`` and a reason naming ``exc`` (the air velocity and wind were not handed
    on: NaN and empty)."""
    from flightsim.track import FlownTrack, TrackBlock

    b = TrackBlock.concat(blocks)
    if isinstance(exc, KeyboardInterrupt):
        why = "interrupted (Ctrl-C)"
    elif isinstance(exc, Exception):
        why = f"stopped by an error ({type(exc).__name__}: {exc})".splitlines()[0]
    else:
        why = str(exc) or type(exc).__name__
    return FlownTrack(
        t_s=b.t_s,
        pos_enu_m=b.pos_enu_m,
        lat_deg=b.lat_deg,
        lon_deg=b.lon_deg,
        alt_m=b.alt_m,
        vel_enu_mps=b.vel_enu_mps,
        air_vel_enu_mps=np.full((b.n, 3), np.nan),
        airspeed_mps=b.airspeed_mps,
        attitude_rad=b.attitude_rad,
        nav_pos_enu_m=b.nav_pos_enu_m,
        leg=b.leg,
        cross_track_m=b.cross_track_m,
        status="interrupted",
        reason=f"the flight was {why} at t = {float(b.t_s[-1]):.1f} s",
        airframe=airframe,
        output_hz=sc.flight.output_hz,
        waypoints_m=np.asarray(p.waypoints_m, dtype=np.float64),
        gnss_t_s=b.gnss_t_s,
        gnss_enu_m=b.gnss_enu_m,
        nav_cov_enu_m2=b.nav_cov_enu_m2,
        speed_mps=sc.uav.speed_mps,
        altitude_m=sc.uav.altitude_m,
    )


class _TrackFile:
    """``fly --out``'s track file, written whole: into a temporary file beside it
    (:func:`~tether.outputs.partial_name`) opened before the flight, so that a folder made
    read-only during the flight still takes what was flown, then renamed into place (a reader
    sees the old track or the new one). A refused rename keeps the temporary file and names
    it in the error line; the next ``fly`` into the folder removes it."""

    def __init__(self, path: Path) -> None:
        self.path = path
        self.tmp = partial_name(path)
        remove_partials(path.parent, path.stem)  # left by an earlier fly (the lock is held)
        try:
            self.fh: IO[bytes] | None = self.tmp.open("wb")
        except OSError as exc:
            raise InputError(f"--out: cannot write {path}: {exc.strerror or exc}") from None

    def save(self, track: Any) -> Path:
        """Write ``track`` and rename it into place; a refused write is one line (naming the
        temporary file when it holds the track)."""
        from flightsim.trackio import write_track

        if self.fh is None:
            raise RuntimeError(f"{self.path} is saved once")
        try:
            with self.fh:
                write_track(track, self.fh)
                self.fh.flush()
                os.fsync(self.fh.fileno())
        except OSError as exc:
            self.discard()
            raise InputError(f"--out: cannot write {self.path}: {exc.strerror or exc}") from None
        self.fh = None
        try:
            os.replace(self.tmp, self.path)
        except OSError as exc:
            raise InputError(
                f"--out: cannot write {self.path}: {exc.strerror or exc}; what was flown is "
                f"kept as {self.tmp} (the next fly into {self.path.parent} removes it)"
            ) from None
        return self.path

    def discard(self) -> None:
        """Close and remove the temporary file unless :meth:`save` wrote it."""
        if self.fh is None:
            return
        self.fh.close()
        self.fh = None
        with contextlib.suppress(OSError):
            self.tmp.unlink()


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
        "--airframe",
        metavar="NAME",
        help="airframe (tether airframes), or 'ideal' for a perfect flyer along the plan "
        "[default: the scenario's]",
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


def _off_plan_cause(track: Any) -> str:
    """What takes a flight off its plan: a straight path has no corners to cut, so only the
    wind, the turbulence and the guidance's settling do."""
    corners = len(getattr(track, "waypoints_m", ())) > 2
    return (
        "corners cut by the turn radius, wind and guidance"
        if corners
        else "a straight path: wind drift and guidance"
    )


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
        ("off the plan (max)", f"{s.plan_distance_max_m:.1f} m ({_off_plan_cause(track)})"),
        ("nav error (RMS)", f"{s.nav_error_rms_m:.2f} m horizontal"),
        (
            "wall time",
            f"{wall_s:.2f} s ({s.duration_s / wall_s:.0f}x real time)" if wall_s > 0 else "-",
        ),
    ]
    return rows


def run(args: argparse.Namespace) -> int:
    from flightsim.airframes import get_airframe
    from tether.run import IDEAL_AIRFRAME

    sc = scenario_from_args(args)
    name = args.airframe if args.airframe is not None else sc.uav.airframe
    ideal = name == IDEAL_AIRFRAME
    # refuse what cannot fly before planning and loading JSBSim
    if ideal:
        sc = sc.with_changes("uav", airframe=IDEAL_AIRFRAME)
    elif args.airframe is not None:
        airframe = get_airframe(args.airframe, "--airframe")
        airframe.check_speed(sc.uav.speed_mps, where="--airframe")
    else:
        airframe = get_airframe(sc.uav.airframe, f"{sc.source}: uav.airframe")
        airframe.check_speed(sc.uav.speed_mps, where=f"{sc.source}: uav.speed_mps")
    out = Path(args.out) if args.out else None
    if out is not None:
        if out.exists() and not out.is_dir():
            raise InputError(f"--out: {args.out!r} exists and is not a directory")
        if _is_file_source(sc):
            check_not_input("--out", [out / TRACK_FILE, out / LOCK_FILE], [Path(sc.source)])

    from planning import plan
    from tether.options import with_flight
    from tether.run import check_flight_size, ideal_flight

    fly: Any
    options: Any = None
    if ideal:

        def fly(p: Any, s: Scenario, _o: Any, rng: Any, **_kw: Any) -> Any:
            return ideal_flight(p, s, rng)
    else:
        from flightsim.simulate import FlyOptions
        from flightsim.simulate import fly as jsbsim_fly

        options = FlyOptions(airframe=args.airframe)
        fly = jsbsim_fly
    plan_options = with_flight(plan_options_from_args(args), sc, name)
    from tether.coverage import planning_map

    p = plan(sc, args.method, plan_options, radio_map=planning_map(sc))
    if not p.feasible or len(p.waypoints_m) < 2:
        print(f"infeasible: {p.reason or 'no feasible path'}; nothing to fly", file=sys.stderr)
        return exits.INFEASIBLE
    check_flight_size(p, sc, ideal=ideal)
    if out is None:
        track, wall = _fly(fly, p, sc, options, args, None)
    else:
        make_folder(out)
        with output_lock(out):
            check_writable(out / TRACK_FILE)  # before flying, not after
            file = _TrackFile(out / TRACK_FILE)
            try:
                track, wall = _fly(fly, p, sc, options, args, file)
                path = file.save(track)
            finally:
                file.discard()  # nothing flown (a stop before the first samples)
    rows = [
        ("scenario", sc.name),
        ("plan", f"{p.method}, {p.length_m or 0.0:.1f} m, {len(p.waypoints_m)} waypoints"),
    ]
    rows += summary(track, wall)
    if out is not None:
        rows.append(("track", str(path)))
    print(table(rows))
    return 0 if track.status == "completed" else exits.FAILED
