"""The computed radio map (``telemetry.radiomap``): what ``p_up`` is, checked against
independent references: the disks of free space, the channel's own formulas, one station's
``coverage_probability``, and brute force over many worlds (``field_seed``) of the flown link."""

from __future__ import annotations

import dataclasses
import math
from typing import Any

import numpy as np
import pytest

from scenarios.coverage import coverage_disks
from scenarios.library import load
from scenarios.model import Scenario, from_mapping
from telemetry import radiomap as rm
from telemetry.channel import SECTOR_PEAK_DBI, Aerial3gpp, model_for, sector_gain_db


def _scenario(
    model: str = "3gpp-uma-av",
    antenna: str = "sector",
    altitude_m: float = 90.0,
    load_: float = 0.0,
    min_snr_db: float = 26.02,
    tx_dbm: float = 16.0,
    stations: list[dict[str, Any]] | None = None,
    outage: str | None = None,
    shadowing: bool = True,
) -> Scenario:
    if stations is None:
        stations = [
            {"x_m": x, "y_m": y, "height_m": 12.5, "azimuth_deg": az}
            for x, y in ((600.0, 700.0), (1400.0, 700.0))
            for az in (0.0, 120.0, 240.0)
        ]
    link: dict[str, Any] = {
        "model": model,
        "ref_snr_db": 80.0,
        "min_snr_db": min_snr_db,
        "tx_power_dbm": tx_dbm,
        "antenna": antenna,
        "downtilt_deg": 10.0,
        "load": load_,
        "shadowing": shadowing,
    }
    if outage is not None:
        link["outage"] = outage
    return from_mapping(
        {
            "name": "rm",
            "area": {"width_m": 2000.0, "height_m": 1400.0},
            "link": link,
            "uav": {"altitude_m": altitude_m, "speed_mps": 50.0},
            "mission": {
                "start_m": [100.0, 100.0],
                "finish_m": [1900.0, 1300.0],
                "max_disconnect_s": 10.0,
            },
            "stations": stations,
        },
        "<test>",
    )


def _free_space(antenna: str = "omni", load_: float = 0.0) -> Scenario:
    stations = [
        {"x_m": 500.0, "y_m": 500.0, "height_m": 12.5},
        {"x_m": 1300.0, "y_m": 900.0, "height_m": 30.0},
    ]
    return _scenario("free-space", antenna, stations=stations, load_=load_)


def test_free_space_is_exactly_the_disks_at_every_cell_centre() -> None:
    sc = _free_space()
    rmap = rm.computed_map(sc, 7.0)
    xs, ys = rmap.centres_m()
    gx, gy = np.meshgrid(xs, ys)
    inside = np.zeros(gx.shape, dtype=bool)
    for x, y, r in coverage_disks(sc):
        inside |= np.hypot(gx - x, gy - y) <= r
    assert set(np.unique(rmap.p_up)) <= {0.0, 1.0}
    assert 0.1 < inside.mean() < 0.9
    np.testing.assert_array_equal(rmap.p_up == 1.0, inside)


def test_the_kernel_uses_the_channels_formulas() -> None:
    """Median excess per state and LoS probability against ``telemetry.channel``'s functions
    (``snr_db`` with the LoS state forced and the shadowing at 0), for both environments, both
    antennas, heights inside and outside the formulas' range, per-station overrides."""
    rng = np.random.default_rng(5)
    for env_model in ("3gpp-uma-av", "3gpp-rma-av"):
        for antenna in ("omni", "sector"):
            for alt in (12.0, 30.0, 60.0, 90.0, 150.0, 400.0):
                stations = [
                    {"x_m": 600.0, "y_m": 700.0, "height_m": 12.5, "azimuth_deg": 30.0},
                    {"x_m": 600.0, "y_m": 700.0, "height_m": 12.5, "azimuth_deg": 200.0,
                     "downtilt_deg": 3.0, "tx_power_dbm": 30.0},
                    {"x_m": 1500.0, "y_m": 300.0, "height_m": 40.0, "azimuth_deg": 300.0},
                ]  # fmt: skip
                sc = _scenario(env_model, antenna, alt, stations=stations)
                model = model_for(sc)
                assert isinstance(model, Aerial3gpp)
                pos = np.column_stack(
                    [rng.uniform(-500, 2500, 300), rng.uniform(-500, 2000, 300), np.full(300, alt)]
                )
                pos[:3, :2] = [[600.0, 700.0], [601.0, 700.0], [1500.0, 305.0]]  # near the masts
                med = rm._medians(model, pos, 26.0)
                n, k = len(pos), 3
                for los, got in ((True, med.m_los), (False, med.m_nlos)):
                    z = np.full((n, k), -np.inf if los else np.inf)
                    want = model.snr_db(pos, z, np.zeros((n, k))).snr_db - 26.0
                    np.testing.assert_allclose(got, want, rtol=0, atol=1e-9)
                from telemetry.channel import los_probability

                d2 = np.hypot(
                    pos[:, None, 0] - [600.0, 600.0, 1500.0],
                    pos[:, None, 1] - [700.0, 700.0, 300.0],
                )
                want_p = los_probability(model.env, d2, np.full((n, k), alt))
                np.testing.assert_allclose(med.p_los, want_p, rtol=0, atol=1e-12)


