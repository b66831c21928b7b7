"""The spatially consistent channel (TR 38.901 7.4.4 / 7.6.3), interference (SINR) and the
TR 36.777 aerial figures at 90 m and 300 m."""

from __future__ import annotations

import dataclasses
import math
from typing import Any

import numpy as np
import pytest

from flightsim.track import FlownTrack
from scenarios.model import Scenario, Station
from telemetry import _field
from telemetry.channel import (
    DECORRELATION_M,
    Aerial3gpp,
    FreeSpace,
    los_probability,
    model_for,
    path_loss_db,
    shadow_sigma_db,
    sinr_db,
)
from telemetry.link import evaluate
from tests.helpers import polyline_track


def _field_at(p: np.ndarray, kx: np.ndarray, ky: np.ndarray, ph: np.ndarray) -> np.ndarray:
    """The fields at the points ``p`` ``(N, 2)`` as the link reads them (the fast kernel)."""
    mask = np.ones((len(p), len(kx)), dtype=np.bool_)
    return _field.evaluate_where(p[:, 0].copy(), p[:, 1].copy(), kx, ky, ph, mask)


def test_field_autocorrelation_is_exponential() -> None:
    """Over many fields (fixed seeds), the mean of ``z(p) z(p + d)`` is ``exp(-d / d_corr)``.

    400 fields x 64 pairs of points far apart (independent within a field to within the
    correlation's tail): the estimate's standard error is under 0.01 at every lag, so the
    0.04 tolerance is over four standard errors (and the seeds are fixed: no test run
    differs from another)."""
    d_corr = 50.0
    lags = np.array([0.0, 10.0, 25.0, 50.0, 100.0, 200.0])
    rng = np.random.default_rng(12345)
    sums = np.zeros(len(lags))
    sq = np.zeros(len(lags))
    n = 0
    for _ in range(400):
        kx, ky, ph = _field.draw_features(rng, np.array([d_corr]))
        p = rng.uniform(-1e5, 1e5, (64, 2))
        ang = rng.uniform(0.0, 2.0 * math.pi, 64)
        z0 = _field_at(p, kx, ky, ph)[:, 0]
        for j, d in enumerate(lags):
            q = p + d * np.column_stack([np.cos(ang), np.sin(ang)])
            z1 = _field_at(q, kx, ky, ph)[:, 0]
            sums[j] += float(np.sum(z0 * z1))
            sq[j] += float(np.sum((z0 * z1) ** 2))
        n += 64
    mean = sums / n
    se = np.sqrt((sq / n - mean**2) / n)
    assert np.all(se < 0.01)
    np.testing.assert_allclose(mean, np.exp(-lags / d_corr), atol=0.04)


def test_field_is_close_to_standard_normal() -> None:
    kx, ky, ph = _field.draw_features(np.random.default_rng(3), np.array([37.0]))
    p = np.random.default_rng(4).uniform(-1e6, 1e6, (20000, 2))
    z = _field_at(p, kx, ky, ph)[:, 0]
    assert abs(z.mean()) < 0.05 and abs(z.std() - 1.0) < 0.05
    # Gaussian tails: P(|z| > 2) = 0.0455
    assert abs(np.mean(np.abs(z) > 2.0) - 0.0455) < 0.01


def test_cos_kernel_is_the_cosine_to_float_rounding() -> None:
    """The vectorisable cosine against the C library's on random phases of every size the
    fields reach (up to 1e6 rad), next to multiples of pi / 2 (where the reduction cancels)
    and past the reduction's limit (where it hands over to ``math.cos``): within 4e-16
    absolute, the bound the module docstring argues."""
    rng = np.random.default_rng(7)
    x = np.concatenate(
        [
            rng.uniform(-4.0, 4.0, 20000),
            rng.uniform(-1e3, 1e3, 20000),
            rng.uniform(-1.6e6, 1.6e6, 20000),
            np.arange(-3000, 3000) * (math.pi / 2) + rng.uniform(-1e-9, 1e-9, 6000),
            np.arange(0, 1 << 20, 997) * (math.pi / 2),
            rng.uniform(-1e9, 1e9, 2000),  # beyond the reduction's limit
            [0.0, -0.0, math.pi / 4, -math.pi / 4, _field.REDUCTION_LIMIT],
        ]
    )
    out = _field.cosines(x, np.empty_like(x))
    assert np.max(np.abs(out - np.cos(x))) <= 4e-16
    assert np.isnan(_field.cosines(np.array([np.nan]), np.empty(1))[0])


