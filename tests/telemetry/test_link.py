"""Outage runs along flown tracks against the planner's exact checker, and their invariants."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st

from flightsim.track import ideal_track
from planning.checker import PathCheck, check_path
from scenarios.coverage import coverage_disks
from scenarios.model import Scenario
from telemetry.link import LinkMeter, evaluate, measure_samples
from telemetry.records import LinkTrace
from tests.helpers import polyline_track

V, H = 50.0, 90.0
CM = 0.01
PHANTOM_M = 1e-9


def _rng() -> np.random.Generator:
    return np.random.default_rng(0)


def _checker_runs(check: PathCheck) -> tuple[list[tuple[float, float]], list[tuple[float, float]]]:
    """The checker's (outages, stretches) as (start_m, end_m)."""
    outages = [(o.start_m, o.end_m) for o in check.outages]
    stretches = [(c.start_m, c.end_m) for c in check.connected]
    return outages, stretches


def _assert_matches_checker(scenario: Scenario, wp: np.ndarray, hz: float = 20.0) -> None:
    track = polyline_track(wp, V, H, hz)
    trace = evaluate(track, scenario, _rng())
    check = check_path(wp, coverage_disks(scenario))
    outages, stretches = _checker_runs(check)
    assert len(trace.outages) == len(outages)
    assert len(trace.stretches) == len(stretches)
    for flown, (a, b) in zip(trace.outages, outages, strict=True):
        assert flown.start_m == pytest.approx(a, abs=CM)
        assert flown.length_m == pytest.approx(b - a, abs=CM)
        assert flown.duration_s == pytest.approx((b - a) / V, abs=CM / V)
    for flown_s, (a, b) in zip(trace.stretches, stretches, strict=True):
        assert flown_s.start_m == pytest.approx(a, abs=CM)
        assert flown_s.length_m == pytest.approx(b - a, abs=CM)
    if outages:
        assert trace.outages[0].at_start == (outages[0][0] == 0.0)
        assert trace.outages[-1].at_finish == (outages[-1][1] >= check.length_m - PHANTOM_M)
    assert trace.length_m == pytest.approx(check.length_m, abs=1e-6)


def test_no_rounding_sized_runs_where_a_chord_ends_on_a_circle(scenario: Scenario) -> None:
    """A segment whose length rounds differently in hypot and sqrt once showed a ~1e-13 m
    outage in the checker at its end; checker and flown measure now agree there."""
    s = scenario
    wp = np.array([(0.0, 0.0), (356.52923175714, 1084.75)])
    check = check_path(wp, coverage_disks(s))
    trace = evaluate(polyline_track(wp, V, H, 10.0), s, _rng())
    assert len(trace.outages) == len(check.outages) == 1
    assert all(o.length_m > PHANTOM_M for o in check.outages)


def test_straight_ideal_track_equals_checker(scenario: Scenario) -> None:
    wp = np.array([scenario.mission.start_m, scenario.mission.finish_m])
    track = ideal_track(wp, V, H, 20.0)
    trace = evaluate(track, scenario, _rng())
    check = check_path(wp, coverage_disks(scenario))
    assert [round(o.length_m, 2) for o in trace.outages] == [
        round(o.length_m, 2) for o in check.outages
    ]
    assert trace.longest_outage_m == pytest.approx(check.longest_outage_m, abs=CM)


@pytest.mark.parametrize("hz", [2.0, 20.0, 50.0])
def test_zigzag_equals_checker_at_any_rate(scenario: Scenario, hz: float) -> None:
    wp = np.array([[100, 750], [700, 1200], [1400, 300], [2000, 900], [2600, 200], [2900, 750.0]])
    _assert_matches_checker(scenario, wp, hz)


def test_start_and_finish_outside_coverage(scenario: Scenario) -> None:
    wp = np.array([[0.0, 0.0], [1500.0, 1500.0], [3000.0, 0.0]])
    _assert_matches_checker(scenario, wp)
    trace = evaluate(polyline_track(wp, V, H), scenario, _rng())
    assert trace.outages[0].at_start and trace.outages[-1].at_finish


@settings(max_examples=25, deadline=None)
@given(
    st.lists(st.tuples(st.floats(0, 3000), st.floats(0, 1500)), min_size=2, max_size=6, unique=True)
)
def test_random_polylines_equal_checker(scenario: Scenario, pts: list[tuple[float, float]]) -> None:
    wp = np.array(pts, dtype=np.float64)
    seg = np.hypot(*np.diff(wp, axis=0).T)
    assume(np.all(seg >= 1.0))
    _assert_matches_checker(scenario, wp, 10.0)


