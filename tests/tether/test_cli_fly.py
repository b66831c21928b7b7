"""``tether fly`` and ``tether airframes``: output, track file, exit codes, one-line errors."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from flightsim import AIRFRAMES, load_track
from tests.helpers import tether


def test_fly_map2_writes_the_track_and_prints_the_figures(tmp_path: Path) -> None:
    r = tether("fly", "paper/map2", "--out", str(tmp_path), "--no-progress")
    assert r.returncode == 0, r.stderr
    for key in (
        "flown length",
        "duration",
        "airspeed",
        "altitude",
        "cross-track error",
        "status",
        "completed",
    ):
        assert key in r.stdout
    track = load_track(tmp_path / "track.npz")
    assert track.status == "completed" and track.airframe == "c172x"
    assert track.n > 100 and np.isfinite(track.pos_enu_m).all()
    # the same seed flies the same track
    r2 = tether("fly", "paper/map2", "--out", str(tmp_path / "again"), "--no-progress")
    assert r2.returncode == 0
    again = load_track(tmp_path / "again" / "track.npz")
    np.testing.assert_array_equal(track.pos_enu_m, again.pos_enu_m)


def test_fly_overrides_reach_the_flight(tmp_path: Path) -> None:
    r = tether(
        "fly",
        "paper/map2",
        "--wind-mps",
        "0,6",
        "--turbulence",
        "light",
        "--gnss-sigma-m",
        "0.5",
        "--seed",
        "9",
        "--out",
        str(tmp_path),
        "--no-progress",
    )
    assert r.returncode == 0, r.stderr
    track = load_track(tmp_path / "track.npz")
    assert track.wind_enu_mps[:, 1].mean() == pytest.approx(6.0, abs=1.5)
    assert track.wind_enu_mps[:, 1].std() > 0.05  # turbulence
    truth = np.column_stack([np.interp(track.gnss_t_s, track.t_s, track.pos_enu_m[:, 0])])
    assert np.abs(track.gnss_enu_m[:, :1] - truth).std() < 1.0  # sigma 0.5 m


@pytest.mark.parametrize(
    ("args", "needle"),
    [
        (["--wind-mps", "3"], "--wind-mps"),
        (["--wind-mps", "a,b"], "--wind-mps"),
        (["--turbulence", "hurricane"], "--turbulence"),
        (["--gnss-sigma-m", "-1"], "--gnss-sigma-m"),
        (["--gnss-sigma-m", "nan"], "--gnss-sigma-m"),
        (["--seed", "-2"], "--seed"),
        (["--airframe", "zeppelin"], "--airframe"),
        (["--airframe", "quad"], "top speed"),  # V = 50 m/s is above the quad's 22 m/s
    ],
)
def test_bad_options_are_one_line_and_exit_2(args: list[str], needle: str) -> None:
    r = tether("fly", "paper/map2", "--no-progress", *args)
    assert r.returncode == 2, (r.stdout, r.stderr)
    assert "Traceback" not in r.stderr
    lines = [ln for ln in r.stderr.splitlines() if ln.strip() and not ln.startswith("usage")]
    assert len(lines) == 1 and needle in lines[0], r.stderr


def test_unwritable_out_is_exit_2(tmp_path: Path) -> None:
    blocker = tmp_path / "file"
    blocker.write_text("not a directory")
    r = tether("fly", "paper/map2", "--out", str(blocker), "--no-progress")
    assert r.returncode == 2 and "--out" in r.stderr and "Traceback" not in r.stderr


def test_airframes_lists_every_entry_with_speed_range_and_turn_radius() -> None:
    r = tether("airframes")
    assert r.returncode == 0, r.stderr
    for name in AIRFRAMES:
        assert name in r.stdout
    assert "442 m" in r.stdout  # c172x at 50 m/s and 30 deg of bank
    rows = json.loads(tether("airframes", "--json", "--speed-mps", "20").stdout)
    quad = next(x for x in rows if x["name"] == "quad")
    assert quad["flies_at_speed"] and quad["turn_radius_m"] > 0
    c172 = next(x for x in rows if x["name"] == "c172x")
    assert not c172["flies_at_speed"] and c172["turn_radius_m"] is None
    assert tether("airframes", "--speed-mps", "-1").returncode == 2