@pytest.mark.parametrize("features", [128, 37])
def test_fast_field_is_the_plain_evaluate_to_float_rounding(features: int) -> None:
    """The link's kernel (:func:`_field.evaluate_where`) against the plain
    :func:`_field.evaluate` on random fields, points and masks: the same values to 1e-12
    where asked (the module docstring bounds the difference by about 3e-14 for 128
    cosines), exactly 0 elsewhere; ``features = 37`` runs the partial sums' tail."""
    rng = np.random.default_rng(11)
    kx, ky, ph = _field.draw_features(rng, rng.uniform(5.0, 200.0, 6), features)
    p = rng.uniform(-2e4, 2e4, (500, 2))
    mask = rng.random((500, 6)) < 0.6
    fast = _field.evaluate_where(p[:, 0].copy(), p[:, 1].copy(), kx, ky, ph, mask)
    plain = _field.evaluate(p[:, 0].copy(), p[:, 1].copy(), kx, ky, ph)
    np.testing.assert_allclose(fast[mask], plain[mask], rtol=0.0, atol=1e-12)
    assert np.all(fast[~mask] == 0.0)
    reference = _field.evaluate_where_plain(p[:, 0].copy(), p[:, 1].copy(), kx, ky, ph, mask)
    assert np.array_equal(reference, np.where(mask, plain, 0.0))
    assert np.max(np.abs(plain[mask])) > 1.0  # real values, not a field of zeros


def test_fast_field_is_a_function_of_the_place() -> None:
    """The same point gives the same float however the points are ordered, cut into calls
    or masked around it."""
    rng = np.random.default_rng(5)
    kx, ky, ph = _field.draw_features(rng, np.array([37.0, 50.0, 120.0]))
    p = rng.uniform(-5e3, 5e3, (300, 2))
    whole = _field_at(p, kx, ky, ph)
    order = rng.permutation(300)
    shuffled = _field_at(p[order], kx, ky, ph)
    assert np.array_equal(shuffled, whole[order])
    parts = np.vstack([_field_at(p[a:b], kx, ky, ph) for a, b in ((0, 1), (1, 120), (120, 300))])
    assert np.array_equal(parts, whole)
    mask = rng.random((300, 3)) < 0.5
    some = _field.evaluate_where(p[:, 0].copy(), p[:, 1].copy(), kx, ky, ph, mask)
    assert np.array_equal(some[mask], whole[mask])


def test_the_link_on_the_fast_field_is_the_link_on_the_plain_one(
    scenario: Scenario, monkeypatch: pytest.MonkeyPatch
) -> None:
    """A UMa-AV flight (LoS states of both kinds, shadowing, the modem) measured with the
    fast field and with the plain ``math.cos`` one: the same LoS states and outages, the SNR
    to 1e-12 dB (float rounding: the module docstring's 3e-14 per field times a few dB)."""
    sc = _uma(scenario)
    track = polyline_track(np.array([[100.0, 300.0], [2900.0, 1200.0], [300.0, 1400.0]]),
                           50.0, 90.0, 10.0)  # fmt: skip
    fast = evaluate(track, sc, np.random.default_rng(1))
    monkeypatch.setattr(_field, "evaluate_where", _field.evaluate_where_plain)
    plain = evaluate(track, sc, np.random.default_rng(1))
    assert 0 < plain.los.sum() < plain.los.size
    assert np.array_equal(fast.los, plain.los)
    np.testing.assert_allclose(fast.snr_db, plain.snr_db, rtol=0.0, atol=1e-12)
    assert not np.array_equal(fast.snr_db, plain.snr_db)  # two kernels, really
    assert len(fast.outages) == len(plain.outages) > 0
    for a, b in zip(fast.outages, plain.outages, strict=True):
        assert a.start_s == pytest.approx(b.start_s, abs=1e-9)
        assert a.end_s == pytest.approx(b.end_s, abs=1e-9)


def _uma(scenario: Scenario, **link: object) -> Scenario:
    return scenario.with_changes("link", model="3gpp-uma-av", min_snr_db=50.0, **link)


