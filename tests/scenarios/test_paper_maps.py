"""The reconstructed paper maps honour every fact the paper's text states about them.

The facts are listed in ``docs/problem.md`` and in the scenario files' headers. The
paper's figures come from its own DP, so the facts about path shapes are checked on
``paper-dp`` with the paper's settings (n_r = 3, cell = one time unit = 50 m).
"""

from __future__ import annotations

import itertools
import math

import numpy as np
import pytest

from planning import plan
from scenarios import library
from scenarios.coverage import coverage_disks
from scenarios.model import Scenario
from tests.planning.reference import lattice_walk_cells, reference_shortest_m

UNIT_S = 1.0  # one time unit is one second of flight


@pytest.fixture(scope="module")
def map1() -> Scenario:
    return library.load("paper/map1")


@pytest.fixture(scope="module")
def map2() -> Scenario:
    return library.load("paper/map2")


def gaps(s: Scenario) -> dict[tuple[str, str], float]:
    d = coverage_disks(s)
    names = [st.name for st in s.stations]
    return {
        (names[i], names[j]): float(math.hypot(*(d[i, :2] - d[j, :2])) - d[i, 2] - d[j, 2])
        for i, j in itertools.combinations(range(len(d)), 2)
    }


def dp_length(s: Scenario, tau_units: float) -> float:
    p = plan(s.with_mission(max_disconnect_s=tau_units * UNIT_S), "paper-dp")
    assert p.feasible, p.reason
    assert p.length_m is not None
    return p.length_m


def straight(s: Scenario) -> float:
    return math.dist(s.mission.start_m, s.mission.finish_m)


def covering(s: Scenario, xy: np.ndarray) -> list[str]:
    d = coverage_disks(s)
    return [
        st.name
        for st, (x, y, r) in zip(s.stations, d, strict=True)
        if math.hypot(xy[0] - x, xy[1] - y) <= r + 1e-6
    ]


def point_at(waypoints: np.ndarray, s_m: float) -> np.ndarray:
    seg = np.hypot(*np.diff(waypoints, axis=0).T)
    cum = np.concatenate([[0.0], np.cumsum(seg)])
    i = int(np.clip(np.searchsorted(cum, s_m, side="right") - 1, 0, len(seg) - 1))
    return waypoints[i] + (waypoints[i + 1] - waypoints[i]) * (s_m - cum[i]) / seg[i]


def test_table_one_settings(map1: Scenario, map2: Scenario) -> None:
    for s, (w, h), st, fi, k in (
        (map1, (70, 60), (25, 20), (5, 5), 6),
        (map2, (80, 60), (46, 46), (75, 55), 9),
    ):
        unit = s.uav.speed_mps * UNIT_S
        assert (s.area.width_m, s.area.height_m) == (w * unit, h * unit)
        assert s.mission.start_m == (st[0] * unit, st[1] * unit)
        assert s.mission.finish_m == (fi[0] * unit, fi[1] * unit)
        assert len(s.stations) == k
        assert s.uav.altitude_m == 90.0 and s.uav.speed_mps == 50.0
        assert all(x.height_m == 12.5 for x in s.stations)
        assert (s.link.ref_snr_db, s.link.min_snr_db) == (80.0, 26.02)


# ----------------------------------------------------------------------------------- Map 1


def test_map1_some_coverage_areas_overlap(map1: Scenario) -> None:
    overlapping = [pair for pair, g in gaps(map1).items() if g < 0]
    assert len(overlapping) >= 2


def test_map1_continuous_connectivity_path_exists(map1: Scenario) -> None:
    p = plan(map1.with_mission(max_disconnect_s=0.0), "paper-dp")
    assert p.feasible and p.check is not None
    assert p.check.outages == ()
    # it goes through the overlaps, so it is longer than the straight line
    assert p.check.length_m > straight(map1) * 1.02


def test_map1_very_high_tolerance_is_close_to_the_straight_line(map1: Scenario) -> None:
    # at 40 units (2000 m) no outage can bind a path of about 25 units, so paper-dp's path is
    # the shortest walk on its grid: from L_S = (25, 20) to L_F = (5, 5), steps within n_r = 3
    unit = map1.uav.speed_mps * UNIT_S
    cells = [
        round((f - s) / unit)
        for s, f in zip(map1.mission.start_m, map1.mission.finish_m, strict=True)
    ]
    walk = lattice_walk_cells(cells[0], cells[1], 3) * unit
    assert walk < 40 * unit
    excess = dp_length(map1, 40) / straight(map1) - 1
    assert excess == pytest.approx(walk / straight(map1) - 1, rel=1e-9)
    # the paper reports 1.1% (its own DP, whose details it does not give); this walk is 1.3%.
    # A regression pin, not a paper fact: the derived walk above is the check.
    assert 0.009 < excess < 0.015


def test_map1_flat_from_7_to_10_units(map1: Scenario) -> None:
    lengths = [dp_length(map1, t) for t in (7, 8, 9, 10)]
    assert max(lengths) - min(lengths) < 1e-6 * lengths[0]
    # and not flat everywhere: a tighter limit costs length
    assert dp_length(map1, 2) > lengths[0] * 1.02


# ----------------------------------------------------------------------------------- Map 2


def test_map2_no_two_coverage_areas_overlap(map2: Scenario) -> None:
    assert min(gaps(map2).values()) > 0


