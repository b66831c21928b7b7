"""Planning on a radio map: the raster coverage kernel, the planners on it and the checker.

References, independent of the planning kernels: each covered cell's closed square clipped
against the segment (Liang and Barsky) for the coverage; a Dijkstra over a fine lattice with
Pareto labels (length, outage run) for the shortest feasible path."""

from __future__ import annotations

import heapq
import math

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from planning._raster_kernels import buffers, raster_cover
from planning.api import plan
from planning.checker import check_path
from planning.raster import cover_of
from scenarios.radiomap import RadioMap
from tests.planning.scenario_factory import scenario


def clip_intervals(
    ax: float, ay: float, bx: float, by: float, mask: np.ndarray, x0: float, y0: float, c: float
) -> list[tuple[float, float]]:
    """Merged covered intervals of A->B (metres from A): every covered cell's closed square
    clipped against the segment (Liang-Barsky), the pieces merged. Cells a whole cell or more
    outside the segment's bounding box, which the clipping rejects, are not visited."""
    seg = math.hypot(bx - ax, by - ay)
    out: list[tuple[float, float]] = []
    dx, dy = bx - ax, by - ay
    ny, nx = mask.shape
    i0 = max(0, math.floor((min(ay, by) - y0) / c) - 1)
    i1 = max(i0, min(ny, math.floor((max(ay, by) - y0) / c) + 2))
    j0 = max(0, math.floor((min(ax, bx) - x0) / c) - 1)
    j1 = max(j0, min(nx, math.floor((max(ax, bx) - x0) / c) + 2))
    rows, cols = np.nonzero(mask[i0:i1, j0:j1])
    for i, j in zip((rows + i0).tolist(), (cols + j0).tolist(), strict=True):
        xa, xb = x0 + j * c, x0 + (j + 1) * c
        ya, yb = y0 + i * c, y0 + (i + 1) * c
        t0, t1 = 0.0, 1.0
        ok = True
        for p, q in ((-dx, ax - xa), (dx, xb - ax), (-dy, ay - ya), (dy, yb - ay)):
            if p == 0.0:
                if q < -1e-9:
                    ok = False
                    break
                continue
            t = q / p
            if p < 0:
                t0 = max(t0, t)
            else:
                t1 = min(t1, t)
        if ok and t0 <= t1 + 1e-12:
            out.append((t0 * seg, max(t0, t1) * seg))
    out.sort()
    merged: list[list[float]] = []
    for a, b in out:
        if merged and a <= merged[-1][1] + 1e-7:
            merged[-1][1] = max(merged[-1][1], b)
        else:
            merged.append([a, b])
    return [(a, b) for a, b in merged]


def kernel_intervals(ax, ay, bx, by, mask, x0, y0, c):
    m = np.ascontiguousarray(mask, dtype=np.uint8)
    lo, hi = buffers(m)
    n = raster_cover(ax, ay, bx, by, m, x0, y0, c, lo, hi)
    return [(float(lo[k]), float(hi[k])) for k in range(n)]


def _random_mask(rng: np.random.Generator, ny: int, nx: int, p: float) -> np.ndarray:
    return (rng.random((ny, nx)) < p).astype(np.uint8)


def test_raster_cover_matches_cell_clipping_on_random_segments():
    rng = np.random.default_rng(3)
    for _ in range(300):
        mask = _random_mask(rng, 7, 9, 0.45)
        c = 10.0
        ax, bx = rng.uniform(-15, 105, 2)
        ay, by = rng.uniform(-15, 85, 2)
        got = kernel_intervals(ax, ay, bx, by, mask, 0.0, 0.0, c)
        ref = clip_intervals(ax, ay, bx, by, mask, 0.0, 0.0, c)
        assert len(got) == len(ref), (got, ref)
        for (a, b), (ra, rb) in zip(got, ref, strict=True):
            assert a == pytest.approx(ra, abs=1e-7) and b == pytest.approx(rb, abs=1e-7)


