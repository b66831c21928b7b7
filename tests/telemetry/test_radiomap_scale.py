"""The radio map at scale (the distance cull against every station's map), the map's outside,
and the flown link read from a file map's SINR."""

from __future__ import annotations

import dataclasses
import math
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from scenarios import raster_files
from scenarios.model import Scenario, from_mapping
from scenarios.radiomap import RadioMap
from telemetry import radiomap as rm
from telemetry.channel import model_for
from telemetry.link import LinkMeter

SIDE_M = 10_000.0


def _many(
    model: str, antenna: str, shadowing: bool = True, k: int = 24, tx_dbm: float = 16.0
) -> Scenario:
    """``k`` stations scattered over 10 km x 10 km (the cull has stations to leave out)."""
    rng = np.random.default_rng(7 + k)
    stations = [
        {
            "x_m": float(x),
            "y_m": float(y),
            "height_m": float(h),
            "azimuth_deg": float(az),
            "name": f"s{i}",
        }
        for i, (x, y, h, az) in enumerate(
            zip(
                rng.uniform(0, SIDE_M, k),
                rng.uniform(0, SIDE_M, k),
                rng.uniform(10, 35, k),
                rng.uniform(0, 360, k),
                strict=True,
            )
        )
    ]
    # a 3-sector mast: sites with several stations
    stations += [
        {
            "x_m": 0.5 * SIDE_M,
            "y_m": 0.5 * SIDE_M,
            "height_m": 25.0,
            "azimuth_deg": az,
            "name": f"m{az}",
        }
        for az in (0.0, 120.0, 240.0)
    ]
    return from_mapping(
        {
            "name": "many",
            "area": {"width_m": SIDE_M, "height_m": SIDE_M},
            "link": {
                "model": model,
                "ref_snr_db": 80.0,
                "min_snr_db": 26.02,
                "tx_power_dbm": tx_dbm,
                "antenna": antenna,
                "shadowing": shadowing,
            },
            "uav": {"altitude_m": 60.0, "speed_mps": 50.0},
            "mission": {
                "start_m": [100.0, 100.0],
                "finish_m": [SIDE_M - 100.0, SIDE_M - 100.0],
                "max_disconnect_s": 10.0,
            },
            "stations": stations,
        },
        "<test>",
    )


CASES = [
    ("free-space", "omni", True),
    ("free-space", "sector", True),
    ("3gpp-uma-av", "sector", True),
    ("3gpp-uma-av", "omni", False),
    ("3gpp-rma-av", "omni", True),
    ("3gpp-rma-av", "sector", False),
]


@pytest.mark.parametrize(("model", "antenna", "shadowing"), CASES)
def test_the_culled_map_is_every_stations_map(
    model: str, antenna: str, shadowing: bool, monkeypatch: pytest.MonkeyPatch
) -> None:
    """Within ``NEGLECT_P`` of the map over every station at every cell; exactly it for free
    space and without shadowing (a cell may differ only where the best quality is within
    1e-9 dB of the threshold), while the cull does leave stations out (tiles of 800 m)."""
    monkeypatch.setattr(rm, "TILE_CELLS", 8)
    sc = _many(model, antenna, shadowing)
    full = rm.computed_map(sc, 100.0, cull=False)
    culled = rm.computed_map(sc, 100.0)
    thr = rm.threshold_db(sc.link)
    reach = rm.reach_bound_m(model_for(sc), thr, sc.uav.altitude_m)  # type: ignore[arg-type]
    assert np.all(reach < 0.4 * SIDE_M), reach  # every tile leaves some stations out
    assert 0.02 < full.p_up.mean() < 0.98
    diff = np.abs(culled.p_up - full.p_up)
    if model != "free-space" and shadowing:
        assert diff.max() <= rm.NEGLECT_P
        return
    bad = np.argwhere(diff > 0.0)
    if len(bad):
        xs, ys = full.centres_m()
        pos = np.column_stack([xs[bad[:, 1]], ys[bad[:, 0]], np.full(len(bad), 60.0)])
        q = model_for(sc).sampler(np.random.default_rng(0))(pos).quality_db.max(axis=1)
        assert np.all(np.abs(q - thr) < 1e-9), q - thr