def test_map2_infeasible_at_0_and_1_units(map2: Scenario) -> None:
    # every path leaves the start's disk and must cross a gap to reach another disk; every
    # gap is wider than 1 unit, so no path can keep its outages within 1 unit
    unit = map2.uav.speed_mps * UNIT_S
    assert min(gaps(map2).values()) > 1 * unit
    assert covering(map2, np.array(map2.mission.start_m)) == ["gbs-1"]
    assert covering(map2, np.array(map2.mission.finish_m)) == ["gbs-9"]
    for tau in (0.0, 1.0):
        assert not plan(map2.with_mission(max_disconnect_s=tau), "paper-dp").feasible


def test_map2_two_units_is_a_zigzag_longer_than_the_sides(map2: Scenario) -> None:
    p = plan(map2.with_mission(max_disconnect_s=2.0), "paper-dp")
    assert p.feasible and p.check is not None
    w, h = map2.area.width_m, map2.area.height_m
    assert p.check.length_m > w + h  # "the sum of the sides", 80 + 60 units = 7000 m
    pts = p.waypoints_m

    def crossings(values: np.ndarray, line: float) -> int:
        side = np.sign(values - line)
        side = side[side != 0]
        return int(np.count_nonzero(np.diff(side)))

    assert crossings(pts[:, 0], w / 2) + crossings(pts[:, 1], h / 2) >= 4
    # it visits every station
    visited = {
        n
        for c in p.check.connected
        for n in covering(map2, point_at(pts, c.start_m + c.length_m / 2))
    }
    assert visited == {st.name for st in map2.stations}


def test_map2_twelve_units_visits_the_finish_neighbour_briefly(map2: Scenario) -> None:
    p = plan(map2.with_mission(max_disconnect_s=12.0), "paper-dp")
    assert p.feasible and p.check is not None
    middle = [c for c in p.check.connected if c.after_outage and not c.at_finish]
    assert len(middle) == 1
    stretch = middle[0]
    names = covering(map2, point_at(p.waypoints_m, stretch.start_m + stretch.length_m / 2))
    assert names == ["gbs-8"]  # gbs-9 covers the finish; gbs-8 is its neighbour
    assert stretch.length_m < 3 * map2.uav.speed_mps  # a brief visit, to break an outage
    assert len(p.check.outages) == 2


def test_map2_flat_from_7_to_10_units(map2: Scenario) -> None:
    lengths = [dp_length(map2, t) for t in (7, 8, 9, 10)]
    assert max(lengths) - min(lengths) < 1e-6 * lengths[0]
    assert dp_length(map2, 2) > 4 * lengths[0]


# ------------------------------------------------- the same facts on the continuous optimum


def exact_length(s: Scenario, tau_units: float) -> float:
    p = plan(s.with_mission(max_disconnect_s=tau_units * UNIT_S), "exact")
    assert p.feasible and p.length_m is not None, p.reason
    return p.length_m


def test_smallest_feasible_limits(map1: Scenario, map2: Scenario) -> None:
    p1 = plan(map1, "exact")
    assert p1.min_feasible_disconnect_s == pytest.approx(0.0, abs=1e-6)
    p2 = plan(map2, "exact")
    assert p2.min_feasible_disconnect_s is not None
    assert 1.0 < p2.min_feasible_disconnect_s <= 2.0  # infeasible at 1 unit, feasible at 2
    assert p2.min_feasible_disconnect_s * map2.uav.speed_mps == pytest.approx(
        min(gaps(map2).values()), abs=0.5
    )


def test_exact_map1_flat_from_7_to_10_and_straight_when_unconstrained(map1: Scenario) -> None:
    lengths = [exact_length(map1, t) for t in (7, 8, 9, 10)]
    assert max(lengths) - min(lengths) < 1e-3 * lengths[0]
    # about 0.8% above the straight line: no longer than the independent visibility graph at 7
    # units (which converges from above) and within 0.01% of it
    ref = reference_shortest_m(map1.with_mission(max_disconnect_s=7 * UNIT_S), 180)
    assert lengths[0] <= ref + 1e-6
    assert ref <= lengths[0] * (1 + 1e-4)
    # a regression pin of the reference's own figure (the paper gives none for the optimum)
    assert ref / straight(map1) - 1 == pytest.approx(0.008, abs=0.001)
    assert exact_length(map1, 40) == pytest.approx(straight(map1), rel=1e-6)


def test_exact_map2_twelve_units_crosses_the_neighbour_briefly(map2: Scenario) -> None:
    p = plan(map2, "exact")  # 12 units
    assert p.feasible and p.check is not None
    assert p.check.length_m == pytest.approx(straight(map2), rel=1e-4)
    middle = [c for c in p.check.connected if c.after_outage and not c.at_finish]
    assert len(middle) == 1
    stretch = middle[0]
    assert covering(map2, point_at(p.waypoints_m, stretch.start_m + stretch.length_m / 2)) == [
        "gbs-8"
    ]
    assert stretch.length_m < 1.5 * map2.uav.speed_mps  # about one time unit


def test_exact_map2_flat_from_7_to_10_units(map2: Scenario) -> None:
    lengths = [exact_length(map2, t) for t in (7, 8, 9, 10)]
    assert max(lengths) - min(lengths) < 0.005 * lengths[0]
    assert exact_length(map2, 2) > map2.area.width_m + map2.area.height_m