def test_runs_tile_the_flight_and_samples_agree(scenario: Scenario) -> None:
    wp = np.array([[100, 750], [1400, 300], [2900, 750.0]])
    trace = evaluate(polyline_track(wp, V, H), scenario, _rng())
    pieces = sorted(
        [(o.start_s, o.end_s) for o in trace.outages]
        + [(s.start_s, s.end_s) for s in trace.stretches]
    )
    assert pieces[0][0] == trace.t_s[0] and pieces[-1][1] == pytest.approx(trace.t_s[-1])
    for (_, b), (a, _) in zip(pieces, pieces[1:], strict=False):
        assert a == pytest.approx(b, abs=1e-9)
    # sample state agrees with the SNR threshold (away from the boundary)
    margin = trace.best_snr_db - trace.min_snr_db
    clear = np.abs(margin) > 1e-6
    assert np.array_equal(trace.connected[clear], margin[clear] >= 0)
    # the current outage length grows at 1 s/s inside each outage and is 0 when connected
    assert np.all(trace.outage_s[trace.connected] == 0)
    for o in trace.outages:
        m = (trace.t_s > o.start_s + 1e-6) & (trace.t_s < o.end_s - 1e-6)
        assert np.allclose(trace.outage_s[m], trace.t_s[m] - o.start_s)
    assert trace.outage_s.max() <= trace.longest_outage_s + 1e-9


def test_interpolated_crossings_agree_with_exact_ones(scenario: Scenario) -> None:
    wp = np.array([[100, 750], [700, 1200], [1400, 300], [2900, 750.0]])
    track = polyline_track(wp, V, H)
    exact = evaluate(track, scenario, _rng())
    approx = measure_samples(
        track.t_s, track.pos_enu_m, exact.snr_db, exact.min_snr_db, exact.station_names
    )
    assert len(approx.outages) == len(exact.outages)
    for a, b in zip(approx.outages, exact.outages, strict=True):
        assert a.start_s == pytest.approx(b.start_s, abs=1e-3)
        assert a.duration_s == pytest.approx(b.duration_s, abs=1e-3)


def _one_sample(scenario: Scenario, xy: tuple[float, float]) -> LinkTrace:
    """The trace of a track of one sample at ``xy`` (a flight that ended where it began)."""
    meter = LinkMeter.for_scenario(scenario, _rng())
    meter.add(np.array([0.0]), np.array([[xy[0], xy[1], H]]))
    return meter.finish()[1]


def test_one_sample_inside_and_outside_coverage(scenario: Scenario) -> None:
    # one sample has no chord: whether it is connected comes from the one-sample branch
    inside = _one_sample(scenario, (500.0, 800.0))  # on the west station
    assert inside.n == 1 and inside.length_m == 0.0
    assert inside.outages == () and len(inside.stretches) == 1
    assert inside.stretches[0].at_finish and inside.stretches[0].length_m == 0.0
    assert inside.connected.tolist() == [True] and inside.best_station.tolist() == [0]
    outside = _one_sample(scenario, (0.0, 0.0))  # 520 m from the west station: uncovered
    assert outside.n == 1 and outside.stretches == ()
    (o,) = outside.outages
    assert o.at_start and o.at_finish and o.length_m == 0.0 and o.duration_s == 0.0
    assert outside.connected.tolist() == [False]


def test_no_stations(scenario: Scenario) -> None:
    from dataclasses import replace

    none = replace(scenario, stations=())
    trace = evaluate(polyline_track(np.array([[0.0, 0.0], [500.0, 0.0]]), V, H), none, _rng())
    assert len(trace.outages) == 1 and trace.outages[0].at_start and trace.outages[0].at_finish
    assert trace.longest_outage_m == pytest.approx(500.0)
    assert np.all(trace.best_station == -1)


@pytest.mark.parametrize("model", ["3gpp-rma-av", "3gpp-uma-av"])
def test_3gpp_trace_is_consistent(scenario: Scenario, model: str) -> None:
    s = scenario.with_changes("link", model=model, tx_power_dbm=0.0)
    wp = np.array([[100, 750], [1400, 300], [2900, 750.0]])
    trace = evaluate(polyline_track(wp, V, H), s, np.random.default_rng(4))
    assert trace.model == model
    margin = trace.best_snr_db - trace.min_snr_db
    assert np.array_equal(trace.connected, margin >= 0)
    again = evaluate(polyline_track(wp, V, H), s, np.random.default_rng(4))
    assert [o.start_s for o in again.outages] == [o.start_s for o in trace.outages]


@settings(max_examples=60, deadline=None)
@given(
    st.integers(1, 30).flatmap(
        lambda n: st.lists(
            st.lists(st.floats(-20, 20, allow_nan=False), min_size=3, max_size=3),
            min_size=n,
            max_size=n,
        )
    )
)
def test_margin_cover_is_where_some_interpolated_margin_is_non_negative(
    rows: list[list[float]],
) -> None:
    from telemetry._kernels import intervals, margin_cover

    m = np.array(rows, dtype=np.float64)
    cov = intervals(margin_cover(m, 0))
    n = len(m)
    assert np.all(cov[:, 0] <= cov[:, 1])
    assert np.all(cov[1:, 0] > cov[:-1, 1])  # sorted, disjoint, merged
    assert np.all((cov >= 0) & (cov <= max(n - 1, 0)))

    def covered(u: float) -> bool:
        return bool(np.any((cov[:, 0] <= u + 1e-9) & (u - 1e-9 <= cov[:, 1])))

    for u in np.linspace(0, n - 1, 7 * n):
        i = min(int(u), max(n - 2, 0))
        f = u - i
        interp = m[i] + f * (m[min(i + 1, n - 1)] - m[i]) if n > 1 else m[0]
        if np.max(interp) > 1e-6:
            assert covered(u), (u, interp)
        elif np.max(interp) < -1e-6:
            assert not covered(u), (u, interp)