def test_raster_cover_on_grid_lines_and_corners():
    # one covered cell (1, 1): a segment along its south edge is covered there, one through
    # its corner only touches it, one along a line between two uncovered cells is not
    mask = np.zeros((3, 3), dtype=np.uint8)
    mask[1, 1] = 1
    assert kernel_intervals(0.0, 10.0, 30.0, 10.0, mask, 0.0, 0.0, 10.0) == [(10.0, 20.0)]
    touch = kernel_intervals(0.0, 0.0, 10.0, 10.0, mask, 0.0, 0.0, 10.0)
    assert len(touch) == 1 and touch[0][1] - touch[0][0] == pytest.approx(0.0, abs=1e-9)
    assert kernel_intervals(0.0, 0.0, 30.0, 0.0, mask, 0.0, 0.0, 10.0) == []
    # vertical, downwards, on the line x = 20 (the cell's east edge)
    got = kernel_intervals(20.0, 30.0, 20.0, 0.0, mask, 0.0, 0.0, 10.0)
    assert got == [(pytest.approx(10.0), pytest.approx(20.0))]


def lattice_reference(mask: np.ndarray, c: float, start, finish, d_max: float, h: float) -> float:
    """Shortest feasible lattice walk (points ``h`` apart, moves to the 16 neighbours of the
    5x5 stencil's primitive offsets): Pareto labels ``(length, run)``, coverage by
    :func:`clip_intervals`; ``inf`` when none. Start and finish are lattice points."""
    ny, nx = mask.shape
    w, hh = nx * c, ny * c
    gx = int(round(w / h)) + 1
    gy = int(round(hh / h)) + 1
    offs = [
        (a, b)
        for a in range(-2, 3)
        for b in range(-2, 3)
        if (a, b) != (0, 0) and math.gcd(abs(a), abs(b)) == 1
    ]
    s = (int(round(start[0] / h)), int(round(start[1] / h)))
    f = (int(round(finish[0] / h)), int(round(finish[1] / h)))
    labels: dict[tuple[int, int], list[tuple[float, float]]] = {}
    heap = [(0.0, 0.0, s)]
    prof_cache: dict[tuple[int, int, int, int], tuple[float, float, float, float, bool]] = {}

    def profile(p, q):
        key = (*p, *q)
        if key not in prof_cache:
            ax, ay, bx, by = p[0] * h, p[1] * h, q[0] * h, q[1] * h
            seg = math.hypot(bx - ax, by - ay)
            iv = clip_intervals(ax, ay, bx, by, mask, 0.0, 0.0, c)
            if not iv:
                prof_cache[key] = (seg, seg, 0.0, seg, False)
            else:
                gap = max((iv[k + 1][0] - iv[k][1] for k in range(len(iv) - 1)), default=0.0)
                prof_cache[key] = (seg, iv[0][0], gap, seg - iv[-1][1], True)
        return prof_cache[key]

    while heap:
        d, run, p = heapq.heappop(heap)
        if p == f:
            return d
        for a, b in offs:
            q = (p[0] + a, p[1] + b)
            if not (0 <= q[0] < gx and 0 <= q[1] < gy):
                continue
            seg, pre, gap, suf, anyc = profile(p, q)
            if anyc:
                if run + pre > d_max or gap > d_max or suf > d_max:
                    continue
                nrun = suf
            else:
                nrun = run + seg
                if nrun > d_max:
                    continue
            nd = d + seg
            lst = labels.setdefault(q, [])
            if any(ld <= nd + 1e-9 and lr <= nrun + 1e-9 for ld, lr in lst):
                continue
            lst[:] = [(ld, lr) for ld, lr in lst if not (nd <= ld and nrun <= lr)]
            lst.append((nd, nrun))
            heapq.heappush(heap, (nd, nrun, q))
    return math.inf


def _scenario_on(mask, c, start, finish, tau_max_s, speed=10.0):
    ny, nx = mask.shape
    sc = scenario(
        [(nx * c / 2.0, ny * c / 2.0)],
        start,
        finish,
        width=nx * c,
        height=ny * c,
        tau_max_s=tau_max_s,
        speed_mps=speed,
        radius_m=1.0,
    )
    rm = RadioMap(0.0, 0.0, c, mask.astype(np.float64), source="test")
    return sc, rm


