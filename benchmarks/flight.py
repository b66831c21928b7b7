"""Flight-simulation speed: ``flightsim.fly`` beside bare JSBSim stepping, and where its time goes.

Usage: ``.venv/bin/python benchmarks/flight.py [--repeat N] [--no-breakdown]``

For each case the plan is made once (not timed); then ``fly`` is timed end to end (model
load, trim, guidance, navigation filter, recording, geodesy) and, in the same run, the same
model is run bare: loaded, trimmed and released as ``fly`` does it, then stepped
(``JsbsimAircraft.step``, the Python loop over ``FGFDMExec.run``, no guidance) for the same
number of integration steps at the same JSBSim rate, alternating
the two so that machine noise hits both alike. Both are timed in CPU seconds of this process
(``time.process_time``: a loaded machine stretches wall time, not much the CPU time) and in
wall seconds. The median of ``--repeat`` runs is reported after a warm-up flight (imports and
first-call costs, numba's cache load, are not flight time). The same bare stepping is timed
once more with the model's own ``<output>`` directives on (``bare+out``: the c172x writes a
CSV file and sends UDP packets to two local ports; ``JsbsimAircraft`` turns them off), to
show what they cost.

Cases: Map 2 as bundled (tau_max = 12 s, c172x at 50 m/s); Map 2 at tau_max = 2 s (the long
zigzag, c172x); Map 2 with the c310 at 65 m/s; Map 2 with the quad at 20 m/s and tau_max =
30 s (the same 600 m outage limit as the first case). Targets (the ``cost`` column, fly CPU
time / bare CPU time): at most 1.5x for the fixed-wings, 2x for the quad.

Where the time goes, two ways. The CPU split (one more, unprofiled flight of each case)
times JSBSim's stepping inside ``fly`` (``JsbsimAircraft.step`` wrapped in a CPU clock) and
its load and trim; the rest is Python: guidance, control, the filter, the recording, the
loop. The steps inside ``fly`` cost more than the same steps bare (``steps/bare``): the
Python work between two guidance steps and JSBSim's stepping evict each other from the
processor's caches; ``over bare`` splits what ``fly`` costs beyond bare into the two: the
Python work and JSBSim's steps run slower between it. The breakdown table (one more flight
a run, medians) splits a flight's wall time by what spends it: JSBSim's own stepping, its
model load and trim, the reads of its state, the writes of its inputs, the failure checks,
the navigation filter, guidance and control, the recording (blocks, geodesy, the track)
and the loop itself, each part's methods wrapped in ``time.perf_counter`` (a clock cheap
enough for calls of a few microseconds; a process's CPU clock is a system call); the
timers' own cost lands in ``loop`` and is shown as the timed flight over a plain one.
Flights are compared byte for byte across revisions by ``benchmarks/flight_tracks.py``.
"""

from __future__ import annotations

import argparse
import statistics
import sys
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from flightsim.airframes import AIRFRAMES, get_airframe
from flightsim.geodesy import enu_to_geodetic
from flightsim.jsbsim_backend import JsbsimAircraft
from flightsim.pilots import FixedWingPilot, MultirotorPilot
from flightsim.simulate import FlyOptions, _Flight, fly
from planning import plan
from planning.records import Plan
from scenarios import library
from scenarios.model import Scenario


@dataclass(frozen=True)
class Case:
    label: str
    scenario: Scenario


def cases() -> list[Case]:
    map2 = library.load("paper/map2")
    return [
        Case("map2 c172x", map2),
        Case("map2 tau=2s c172x", map2.with_mission(max_disconnect_s=2.0)),
        Case("map2 c310 65 m/s", map2.with_changes("uav", airframe="c310", speed_mps=65.0)),
        Case(
            "map2 quad 20 m/s",
            map2.with_changes("uav", airframe="quad", speed_mps=20.0).with_mission(
                max_disconnect_s=30.0
            ),
        ),
    ]


