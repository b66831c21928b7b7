"""The optimum in the forecast wind (``docs/problem.md``, "The optimum in the wind").

``exact`` and ``grid-exact`` search in flight time when ``V`` is the airspeed and a steady
wind blows; their answers are checked against Zermelo's closed forms for single legs, against
an independent time-optimal visibility graph written in ``tests/planning/reference.py``
(NumPy only, its own geometry and wind triangle), and against invariants: no wind gives the
still-air answers, mirroring the map and the wind together gives the same time, a stronger
headwind never makes an infeasible crossing feasible.
"""

from __future__ import annotations

import dataclasses
import math
from typing import TypedDict

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from planning import bottleneck, exact, plan
from planning.api import PlanOptions
from planning.checker import SpeedModel, timed_check
from planning.flyable import FlyableOptions
from planning.problem import Problem, problem_from, time_rule
from scenarios.errors import InputError
from scenarios.model import Scenario
from tests.planning.reference import reference_disks, visibility_fastest_s, zermelo_ground_speed
from tests.planning.scenario_factory import scenario


def windy(sc_wind: tuple[float, float]) -> PlanOptions:
    """Options for a fixed-wing holding ``V`` as its airspeed in the wind ``sc_wind``."""
    return PlanOptions(airspeed_hold=True, wind_mps=sc_wind)


def wind_problem(p: Problem, wind: tuple[float, float]) -> Problem:
    return dataclasses.replace(p, time_rule=time_rule(SpeedModel(p.speed_mps, wind, True)))


def flight_time(pts: np.ndarray, v: float, wind: tuple[float, float]) -> float:
    """The polyline's time by the test's own wind triangle."""
    d = np.diff(pts, axis=0)
    length = np.hypot(d[:, 0], d[:, 1])
    keep = length > 0
    u = d[keep] / length[keep, None]
    return float(np.sum(length[keep] / zermelo_ground_speed(v, wind, u)))


# -- Zermelo's closed forms for single legs ------------------------------------------------


@pytest.mark.parametrize(
    ("wind", "expect"),
    [
        ((-8.0, 0.0), 3000.0 / (20.0 - 8.0)),  # a headwind: V - w
        ((8.0, 0.0), 3000.0 / (20.0 + 8.0)),  # a tailwind: V + w
        ((0.0, 12.0), 3000.0 / math.sqrt(20.0**2 - 12.0**2)),  # a crosswind: sqrt(V^2 - w^2)
    ],
)
def test_a_covered_straight_leg_takes_zermelos_time(
    wind: tuple[float, float], expect: float
) -> None:
    # one big disk covers the whole line: the straight leg is the optimum in any steady wind
    sc = scenario(
        [(2000.0, 500.0)], (500.0, 500.0), (3500.0, 500.0), radius_m=1800.0, speed_mps=20.0
    )
    sc = sc.with_mission(max_disconnect_s=1.0)
    p = plan(sc, "exact", windy(wind))
    assert p.feasible and len(p.waypoints_m) == 2
    assert p.flight_time_s == pytest.approx(expect, rel=1e-12)
    assert p.to_json()["flight_time_s"] == pytest.approx(expect, rel=1e-12)


def test_the_gap_between_two_disks_in_closed_form_against_brute_force() -> None:
    # the fastest chord from one disk to another: the closed form against every pair of
    # 1500 x 1500 boundary points (an upper bound that converges to it)
    gp = time_rule(SpeedModel(20.0, (-6.0, 7.0), True))
    a, b = (0.0, 0.0, 300.0), (900.0, 400.0, 200.0)
    cost, px, py, qx, qy = bottleneck.wind_gap_disks(gp, *a, *b)
    t = np.linspace(0, 2 * np.pi, 1500, endpoint=False)
    pa = np.column_stack([a[0] + a[2] * np.cos(t), a[1] + a[2] * np.sin(t)])
    pb = np.column_stack([b[0] + b[2] * np.cos(t), b[1] + b[2] * np.sin(t)])
    d = (pb[None, :, :] - pa[:, None, :]).reshape(-1, 2)
    length = np.hypot(d[:, 0], d[:, 1])
    secs = length / zermelo_ground_speed(20.0, (-6.0, 7.0), d / length[:, None])
    brute = float(secs.min()) * 20.0
    assert brute >= cost * (1 - 1e-12) and brute == pytest.approx(cost, rel=1e-4)
    # the ends it names are on the circles and realise the cost
    assert math.hypot(px - a[0], py - a[1]) == pytest.approx(a[2])
    assert math.hypot(qx - b[0], qy - b[1]) == pytest.approx(b[2])
    leg = np.array([[px, py], [qx, qy]])
    assert flight_time(leg, 20.0, (-6.0, 7.0)) * 20.0 == pytest.approx(cost, rel=1e-12)
    # and the boundary search (used where the area clips the disks) agrees
    c2, *_ = bottleneck.wind_gap_search(gp, *a, *b, 1e6, 1e6)
    assert c2 == pytest.approx(cost, rel=1e-9)


