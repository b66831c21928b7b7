"""``flyable``'s rounds against a scripted base: what a short reconnection asks of the next
round, and a base whose search stops on its budget."""

from __future__ import annotations

from typing import Any

import numpy as np

from planning import flyable
from planning.flyable import FlyableOptions
from planning.problem import Problem
from scenarios.errors import PlanningError

#: 10 m/s, one disk of 100 m whose bottom the path's bend dips 5 cm into: the reconnection
#: there lasts 0.03 s against the 2 s asked, two outages of 54 s each side within 80 s.
_PROBLEM = Problem(
    "dip", 1000.0, 600.0, (0.0, 0.0), (1000.0, 0.0), np.array([[500.0, 300.0, 100.0]]),
    800.0, 0.0, 10.0,
)  # fmt: skip
_PATH = np.array([[0.0, 0.0], [500.0, 200.05], [1000.0, 0.0]])
_OPTIONS = FlyableOptions(
    turn_radius_m=0.0, margin_m=0.0, reserve_s=0.0, min_contact_s=2.0, min_scale=1.0,
    floor_scale=1.0,
)  # fmt: skip


def test_a_short_reconnection_asks_the_next_round_for_its_shortfall_not_a_multiple():
    """The base returns the same path whatever it is asked, so every round finds the same
    0.03 s reconnection: each round asks for the 2 s reconnection's shortfall more (1.97 s at
    10 m/s, plus :data:`planning.flyable.RECONNECT_STEP_M`), not for ``2 / 0.03`` times as
    much (67x, 1340 m after one round: a search under ``tau_min`` of that length does not
    finish on a radio map)."""
    asked: list[float] = []

    def base(p: Problem) -> tuple[Any, dict[str, Any], str]:
        asked.append(p.min_reconnect_m)
        return _PATH.copy(), {}, ""

    pts, _, reason = flyable.solve(_PROBLEM, _OPTIONS, base)
    assert pts is None and "lasts 0.03 s < 2.00 s" in reason
    rounds = asked[: _OPTIONS.max_rounds]
    assert rounds[0] == 20.0  # 2 s at 10 m/s
    step = 1.005 * 2.0 * 10.0 + flyable.RECONNECT_STEP_M
    for a, b in zip(rounds, rounds[1:], strict=False):
        assert a < b <= a + step


def test_a_base_stopped_by_its_budget_is_a_refused_attempt():
    """A base whose search stops on its work budget (a ``PlanningError``) refuses that
    attempt: ``flyable`` answers with one line naming the stop, it does not raise."""
    calls = 0

    def base(p: Problem) -> tuple[Any, dict[str, Any], str]:
        nonlocal calls
        calls += 1
        raise PlanningError("exact on the radio map: the search grew to 5 steps of work")

    pts, stats, reason = flyable.solve(_PROBLEM, _OPTIONS, base)
    assert pts is None and calls > 1 and reason.count("\n") == 0
    assert "the search grew to 5 steps of work" in reason
    assert stats["smallest_flyable_disconnect_s"] is None


def test_a_refused_base_names_the_coverage_it_planned_on():
    """The base's reason is given on what it searched: the shrunk disks, or on a radio map
    the shrunk map (its covered cells eroded), never disks a map does not have."""
    import dataclasses

    from planning.raster import cover_of
    from scenarios.radiomap import RadioMap

    def base(p: Problem) -> tuple[Any, dict[str, Any], str]:
        return None, {}, "no path exists"

    p_up = np.zeros((60, 100))
    p_up[20:40, 40:60] = 1.0
    on_map = dataclasses.replace(
        _PROBLEM, raster=cover_of(RadioMap(0.0, 0.0, 10.0, p_up, source="test"), 0.95)
    )
    for problem, shrunk in ((_PROBLEM, "the shrunk disks"), (on_map, "the shrunk map")):
        pts, _, reason = flyable.solve(problem, _OPTIONS, base)
        assert pts is None and f"metres on {shrunk}: no path exists" in reason, reason