def test_one_station_map_is_its_coverage_probability() -> None:
    sc = _scenario(stations=[{"x_m": 1000.0, "y_m": 700.0, "height_m": 12.5, "azimuth_deg": 45.0}])
    sc = sc.with_changes("link", outage="threshold")
    rmap = rm.computed_map(sc, 25.0)
    xs, ys = rmap.centres_m()
    gx, gy = np.meshgrid(xs, ys)
    pos = np.column_stack([gx.ravel(), gy.ravel(), np.full(gx.size, 90.0)])
    want = model_for(sc).coverage_probability(pos)[:, 0]  # type: ignore[attr-defined]
    assert 0.05 < (want > 0.5).mean() < 0.95
    np.testing.assert_allclose(rmap.p_up.ravel(), want, rtol=0, atol=1e-12)


def _brute_force_up(sc: Scenario, pos: np.ndarray, thr_db: float, worlds: int) -> np.ndarray:
    """Fraction of ``worlds`` field seeds in which the flown link's best quality at ``pos``
    reaches ``thr_db`` (the flown link's own sampler: fields, LoS state, sectors, SINR)."""
    ups = np.zeros(len(pos))
    for seed in range(worlds):
        model = model_for(sc.with_changes("link", field_seed=1000 + seed))
        q = model.sampler(np.random.default_rng(0))(pos).quality_db
        ups += q.max(axis=1) >= thr_db
    return ups / worlds