# -- a map where the wind optimum goes another way ------------------------------------------


def detour_map() -> tuple[Scenario, tuple[float, float]]:
    """A direct 300 m gap east (15 s in still air, 30 s into a 10 m/s headwind at V = 20) or
    a detour north through a chain of overlapping disks, over two 250 m gaps across the wind
    (12.5 s in still air, about 14 s in the wind)."""
    sc = scenario(
        [(300.0, 300.0), (1000.0, 300.0), (300.0, 950.0), (650.0, 950.0), (1000.0, 950.0)],
        (300.0, 300.0),
        (1000.0, 300.0),
        width=1400.0,
        height=1300.0,
        radius_m=200.0,
        speed_mps=20.0,
        tau_max_s=25.0,
    )
    return sc, (-10.0, 0.0)


def test_the_still_air_path_breaks_the_limit_in_a_headwind_and_the_wind_optimum_detours() -> None:
    sc, wind = detour_map()
    calm = plan(sc, "exact")
    assert calm.feasible and len(calm.waypoints_m) == 2  # straight across the 300 m gap
    timed = timed_check(calm.waypoints_m, problem_from(sc).disks_m, SpeedModel(20.0, wind, True))
    assert timed.longest_outage_s == pytest.approx(30.0)  # breaks the 25 s limit in the wind
    p = plan(sc, "exact", windy(wind))
    assert p.feasible, p.reason
    assert float(np.max(p.waypoints_m[:, 1])) > 600.0  # it went north, round the headwind
    assert p.longest_outage_s is not None and p.longest_outage_s <= 25.0 + 1e-6
    # its time against the independent reference
    ref = visibility_fastest_s(
        reference_disks(sc), (300.0, 300.0), (1000.0, 300.0), 1400.0, 1300.0, 20.0, wind, 25.0, 192
    )
    assert p.flight_time_s is not None
    assert p.flight_time_s <= ref * (1 + 1e-9) and p.flight_time_s >= ref * (1 - 3e-3)
    # the smallest limit is the detour's gap either way: 250 m, across the wind in the wind
    assert p.min_feasible_disconnect_still_s == pytest.approx(12.5, rel=1e-6)
    assert p.min_feasible_disconnect_s is not None
    assert 12.5 < p.min_feasible_disconnect_s <= 250.0 / math.sqrt(300.0) + 1e-9


# -- the independent reference on random small maps ----------------------------------------


def _random_case(seed: int) -> tuple[Scenario, tuple[float, float], float]:
    rng = np.random.default_rng(seed)
    k = int(rng.integers(2, 5))
    stations = [(float(rng.uniform(300, 2700)), float(rng.uniform(300, 1700))) for _ in range(k)]
    start = (float(rng.uniform(100, 900)), float(rng.uniform(100, 1900)))
    finish = (float(rng.uniform(2100, 2900)), float(rng.uniform(100, 1900)))
    v = float(rng.uniform(13, 40))
    wmag = float(rng.uniform(0.1, 0.6)) * v
    ang = float(rng.uniform(0, 2 * math.pi))
    wind = (wmag * math.cos(ang), wmag * math.sin(ang))
    sc = scenario(stations, start, finish, width=3000.0, height=2000.0, radius_m=450.0, speed_mps=v)
    bn = bottleneck.solve(wind_problem(problem_from(sc), wind))
    tau = bn.value_m / v * float(rng.uniform(1.0, 1.6)) + 0.05
    return sc.with_mission(max_disconnect_s=tau), wind, bn.value_m / v


@pytest.mark.parametrize("seed", range(8))
def test_exact_in_the_wind_against_the_independent_reference(seed: int) -> None:
    sc, wind, limit = _random_case(seed)
    m = sc.mission
    ref = visibility_fastest_s(
        reference_disks(sc),
        m.start_m,
        m.finish_m,
        sc.area.width_m,
        sc.area.height_m,
        sc.uav.speed_mps,
        wind,
        m.max_disconnect_s,
        192,
    )
    p = plan(sc, "exact", windy(wind))
    if math.isfinite(ref):
        assert p.feasible, p.reason  # never "no path" where the reference has one
    if not p.feasible:
        return
    t = p.flight_time_s
    assert t is not None
    assert t == pytest.approx(flight_time(p.waypoints_m, sc.uav.speed_mps, wind), rel=1e-9)
    assert p.longest_outage_s is not None and p.longest_outage_s <= m.max_disconnect_s + 1e-6
    if math.isfinite(ref):
        # the reference converges from above: exact is no slower, and not far below it
        assert t <= ref * (1 + 1e-9)
        assert t >= ref * (1 - 5e-3)
    assert p.min_feasible_disconnect_s == pytest.approx(limit)