def test_the_same_place_gives_the_same_link_on_both_laps(scenario: Scenario) -> None:
    """A closed loop flown twice: the same SNR, LoS states and (lap for lap) the same outages;
    a third track through the same points (the plan's samples) reads the same values."""
    sc = _uma(scenario)
    loop = np.array([[300.0, 300.0], [2700.0, 300.0], [2700.0, 1200.0], [300.0, 1200.0]])
    lap = polyline_track(np.vstack([loop, loop[:1]]), 50.0, 90.0, 10.0)
    n = lap.n
    twice: dict[str, Any] = {
        f.name: np.concatenate([getattr(lap, f.name)] * 2)
        for f in dataclasses.fields(FlownTrack)
        if isinstance(getattr(lap, f.name), np.ndarray) and len(getattr(lap, f.name)) == n
    }
    twice["t_s"] = np.concatenate([lap.t_s, lap.t_s + lap.t_s[-1] + 0.1])
    two = dataclasses.replace(lap, **twice)
    trace = evaluate(two, sc, np.random.default_rng(1))
    assert np.array_equal(trace.snr_db[:n], trace.snr_db[n:])
    assert np.array_equal(trace.los[:n], trace.los[n:])
    assert 0 < trace.los.sum() < trace.los.size  # both states occur: a real test of the field
    # another flight (another link rng) and the model asked directly, at the same points
    other = evaluate(lap, sc, np.random.default_rng(99))
    assert np.array_equal(other.snr_db, trace.snr_db[:n])
    model = model_for(sc)
    assert isinstance(model, Aerial3gpp)
    assert np.array_equal(model.at(lap.pos_enu_m[::7]).snr_db, trace.snr_db[:n:7])
    # a different field seed is a different world
    moved = evaluate(lap, _uma(scenario, field_seed=1), np.random.default_rng(1))
    assert not np.array_equal(moved.snr_db, other.snr_db)


def test_sectors_of_one_site_share_their_fields(scenario: Scenario) -> None:
    st = scenario.stations[0]
    sectors = tuple(dataclasses.replace(st, azimuth_deg=a) for a in (0.0, 120.0, 240.0))
    sc = dataclasses.replace(_uma(scenario), stations=(*sectors, scenario.stations[1]))
    model = model_for(sc)
    assert isinstance(model, Aerial3gpp)
    pos = np.column_stack([np.linspace(0, 3000, 50), np.full(50, 700.0), np.full(50, 90.0)])
    z_los, z_sf, z_nlos = model.fields.at(pos)
    for z in (z_los, z_sf, z_nlos):
        assert np.array_equal(z[:, 0], z[:, 1]) and np.array_equal(z[:, 0], z[:, 2])
        assert not np.array_equal(z[:, 0], z[:, 3])


def test_a_field_is_read_where_some_station_of_its_site_needs_it(scenario: Scenario) -> None:
    """``ShadowFields.where``: each kind's field of a site where the mask holds for any of the
    site's stations (the values of ``at``), 0 where it holds for none."""
    st = scenario.stations
    sectors = tuple(dataclasses.replace(st[0], azimuth_deg=a) for a in (0.0, 120.0, 240.0))
    sc = dataclasses.replace(_uma(scenario), stations=(st[1], *sectors, st[2]))
    model = model_for(sc)
    assert isinstance(model, Aerial3gpp)
    f = model.fields
    rng = np.random.default_rng(8)
    pos = np.column_stack([rng.uniform(0, 3000, 80), rng.uniform(0, 1500, 80), np.full(80, 90.0)])
    every = f.at(pos)
    site = f.site
    for which in range(3):
        mask = rng.random((80, len(site))) < 0.3
        need = np.array([[mask[i, site == site[k]].any() for k in range(len(site))]
                         for i in range(80)])  # fmt: skip
        z = f.where(pos, which, mask)
        assert np.array_equal(z[need], every[which][need])
        assert np.all(z[~need] == 0.0)
        assert need.any() and not need.all()


def test_sinr_of_two_stations_at_equal_distance_is_s_over_n_plus_load_s(
    scenario: Scenario,
) -> None:
    a = Station(x_m=1000.0, y_m=750.0, height_m=12.5, name="a")
    b = Station(x_m=2000.0, y_m=750.0, height_m=12.5, name="b")
    for load in (0.1, 0.5, 1.0):
        link = dataclasses.replace(scenario.link, load=load)
        m = FreeSpace((a, b), link.ref_snr_db, link.min_snr_db, link=link)
        y = np.linspace(200.0, 1300.0, 12)
        pos = np.column_stack([np.full(12, 1500.0), y, np.full(12, 90.0)])
        s = m.sample(pos, np.random.default_rng(0))
        snr = s.snr_db[:, 0]
        assert np.array_equal(s.snr_db[:, 0], s.snr_db[:, 1])  # equal distances
        lin = 10.0 ** (snr / 10.0)
        expected = 10.0 * np.log10(lin / (1.0 + load * lin))  # S / (N + load S), N = 1
        assert s.sinr_db is not None
        np.testing.assert_allclose(s.sinr_db[:, 0], expected, rtol=0, atol=1e-9)
        np.testing.assert_allclose(s.sinr_db[:, 1], expected, rtol=0, atol=1e-9)


