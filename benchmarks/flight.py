"""Flight-simulation speed: real-time factor of ``flightsim.fly`` beside bare JSBSim stepping.

Usage: ``.venv/bin/python benchmarks/flight.py [--repeat N]``

For each case the plan is made once (not timed); then ``fly`` is timed end to end (model
load, trim, guidance, navigation filter, recording, geodesy) and, in the same run, the same
model is stepped bare (``JsbsimAircraft.step``, the Python loop over ``FGFDMExec.run`` with
no guidance) for the same number of integration steps, alternating the two so that machine
noise hits both alike. The median of ``--repeat`` runs is reported after a warm-up flight
(imports and first-call costs are not flight time).

Cases: Map 2 as bundled (tau_max = 12 s, c172x at 50 m/s); Map 2 at tau_max = 2 s (the long
zigzag, c172x); Map 2 with the quad at 20 m/s and tau_max = 30 s (the same 600 m outage limit
as the first case). Target: ``fly`` at least 200x real time on one core, and within 2x of
bare stepping (the ``cost`` column: fly wall time / bare wall time).
"""

from __future__ import annotations

import argparse
import statistics
import sys
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from flightsim.airframes import AIRFRAMES, get_airframe
from flightsim.geodesy import enu_to_geodetic
from flightsim.jsbsim_backend import JsbsimAircraft
from flightsim.simulate import FlyOptions, fly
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
        Case(
            "map2 quad 20 m/s",
            map2.with_changes("uav", airframe="quad", speed_mps=20.0).with_mission(
                max_disconnect_s=30.0
            ),
        ),
    ]


def time_fly(p: Plan, sc: Scenario) -> tuple[float, float, int, str]:
    """``(wall_s, sim_s, samples, status)`` of one flight."""
    t0 = time.perf_counter()
    track = fly(p, sc, FlyOptions(), np.random.default_rng(sc.seed))
    return time.perf_counter() - t0, track.duration_s, track.n, track.status


def time_bare(sc: Scenario, steps: int, sim_hz: float) -> float:
    """Wall time of ``steps`` bare integration steps of the scenario's model (s)."""
    af = get_airframe(sc.uav.airframe)
    ac = JsbsimAircraft(af, sim_hz)
    try:
        e, n = sc.mission.start_m
        lat, lon, _ = enu_to_geodetic(sc.area, e, n, 0.0)
        ac.initialize(
            float(lat),
            float(lon),
            sc.area.origin_alt_m,
            sc.uav.altitude_m,
            sc.uav.speed_mps,
            0.0,
            sc.seed,
        )
        t0 = time.perf_counter()
        ac.step(steps)
        return time.perf_counter() - t0
    finally:
        ac.close()


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=5, help="runs per case; the median is kept")
    args = ap.parse_args(argv)
    sim_hz = FlyOptions().sim_hz
    rates = ", ".join(f"{a.name} {a.guidance_hz:g} Hz" for a in AIRFRAMES.values())
    rows = []
    warm = True
    for case in cases():
        p = plan(case.scenario)
        if not p.feasible:
            print(f"{case.label}: plan infeasible ({p.reason}); skipped", file=sys.stderr)
            continue
        if warm:
            time_fly(p, case.scenario)
            warm = False
        fly_runs: list[float] = []
        bare_runs: list[float] = []
        for _ in range(max(1, args.repeat)):
            wall, sim, _, status = time_fly(p, case.scenario)
            fly_runs.append(wall)
            steps = round(sim * sim_hz)
            bare_runs.append(time_bare(case.scenario, steps, sim_hz))
        fly_s = statistics.median(fly_runs)
        bare_s = statistics.median(bare_runs)
        rows.append((case.label, p.length_m or 0.0, sim, status, fly_s, bare_s))

    print(
        f"flight simulation speed (one core, JSBSim at {sim_hz:g} Hz, guidance at {rates}; "
        f"median of {args.repeat})"
    )
    head = (
        f"{'case':<20} {'plan m':>8} {'sim s':>7} {'status':>10} {'fly s':>7} "
        f"{'fly RTF':>8} {'bare RTF':>9} {'bare steps/s':>13} {'cost':>6}"
    )
    print(head)
    print("-" * len(head))
    for label, length, sim, status, fly_s, bare_s in rows:
        print(
            f"{label:<20} {length:>8.0f} {sim:>7.1f} {status:>10} {fly_s:>7.3f} "
            f"{sim / fly_s:>7.0f}x {sim / bare_s:>8.0f}x {sim * sim_hz / bare_s:>13,.0f} "
            f"{fly_s / bare_s:>5.2f}x"
        )
    print(
        "fly RTF: simulated s per wall s of the whole fly(); bare RTF: the same model's "
        "JSBSim steps alone; cost: fly time / bare time (target <= 2x, fly RTF >= 200x)"
    )
    return 0


if __name__ == "__main__":
    sys.exit(main())