def test_grid_exact_times_its_moves_in_the_wind() -> None:
    sc, wind = detour_map()
    calm = plan(sc, "grid-exact", PlanOptions(cell_m=25.0, neighbor_range=3))
    assert calm.feasible and float(np.max(calm.waypoints_m[:, 1])) < 400.0
    p = plan(sc, "grid-exact", PlanOptions(cell_m=25.0, neighbor_range=3, **_hold(wind)))
    assert p.feasible, p.reason
    assert float(np.max(p.waypoints_m[:, 1])) > 600.0
    best = plan(sc, "exact", windy(wind))
    assert best.flight_time_s is not None and p.flight_time_s is not None
    assert best.flight_time_s <= p.flight_time_s <= best.flight_time_s * 1.05
    # paper-dp stays the paper's algorithm, in still air: judged in the wind it breaks
    dp = plan(sc, "paper-dp", PlanOptions(cell_m=25.0, neighbor_range=3, **_hold(wind)))
    assert not dp.feasible and "lasts" in dp.reason


class _Hold(TypedDict):
    airspeed_hold: bool
    wind_mps: tuple[float, float]


def _hold(wind: tuple[float, float]) -> _Hold:
    return {"airspeed_hold": True, "wind_mps": wind}


# -- invariants ----------------------------------------------------------------------------


@settings(max_examples=12, deadline=None)
@given(st.integers(min_value=100, max_value=10_000))
def test_no_wind_through_the_wind_code_gives_the_still_air_answer(seed: int) -> None:
    sc, _, _ = _random_case(seed)
    p = problem_from(sc)
    # a time rule for a zero wind: every scale is V / V, the wind code's own path
    zero = dataclasses.replace(
        p, time_rule=np.array([p.speed_mps, 0.0, 0.0, p.speed_mps, 1.0, 0.0])
    )
    a, _, _ = exact.solve(p)
    b, _, _ = exact.solve(zero)
    assert (a is None) == (b is None)
    assert bottleneck.solve(zero).value_m == pytest.approx(bottleneck.solve(p).value_m, rel=1e-9)
    if a is not None and b is not None:
        la = float(np.sum(np.hypot(*np.diff(a, axis=0).T)))
        lb = float(np.sum(np.hypot(*np.diff(b, axis=0).T)))
        assert lb == pytest.approx(la, rel=1e-9)


@settings(max_examples=10, deadline=None)
@given(st.integers(min_value=100, max_value=10_000))
def test_mirroring_the_map_and_the_wind_gives_the_same_time(seed: int) -> None:
    sc, wind, _ = _random_case(seed)
    p = wind_problem(problem_from(sc), wind)
    w = p.width_m
    disks = p.disks_m.copy()
    disks[:, 0] = w - disks[:, 0]
    mirrored = dataclasses.replace(
        p,
        disks_m=disks,
        start_m=(w - p.start_m[0], p.start_m[1]),
        finish_m=(w - p.finish_m[0], p.finish_m[1]),
        time_rule=time_rule(SpeedModel(p.speed_mps, (-wind[0], wind[1]), True)),
    )
    a, _, _ = exact.solve(p)
    b, _, _ = exact.solve(mirrored)
    assert (a is None) == (b is None)
    assert bottleneck.solve(mirrored).value_m == pytest.approx(
        bottleneck.solve(p).value_m, rel=1e-9
    )
    if a is not None and b is not None:
        ta = exact.cost_m(p, a)
        tb = exact.cost_m(mirrored, b)
        assert tb == pytest.approx(ta, rel=1e-3)