def test_exact_on_small_rasters_against_a_lattice_search():
    """On small random rasters: ``exact`` on the map finds a path exactly when the lattice
    search does (the lattice is 2.5 m, four to a cell), and it is never longer than the
    lattice walk (the continuous optimum is shorter than any lattice walk)."""
    rng = np.random.default_rng(11)
    c = 10.0
    compared = 0
    for _ in range(6):
        mask = _random_mask(rng, 6, 8, 0.55)
        start, finish = (0.0, 0.0), (80.0, 60.0)
        tau = float(rng.uniform(1.0, 3.0))
        sc, rm = _scenario_on(mask, c, start, finish, tau)
        ref = lattice_reference(mask, c, start, finish, tau * 10.0 - 1e-6, 2.5)
        p = plan(sc, "exact", radio_map=rm)
        if math.isfinite(ref):  # never "no path" where the lattice has one
            assert p.feasible, p.reason
            compared += 1
            assert p.check is not None
            assert p.check.length_m <= ref + 1e-6
            # and not absurdly short: never below the straight line
            assert p.check.length_m >= math.hypot(80.0, 60.0) - 1e-9
    assert compared >= 3


def test_plans_on_the_map_never_break_the_limit_there():
    rng = np.random.default_rng(5)
    c = 10.0
    for _ in range(6):
        mask = _random_mask(rng, 8, 10, 0.5)
        sc, rm = _scenario_on(mask, c, (5.0, 5.0), (95.0, 75.0), 1.5)
        for method in ("exact", "grid-exact", "paper-dp"):
            p = plan(sc, method, radio_map=rm)
            if not p.feasible:
                continue
            chk = check_path(p.waypoints_m, cover_of(rm, 0.95), (100.0, 80.0))
            assert chk.longest_outage_m <= 15.0
            # the independent coverage agrees with the checker's, run by run
            pts = p.waypoints_m
            total = 0.0
            for a, b in zip(pts[:-1], pts[1:], strict=True):
                ivs = clip_intervals(a[0], a[1], b[0], b[1], mask, 0.0, 0.0, c)
                seg = math.hypot(*(b - a))
                edges = [0.0] + [x for iv in ivs for x in iv] + [seg]
                gaps = [edges[k + 1] - edges[k] for k in range(0, len(edges), 2)]
                inner = gaps[1:-1] if len(gaps) > 2 else []
                assert all(g <= 15.0 + 1e-6 for g in inner)
                total += seg
            assert p.check is not None
            assert total == pytest.approx(p.check.length_m)


def disk_map(sc, cell: float) -> RadioMap:
    """The scenario's coverage disks rasterised: a cell is covered when its centre is."""
    from scenarios.coverage import coverage_disks

    d = coverage_disks(sc)
    nx = math.ceil(sc.area.width_m / cell)
    ny = math.ceil(sc.area.height_m / cell)
    xs = (np.arange(nx) + 0.5) * cell
    ys = (np.arange(ny) + 0.5) * cell
    gx, gy = np.meshgrid(xs, ys)
    p = np.zeros((ny, nx))
    for cx, cy, r in d:
        p[np.hypot(gx - cx, gy - cy) <= r] = 1.0
    return RadioMap(0.0, 0.0, cell, p, source="disks")


def test_a_rasterised_disk_map_gives_the_disk_answers():
    sc = scenario(
        [(600.0, 600.0), (1500.0, 700.0), (2300.0, 500.0)],
        (200.0, 600.0),
        (2700.0, 500.0),
        width=3000.0,
        height=1200.0,
        tau_max_s=2.0,
        speed_mps=50.0,
        radius_m=420.0,
    )
    disks = plan(sc, "exact")
    on_map = plan(sc, "exact", radio_map=disk_map(sc, 5.0))
    assert disks.feasible and on_map.feasible
    assert disks.check is not None and on_map.check is not None
    # the raster's edge is within half a cell's diagonal of the circles
    assert on_map.check.length_m == pytest.approx(disks.check.length_m, rel=0.01)


