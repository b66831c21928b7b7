"""Plans that stay valid when flown: the flyable plan passes in JSBSim where the optimum fails."""

from __future__ import annotations

import json

import pytest

from flightsim.airframes import get_airframe
from flightsim.pilots import corner_radius_m
from planning import PlanOptions, plan
from scenarios import library
from scenarios.errors import PlanningError
from tests.helpers import tether
from tether.options import with_corner_radius
from tether.run import RunOptions, run


def test_corner_radius_comes_from_the_airframe() -> None:
    c172 = get_airframe("c172x")
    r = corner_radius_m(c172, 50.0)
    assert r > c172.turn_radius_m(50.0)  # guidance plans its fillets below the bank limit
    assert corner_radius_m(get_airframe("quad"), 20.0) == 0.0
    opts = with_corner_radius(PlanOptions(), "c172x", 50.0)
    assert opts.flyable.turn_radius_m == pytest.approx(r)
    assert with_corner_radius(PlanOptions(), "ideal", 50.0).flyable.turn_radius_m == 0.0
    # a radius the caller chose is kept
    mine = with_corner_radius(opts, "quad", 50.0)
    assert mine.flyable.turn_radius_m == pytest.approx(r)


def test_flyable_needs_a_turn_radius() -> None:
    with pytest.raises(PlanningError, match="turn radius"):
        plan(library.load("paper/map2"), "flyable")


def test_optimum_fails_in_flight_and_flyable_passes() -> None:
    s = library.load("paper/map2")  # tau_max = 12 s, c172x
    optimum = run(s, RunOptions(method="exact", write_mcap=False, write_rrd=False))
    flyable = run(s, RunOptions(method="flyable", write_mcap=False, write_rrd=False))
    assert optimum.plan.feasible and flyable.plan.feasible
    # the optimum touches gbs-8 for a few tens of metres; the Cessna misses it
    assert optimum.summary.verdict == "fail"
    assert optimum.summary.flown_longest_outage_s > s.mission.max_disconnect_s
    assert flyable.summary.verdict == "pass"
    assert flyable.summary.flown_longest_outage_s <= s.mission.max_disconnect_s
    # and what was planned is what was flown, within a second
    assert flyable.summary.flown_longest_outage_s == pytest.approx(
        flyable.summary.planned_longest_outage_s, abs=1.0
    )
    # the price of robustness: a longer path than the optimum, by little
    assert optimum.plan.length_m < flyable.plan.length_m < 1.05 * optimum.plan.length_m


def test_cli_flyable_plan() -> None:
    r = tether("plan", "paper/map2", "--method", "flyable", "--json")
    assert r.returncode == 0, r.stderr
    out = json.loads(r.stdout)
    assert out["method"] == "flyable" and out["feasible"]
    assert out["stats"]["turn_radius_m"] == pytest.approx(
        corner_radius_m(get_airframe("c172x"), 50.0)
    )
    assert out["grazing_m"] == []
    r = tether("plan", "paper/map2", "--method", "flyable", "--margin-m", "-3")
    assert r.returncode == 2 and "--margin-m" in r.stderr
