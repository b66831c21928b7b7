"""A plan's checks of one path are done once (:func:`planning.checker.shared`), the timing of
its runs is :meth:`planning.checker.Clock.duration_s` bit for bit, and the kernels' worker
threads are kept between calls (:mod:`planning.interrupt`)."""

from __future__ import annotations

import math
import threading

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from planning import checker, interrupt
from planning.checker import Clock, SpeedModel, check_path, time_check


def _case(seed: int) -> tuple[np.ndarray, np.ndarray, SpeedModel]:
    rng = np.random.default_rng(seed)
    disks = np.column_stack(
        [rng.uniform(0, 3000, 6), rng.uniform(0, 2000, 6), rng.uniform(100, 500, 6)]
    )
    pts = rng.uniform((0.0, 0.0), (3000.0, 2000.0), size=(int(rng.integers(2, 9)), 2))
    v = float(rng.uniform(10.0, 50.0))
    ang = float(rng.uniform(0.0, 2.0 * math.pi))
    # up to 1.2 V: some legs then cannot be flown (infinite times on the way)
    w = float(rng.uniform(0.0, 1.2)) * v
    speed = SpeedModel(v, (w * math.cos(ang), w * math.sin(ang)), bool(rng.integers(0, 2)), None)
    return pts, disks, speed


@settings(max_examples=200, deadline=None)
@given(seed=st.integers(0, 100_000))
def test_the_runs_are_timed_as_duration_s_times_them(seed: int) -> None:
    pts, disks, speed = _case(seed)
    chk = check_path(pts, disks)
    clock = Clock.along(pts, speed)
    got = time_check(chk, clock)
    want_o = [clock.duration_s(o.start_m, o.length_m) for o in chk.outages]
    want_c = [clock.duration_s(s.start_m, s.length_m) for s in chk.connected]
    assert list(got.outage_s) == want_o
    assert list(got.connected_s) == want_c
    assert got.duration_s == clock.duration_s(0.0, chk.length_m)


def test_within_shared_one_path_is_checked_once_and_nothing_is_kept_after() -> None:
    pts, disks, speed = _case(3)
    outside = check_path(pts, disks, (3000.0, 2000.0))
    assert check_path(pts, disks, (3000.0, 2000.0)) is not outside  # no sharing outside
    with checker.shared():
        a = check_path(pts, disks, (3000.0, 2000.0))
        assert check_path(pts.copy(), disks.copy(), (3000.0, 2000.0)) is a  # by value
        assert a == outside
        assert check_path(pts, disks, None) is not a  # another area test: checked anew
        moved = pts.copy()
        moved[0, 0] += 1e-9
        assert check_path(moved, disks, (3000.0, 2000.0)) is not a
        c = Clock.along(pts, speed)
        assert Clock.along(pts.copy(), speed) is c
        assert time_check(a, c) is time_check(a, c)
    assert not checker._CHECKS and not checker._CLOCKS and not checker._TIMED


def test_kernel_calls_reuse_a_worker_thread_and_errors_come_back() -> None:
    def who() -> int:
        return threading.get_ident()

    first = interrupt.call(who)
    assert first != threading.get_ident()
    assert interrupt.call(who) == first

    def boom() -> None:
        raise ZeroDivisionError

    try:
        interrupt.call(boom)
    except ZeroDivisionError:
        pass
    else:
        raise AssertionError("the kernel's error did not come back")
    assert interrupt.call(who) == first  # the worker serves again after an error


@settings(max_examples=300, deadline=None)
@given(
    seed=st.integers(0, 100_000),
    hold=st.booleans(),
    cap=st.sampled_from([None, 0.9, 1.1, 2.0]),
    repeat_vertex=st.booleans(),
)
def test_the_clock_on_floats_is_the_clock_on_arrays(
    seed: int, hold: bool, cap: float | None, repeat_vertex: bool
) -> None:
    pts, _, speed = _case(seed)
    if repeat_vertex:  # a zero-length leg
        pts = np.insert(pts, 1, pts[1], axis=0)
    ceiling = None if hold or cap is None else cap * speed.speed_mps
    speed = SpeedModel(speed.speed_mps, speed.wind_mps, hold, ceiling)
    a = Clock._along_floats(pts, speed)
    b = Clock._along_arrays(pts, speed)
    for f in ("s_m", "t_s", "v_mps"):
        x, y = getattr(a, f), getattr(b, f)
        assert x.dtype == y.dtype and x.shape == y.shape and x.tobytes() == y.tobytes(), f
    assert (a.speed_mps, a.constant) == (b.speed_mps, b.constant)
