"""The verdict: tau_max on the flown outages (merged across reconnections shorter than tau_min),
planned beside flown."""

from __future__ import annotations

import numpy as np
import pytest

from planning import plan
from scenarios.model import Scenario
from telemetry.link import evaluate
from telemetry.summary import summarise
from telemetry.verdict import judge, judge_run
from tests.helpers import SUMMARY_KEYS, polyline_track

V, H = 50.0, 90.0
# through the west station's disk, a gap, then the middle one's: one outage of ~ 230 m
WP = np.array([[300.0, 800.0], [1500.0, 600.0]])


def _trace(scenario: Scenario, wp: np.ndarray = WP):
    return evaluate(polyline_track(wp, V, H), scenario, np.random.default_rng(0))


def _judge(trace, tau_max: float, tau_min: float = 0.0, status: str = "completed"):
    return judge(
        trace,
        max_disconnect_s=tau_max,
        min_reconnect_s=tau_min,
        planned_feasible=True,
        planned_length_m=1000.0,
        planned_longest_outage_s=1.0,
        flight_status=status,
    )


def test_pass_and_fail_on_tau_max(scenario: Scenario) -> None:
    trace = _trace(scenario)
    longest = trace.longest_outage_s
    assert 0.5 < longest < 10.0
    ok = _judge(trace, longest + 0.01)
    assert ok.passed and ok.word == "pass" and ok.time_over_limit_s == 0.0
    bad = _judge(trace, longest - 0.5)
    assert not bad.passed and bad.word == "fail"
    assert bad.time_over_limit_s == pytest.approx(0.5, abs=1e-9)
    assert "over the" in bad.reason


def test_limit_exactly_met_passes(scenario: Scenario) -> None:
    trace = _trace(scenario)
    assert _judge(trace, trace.longest_outage_s).passed


def test_tau_min_short_reconnect(scenario: Scenario) -> None:
    # west disk, gap, middle disk, gap, east disk: the middle stretch is after an outage and
    # not at the finish
    wp = np.array([[300.0, 800.0], [2700.0, 750.0]])
    trace = _trace(scenario, wp)
    middle = [s for s in trace.stretches if s.after_outage and not s.at_finish]
    assert middle
    d = middle[0].duration_s
    a, b = trace.outages  # the two gaps, around the middle stretch
    assert _judge(trace, 60.0, tau_min=d - 0.1).passed
    # the merged reading: the middle stretch, shorter than tau_min, does not end the first
    # outage; one outage from the first gap's start to the second's end, judged on tau_max
    joined = b.end_s - a.start_s
    v = _judge(trace, joined + 0.01, tau_min=d + 0.1)
    assert v.passed and v.merged_reconnects == (middle[0],) and v.short_reconnects == ()
    assert [(o.start_s, o.end_s) for o in v.outages] == [(a.start_s, b.end_s)]
    assert v.flown_longest_outage_s == pytest.approx(joined, abs=1e-12)
    assert "1 reconnection(s) shorter than" in v.reason and "merged" in v.reason
    bad = _judge(trace, joined - 0.5, tau_min=d + 0.1)  # each gap alone is well within it
    assert max(a.duration_s, b.duration_s) < joined - 0.5
    assert not bad.passed and "2 outages joined" in bad.reason
    assert bad.time_over_limit_s == pytest.approx(0.5, abs=1e-9)


def test_flight_status_and_infeasible_plan_fail(scenario: Scenario) -> None:
    trace = _trace(scenario)
    v = _judge(trace, 60.0, status="crashed")
    assert not v.passed and "crashed" in v.reason
    v2 = judge(
        trace,
        max_disconnect_s=60.0,
        min_reconnect_s=0.0,
        planned_feasible=False,
        planned_length_m=None,
        planned_longest_outage_s=None,
        flight_status="completed",
    )
    assert not v2.passed and "infeasible" in v2.reason


def test_judge_run_and_summary_keys(scenario: Scenario) -> None:
    p = plan(scenario)
    track = polyline_track(p.waypoints_m, V, H)
    trace = evaluate(track, scenario, np.random.default_rng(0))
    v = judge_run(p, track, trace)
    assert v.planned_longest_outage_s == pytest.approx(v.flown_longest_outage_s, abs=1e-6)
    assert v.planned_length_m == pytest.approx(v.flown_length_m, abs=1e-6)
    s = summarise(
        v, trace, scenario=scenario.name, method=p.method, airframe="ideal", seed=scenario.seed
    ).to_json()
    assert set(s) >= SUMMARY_KEYS
    assert s["verdict"] == "pass"
    assert all({"start_s", "duration_s", "length_m"} <= set(o) for o in s["outages"])
