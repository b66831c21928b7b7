"""``flyable`` reuses what it computed at the same inputs (:data:`planning.flyable.REUSE`,
:func:`planning.corners.loosened`'s memo) and rounds its corners on Python floats: the
answers are the ones of the plain recomputation, bit for bit (the same IEEE operations in
the same order), and the repeated work is gone."""

from __future__ import annotations

import math
from collections import Counter
from typing import Any

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from planning import corners, exact, flyable
from planning.corners import (
    RoundingMemo,
    _bends,
    _dedup,
    arc_radius_m,
    loosened,
    round_corners,
)
from planning.flyable import FlyableOptions
from planning.problem import Problem, problem_from
from scenarios import library


def _round_corners_on_rows(
    waypoints_m: np.ndarray, radius_m: float, arc_step_deg: float = 5.0
) -> tuple[np.ndarray, int]:
    """The reference: :func:`round_corners` computed on the arrays' rows, one array a point."""
    pts = _dedup(np.asarray(waypoints_m, dtype=np.float64))
    if radius_m <= 0 or len(pts) < 3:
        return pts.copy(), 0
    theta, _, granted = _bends(pts, radius_m)
    tight = len(corners.tight_bends(pts, radius_m))
    legs = np.diff(pts, axis=0)
    lens = np.hypot(legs[:, 0], legs[:, 1])
    out = [pts[0]]
    for i in range(1, len(pts) - 1):
        th = float(theta[i - 1])
        if abs(th) < 1e-9 or abs(th) > corners.MAX_ARC_TURN_RAD:
            out.append(pts[i])
            continue
        u1 = legs[i - 1] / lens[i - 1]
        t = float(granted[i - 1])
        r = arc_radius_m(th, t)
        a = pts[i] - u1 * t
        side = 1.0 if th > 0 else -1.0
        normal = np.array([-u1[1], u1[0]]) * side
        centre = a + normal * r
        start = math.atan2(a[1] - centre[1], a[0] - centre[0])
        steps = max(1, math.ceil(abs(math.degrees(th)) / arc_step_deg))
        for k in range(steps + 1):
            ang = start + side * abs(th) * k / steps
            out.append(centre + r * np.array([math.cos(ang), math.sin(ang)]))
    out.append(pts[-1])
    arr = _dedup(np.array(out))
    arr[-1] = pts[-1]
    return arr, tight


_coord = st.floats(-5000.0, 5000.0, allow_nan=False)
_polyline = st.lists(st.tuples(_coord, _coord), min_size=2, max_size=9)


@settings(max_examples=200, deadline=None)
@given(_polyline, st.floats(0.0, 1500.0), st.sampled_from([1.0, 5.0, 20.0]))
def test_round_corners_on_floats_is_the_row_arithmetic_bit_for_bit(
    pts: list[tuple[float, float]], radius_m: float, step_deg: float
) -> None:
    w = np.array(pts, dtype=np.float64)
    got, tight = round_corners(w, radius_m, step_deg)
    want, want_tight = _round_corners_on_rows(w, radius_m, step_deg)
    assert tight == want_tight
    assert got.dtype == want.dtype and got.shape == want.shape
    assert got.tobytes() == want.tobytes()


def _zigzag(rng: np.random.Generator, n: int) -> np.ndarray:
    """A path with bends a few hundred metres apart: tight for a 600 m turn."""
    x = np.cumsum(rng.uniform(150.0, 900.0, n))
    y = rng.uniform(-300.0, 300.0, n)
    return np.column_stack([np.r_[0.0, x], np.r_[0.0, y]])


