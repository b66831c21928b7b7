"""Planner front end: one entry point, a registry of methods, every result re-checked."""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from planning import paper_dp
from planning.checker import check_path
from planning.problem import Problem, problem_from
from planning.records import Plan
from scenarios.errors import InputError, PlanningError
from scenarios.model import Scenario


@dataclass(frozen=True)
class PlanOptions:
    """Method options. ``cell_m`` defaults to one of the paper's time units (``V x 1 s``)."""

    cell_m: float | None = None
    neighbor_range: int = 3


@dataclass(frozen=True)
class PlannerResult:
    waypoints_m: NDArray[np.float64] | None
    stats: dict[str, Any]
    reason: str = ""


PlannerFn = Callable[[Problem, PlanOptions], PlannerResult]


def _paper_dp(problem: Problem, options: PlanOptions) -> PlannerResult:
    if problem.min_reconnect_m > 0:
        raise PlanningError(
            "paper-dp does not support min_reconnect_s (tau_min); use --method exact or grid-exact"
        )
    cell = options.cell_m if options.cell_m is not None else problem.speed_mps * 1.0
    pts, stats, reason = paper_dp.solve(problem, cell, options.neighbor_range)
    return PlannerResult(pts, stats, reason)


PLANNERS: dict[str, PlannerFn] = {
    "paper-dp": _paper_dp,
}
DEFAULT_METHOD = "paper-dp"


def plan(scenario: Scenario, method: str = DEFAULT_METHOD, options: PlanOptions | None = None) -> Plan:
    """Plan ``scenario`` with ``method`` and re-verify the path with the checker."""
    if method not in PLANNERS:
        raise InputError(f"--method: unknown method {method!r} (choose from {', '.join(PLANNERS)})")
    options = options or PlanOptions()
    problem = problem_from(scenario)
    t0 = time.perf_counter()
    result = PLANNERS[method](problem, options)
    elapsed = time.perf_counter() - t0
    return _finish(scenario, problem, method, result, elapsed)


def _finish(
    scenario: Scenario, problem: Problem, method: str, result: PlannerResult, elapsed: float
) -> Plan:
    common: dict[str, Any] = dict(
        scenario=scenario.name,
        method=method,
        max_disconnect_s=scenario.mission.max_disconnect_s,
        min_reconnect_s=scenario.mission.min_reconnect_s,
        speed_mps=scenario.uav.speed_mps,
        plan_time_s=elapsed,
        stats=result.stats,
    )
    if result.waypoints_m is None:
        return Plan(
            feasible=False,
            waypoints_m=np.zeros((0, 2)),
            check=None,
            reason=result.reason or f"{method} found no path",
            **common,
        )
    check = check_path(result.waypoints_m, problem.disks_m, (problem.width_m, problem.height_m))
    problems = check.violations(problem.max_disconnect_m, problem.min_reconnect_m)
    reason = result.reason
    if problems:
        reason = f"{method} returned a path that breaks the mission: " + "; ".join(problems[:3])
    return Plan(
        feasible=not problems,
        waypoints_m=np.asarray(result.waypoints_m, dtype=np.float64),
        check=check,
        reason=reason,
        **common,
    )
