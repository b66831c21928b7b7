"""``flyable``'s ``work_*`` stats: what a plan spent, counted against the test's own tally of
the attempts and base plans it made."""

from __future__ import annotations

import dataclasses
import time
from typing import Any

import numpy as np
import pytest

from planning import exact, flyable
from planning.flyable import FlyableOptions
from planning.problem import Problem, problem_from
from scenarios import library


def _counted(monkeypatch: pytest.MonkeyPatch) -> dict[str, Any]:
    """Count every attempt (one scale) and its rounds, seen from outside the tally."""
    seen: dict[str, Any] = {"attempts": 0, "rounds": 0}
    inner = flyable._attempt_at

    def attempt_at(*args: Any) -> Any:
        a = inner(*args)
        seen["attempts"] += 1
        seen["rounds"] += a.rounds
        return a

    monkeypatch.setattr(flyable, "_attempt_at", attempt_at)
    return seen


def _base(calls: dict[str, Any]) -> Any:
    """``exact`` on the shrunk disks, its calls and its CPU counted here."""

    def base(p: Problem) -> tuple[Any, dict[str, Any], str]:
        c0 = time.process_time()
        out = exact.solve(p)
        calls["n"] += 1
        calls["cpu_s"] += time.process_time() - c0
        return out

    return base


@pytest.mark.parametrize("tau", [2.1, 1.0])  # Map 2: planned at the last resort; refused
def test_work_counts_every_attempt_and_base_plan(monkeypatch: pytest.MonkeyPatch, tau: float):
    """Planned or refused (a refusal's smallest-limit search counted too): the counts are
    the attempts and base plans made, and the base's CPU lies within the whole solve's."""
    pr = problem_from(library.load("paper/map2").with_mission(max_disconnect_s=tau))
    opts = FlyableOptions(turn_radius_m=441.0, margin_m=15.0, reserve_s=0.5)
    seen = _counted(monkeypatch)
    calls: dict[str, Any] = {"n": 0, "cpu_s": 0.0}
    c0 = time.process_time()
    pts, stats, _ = flyable.solve(pr, opts, _base(calls))
    total_s = time.process_time() - c0
    assert (pts is None) == (tau == 1.0)
    assert stats["work_attempts"] == seen["attempts"] > 1
    assert stats["work_rounds"] == seen["rounds"]
    assert stats["work_base_plans"] == calls["n"] > 1
    # the tally's interval around each base call encloses the test's own
    assert calls["cpu_s"] <= stats["work_base_cpu_s"]
    assert stats["work_base_cpu_s"] + stats["work_rounding_cpu_s"] <= total_s
    assert stats["work_rounding_cpu_s"] >= 0.0


def test_an_attempt_refused_before_planning_counts_no_base_plan(monkeypatch: pytest.MonkeyPatch):
    """A time reserve larger than the limit refuses the mission's own attempt without a base
    plan; the smallest-limit search then plans at larger limits, where the base refuses: each
    base plan is one round, and the attempts (those below the reserve too) outnumber them."""
    pr = Problem(
        "tiny", 1000.0, 600.0, (0.0, 0.0), (1000.0, 0.0), np.array([[500.0, 0.0, 400.0]]),
        10.0, 0.0, 10.0,
    )  # fmt: skip
    opts = FlyableOptions(turn_radius_m=0.0, margin_m=0.0, reserve_s=5.0)
    opts = dataclasses.replace(opts, min_scale=1.0, floor_scale=1.0)
    seen = _counted(monkeypatch)
    calls = 0

    def base(p: Problem) -> tuple[Any, dict[str, Any], str]:
        nonlocal calls
        calls += 1
        return None, {}, "refused"

    pts, stats, reason = flyable.solve(pr, opts, base)
    assert pts is None and "time reserve takes the whole limit" in reason
    assert stats["work_base_plans"] == calls == stats["work_rounds"] > 0
    assert stats["work_attempts"] == seen["attempts"] > calls