def _accept(seen: Counter[bytes]) -> Any:
    """A deterministic verdict on a rounded path (its length's parity in 50 m steps and a
    bound), counting how often each distinct path is asked."""

    def accept(rounded: np.ndarray) -> bool:
        seen[rounded.tobytes()] += 1
        length = float(np.sum(np.hypot(*np.diff(rounded, axis=0).T)))
        return int(length // 50.0) % 3 != 0 and rounded[:, 1].max() < 400.0

    return accept


def _rounded(monkeypatch: pytest.MonkeyPatch) -> Counter[bytes]:
    """Count how often :func:`corners.flown_path` rounds each distinct path."""
    seen: Counter[bytes] = Counter()
    inner = corners.flown_path

    def flown_path(w: np.ndarray, *args: Any) -> Any:
        seen[np.ascontiguousarray(w).tobytes()] += 1
        return inner(w, *args)

    monkeypatch.setattr(corners, "flown_path", flown_path)
    return seen


@pytest.mark.parametrize("through", [True, False])
@pytest.mark.parametrize("seed", range(12))
def test_loosened_with_its_memo_is_the_same_answer_and_asks_once(
    monkeypatch: pytest.MonkeyPatch, seed: int, through: bool
):
    """Memo on and off: the same rounded path bit for bit and the same tight bends left;
    with the memo, each distinct candidate is rounded once and ``accept`` asked at most once
    per distinct path, the same paths as without."""
    w = _zigzag(np.random.default_rng(seed), 9)
    rounded = _rounded(monkeypatch)
    off: Counter[bytes] = Counter()
    want, want_left = loosened(w, 600.0, _accept(off), 5.0, through, memo=False)
    rounded_off = Counter(rounded)
    rounded.clear()
    on: Counter[bytes] = Counter()
    got, left = loosened(w, 600.0, _accept(on), 5.0, through, memo=True)
    assert left == want_left
    assert got.shape == want.shape and got.tobytes() == want.tobytes()
    assert max(on.values(), default=1) == 1 and set(on) == set(off)
    assert max(rounded.values()) == 1 and set(rounded) == set(rounded_off)


def test_loosened_memo_saves_repeats_on_zigzags(monkeypatch: pytest.MonkeyPatch) -> None:
    """Over the zigzags above, the plain recomputation rounds some candidate twice (the
    answer's path at least: it was a candidate): the memo is not idle."""
    rounded = _rounded(monkeypatch)
    repeats = 0
    for seed in range(12):
        rounded.clear()
        loosened(_zigzag(np.random.default_rng(seed), 9), 600.0, _accept(Counter()), memo=False)
        repeats += sum(n - 1 for n in rounded.values())
    assert repeats > 6


def _solve(pr: Problem, opts: FlyableOptions) -> tuple[Any, dict[str, Any], str]:
    pts, stats, reason = flyable.solve(pr, opts, lambda p: exact.solve(p))
    return pts, {k: v for k, v in stats.items() if not k.endswith("_cpu_s")}, reason


@pytest.mark.parametrize("tau", [2.1, 1.0])  # Map 2: planned at the last resort; refused
def test_flyable_reuse_on_and_off_plans_the_same(monkeypatch: pytest.MonkeyPatch, tau: float):
    """:data:`flyable.REUSE` on and off: the same waypoints bit for bit, the same stats and
    reason (the CPU seconds aside), and fewer timings of a path with it on."""
    pr = problem_from(library.load("paper/map2").with_mission(max_disconnect_s=tau))
    opts = FlyableOptions(turn_radius_m=441.0, margin_m=15.0, reserve_s=0.5)
    timings = Counter[str]()
    inner = flyable.time_check

    def counted(check: Any, clock: Any) -> Any:
        timings[str(flyable.REUSE)] += 1
        return inner(check, clock)

    monkeypatch.setattr(flyable, "time_check", counted)
    monkeypatch.setattr(flyable, "REUSE", False)
    want = _solve(pr, opts)
    monkeypatch.setattr(flyable, "REUSE", True)
    got = _solve(pr, opts)
    assert (got[0] is None) == (want[0] is None) == (tau == 1.0)
    if want[0] is not None:
        assert got[0].tobytes() == want[0].tobytes()
    assert got[1] == want[1] and got[2] == want[2]
    assert 0 < timings["True"] < timings["False"]


@pytest.mark.parametrize("seed", range(6))
def test_a_shared_rounding_memo_gives_each_call_its_own_answer(
    monkeypatch: pytest.MonkeyPatch, seed: int
):
    """One :class:`RoundingMemo` across calls with other verdicts (another limit's attempt on
    the same base path) and both ``through``: each call's answer is its answer without a
    memo, and a call repeated rounds nothing again."""
    w = _zigzag(np.random.default_rng(100 + seed), 8)
    memo = RoundingMemo()
    strict = _accept(Counter())

    def lax(rounded: np.ndarray) -> bool:
        return bool(rounded[:, 1].max() < 600.0)

    for accept in (strict, lax, strict):
        for through in (True, False):
            want = loosened(w, 600.0, accept, 5.0, through, memo=False)
            got = loosened(w, 600.0, accept, 5.0, through, memo=memo)
            assert got[1] == want[1] and got[0].tobytes() == want[0].tobytes()
    rounded = _rounded(monkeypatch)
    again = loosened(w, 600.0, lax, 5.0, True, memo=memo)
    assert sum(rounded.values()) == 0
    assert again[0].tobytes() == loosened(w, 600.0, lax, 5.0, True, memo=False)[0].tobytes()


@settings(max_examples=100, deadline=None)
@given(_polyline, st.floats(0.0, 1500.0))
def test_the_tangents_wanted_are_tangent_length_m_bit_for_bit(
    pts: list[tuple[float, float]], radius_m: float
) -> None:
    w = _dedup(np.array(pts, dtype=np.float64))
    if len(w) < 3:
        return
    theta, want, _ = _bends(w, radius_m)
    for t, got in zip(theta, want, strict=True):
        ref = 0.0 if abs(t) > corners.MAX_ARC_TURN_RAD else corners.tangent_length_m(t, radius_m)
        assert got == ref


@pytest.mark.parametrize("tau", [2.1, 3.0])
def test_a_path_met_again_on_other_coverage_is_timed_there(
    monkeypatch: pytest.MonkeyPatch, tau: float
):
    """A base that returns one path whatever the disks (the plan on the unshrunk map): every
    scale meets the same paths on its own disks, and each is timed there: REUSE on and off
    give the same plan, stats and reason."""
    pr = problem_from(library.load("paper/map2").with_mission(max_disconnect_s=tau))
    fixed, _, _ = exact.solve(pr)
    assert fixed is not None
    opts = FlyableOptions(turn_radius_m=441.0, margin_m=15.0, reserve_s=0.5)

    def base(p: Problem) -> tuple[Any, dict[str, Any], str]:
        return fixed.copy(), {}, ""

    out = {}
    for reuse in (False, True):
        monkeypatch.setattr(flyable, "REUSE", reuse)
        pts, stats, reason = flyable.solve(pr, opts, base)
        out[reuse] = (
            None if pts is None else pts.tobytes(),
            {k: v for k, v in stats.items() if not k.endswith("_cpu_s")},
            reason,
        )
    assert out[True] == out[False]
    assert out[False][1]["work_attempts"] > 1