def time_fly(p: Plan, sc: Scenario) -> tuple[float, float, float, int, str]:
    """``(cpu_s, wall_s, sim_s, samples, status)`` of one flight."""
    t0, c0 = time.perf_counter(), time.process_time()
    track = fly(p, sc, FlyOptions(), np.random.default_rng(sc.seed))
    cpu, wall = time.process_time() - c0, time.perf_counter() - t0
    return cpu, wall, track.duration_s, track.n, track.status


def time_bare(
    sc: Scenario, steps: int, sim_hz: float, model_outputs: bool = False
) -> tuple[float, float]:
    """``(cpu_s, wall_s)`` of bare JSBSim for the scenario's model: load it, release it
    trimmed at the scenario's V and H in its wind (``JsbsimAircraft.initialize``, as ``fly``
    does) and step it ``steps`` times with no guidance."""
    af = get_airframe(sc.uav.airframe)
    e, n = sc.mission.start_m
    lat, lon, _ = enu_to_geodetic(sc.area, e, n, 0.0)
    t0, c0 = time.perf_counter(), time.process_time()
    ac = JsbsimAircraft(af, sim_hz, model_outputs=model_outputs)
    try:
        ac.initialize(
            float(lat),
            float(lon),
            sc.area.origin_alt_m,
            sc.uav.altitude_m,
            sc.uav.speed_mps,
            0.0,
            sc.seed,
            sc.flight.wind_mps,
        )
        ac.step(steps)
        return time.process_time() - c0, time.perf_counter() - t0
    finally:
        ac.close()


#: the parts of a flight :func:`breakdown` times: (label, class, method names); a part's
#: time is its calls' wall time outside any other part's (a timed call inside another timed
#: call counts for the outer one)
PARTS: list[tuple[str, type, tuple[str, ...]]] = [
    ("JSBSim steps", JsbsimAircraft, ("step",)),
    ("JSBSim load+trim", JsbsimAircraft, ("__init__", "initialize", "set_turbulence")),
    ("state read", JsbsimAircraft, ("state",)),
    ("inputs", JsbsimAircraft, ("set_surfaces", "set_attitude_command", "start_gust")),
    ("checks", _Flight, ("_check",)),
    ("navigation", _Flight, ("_navigate",)),
    ("guidance+control", FixedWingPilot, ("update",)),
    ("guidance+control", MultirotorPilot, ("update",)),
    ("recording", _Flight, ("_hand_on", "_track")),
]
PART_LABELS = list(dict.fromkeys(label for label, _, _ in PARTS)) + ["loop"]


def cpu_split(p: Plan, sc: Scenario) -> tuple[float, float, float]:
    """``(total, steps, load+trim)`` CPU seconds of one flight: JSBSim's stepping and its
    load and trim timed inside ``fly`` (the methods wrapped in a CPU clock)."""
    spent = {"step": 0.0, "load": 0.0}
    step, init, new = JsbsimAircraft.step, JsbsimAircraft.initialize, JsbsimAircraft.__init__

    def timed(fn: Callable[..., Any], key: str) -> Callable[..., Any]:
        def wrapper(*args: Any, **kwargs: Any) -> Any:
            c = time.process_time()
            try:
                return fn(*args, **kwargs)
            finally:
                spent[key] += time.process_time() - c

        return wrapper

    JsbsimAircraft.step = timed(step, "step")  # type: ignore[method-assign]
    JsbsimAircraft.initialize = timed(init, "load")  # type: ignore[method-assign]
    JsbsimAircraft.__init__ = timed(new, "load")  # type: ignore[method-assign]
    try:
        c0 = time.process_time()
        fly(p, sc, FlyOptions(), np.random.default_rng(sc.seed))
        total = time.process_time() - c0
    finally:
        JsbsimAircraft.step, JsbsimAircraft.initialize = step, init  # type: ignore[method-assign]
        JsbsimAircraft.__init__ = new  # type: ignore[method-assign]
    return total, spent["step"], spent["load"]