@settings(max_examples=25, deadline=None)
@given(
    st.floats(min_value=100.0, max_value=400.0),
    st.floats(min_value=100.0, max_value=600.0),
    st.floats(min_value=12.0, max_value=40.0),
    st.floats(min_value=0.0, max_value=0.9),
    st.floats(min_value=0.0, max_value=0.9),
    st.floats(min_value=-0.5, max_value=0.5),
)
def test_a_stronger_headwind_never_makes_an_infeasible_crossing_feasible(
    r: float, gap: float, v: float, f1: float, f2: float, cross: float
) -> None:
    # two disks east-west, start in the first, finish in the second: one gap to cross east
    weak, strong = sorted((f1, f2))
    x1, x2 = 100.0 + r, 100.0 + 3 * r + gap
    base = Problem(
        "two",
        x2 + r + 100.0,
        2 * r + 200.0,
        (x1, r + 100.0),
        (x2, r + 100.0),
        np.array([[x1, r + 100.0, r], [x2, r + 100.0, r]]),
        gap / v * 1.3,  # a limit between the still-air gap and the headwinds'
        0.0,
        v,
    )
    verdict = []
    for f in (weak, strong):
        wind = (-f * v, cross * v * (1 - f))
        pw = wind_problem(base, wind)
        pts, _, _ = exact.solve(pw)
        verdict.append(pts is not None)
    assert not (verdict[1] and not verdict[0])


# -- the front end -------------------------------------------------------------------------


def test_a_wind_at_the_airspeed_is_one_line() -> None:
    sc, _ = detour_map()
    with pytest.raises(InputError, match=r"--wind-mps: a wind of 20 m/s is at or above"):
        plan(sc, "exact", windy((0.0, 20.0)))
    gale = sc.with_changes("flight", wind_mps=(25.0, 0.0))
    with pytest.raises(InputError, match=r"flight.wind_mps: a wind of 25 m/s"):
        plan(gale, "exact", PlanOptions(airspeed_hold=True))


# -- a forecast is never exact -------------------------------------------------------------


def test_a_plan_with_a_wind_error_holds_for_every_wind_within_it() -> None:
    sc, wind = detour_map()
    disks = problem_from(sc).disks_m
    ang = np.linspace(0, 2 * np.pi, 720, endpoint=False)

    def worst_s(pts: np.ndarray, e: float) -> float:
        return max(
            timed_check(
                pts,
                disks,
                SpeedModel(20.0, (wind[0] + e * np.cos(a), wind[1] + e * np.sin(a)), True),
            ).longest_outage_s
            for a in ang
        )

    sure = plan(sc, "exact", PlanOptions(airspeed_hold=True, wind_mps=wind, wind_error_mps=3.0))
    bare = plan(sc, "exact", windy(wind))
    assert sure.feasible and bare.feasible
    assert worst_s(sure.waypoints_m, 3.0) <= 25.0 + 1e-6  # every wind on the 3 m/s circle
    assert worst_s(sure.waypoints_m, 1.5) <= 25.0 + 1e-6  # and inside it
    assert worst_s(bare.waypoints_m, 3.0) > 25.0 + 0.1  # the forecast's own plan does not
    assert sure.stats["wind_error_mps"] == 3.0
    assert sure.flight_time_s is not None and bare.flight_time_s is not None
    assert sure.flight_time_s >= bare.flight_time_s
    # the scenario key does the same
    keyed = sc.with_changes("flight", wind_error_mps=3.0, wind_mps=wind)
    again = plan(keyed, "exact", PlanOptions(airspeed_hold=True))
    assert np.array_equal(again.waypoints_m, sure.waypoints_m)
    with pytest.raises(InputError, match="wind-error-mps"):
        plan(sc, "exact", PlanOptions(airspeed_hold=True, wind_mps=wind, wind_error_mps=10.0))


def test_flyable_starts_from_the_wind_optimum() -> None:
    sc, wind = detour_map()
    sharp = FlyableOptions(turn_radius_m=0.0, margin_m=0.0, margin_db=0.0, reserve_s=0.0)
    fly = plan(sc, "flyable", PlanOptions(airspeed_hold=True, wind_mps=wind, flyable=sharp))
    best = plan(sc, "exact", windy(wind))
    assert fly.feasible, fly.reason
    assert fly.flight_time_s is not None and best.flight_time_s is not None
    assert best.flight_time_s <= fly.flight_time_s <= best.flight_time_s * 1.001


def test_tau_min_in_the_wind_is_kept_in_seconds() -> None:
    sc, wind = detour_map()
    sc = sc.with_mission(min_reconnect_s=6.0)
    p = plan(sc, "exact", windy(wind))
    assert p.feasible, p.reason
    assert p.timing is not None
    after = [
        d
        for s, d in zip(p.timing.check.connected, p.timing.connected_s, strict=True)
        if s.after_outage and not s.at_finish
    ]
    assert after and min(after) >= 6.0 - 1e-6
    assert float(np.max(p.waypoints_m[:, 1])) > 600.0  # still round the headwind
    assert p.min_feasible_disconnect_s is not None and p.min_feasible_disconnect_s < 25.0
