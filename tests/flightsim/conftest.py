"""Shared helpers: small synthetic scenarios and plans for short flights."""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from flightsim.simulate import FlyOptions, fly
from flightsim.track import FlownTrack
from planning.records import Plan
from scenarios.model import Scenario, load_text

BASE_TOML = """
name = "flightsim-test"
seed = 11

[area]
width_m = 6000.0
height_m = 6000.0

[link]
ref_snr_db = 80.0
min_snr_db = 26.02

[uav]
altitude_m = 90.0
speed_mps = 50.0

[mission]
start_m = [500.0, 500.0]
finish_m = [3000.0, 500.0]
max_disconnect_s = 10.0
"""


def scenario(**sections: dict[str, Any]) -> Scenario:
    """The base scenario with per-table overrides, e.g. ``scenario(uav={"speed_mps": 20})``."""
    sc = load_text(BASE_TOML, "flightsim-test")
    for section, changes in sections.items():
        sc = sc.with_changes(section, **changes)
    return sc


def plan(waypoints_m: ArrayLike, speed_mps: float = 50.0) -> Plan:
    """A hand-made plan through ``waypoints_m`` (the planner is not under test here)."""
    return Plan(
        scenario="flightsim-test",
        method="hand",
        feasible=True,
        waypoints_m=np.asarray(waypoints_m, dtype=np.float64),
        check=None,
        max_disconnect_s=10.0,
        min_reconnect_s=0.0,
        speed_mps=speed_mps,
        plan_time_s=0.0,
    )


def flight(
    waypoints_m: ArrayLike,
    sc: Scenario | None = None,
    seed: int = 0,
    **options: Any,
) -> FlownTrack:
    sc = sc or scenario()
    return fly(
        plan(waypoints_m, sc.uav.speed_mps), sc, FlyOptions(**options), np.random.default_rng(seed)
    )


def distance_to_polyline(points: np.ndarray, waypoints: ArrayLike) -> np.ndarray:
    from flightsim.stats import distance_to_polyline as d

    return d(points, np.asarray(waypoints, dtype=np.float64))
