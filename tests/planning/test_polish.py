"""The polish's tube: its two-step filter keeps exactly the samples a test of
every sample keeps, and its string pulling drops only bends a feasible segment skips."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st

from planning import bottleneck
from planning.checker import check_path
from planning.exact_graph import build_nodes
from planning.polish import TUBE_M, pulled, tube_nodes
from planning.problem import Problem, problem_from
from tests.planning.scenario_factory import random_scenario


def _problem(seed: int, k: int) -> tuple[Problem, np.random.Generator]:
    rng = np.random.default_rng(seed)
    sc = random_scenario(rng, k, width=4000.0, height=3000.0)
    return problem_from(sc.with_mission(max_disconnect_s=30.0)), rng


@settings(max_examples=40, deadline=None)
@given(
    seed=st.integers(0, 10_000),
    k=st.integers(1, 8),
    n_pts=st.integers(2, 9),
    fine=st.sampled_from([64, 128, 512, 520]),
)
def test_tube_nodes_keep_what_testing_every_sample_keeps(
    seed: int, k: int, n_pts: int, fine: int
) -> None:
    pr, rng = _problem(seed, k)
    nodes = build_nodes(pr, 16, bottleneck.solve(pr))
    pts = rng.uniform((0.0, 0.0), (pr.width_m, pr.height_m), size=(n_pts, 2))
    fast = tube_nodes(pr, nodes, pts, fine)
    brute = tube_nodes(pr, nodes, pts, fine, stride=1)
    assert fast == brute
    # and the brute force is what it says: every sample kept lies within TUBE_M of the path
    seg = np.diff(pts, axis=0)
    for x, y, c in zip(brute.x, brute.y, brute.ca, strict=True):
        if c < 0:
            continue
        q = np.array([x, y]) - pts[:-1]
        u = np.clip(np.sum(q * seg, axis=1) / np.maximum(np.sum(seg * seg, axis=1), 1e-300), 0, 1)
        d = np.hypot(*(q - u[:, None] * seg).T).min()
        assert d <= TUBE_M + 1e-9


@settings(max_examples=30, deadline=None)
@given(seed=st.integers(0, 10_000), k=st.integers(2, 8))
def test_pulled_path_is_a_feasible_subsequence_no_longer(seed: int, k: int) -> None:
    pr, rng = _problem(seed, k)
    nodes = build_nodes(pr, 16, bottleneck.solve(pr))
    x, y = np.array(nodes.x), np.array(nodes.y)
    # a feasible path: the start, covered nodes in a random order that the checker accepts
    area = (pr.width_m, pr.height_m)
    path = [0]
    for i in rng.permutation(np.arange(2, len(x)))[:40]:
        if len(path) > 6:
            break
        trial = [*path, int(i), 1]
        chk = check_path(np.column_stack([x[trial], y[trial]]), pr.disks_m, area)
        if not chk.violations(pr.max_disconnect_m, 0.0):
            path.append(int(i))
    path.append(1)
    pts = np.column_stack([x[path], y[path]])
    assume(not check_path(pts, pr.disks_m, area).violations(pr.max_disconnect_m, 0.0))
    assume(len(path) > 3)
    got = pulled(pr, x, y, np.array(path, dtype=np.int64))
    assert got[0] == 0 and got[-1] == 1
    pos = [path.index(int(i)) for i in got]
    assert pos == sorted(pos)  # a subsequence, in order
    out = np.column_stack([x[got], y[got]])
    chk = check_path(out, pr.disks_m, area)
    assert not chk.violations(pr.max_disconnect_m, 0.0)
    assert chk.length_m <= check_path(pts, pr.disks_m, area).length_m + 1e-9


def test_pulled_drops_every_bend_when_the_straight_line_is_feasible() -> None:
    pr = problem_from(
        random_scenario(np.random.default_rng(3), 5, width=4000.0, height=3000.0).with_mission(
            max_disconnect_s=200.0
        )
    )
    nodes = build_nodes(pr, 16, bottleneck.solve(pr))
    x, y = np.array(nodes.x), np.array(nodes.y)
    path = np.array([0, 5, 9, 14, 1], dtype=np.int64)
    assert list(pulled(pr, x, y, path)) == [0, 1]


def test_the_tube_hands_near_polyline_the_array_type_of_the_stage_2_kernel(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    """:func:`planning.polish.tube_nodes` passes :func:`planning._kernels.near_polyline`
    writable C-contiguous float64 arrays only, the type
    :mod:`planning._polish_kernels` passes it: one numba specialisation for both (the
    tolerances broadcast from the disks' radii are a read-only view, another type)."""
    import numba

    from planning import polish

    seen = set()
    kernel = polish.near_polyline

    def record(*args: np.ndarray) -> np.ndarray:
        seen.add(tuple(numba.typeof(a) for a in args))
        return kernel(*args)

    monkeypatch.setattr(polish, "near_polyline", record)
    pr, rng = _problem(3, 5)
    nodes = build_nodes(pr, 16, bottleneck.solve(pr))
    pts = rng.uniform((0.0, 0.0), (pr.width_m, pr.height_m), size=(4, 2))
    tube_nodes(pr, nodes, pts, 64)
    assert seen == {(numba.typeof(np.empty(1)),) * 5}