@pytest.mark.parametrize(("model", "antenna", "shadowing"), CASES)
def test_beyond_the_reach_bound_a_station_is_negligible(
    model: str, antenna: str, shadowing: bool
) -> None:
    """The channel's own ``coverage_probability`` (free space: its 0/1 coverage) just past
    each station's bound, in every direction, is at most ``NEGLECT_P / sites``."""
    sc = _many(model, antenna, shadowing)
    m = model_for(sc)
    # coverage_probability is against S_min: the bound at that threshold
    thr = rm.threshold_db(sc.link, "qout")
    reach = rm.reach_bound_m(m, thr, sc.uav.altitude_m)  # type: ignore[arg-type]
    eps = rm.NEGLECT_P / len({(s.x_m, s.y_m) for s in sc.stations})
    bearings = np.radians(np.arange(0.0, 360.0, 7.5))
    for j, st in enumerate(sc.stations):
        for f in (1.0 + 1e-6, 1.05, 2.0):
            d = max(reach[j], 0.0) * f + 1e-3
            pos = np.column_stack(
                [
                    st.x_m + d * np.sin(bearings),
                    st.y_m + d * np.cos(bearings),
                    np.full(len(bearings), sc.uav.altitude_m),
                ]
            )
            p = m.coverage_probability(pos)[:, j]  # type: ignore[attr-defined]
            assert p.max() <= eps, (j, f, p.max())


def test_the_bound_is_not_loose_where_it_need_not_be() -> None:
    """Without shadowing a 3GPP omni station's bound is where its LoS median meets the
    threshold: just inside it the station covers (the cull leaves nothing that counts)."""
    sc = _many("3gpp-uma-av", "omni", shadowing=False)
    m = model_for(sc)
    reach = rm.reach_bound_m(m, rm.threshold_db(sc.link, "qout"), sc.uav.altitude_m)  # type: ignore[arg-type]
    st = sc.stations[0]
    pos = np.array([[st.x_m + 0.999 * reach[0], st.y_m, sc.uav.altitude_m]])
    assert m.coverage_probability(pos)[0, 0] > 0.0  # type: ignore[attr-defined]


def test_off_the_map_is_not_covered() -> None:
    """``p_at`` reads 0 off the raster (unknown is not coverage), the cell's value on it,
    its closed edges included."""
    rmap = RadioMap(100.0, 200.0, 10.0, np.full((3, 4), 0.9))
    on = np.array([[100.0, 200.0], [140.0, 230.0], [120.0, 215.0]])
    off = np.array([[99.9, 210.0], [140.1, 210.0], [120.0, 199.0], [120.0, 230.5]])
    np.testing.assert_array_equal(rmap.p_at(on), [0.9, 0.9, 0.9])
    np.testing.assert_array_equal(rmap.p_at(off), [0.0, 0.0, 0.0, 0.0])


def test_the_maps_sinr_is_bilinear_between_cell_centres() -> None:
    """A SINR plane ``a + b x + c y`` is reproduced exactly between the centres, held at the
    edge cells' value out to the raster's edge, and absent (far below any threshold) off it
    and on a no-data cell."""
    ys, xs = np.mgrid[0:5, 0:6]
    cx, cy = 10.0 + (xs + 0.5) * 20.0, -40.0 + (ys + 0.5) * 20.0
    sinr = 3.0 + 0.1 * cx - 0.05 * cy
    rmap = RadioMap(10.0, -40.0, 20.0, np.ones(sinr.shape), sinr_db=sinr)
    rng = np.random.default_rng(3)
    pts = np.column_stack([rng.uniform(20.0, 120.0, 50), rng.uniform(-30.0, 50.0, 50)])
    np.testing.assert_allclose(
        rm.sinr_at(rmap, pts), 3.0 + 0.1 * pts[:, 0] - 0.05 * pts[:, 1], atol=1e-9
    )
    edge = rm.sinr_at(rmap, np.array([[11.0, -39.0]]))  # nearer the edge than the centre
    np.testing.assert_allclose(edge, sinr[0, 0])
    assert rm.sinr_at(rmap, np.array([[9.0, 0.0], [50.0, 61.0]])).max() == rm.NO_MAP_SINR_DB
    holed = sinr.copy()
    holed[2, 2] = np.nan
    hm = RadioMap(10.0, -40.0, 20.0, np.ones(sinr.shape), sinr_db=holed)
    at = rm.sinr_at(hm, np.array([[65.0, 15.0], [78.0, 15.0], [85.0, 15.0]]))
    assert at[0] == rm.NO_MAP_SINR_DB  # the no-data cell itself
    assert at[1] == holed[2, 3]  # a neighbour missing: the nearest cell's own value
    np.testing.assert_allclose(at[2], 3.0 + 0.1 * 85.0 - 0.05 * 15.0)


def _track_scenario(map_path: Path | None) -> Scenario:
    plan: dict[str, Any] = {} if map_path is None else {"radio_map": str(map_path)}
    return from_mapping(
        {
            "name": "sinr-map",
            "area": {"width_m": 3000.0, "height_m": 1000.0},
            "link": {"model": "free-space", "ref_snr_db": 60.0, "min_snr_db": 10.0},
            "uav": {"altitude_m": 50.0, "speed_mps": 50.0},
            "mission": {
                "start_m": [3.0, 500.0],
                "finish_m": [2953.0, 500.0],
                "max_disconnect_s": 100.0,
            },
            "plan": plan,
            "stations": [{"x_m": 2000.0, "y_m": 500.0, "height_m": 10.0}],
        },
        "<test>",
    )