def breakdown(p: Plan, sc: Scenario) -> tuple[dict[str, float], float]:
    """Shares of one flight's wall time by :data:`PARTS` (``loop``: the rest, the loop's
    own bookkeeping, the rows and the timers' own calls), timed with
    ``time.perf_counter`` around each part's methods, and that flight's wall time."""
    spent = dict.fromkeys(PART_LABELS, 0.0)
    depth = [0]
    clock = time.perf_counter
    saved: list[tuple[type, str, Any]] = []

    def timed(fn: Callable[..., Any], label: str) -> Callable[..., Any]:
        def wrapper(*args: Any, **kwargs: Any) -> Any:
            if depth[0]:
                return fn(*args, **kwargs)
            depth[0] = 1
            c = clock()
            try:
                return fn(*args, **kwargs)
            finally:
                spent[label] += clock() - c
                depth[0] = 0

        return wrapper

    for label, cls, names in PARTS:
        for name in names:
            fn = cls.__dict__[name]
            saved.append((cls, name, fn))
            setattr(cls, name, timed(fn, label))
    try:
        c0 = clock()
        fly(p, sc, FlyOptions(), np.random.default_rng(sc.seed))
        total = clock() - c0
    finally:
        for cls, name, fn in saved:
            setattr(cls, name, fn)
    spent["loop"] = total - sum(spent.values())
    return {k: v / total for k, v in spent.items()}, total


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=5, help="runs per case; the median is kept")
    ap.add_argument(
        "--no-breakdown", action="store_true", help="skip the timed flights (where the time goes)"
    )
    args = ap.parse_args(argv)
    sim_hz = FlyOptions().sim_hz
    rates = ", ".join(f"{a.name} {a.guidance_hz:g} Hz" for a in AIRFRAMES.values())
    rows = []
    shares: dict[str, tuple[dict[str, float], float]] = {}
    splits: dict[str, tuple[tuple[float, ...], float]] = {}
    warm = True
    for case in cases():
        p = plan(case.scenario)
        if not p.feasible:
            print(f"{case.label}: plan infeasible ({p.reason}); skipped", file=sys.stderr)
            continue
        if warm:
            time_fly(p, case.scenario)
            warm = False
        fly_runs: list[tuple[float, float]] = []
        bare_runs: list[tuple[float, float]] = []
        out_runs: list[float] = []
        split_runs: list[tuple[float, float, float]] = []
        part_runs: list[tuple[dict[str, float], float]] = []
        for _ in range(max(1, args.repeat)):
            cpu, wall, sim, _, status = time_fly(p, case.scenario)
            fly_runs.append((cpu, wall))
            steps = round(sim * sim_hz)
            bare_runs.append(time_bare(case.scenario, steps, sim_hz))
            out_runs.append(time_bare(case.scenario, steps, sim_hz, model_outputs=True)[0])
            split_runs.append(cpu_split(p, case.scenario))
            if not args.no_breakdown:
                part_runs.append(breakdown(p, case.scenario))
        fly_cpu = statistics.median(r[0] for r in fly_runs)
        bare_cpu = statistics.median(r[0] for r in bare_runs)
        kind = get_airframe(case.scenario.uav.airframe).kind
        target = 1.5 if kind == "fixed-wing" else 2.0
        # the cost ratios: medians of each run's fly over the bare run beside it (a paired
        # ratio shrugs off load that drifts between runs better than a ratio of medians)
        cost = statistics.median(f[0] / b[0] for f, b in zip(fly_runs, bare_runs, strict=True))
        wall_cost = statistics.median(f[1] / b[1] for f, b in zip(fly_runs, bare_runs, strict=True))
        rows.append(
            (case.label, p.length_m or 0.0, sim, status, fly_cpu, wall_cost, bare_cpu, cost,
             target, statistics.median(out_runs))
        )  # fmt: skip
        splits[case.label] = (
            tuple(statistics.median(r[k] for r in split_runs) for k in range(3)),
            bare_cpu,
        )
        if part_runs:
            timed_wall = statistics.median(r[1] for r in part_runs)
            shares[case.label] = (
                {k: statistics.median(r[0][k] for r in part_runs) for k in PART_LABELS},
                timed_wall / statistics.median(r[1] for r in fly_runs),
            )

    print(
        f"flight simulation speed (one core, JSBSim at {sim_hz:g} Hz, guidance at {rates}; "
        f"median of {args.repeat}; CPU seconds of this process)"
    )
    head = (
        f"{'case':<20} {'plan m':>7} {'sim s':>6} {'status':>10} {'fly s':>7} {'bare s':>7} "
        f"{'fly RTF':>8} {'bare RTF':>9} {'wall cost':>9} {'cost':>6} {'target':>6} "
        f"{'bare+out s':>10}"
    )
    print(head)
    print("-" * len(head))
    for label, length, sim, status, fc, wall_cost, bc, cost, target, oc in rows:
        print(
            f"{label:<20} {length:>7.0f} {sim:>6.1f} {status:>10} {fc:>7.3f} {bc:>7.3f} "
            f"{sim / fc:>7.0f}x {sim / bc:>8.0f}x {wall_cost:>8.2f}x {cost:>5.2f}x "
            f"{'<=' + format(target, 'g') + 'x':>6} {oc:>10.3f}"
        )
    print(
        "fly RTF: simulated s per CPU s of the whole fly(); bare RTF: the same model's JSBSim "
        "steps alone; cost: fly CPU time / bare CPU time (median of the runs' ratios); wall "
        "cost: the same in wall time; "
        "bare+out: bare with the model's own outputs on"
    )
    print()
    print("where a flight's CPU time goes (one unprofiled flight, medians; CPU s)")
    head = (
        f"{'case':<20} {'fly s':>7} {'steps s':>8} {'load+trim':>9} {'Python s':>9} "
        f"{'Python share':>12} {'steps/bare':>10} {'over bare: Python':>17} {'slower JSBSim':>13}"
    )
    print(head)
    print("-" * len(head))
    for label, ((total, steps_s, load_s), bc) in splits.items():
        rest = total - steps_s - load_s
        slower = steps_s + load_s - bc
        print(
            f"{label:<20} {total:>7.3f} {steps_s:>8.3f} {load_s:>9.3f} {rest:>9.3f} "
            f"{rest / total:>11.1%} {(steps_s + load_s) / bc:>9.2f}x "
            f"{rest / bc:>16.0%} {slower / bc:>12.0%}"
        )
    print(
        "steps: JSBSim's stepping inside fly(); Python: the rest (guidance, control, the "
        "filter, the recording, the loop); steps/bare: JSBSim's stepping, load and trim "
        "inside fly() over the same bare; over bare: what fly() costs beyond bare, as a share "
        "of bare, split into the Python work and JSBSim's own steps run slower between it "
        "(the two evict each other from the processor's caches)"
    )
    if shares:
        print()
        print(
            "where a flight's time goes (shares of one timed flight's wall time, medians; "
            "each part's calls timed with perf_counter)"
        )
        head = (
            f"{'case':<20} "
            + " ".join(f"{lab:>{max(8, len(lab))}}" for lab in PART_LABELS)
            + f" {'timed/plain':>11}"
        )
        print(head)
        print("-" * len(head))
        for case_label, (sh, slowdown) in shares.items():
            print(
                f"{case_label:<20} "
                + " ".join(f"{sh[lab]:>{max(8, len(lab))}.1%}" for lab in PART_LABELS)
                + f" {slowdown:>10.2f}x"
            )
        print(
            "JSBSim steps: FGFDMExec.run; state read: the 21 properties a guidance or sample "
            "step reads; inputs: the surfaces or attitude command, gusts; checks: the failure "
            "tests; navigation: accelerometer, GNSS and the Kalman step; guidance+control: the "
            "pilot (L1 or speed plan, autopilot); recording: the blocks, geodesy, the track; "
            "loop: the rest (the loop's bookkeeping, the rows, the timers' own calls); "
            "timed/plain: the timed flight's wall time over a plain one's (the timers' cost)"
        )
    return 0


if __name__ == "__main__":
    sys.exit(main())