def test_a_hole_above_the_mast_the_map_plan_goes_round():
    """A downtilted mast leaves a hole above itself: the disk plan flies straight over the
    mast, the map plan goes round the hole, and on the map the disk plan breaks the limit."""
    sc = scenario(
        [(1000.0, 500.0)],
        (550.0, 500.0),
        (1450.0, 500.0),
        width=2000.0,
        height=1000.0,
        tau_max_s=2.0,
        speed_mps=50.0,
        radius_m=480.0,
    )
    cell = 10.0
    rm0 = disk_map(sc, cell)
    xs, ys = rm0.centres_m()
    gx, gy = np.meshgrid(xs, ys)
    p = rm0.p_up.copy()
    p[np.hypot(gx - 1000.0, gy - 500.0) < 120.0] = 0.2  # the hole: 240 m > 100 m limit
    rm = RadioMap(0.0, 0.0, cell, p, source="hole")
    disks = plan(sc, "exact")
    on_map = plan(sc, "exact", radio_map=rm)
    assert disks.feasible and on_map.feasible
    assert len(disks.waypoints_m) == 2  # the straight line
    assert not check_path(disks.waypoints_m, cover_of(rm, 0.95)).feasible(100.0)
    pts = on_map.waypoints_m
    dist = _min_dist_to_point(pts, (1000.0, 500.0))
    assert dist >= 120.0 - 50.0  # round the hole: at most half the limit inside it
    assert on_map.check is not None and on_map.check.longest_outage_m <= 100.0


def _min_dist_to_point(pts: np.ndarray, c: tuple[float, float]) -> float:
    best = math.inf
    for a, b in zip(pts[:-1], pts[1:], strict=True):
        d = b - a
        t = np.clip(np.dot(np.asarray(c) - a, d) / max(np.dot(d, d), 1e-12), 0.0, 1.0)
        best = min(best, float(np.hypot(*(a + t * d - np.asarray(c)))))
    return best


def test_no_radio_map_changes_nothing():
    sc = scenario(
        [(600.0, 600.0), (1500.0, 700.0)],
        (200.0, 600.0),
        (1900.0, 700.0),
        width=2200.0,
        height=1200.0,
        tau_max_s=2.0,
    )
    a = plan(sc, "exact")
    b = plan(sc, "exact", radio_map=None)
    assert np.array_equal(a.waypoints_m, b.waypoints_m)
    assert "radio_map" not in b.stats


def test_the_plan_says_it_planned_on_a_radio_map():
    mask = np.ones((8, 10), dtype=np.uint8)
    sc, rm = _scenario_on(mask, 10.0, (5.0, 5.0), (95.0, 75.0), 1.5)
    p = plan(sc, "exact", radio_map=rm)
    info = p.stats["radio_map"]
    assert info["source"] == "test" and info["cell_m"] == 10.0
    assert info["coverage_confidence"] == pytest.approx(0.95)
    assert info["digest"] == rm.digest() and info["shape"] == [8, 10]
    assert info["covered_fraction"] == 1.0
    rm.p_up.setflags(write=False)  # a read-only map's cover (and its description) is kept
    kept = plan(sc, "exact", radio_map=rm).stats["radio_map"]
    kept["shape"].append(0)  # a plan's stats are its own: the next plan's are untouched
    again = plan(sc, "exact", radio_map=rm).stats["radio_map"]
    assert again["shape"] == [8, 10] and again["digest"] == info["digest"]
    half = mask.copy()
    half[:, 5:] = 0
    sc2, rm2 = _scenario_on(half, 10.0, (5.0, 5.0), (45.0, 75.0), 1.5)
    other = plan(sc2, "exact", radio_map=rm2).stats["radio_map"]
    assert other["digest"] == rm2.digest() != info["digest"]
    assert other["covered_fraction"] == pytest.approx(0.5)