def _uncertain_points(rmap: Any, count: int) -> np.ndarray:
    """``count`` cell centres where ``0.15 < p_up < 0.85``, half of them midway between two
    sectors of one mast (bearings 60 and 180 deg, where both sectors' gains are equal and
    sharing the mast's field matters)."""
    xs, ys = rmap.centres_m()
    rows, cols = np.nonzero((rmap.p_up > 0.15) & (rmap.p_up < 0.85))
    pick = np.linspace(0, len(rows) - 1, count // 2).astype(int)
    spread = np.column_stack([xs[cols[pick]], ys[rows[pick]]])
    between = []
    for mx, my in ((600.0, 700.0), (1400.0, 700.0)):
        for bearing in (60.0, 180.0):
            for d in np.arange(50.0, 1000.0, 10.0):
                b = math.radians(bearing)
                between.append((mx + d * math.sin(b), my + d * math.cos(b)))
    rows, cols = rmap.cell_of(np.array(between))
    cand = np.unique(np.column_stack([xs[cols], ys[rows]]), axis=0)  # their cells' centres
    p = rmap.p_at(cand)
    cand = cand[(p > 0.2) & (p < 0.8)]
    cand = cand[np.linspace(0, len(cand) - 1, count - count // 2).astype(int)]
    xy = np.vstack([spread, cand])
    return np.column_stack([xy, np.full(len(xy), rmap.altitude_m)])


@pytest.mark.parametrize("load_", [0.0, 0.02])
def test_p_up_is_the_fraction_of_worlds_where_the_link_is_up(load_: float) -> None:
    """Over 400 worlds, at points where the map is uncertain (sectors of one mast sharing a
    field and masts with independent ones both matter there), the flown link is up as often
    as ``p_up`` says, within 4.5 binomial standard errors (the map's own sampling error
    included with interference)."""
    sc = _scenario(load_=load_, min_snr_db=26.02 if load_ == 0 else 16.0, outage="threshold")
    rmap = rm.computed_map(sc, 20.0)
    pos = _uncertain_points(rmap, 24)
    p = rmap.p_at(pos[:, :2])
    worlds = 400
    freq = _brute_force_up(sc, pos, sc.link.min_snr_db, worlds)
    se = np.sqrt(p * (1 - p) / worlds)
    if load_ > 0:
        se = np.sqrt(se**2 + 0.25 / rm.DEFAULT_SAMPLES)
    assert np.all(np.abs(freq - p) <= 4.5 * se + 0.01), np.column_stack([p, freq])


def test_sampled_sinr_kernel_without_load_is_the_exact_map() -> None:
    """With ``load`` 0 the sampled kernel estimates the exact any-server probability."""
    sc = _scenario(outage="threshold")
    model = model_for(sc)
    assert isinstance(model, Aerial3gpp)
    exact = rm.computed_map(sc, 40.0)
    xs, ys = exact.centres_m()
    gx, gy = np.meshgrid(xs, ys)
    pos = np.column_stack([gx.ravel(), gy.ravel(), np.full(gx.size, 90.0)])
    from telemetry import _radiomap
    from telemetry.channel import sites

    site = sites(sc.stations)
    draws = rm._draws(model, 2, 1024, 90.0)
    med = rm._medians(model, pos, sc.link.min_snr_db)
    got = _radiomap.sinr_sampled(
        10 ** (med.m_los / 10), 10 ** (med.m_nlos / 10), med.p_los, site, *draws, 1.0, 0.0
    )
    assert np.abs(got - exact.p_up.ravel()).max() <= 4.5 * math.sqrt(0.25 / 1024)


def test_modem_maps_use_qin_and_qout_is_s_min() -> None:
    sc = _scenario(outage="modem")
    qin = rm.computed_map(sc, 40.0)
    qout = rm.computed_map(sc, 40.0, level="qout")
    raised = sc.with_changes(
        "link", min_snr_db=sc.link.min_snr_db + sc.link.qin_margin_db, outage="threshold"
    )
    assert sc.link.qin_margin_db > 0
    np.testing.assert_array_equal(qin.p_up, rm.computed_map(raised, 40.0).p_up)
    assert np.all(qin.p_up <= qout.p_up) and (qin.p_up < qout.p_up).any()
    thr = sc.with_changes("link", outage="threshold")
    np.testing.assert_array_equal(qout.p_up, rm.computed_map(thr, 40.0).p_up)


def test_load_lowers_the_map() -> None:
    sc = _scenario(outage="threshold", min_snr_db=10.0)
    snr = rm.computed_map(sc, 50.0)
    sinr = rm.computed_map(sc.with_changes("link", load=0.1), 50.0)
    assert np.all(sinr.p_up <= snr.p_up + 3 * math.sqrt(0.25 / rm.DEFAULT_SAMPLES))
    assert sinr.p_up.mean() < snr.p_up.mean() - 0.05


def test_the_cache_keys_on_the_link_relevant_scenario() -> None:
    sc = _scenario()
    a = rm.radio_map_for(sc, 50.0)
    assert rm.radio_map_for(sc, 50.0) is a
    with pytest.raises(ValueError, match="read-only"):
        a.p_up[0, 0] = 0.5
    assert rm.radio_map_for(dataclasses.replace(sc, name="other"), 50.0) is a
    b = rm.radio_map_for(sc.with_changes("link", tx_power_dbm=20.0), 50.0)
    assert b is not a and b.p_up.mean() > a.p_up.mean()
    assert rm.radio_map_for(sc, 25.0).shape == (56, 80)


def test_default_cell_and_bundled_example() -> None:
    sc = load("examples/map2-uma-sectors")
    assert rm.default_cell_m(sc) == 10.0
    rmap = rm.radio_map_for(sc)
    assert rmap.shape == (300, 400) and rmap.cell_m == 10.0
    assert rmap.p_up.min() >= 0.0 and rmap.p_up.max() <= 1.0
    big = sc.with_changes("plan", radio_map_cell_m=0.0)
    assert rm.default_cell_m(big) == 10.0
    assert rm.default_cell_m(sc.with_changes("plan", radio_map_cell_m=5.0)) == 5.0


@pytest.mark.parametrize(("height_m", "tilt_deg"), [(12.5, 10.0), (25.0, 4.0), (150.0, 10.0)])
def test_the_hole_radius_is_where_the_pattern_is_10_db_down(
    height_m: float, tilt_deg: float
) -> None:
    """On the boresight at the flight altitude, the channel's own element gain
    (``sector_gain_db``) is 10 dB under its peak at ``hole_radius_m``: more inside, less
    outside (above the mast and, for a mast over the flight, below it)."""
    sc = load("examples/map2-uma-sectors")
    st = dataclasses.replace(sc.stations[0], height_m=height_m, downtilt_deg=tilt_deg)
    one = dataclasses.replace(sc, stations=(st,))
    r = rm.hole_radius_m(one)
    az = math.radians(st.azimuth_deg)
    for f, inside in ((0.999, True), (1.001, False)):
        pos = np.array([[st.x_m + f * r * math.sin(az), st.y_m + f * r * math.cos(az), 90.0]])
        down = SECTOR_PEAK_DBI - sector_gain_db(pos, one.stations, sc.link.downtilt_deg)[0, 0]
        assert (down > rm.HOLE_ATTENUATION_DB) == inside, (f, down)
    assert rm.hole_radius_m(one.with_changes("link", antenna="omni")) == math.inf


def test_the_automatic_cell_keeps_sectors_and_uma_fine_on_a_large_area() -> None:
    """Over 400 km2 the automatic cell coarsens to at most 4 million cells, but with sector
    antennas not beyond the hole radius over ``HOLE_CELLS``, on UMa-AV not beyond
    ``UMA_MAX_CELL_M`` (and never under 10 m); free space and RMa-AV omni coarsen freely."""
    sc = load("examples/map2-uma-sectors")
    big = dataclasses.replace(
        sc, area=dataclasses.replace(sc.area, width_m=40_000.0, height_m=40_000.0)
    )
    for model in ("free-space", "3gpp-rma-av"):
        omni = big.with_changes("link", antenna="omni", model=model)
        assert rm.default_cell_m(omni) == pytest.approx(20.0)
    assert rm.default_cell_m(big.with_changes("link", antenna="omni")) == rm.UMA_MAX_CELL_M
    rma = big.with_changes("link", model="3gpp-rma-av")
    hole = rm.hole_radius_m(rma)
    assert 6.0 * rm.HOLE_CELLS < hole < 20.0 * rm.HOLE_CELLS
    assert rm.default_cell_m(rma) == pytest.approx(hole / rm.HOLE_CELLS)
    assert rm.default_cell_m(big) == pytest.approx(min(hole / rm.HOLE_CELLS, rm.UMA_MAX_CELL_M))
    low = big.with_changes("uav", altitude_m=40.0)  # 27.5 m over the masts: a narrow hole
    assert rm.hole_radius_m(low) < 10.0 * rm.HOLE_CELLS
    assert rm.default_cell_m(low) == 10.0


@pytest.mark.parametrize("min_snr_db", [5.0, 16.0, 40.0])
def test_the_sampled_kernels_shortcuts_change_no_cell(min_snr_db: float) -> None:
    """The bounds that settle a cell without sampling (never up, always up) agree with the
    draws counted one by one (numpy, every draw), where the map is 0, 1 and in between."""
    from telemetry import _radiomap
    from telemetry.channel import sites

    sc = _scenario(load_=0.05, min_snr_db=min_snr_db, outage="threshold")
    model = model_for(sc)
    assert isinstance(model, Aerial3gpp)
    xs, ys = np.meshgrid(np.arange(25.0, 2000.0, 50.0), np.arange(25.0, 1400.0, 50.0))
    pos = np.column_stack([xs.ravel(), ys.ravel(), np.full(xs.size, 90.0)])
    site = sites(sc.stations)
    u, f_los, f_nlos = rm._draws(model, 2, 64, 90.0)
    med = rm._medians(model, pos, min_snr_db)
    lin_l, lin_n = 10 ** (med.m_los / 10), 10 ** (med.m_nlos / 10)
    load = 0.05 * 10 ** (min_snr_db / 10)
    got = _radiomap.sinr_sampled(lin_l, lin_n, med.p_los, site, u, f_los, f_nlos, 1.0, load)
    los = u[site][None, :, :] < med.p_los[:, :, None]  # (N, K, M)
    v = np.where(los, lin_l[:, :, None] * f_los[site][None], lin_n[:, :, None] * f_nlos[site][None])
    best, tot = v.max(axis=1), v.sum(axis=1)
    want = (best >= 1.0 + load * (tot - best)).mean(axis=1)
    assert np.abs(got - want).max() <= 1 / 64 and np.mean(got != want) < 0.01
    if min_snr_db == 16.0:
        assert (want == 0).any() or (want == 1).any()
        assert ((want > 0) & (want < 1)).any()


def test_a_coarsened_map_keeps_cells_at_their_centres() -> None:
    rng = np.random.default_rng(1)
    from scenarios.radiomap import RadioMap

    fine = RadioMap(100.0, -50.0, 2.0, rng.random((301, 402)))
    coarse = rm.coarsened(fine, 10_000)
    assert coarse.p_up.size <= 10_000 and coarse.cell_m == 2.0 * 5  # sqrt(12.1) -> 4 -> 5 (odd)
    xs, ys = coarse.centres_m()
    gx, gy = np.meshgrid(xs, ys)
    want = fine.p_at(np.column_stack([gx.ravel(), gy.ravel()])).reshape(coarse.shape)
    np.testing.assert_array_equal(coarse.p_up, want)
    assert rm.coarsened(fine, 10**6) is fine


def test_covered_cells_that_touch_at_a_corner_are_one_island() -> None:
    """Covered cells are closed: two blocks meeting at one corner are one covered region (a
    path through the corner point stays covered, as the planners' 8-connected components
    have it), while the two uncovered cells between them stay two gaps."""
    from scenarios.radiomap import RadioMap

    p = np.zeros((4, 4))
    p[0:2, 0:2] = 1.0
    p[2:4, 2:4] = 1.0
    st = rm.coverage_stats(RadioMap(0.0, 0.0, 10.0, p), 0.5, (5.0, 5.0), (35.0, 35.0))
    assert st.island_count == 1
    assert st.gap_count == 2 and [g.cells for g in st.gaps] == [4, 4]


def test_coverage_stats_on_a_hand_made_map() -> None:
    """Two uncovered regions (4-connected: the diagonal touch does not join them) and a
    start-finish line across the lower one."""
    p = np.ones((6, 10))
    p[1:3, 1:4] = 0.0  # 6 cells
    p[3, 4] = 0.0  # touches the first only at a corner
    p[4:6, 6:10] = 0.5  # 8 cells, below q
    from scenarios.radiomap import RadioMap

    rmap = RadioMap(0.0, 0.0, 10.0, p)
    st = rm.coverage_stats(rmap, 0.9, (0.0, 45.0), (100.0, 45.0))
    assert st.gap_count == 3 and st.island_count == 1
    assert [g.cells for g in st.gaps] == [8, 6, 1]
    # deepest cells: (5, 9) is 3 cells from (5, 5) and 2 from (3, 9): 2 cells; the 2 x 3 box
    # and the single cell are 1 cell from coverage
    assert [g.depth_m for g in st.gaps] == [20.0, 10.0, 10.0]
    assert st.gaps[0].bbox_m == (60.0, 40.0, 100.0, 60.0)
    assert st.gaps[1].area_m2 == 600.0 and st.gaps[1].bbox_m == (10.0, 10.0, 40.0, 30.0)
    assert st.covered_fraction == pytest.approx(1 - 15 / 60)
    assert st.line_m == 100.0
    assert st.line_longest_gap_m == pytest.approx(40.0, abs=2.6)  # x from 60 to 100
    assert st.line_uncovered_m == pytest.approx(40.0, abs=2.6)


def test_the_distance_transform_is_the_brute_force_distance() -> None:
    from telemetry._radiomap import distance_to

    rng = np.random.default_rng(0)
    for _ in range(40):
        ny, nx = (int(v) for v in rng.integers(1, 15, 2))
        mask = rng.random((ny, nx)) < rng.uniform(0.0, 0.3)
        got = distance_to(mask)
        pts = np.argwhere(mask)
        if not len(pts):
            assert np.isinf(got).all()
            continue
        ii, jj = np.mgrid[0:ny, 0:nx]
        d2 = (ii[..., None] - pts[:, 0]) ** 2 + (jj[..., None] - pts[:, 1]) ** 2
        np.testing.assert_allclose(got, np.sqrt(d2.min(axis=-1)), rtol=0, atol=1e-12)