def _fly(sc: Scenario) -> Any:
    t = np.arange(0.0, 59.0 + 1e-9, 0.5)
    pos = np.column_stack([3.0 + 50.0 * t, np.full(len(t), 500.0), np.full(len(t), 50.0)])
    meter = LinkMeter.for_scenario(sc, np.random.default_rng(0))
    meter.add(t, pos)
    return meter.finish()[1]


@pytest.mark.parametrize("suffix", [".npz", ".tif"])
def test_the_flown_link_reads_the_maps_sinr(tmp_path: Path, suffix: str) -> None:
    """A map whose SINR falls linearly eastwards through S_min = 10 dB at x = 500 m: the flown
    link is up to x = 500 m and down after it (where the station's own disk, around x = 2000 m,
    would have had it up), and its quality is the map's at every sample."""
    sc0 = _track_scenario(None)
    ys, xs = np.mgrid[0:100, 0:300]
    sinr = 20.0 - 0.02 * ((xs + 0.5) * 10.0)
    path = tmp_path / f"sinr{suffix}"
    raster_files.write_radio_map(
        path, RadioMap(0.0, 0.0, 10.0, (sinr >= 10.0).astype(float), sinr_db=sinr), sc0.area
    )
    sc = _track_scenario(path)
    model_only = _fly(sc0)
    assert model_only.connected[np.argmin(np.abs(model_only.s_m + 3.0 - 2000.0))]
    tr = _fly(sc)
    x = 3.0 + tr.s_m
    np.testing.assert_array_equal(tr.connected, x <= 500.0)
    assert tr.sinr_db is not None
    np.testing.assert_allclose(tr.sinr_db.max(axis=1), 20.0 - 0.02 * np.clip(x, 5.0, 2995.0))
    assert len(tr.outages) == 1
    assert math.isclose(tr.outages[0].start_m + 3.0, 500.0, abs_tol=1e-6)
    assert tr.model.endswith("+map-sinr")


def test_a_p_up_map_leaves_the_flown_link_the_models(tmp_path: Path) -> None:
    sc0 = _track_scenario(None)
    path = tmp_path / "p.npz"
    raster_files.write_radio_map(path, RadioMap(0.0, 0.0, 10.0, np.zeros((100, 300))), sc0.area)
    a, b = _fly(sc0), _fly(_track_scenario(path))
    np.testing.assert_array_equal(a.connected, b.connected)
    assert a.model == b.model


@pytest.mark.parametrize("tx_dbm", [16.0, 40.0])
@pytest.mark.parametrize(
    ("model", "antenna", "shadowing"), [c for c in CASES if c[0] != "free-space"]
)
def test_a_sites_bound_holds_over_its_tile(
    model: str, antenna: str, shadowing: bool, tx_dbm: float
) -> None:
    """The culled 3GPP map's per-site bound at a tile's nearest cell is at least that site's
    own map (computed alone, uncapped) at every cell of the tile, and it is small far away
    (the cull has sites to leave out at 16 dBm); at 40 dBm the NLoS state counts too near
    the mast."""
    sc = _many(model, antenna, shadowing, k=3, tx_dbm=tx_dbm)
    mast = [s for s in sc.stations if s.name.startswith("m")]  # one 3-sector site
    for stations in (sc.stations[:1], tuple(mast)):
        one = dataclasses.replace(sc, stations=stations)
        full = rm.computed_map(one, 250.0, cull=False).p_up
        table = rm.sites_of(model_for(one), one.uav.altitude_m, rm.threshold_db(one.link))  # type: ignore[arg-type]
        assert len(table.xy_m) == 1
        xs = (np.arange(full.shape[1]) + 0.5) * 250.0
        ys = (np.arange(full.shape[0]) + 0.5) * 250.0
        sx, sy = table.xy_m[0]
        t = 4
        smallest = 1.0
        for r0 in range(0, len(ys), t):
            for c0 in range(0, len(xs), t):
                tx, ty = xs[c0 : c0 + t], ys[r0 : r0 + t]
                gap = math.hypot(
                    max(tx[0] - sx, sx - tx[-1], 0.0), max(ty[0] - sy, sy - ty[-1], 0.0)
                )
                bound = float(table.bounds(np.array([gap]))[0])
                assert full[r0 : r0 + t, c0 : c0 + t].max() <= bound + 1e-12, (r0, c0, bound)
                smallest = min(smallest, bound)
        assert full.max() > 0.0
        assert smallest < rm.NEGLECT_P or tx_dbm > 20.0
