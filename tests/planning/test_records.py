"""``Plan.to_json`` / ``Plan.from_json``: a plan read back is the plan written."""

from __future__ import annotations

import json
import re

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from planning import plan
from planning.checker import PathCheck, check_path
from planning.records import Plan
from scenarios import library
from scenarios.errors import InputError
from tests.planning.scenario_factory import random_scenario


def _same_check(a: PathCheck | None, b: PathCheck | None) -> None:
    assert (a is None) == (b is None)
    if a is None or b is None:
        return
    assert a.length_m == b.length_m and a.inside_area == b.inside_area
    assert a.outages == b.outages  # the runs are written as they are: exactly equal
    assert len(a.connected) == len(b.connected)
    for x, y in zip(a.connected, b.connected, strict=True):
        # a stretch is rebuilt from its neighbours' ends: equal up to rounding
        assert x.start_m == pytest.approx(y.start_m, abs=1e-9)
        assert x.length_m == pytest.approx(y.length_m, abs=1e-9)
        assert (x.after_outage, x.at_finish, x.grazing) == (y.after_outage, y.at_finish, y.grazing)


def _round_trip(p: Plan) -> Plan:
    return Plan.from_json(json.loads(json.dumps(p.to_json())))


@pytest.mark.parametrize("name", ["paper/map1", "paper/map2", "examples/rural-corridor"])
@pytest.mark.parametrize("method", ["exact", "grid-exact", "paper-dp"])
def test_bundled_plans_read_back(name: str, method: str) -> None:
    sc = library.load(name)
    if method == "paper-dp" and sc.mission.min_reconnect_s > 0:
        pytest.skip("paper-dp has no tau_min")
    p = plan(sc, method)
    q = _round_trip(p)
    _same_check(p.check, q.check)
    assert q.to_json() == p.to_json()
    assert np.array_equal(q.waypoints_m, p.waypoints_m)


@settings(max_examples=40, deadline=None)
@given(seed=st.integers(0, 2**32 - 1), k=st.integers(0, 6), tau=st.floats(0.5, 20.0))
def test_random_plans_read_back(seed: int, k: int, tau: float) -> None:
    """Plans put bends on circles (touches, grazing contacts, outages at both ends)."""
    sc = random_scenario(np.random.default_rng(seed), k, tau_max_s=tau)
    p = plan(sc, "exact")
    q = _round_trip(p)
    _same_check(p.check, q.check)
    assert q.to_json() == p.to_json()


@settings(max_examples=60, deadline=None)
@given(
    pts=st.lists(st.tuples(st.floats(0, 2000), st.floats(0, 2000)), min_size=1, max_size=6),
    disks=st.lists(
        st.tuples(st.floats(0, 2000), st.floats(0, 2000), st.floats(0, 600)), max_size=5
    ),
)
def test_any_check_is_rebuilt_from_its_runs(pts, disks) -> None:
    from planning.records import _check_from_runs

    c = check_path(np.array(pts), np.array(disks, dtype=np.float64).reshape(-1, 3), (1e4, 1e4))
    runs = [(o.start_m, o.length_m) for o in c.outages]
    _same_check(c, _check_from_runs(c.length_m, runs, c.inside_area, c.grazing_m))


def test_a_touch_at_the_finish_is_not_an_outage_to_the_finish() -> None:
    """A path whose last outage ends on a tangent touch at the finish (found by hypothesis
    with a disk of radius 1e-184 on the finish, which covers the last 1e-7 m, the cover
    tolerance, since segment_cover stopped cancelling digits: the touch is now a disk
    tangent to the path's line at the finish, 1e-7 m further off)."""
    from planning.records import _check_from_runs
    from scenarios.coverage import COVER_TOL_M

    c = check_path(np.array([(0.0, 12.0), (0.0, 0.0)]), np.array([(0.5 + COVER_TOL_M, 0.0, 0.5)]))
    assert c.connected and c.connected[-1].length_m == 0.0 and not c.outages[-1].at_finish
    runs = [(o.start_m, o.length_m) for o in c.outages]
    _same_check(c, _check_from_runs(c.length_m, runs, True, c.grazing_m))


def test_a_plan_outside_the_area_reads_back_outside() -> None:
    sc = library.load("paper/map1")
    p = plan(sc, "exact")
    assert p.check is not None
    outside = Plan(**{**p.__dict__, "check": PathCheck(p.check.length_m, p.check.outages,
                                                      p.check.connected, False)})  # fmt: skip
    assert _round_trip(outside).check.inside_area is False  # type: ignore[union-attr]
    assert "inside_area" not in p.to_json()


@pytest.mark.parametrize(
    "mutate,key",
    [
        (lambda d: d.pop("method"), "method"),
        (lambda d: d.update(feasible="yes"), "feasible"),
        (lambda d: d.update(waypoints_m=[[0, "a"]]), "waypoints_m"),
        (lambda d: d.update(outages=[{"start_m": 1.0}]), "outages[0]"),
        (lambda d: d.update(speed_mps=True), "speed_mps"),
    ],
)
def test_a_bad_plan_is_one_error_naming_the_key(mutate, key: str) -> None:
    d = plan(library.load("paper/map2"), "exact").to_json()
    mutate(d)
    with pytest.raises(InputError, match="plan: " + re.escape(key)):
        Plan.from_json(d)