@settings(max_examples=25, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(
    seed=st.integers(0, 10_000),
    density=st.floats(0.3, 0.8),
    tau=st.floats(0.5, 3.0),
)
def test_feasible_plans_on_a_raster_keep_the_limit(seed, density, tau):
    rng = np.random.default_rng(seed)
    mask = _random_mask(rng, 6, 7, density)
    sc, rm = _scenario_on(mask, 10.0, (0.0, 0.0), (70.0, 60.0), tau)
    p = plan(sc, "exact", radio_map=rm)
    if p.feasible:
        pts = p.waypoints_m
        run = 0.0
        worst = 0.0
        for a, b in zip(pts[:-1], pts[1:], strict=True):
            seg = math.hypot(*(b - a))
            pos = 0.0
            for lo, hi in clip_intervals(a[0], a[1], b[0], b[1], mask, 0.0, 0.0, 10.0):
                run += lo - pos
                worst = max(worst, run)
                run = 0.0
                pos = hi
            run += seg - pos
            worst = max(worst, run)
        assert worst <= tau * 10.0 + 1e-6


def test_flyable_on_a_map_keeps_its_plan_inside_the_map_and_says_its_confidence():
    sc = scenario(
        [(1000.0, 500.0)],
        (550.0, 500.0),
        (1450.0, 500.0),
        width=2000.0,
        height=1000.0,
        tau_max_s=2.0,
        speed_mps=50.0,
        radius_m=480.0,
    )
    rm0 = disk_map(sc, 10.0)
    xs, ys = rm0.centres_m()
    gx, gy = np.meshgrid(xs, ys)
    p = rm0.p_up * 0.97  # covered at 0.95, not at flyable's 0.99
    p[np.hypot(gx - 1000.0, gy - 500.0) < 120.0] = 0.2
    rm = RadioMap(0.0, 0.0, 10.0, p, source="hole")
    from planning.api import FlyableOptions, PlanOptions

    opts = PlanOptions(flyable=FlyableOptions(turn_radius_m=40.0, margin_m=5.0))
    f = plan(sc, "flyable", opts, radio_map=rm)
    assert f.feasible, f.reason
    assert 0.95 <= f.stats["coverage_confidence"] <= 0.99
    assert f.stats["radio_map"]["source"] == "hole"
    chk = check_path(f.waypoints_m, cover_of(rm, 0.95), (2000.0, 1000.0))
    assert chk.longest_outage_m <= 100.0


def test_flyable_on_a_map_is_judged_at_the_confidence_it_planned_at():
    """Cells covered at the scenario's q (0.95) but not at flyable's 0.99 make an island in
    the middle of flyable's outage: at 0.95 the straight path reconnects there for 1.2 s,
    under tau_min = 2 s. The plan is judged on the coverage it planned on (0.99), where it
    keeps the mission; at 0.95 the same path breaks tau_min."""
    sc = scenario(
        [],
        (100.0, 200.0),
        (1900.0, 200.0),
        width=2000.0,
        height=400.0,
        tau_max_s=40.0,
        tau_min_s=2.0,
        speed_mps=50.0,
    )
    cell = 10.0
    nx, ny = 200, 40
    xs = (np.arange(nx) + 0.5) * cell
    p = np.zeros((ny, nx))
    p[:, xs < 300.0] = 1.0
    p[:, xs > 1700.0] = 1.0
    p[10:30, (xs > 900.0) & (xs < 960.0)] = 0.97  # the island: 60 m = 1.2 s at 50 m/s
    rm = RadioMap(0.0, 0.0, cell, p, source="island")
    from planning.api import FlyableOptions, PlanOptions

    opts = PlanOptions(flyable=FlyableOptions(turn_radius_m=0.0, margin_m=5.0))
    f = plan(sc, "flyable", opts, radio_map=rm)
    assert f.feasible, f.reason
    assert f.stats["coverage_confidence"] == pytest.approx(0.99)
    assert f.check is not None and len(f.check.outages) == 1  # the island is no reconnection
    at_q0 = check_path(f.waypoints_m, cover_of(rm, 0.95), (2000.0, 400.0))
    assert len(at_q0.outages) == 2  # at 0.95 the island splits the outage


def test_a_read_only_maps_cover_is_made_once_and_dies_with_the_map():
    """The same cover for the same read-only map and confidence (what plans on it remember
    per cover is reused), a new one for a writable map (whose cells may change), and the
    map is freed once nothing else holds it."""
    import dataclasses
    import gc
    import pickle
    import weakref

    p = np.zeros((4, 5))
    p[1:3, 1:4] = 0.9
    writable = RadioMap(0.0, 0.0, 10.0, p.copy(), source="test")
    assert cover_of(writable, 0.5) is not cover_of(writable, 0.5)
    ro = p.copy()
    ro.flags.writeable = False
    rmap = RadioMap(0.0, 0.0, 10.0, ro, source="test")
    a = cover_of(rmap, 0.5)
    assert cover_of(rmap, 0.5) is a and cover_of(rmap, 0.95) is not a
    assert int(a.mask.sum()) == 6
    back = pickle.loads(pickle.dumps(rmap))  # the cover stays out of what workers are sent
    assert vars(back).keys() == {f.name for f in dataclasses.fields(RadioMap)}
    assert np.array_equal(back.p_up, rmap.p_up) and back.source == "test"
    gone = weakref.ref(rmap)
    del rmap, a
    gc.collect()
    assert gone() is None
