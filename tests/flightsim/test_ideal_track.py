"""The perfect flyer: constant speed along the plan, a sample on every waypoint."""

from __future__ import annotations

import numpy as np
import pytest

from flightsim.track import ideal_track


def test_samples_land_on_every_waypoint_at_constant_speed() -> None:
    wp = np.array([[0.0, 0.0], [100.0, 0.0], [100.0, 37.0], [0.0, 37.0]])
    tr = ideal_track(wp, 50.0, 90.0, output_hz=20.0)
    for p in wp:
        assert np.min(np.hypot(*(tr.pos_enu_m[:, :2] - p).T)) < 1e-9
    assert tr.t_s[-1] == pytest.approx(237.0 / 50.0)
    assert tr.length_m == pytest.approx(237.0)
    step = np.hypot(*np.diff(tr.pos_enu_m[:, :2], axis=0).T)
    assert step / np.diff(tr.t_s) == pytest.approx(np.full(len(step), 50.0))
    assert np.all(np.diff(tr.t_s) <= 1 / 20 + 1e-12)
    assert tr.leg[0] == 0 and tr.leg[-1] == 2 and np.all(np.diff(tr.leg) >= 0)
    assert np.all(tr.pos_enu_m[:, 2] == 90.0) and tr.status == "completed"


def test_repeated_and_single_points() -> None:
    tr = ideal_track(np.array([[5.0, 5.0], [5.0, 5.0], [15.0, 5.0]]), 10.0, 50.0)
    assert tr.length_m == pytest.approx(10.0) and tr.t_s[-1] == pytest.approx(1.0)
    one = ideal_track(np.array([[5.0, 5.0]]), 10.0, 50.0)
    assert one.n == 1 and one.duration_s == 0.0