def test_load_zero_is_the_snr_itself(scenario: Scenario) -> None:
    """``load = 0``: the quality is the SNR array itself (the same floats, not a recomputed
    equal), and free space keeps the exact sphere cover: the paper's numbers stay."""
    snr = np.random.default_rng(0).normal(20.0, 10.0, (30, 4))
    assert sinr_db(snr, 0.0) is snr
    m = model_for(scenario)
    assert isinstance(m, FreeSpace)
    track = polyline_track(np.array([[100.0, 750.0], [2900.0, 750.0]]), 50.0, 90.0, 10.0)
    s = m.sample(track.pos_enu_m, np.random.default_rng(0))
    assert s.sinr_db is s.snr_db
    trace = evaluate(track, scenario, np.random.default_rng(0))
    assert trace.sinr_db is not None and np.array_equal(trace.sinr_db, trace.snr_db)
    assert trace.outage_rule is not None and trace.outage_rule.definition == "threshold"
    # with load the cover is the SINR's: at least as many outages, each at least as long
    loaded = evaluate(track, scenario.with_changes("link", load=1.0), np.random.default_rng(0))
    assert sum(o.duration_s for o in loaded.outages) > sum(o.duration_s for o in trace.outages)


@pytest.mark.parametrize(
    ("env", "h", "sigma_los"),
    [("rma", 90.0, 2.776), ("rma", 300.0, 1.057), ("uma", 90.0, 2.562), ("uma", 300.0, 0.641)],
)
def test_tr_36_777_shadowing_spread(env: str, h: float, sigma_los: float) -> None:
    """TR 36.777 Table B-2: LoS sigma ``4.2 exp(-0.0046 h)`` (RMa-AV), ``4.64 exp(-0.0066 h)``
    (UMa-AV), NLoS 6 dB; the numbers worked by hand."""
    hh = np.array([h])
    assert shadow_sigma_db(env, True, hh)[0] == pytest.approx(sigma_los, abs=0.001)  # type: ignore[arg-type]
    assert shadow_sigma_db(env, False, hh)[0] == 6.0  # type: ignore[arg-type]


def test_tr_36_777_los_probability_and_path_loss_at_90_and_300_m() -> None:
    # above 40 m (RMa-AV) and 100 m (UMa-AV) the aerial UE is always in LoS
    d2 = np.array([100.0, 1000.0, 5000.0])
    for env in ("rma", "uma"):
        assert np.all(los_probability(env, d2, np.full(3, 300.0)) == 1.0)
    assert np.all(los_probability("rma", d2, np.full(3, 90.0)) == 1.0)
    # RMa-AV at 30 m: p1 = 6134.8, d1 = 393.3 -> 0.7765 at 2 km
    assert los_probability("rma", np.array([2000.0]), np.array([30.0]))[0] == pytest.approx(
        0.7765, abs=1e-4
    )
    # RMa-AV LoS path loss (35 m mast, 1 km away, 2 GHz): 99.62 dB at 90 m, 98.76 dB at 300 m
    for h, pl in ((90.0, 99.62), (300.0, 98.76)):
        d3 = np.array([math.hypot(1000.0, h - 35.0)])
        assert path_loss_db("rma", True, d3, np.array([h]), 2.0)[0] == pytest.approx(pl, abs=0.01)
    # UMa-AV LoS at 300 m (25 m mast, 500 m away): 94.66 dB
    d3 = np.array([math.hypot(500.0, 275.0)])
    assert path_loss_db("uma", True, d3, np.array([300.0]), 2.0)[0] == pytest.approx(
        94.66, abs=0.01
    )


def test_decorrelation_distances_are_the_specs() -> None:
    """TR 38.901 Table 7.5-6 (shadow fading) and 7.6.3.1-2 (LoS state)."""
    assert DECORRELATION_M == {"rma": (37.0, 120.0, 60.0), "uma": (37.0, 50.0, 50.0)}
