"""tau_min (paper eq. 7): every connected stretch that follows an outage, except the one that
ends at the finish, lasts at least tau_min. Paths are verified stretch by stretch."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from planning import bottleneck, plan
from planning._kernels import buffers
from planning._steps import apply_profile, step_profile, step_state
from planning.api import PlanOptions
from planning.checker import LENGTH_TOL_M, PathCheck
from planning.problem import problem_from
from planning.records import Plan
from scenarios import library
from scenarios.errors import PlanningError
from tests.planning.scenario_factory import random_scenario


def _verify_stretches(p: Plan) -> PathCheck:
    assert p.feasible, p.reason
    chk = p.check
    assert chk is not None
    d_max = p.max_disconnect_s * p.speed_mps
    m_r = p.min_reconnect_s * p.speed_mps
    for o in chk.outages:
        assert o.length_m <= d_max + LENGTH_TOL_M
    for s in chk.connected:
        if s.after_outage and not s.at_finish:
            assert s.length_m >= m_r - LENGTH_TOL_M, s
    # runs and stretches tile the path
    pieces = sorted(
        [(o.start_m, o.length_m) for o in chk.outages]
        + [(s.start_m, s.length_m) for s in chk.connected]
    )
    assert sum(length for _, length in pieces) == pytest.approx(chk.length_m, abs=1e-6)
    return chk


def test_paper_dp_rejects_tau_min() -> None:
    sc = library.load("paper/map2").with_mission(min_reconnect_s=2.0)
    with pytest.raises(PlanningError, match="min_reconnect_s"):
        plan(sc, "paper-dp")


@pytest.mark.parametrize("method", ["exact", "grid-exact"])
@pytest.mark.parametrize("tau_min", [2.0, 5.0, 10.0])
def test_map2_paths_hold_every_reconnection(method: str, tau_min: float) -> None:
    base = library.load("paper/map2").with_mission(max_disconnect_s=3.0)
    free = plan(base, method)
    p = plan(base.with_mission(min_reconnect_s=tau_min), method)
    chk = _verify_stretches(p)
    assert any(s.after_outage and not s.at_finish for s in chk.connected)
    # the extra rule can only lengthen the optimum (exact: to within its 0.1%)
    assert p.length_m is not None and free.length_m is not None
    assert p.length_m >= free.length_m * (1 - 1e-3)


def test_grazing_touch_is_not_a_reconnection() -> None:
    # at tau_max = 12 s Map 2's best path breaks an outage in gbs-8 for about 55 m; with
    # tau_min = 3 s (150 m) that short visit is no longer allowed
    sc = library.load("paper/map2")
    short = [s for s in plan(sc).check.connected if s.after_outage and not s.at_finish]  # type: ignore[union-attr]
    assert any(s.length_m < 150.0 for s in short)
    _verify_stretches(plan(sc.with_mission(min_reconnect_s=3.0)))


def test_profile_transition_matches_the_direct_one() -> None:
    rng = np.random.default_rng(5)
    disks = rng.uniform(0, 1000, size=(6, 3))
    disks[:, 2] = rng.uniform(50, 200, size=6)
    cx, cy, r = (np.ascontiguousarray(disks[:, i]) for i in range(3))
    lo, hi = buffers(6)
    prof = np.empty(8)
    for _ in range(500):
        ax, ay, bx, by = rng.uniform(0, 1000, 4)
        cov = bool(rng.integers(2))
        c, run = float(rng.uniform(0, 300)), 0.0 if cov else float(rng.uniform(0, 200))
        d_max, m_r = float(rng.uniform(50, 400)), float(rng.uniform(0, 300))
        c = min(c, m_r)
        ok, ncov, nc, nrun, _ = step_state(
            ax, ay, bx, by, cx, cy, r, lo, hi, cov, c, run, d_max, m_r
        )
        step_profile(ax, ay, bx, by, cx, cy, r, lo, hi, prof)
        ok2, ncov2, nc2, nrun2, pad = apply_profile(prof, cov, c, run, d_max, m_r, False)
        assert ok == ok2 and pad == 0.0
        if ok:
            assert (ncov, nc, nrun) == pytest.approx((ncov2, nc2, nrun2), abs=1e-9)


@settings(max_examples=25, deadline=None)
@given(seed=st.integers(0, 100_000), k=st.integers(2, 6), tau_min=st.floats(0.5, 8.0))
def test_random_scenarios_with_tau_min(seed: int, k: int, tau_min: float) -> None:
    sc = random_scenario(np.random.default_rng(seed), k)
    limit = bottleneck.solve(problem_from(sc)).value_m / 50.0
    sc = sc.with_mission(max_disconnect_s=limit * 1.5 + 0.5, min_reconnect_s=tau_min)
    p = plan(sc, "exact", PlanOptions(samples_per_circle=24))
    if p.feasible:
        _verify_stretches(p)
    else:
        assert p.min_feasible_disconnect_s is None or (
            p.min_feasible_disconnect_s > sc.mission.max_disconnect_s
        )
    g = plan(sc, "grid-exact", PlanOptions(cell_m=100.0, neighbor_range=3))
    if g.check is not None:
        _verify_stretches(g)
