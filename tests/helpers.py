"""What several test packages share: a small free-space scenario (its text, the record and a
file of it), exactly flown tracks, and the command line run as a user runs it."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from flightsim.track import FlownTrack, ideal_track
from scenarios.model import Scenario, load_text

#: The keys the issue requires of summary.json.
SUMMARY_KEYS = {
    "scenario",
    "method",
    "airframe",
    "feasible",
    "planned_length_m",
    "flown_length_m",
    "flight_status",
    "duration_s",
    "max_disconnect_s",
    "planned_longest_outage_s",
    "flown_longest_outage_s",
    "outages",
    "handovers",
    "verdict",
    "reason",
}

SCENARIO_TOML = """
name = "telemetry-test"
description = "three stations on a 3 km x 1.5 km strip; gaps between them"
seed = 7

[area]
width_m = 3000.0
height_m = 1500.0

[link]
ref_snr_db = 80.0
min_snr_db = 26.02

[uav]
altitude_m = 90.0
speed_mps = 50.0
airframe = "ideal"

[mission]
start_m = [100.0, 750.0]
finish_m = [2900.0, 750.0]
max_disconnect_s = 12.0

[[stations]]
x_m = 500.0
y_m = 800.0
height_m = 12.5
name = "west"

[[stations]]
x_m = 1500.0
y_m = 600.0
height_m = 12.5
name = "middle"

[[stations]]
x_m = 2500.0
y_m = 750.0
height_m = 12.5
"""


def polyline_track(
    waypoints_m: NDArray[np.float64], speed_mps: float, altitude_m: float, hz: float = 20.0
) -> FlownTrack:
    """An exactly flown polyline (a sample on every waypoint)."""
    return ideal_track(waypoints_m, speed_mps, altitude_m, hz)


def small_scenario() -> Scenario:
    """:data:`SCENARIO_TOML` read (three stations on a 3 km x 1.5 km strip)."""
    return load_text(SCENARIO_TOML, "test:telemetry")


def write_scenario(folder: Path, text: str = SCENARIO_TOML, name: str = "s.toml") -> Path:
    """A scenario file ``folder / name`` holding ``text``; its path."""
    path = folder / name
    path.write_text(text)
    return path


def tether(*args: str, timeout: float = 300) -> subprocess.CompletedProcess[str]:
    """``tether ARGS...`` in a fresh interpreter (``python -m tether.cli``), output captured."""
    return subprocess.run(
        [sys.executable, "-m", "tether.cli", *args],
        capture_output=True,
        text=True,
        timeout=timeout,
    )
