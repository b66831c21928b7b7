"""Stage 2 as one numba kernel (:mod:`planning._polish_kernels`) decides bit for bit what the
Python rounds decide (:data:`planning.polish.KERNEL` off): the same waypoints, the same
rounds, on random maps in still air and in the wind, and so the same plans."""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable
from typing import Any

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from planning import bottleneck, exact, plan, polish
from planning._polish_kernels import tube_arrays
from planning.api import PlanOptions
from planning.checker import SpeedModel
from planning.exact_graph import TIGHT_SAMPLES_TUBE, Nodes, build_nodes, edge_radius_m, search
from planning.prepare import for_search
from planning.problem import Problem, problem_from, time_rule
from scenarios import library
from tests.planning.scenario_factory import random_scenario


def _problem(seed: int, k: int, wind: float, tau_s: float) -> Problem:
    rng = np.random.default_rng(seed)
    sc = random_scenario(rng, k, width=4000.0, height=3000.0, tau_max_s=tau_s)
    p = for_search(problem_from(sc))
    if wind > 0.0:
        ang = float(rng.uniform(0.0, 2.0 * math.pi))
        speed = SpeedModel(p.speed_mps, (wind * math.cos(ang), wind * math.sin(ang)), True)
        p = dataclasses.replace(p, time_rule=time_rule(speed))
    return p


def _both(monkeypatch: pytest.MonkeyPatch, fn: Callable[..., Any], *args: Any) -> tuple[Any, Any]:
    monkeypatch.setattr(polish, "KERNEL", True)
    new = fn(*args)
    monkeypatch.setattr(polish, "KERNEL", False)
    old = fn(*args)
    monkeypatch.setattr(polish, "KERNEL", True)
    return new, old


def _stage1(p: Problem) -> tuple[Nodes, np.ndarray] | None:
    bn = bottleneck.solve(p)
    if bn.value_m > p.max_disconnect_m:
        return None
    nodes = build_nodes(p, 16, bn, TIGHT_SAMPLES_TUBE)
    x, y = np.array(nodes.x), np.array(nodes.y)
    layer = np.full(len(x), -1, dtype=np.int64)
    path, *_ = search(p, x, y, layer, 0, 1, radius_m=edge_radius_m(p))
    if len(path) < 3:
        return None
    return nodes, path


@settings(max_examples=25, deadline=None)
@given(
    seed=st.integers(0, 10_000),
    k=st.integers(2, 8),
    wind=st.sampled_from([0.0, 8.0, 20.0]),
    tau_s=st.sampled_from([2.0, 6.0, 20.0]),
)
def test_the_kernel_polishes_bit_for_bit_as_the_python_rounds(
    seed: int, k: int, wind: float, tau_s: float
) -> None:
    mp = pytest.MonkeyPatch()
    try:
        p = _problem(seed, k, wind, tau_s)
        got = _stage1(p)
        if got is None:
            return
        nodes, path = got
        gp = np.column_stack([np.array(nodes.x)[path], np.array(nodes.y)[path]])
        fine = exact.tube_samples(int(bottleneck.usable_disks(p).sum()), 16)
        (a_pts, a_len, a_rounds), (b_pts, b_len, b_rounds) = _both(
            mp, polish.tube_pass, p, nodes, gp, fine
        )
        assert (a_pts is None) == (b_pts is None)
        if a_pts is not None:
            assert a_pts.tobytes() == b_pts.tobytes() and a_len == b_len
            assert a_rounds == b_rounds
        (c_pts, c_pads, c_rounds), (d_pts, d_pads, d_rounds) = _both(
            mp, polish.polish, p, nodes, [int(i) for i in path], 2.0 * math.pi / 16
        )
        assert c_pts.tobytes() == d_pts.tobytes() and c_rounds == d_rounds
        assert not np.any(c_pads) and c_pads.shape == d_pads.shape
    finally:
        mp.undo()


@pytest.mark.parametrize("tau_s", [2.0, 12.0])
@pytest.mark.parametrize("wind", [None, (-7.4, -3.0)])
def test_map2_plans_are_the_same_with_the_kernel(
    tau_s: float, wind: tuple[float, float] | None, monkeypatch: pytest.MonkeyPatch
) -> None:
    sc = library.load("paper/map2").with_mission(max_disconnect_s=tau_s)
    opts = PlanOptions(airspeed_hold=wind is not None, wind_mps=wind)
    new, old = _both(monkeypatch, plan, sc, "exact", opts)
    assert new.waypoints_m.tobytes() == old.waypoints_m.tobytes()
    assert new.stats["polish_rounds"] == old.stats["polish_rounds"]
    assert new.feasible
    if wind is not None:  # in the wind both rows run the polish
        assert new.stats["polish_rounds"] > 0


@settings(max_examples=30, deadline=None)
@given(
    seed=st.integers(0, 10_000),
    k=st.integers(1, 8),
    n_pts=st.integers(2, 9),
    fine=st.sampled_from([64, 128, 512, 520]),
)
def test_the_kernels_tube_is_the_python_tube(seed: int, k: int, n_pts: int, fine: int) -> None:
    p = _problem(seed, k, 0.0, 30.0)
    rng = np.random.default_rng(seed + 1)
    nodes = build_nodes(p, 16, bottleneck.solve(p))
    pts = rng.uniform((0.0, 0.0), (p.width_m, p.height_m), size=(n_pts, 2))
    want = polish.tube_nodes(p, nodes, pts, fine)
    got = tube_arrays(  # type: ignore[call-arg]
        *(np.array(v) for v in (nodes.x, nodes.y, nodes.ca, nodes.ta, nodes.cb, nodes.tb)),
        np.ascontiguousarray(pts[:, 0]),
        np.ascontiguousarray(pts[:, 1]),
        bottleneck.usable_disks(p),
        p.cx,
        p.cy,
        p.r,
        p.width_m,
        p.height_m,
        fine,
        polish.TUBE_STRIDE,
        polish.TUBE_M,
    )
    for a, b in zip(got, (want.x, want.y, want.ca, want.ta, want.cb, want.tb), strict=True):
        assert a.tolist() == b
