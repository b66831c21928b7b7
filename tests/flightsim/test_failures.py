"""Planted causes end the flight with the right status, a reason and the track so far."""

from __future__ import annotations

import numpy as np
import pytest

from flightsim.simulate import LEAVE_AREA_MARGIN_M, Fault
from flightsim.track import FlownTrack
from tests.flightsim.conftest import flight, scenario

LEG = [[500.0, 500.0], [4500.0, 500.0]]


def _ended_early(tr: FlownTrack, status: str) -> None:
    assert tr.status == status, (tr.status, tr.reason)
    assert tr.status != "completed" and tr.reason
    assert tr.n > 0
    # the track so far: samples up to the end, the last one where the flight ended
    assert np.all(np.diff(tr.t_s) > 0)
    finite = np.isfinite(tr.pos_enu_m).all(axis=1)
    assert np.hypot(*(tr.pos_enu_m[finite][-1, :2] - LEG[-1])) > 100.0


def test_impossible_speed_stalls() -> None:
    # 15 m/s is far below the c172x's stall speed; with the envelope check off it is flown
    tr = flight(LEG, scenario(uav={"speed_mps": 15.0}), check_envelope=False)
    _ended_early(tr, "stalled")
    assert "stall speed" in tr.reason
    assert tr.duration_s < 30.0


def test_dive_crashes() -> None:
    tr = flight(LEG, fault=Fault("dive", at_s=5.0))
    _ended_early(tr, "crashed")
    assert 5.0 < tr.duration_s < 30.0
    assert tr.pos_enu_m[-1, 2] < 2.0 and tr.vel_enu_mps[-1, 2] < -5.0


def test_engine_failure_ends_in_a_crash_or_a_stall() -> None:
    tr = flight(LEG, fault=Fault("engine-out", at_s=2.0))
    assert tr.status in ("crashed", "stalled"), tr.reason
    _ended_early(tr, tr.status)


def test_nan_state_diverges() -> None:
    tr = flight(LEG, fault=Fault("nan", at_s=3.0))
    _ended_early(tr, "diverged")
    assert "NaN" in tr.reason
    assert tr.duration_s == pytest.approx(3.0, abs=0.2)
    assert np.isfinite(tr.pos_enu_m[:-1]).all()  # only the last sample may hold the NaN


def test_time_limit_times_out() -> None:
    tr = flight(LEG, scenario(flight={"time_limit_s": 10.0}))
    _ended_early(tr, "timeout")
    assert tr.duration_s == pytest.approx(10.0, abs=0.1)


def test_leaving_the_area_by_a_kilometre_ends_the_flight() -> None:
    # the area is 6 km wide; a plan (hand-made, unchecked) that leads 2 km beyond it
    tr = flight([[5500.0, 500.0], [8500.0, 500.0]])
    assert tr.status == "left-area", tr.reason
    assert tr.pos_enu_m[-1, 0] == pytest.approx(6000.0 + LEAVE_AREA_MARGIN_M, abs=5.0)


def test_multirotor_nan_diverges() -> None:
    sc = scenario(uav={"airframe": "quad", "speed_mps": 10.0})
    tr = flight(LEG, sc, time_limit_s=8.0, fault=Fault("nan", at_s=1.0))
    _ended_early(tr, "diverged")


@pytest.mark.parametrize("kind", ["engine-out", "dive"])
def test_multirotor_power_loss_or_dive_crashes(kind: str) -> None:
    sc = scenario(uav={"airframe": "quad", "speed_mps": 10.0})
    tr = flight(LEG, sc, fault=Fault(kind, at_s=2.0))  # type: ignore[arg-type]
    _ended_early(tr, "crashed")
    assert tr.pos_enu_m[-1, 2] < 1.5
