"""Link models against closed-form values (TR 36.777 worked figures, free space, antenna)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from scenarios.model import Link, Scenario, Station
from telemetry.channel import (
    Aerial3gpp,
    FreeSpace,
    los_probability,
    model_for,
    noise_dbm,
    path_loss_db,
    sector_gain_db,
    shadow_sigma_db,
)

H = 90.0


def _d3(d2: float, h_bs: float = 12.5) -> float:
    return math.hypot(d2, H - h_bs)


def test_free_space_snr_is_closed_form(scenario: Scenario) -> None:
    m = model_for(scenario)
    assert isinstance(m, FreeSpace)
    st = scenario.stations[0]
    pos = np.array([[st.x_m + 300.0, st.y_m - 400.0, H], [st.x_m, st.y_m, H]])
    snr = m.sample(pos, np.random.default_rng(0)).snr_db
    d = [
        math.dist((st.x_m + 300.0, st.y_m - 400.0, H), (st.x_m, st.y_m, st.height_m)),
        H - st.height_m,
    ]
    for i in range(2):
        assert snr[i, 0] == pytest.approx(80.0 - 20.0 * math.log10(d[i]), abs=1e-9)


def test_uma_av_worked_values() -> None:
    d2 = np.array([500.0, 1000.0])
    h = np.array([H, H])
    p = los_probability("uma", d2, h)
    assert p[0] == pytest.approx(0.94, abs=0.005)
    assert p[1] == pytest.approx(0.84, abs=0.005)
    # independent closed form of the same expression
    d1 = max(460 * math.log10(H) - 700, 18)
    p1 = 4300 * math.log10(H) - 3800
    assert p[1] == pytest.approx(d1 / 1000 + math.exp(-1000 / p1) * (1 - d1 / 1000), rel=1e-12)
    d3 = np.array([_d3(500.0)])
    los = path_loss_db("uma", True, d3, np.array([H]), 2.0)[0]
    nlos = path_loss_db("uma", False, d3, np.array([H]), 2.0)[0]
    assert los == pytest.approx(93.5, abs=0.05)
    assert nlos == pytest.approx(108.3, abs=0.1)
    assert los == pytest.approx(28 + 22 * math.log10(d3[0]) + 20 * math.log10(2.0), abs=1e-9)
    assert shadow_sigma_db("uma", True, np.array([H]))[0] == pytest.approx(2.6, abs=0.05)
    assert shadow_sigma_db("uma", False, np.array([H]))[0] == 6.0


def test_uma_av_los_is_certain_above_100_m_and_near() -> None:
    assert los_probability("uma", np.array([3000.0]), np.array([150.0]))[0] == 1.0
    assert los_probability("uma", np.array([10.0]), np.array([H]))[0] == 1.0


def test_rma_av_values() -> None:
    # always LoS above 40 m
    assert np.all(los_probability("rma", np.array([100.0, 5000.0]), np.array([H, H])) == 1.0)
    h = 30.0
    d1 = max(1350.8 * math.log10(h) - 1602, 18)
    p1 = max(15021 * math.log10(h) - 16053, 1000)
    want = d1 / 2000 + math.exp(-2000 / p1) * (1 - d1 / 2000)
    assert los_probability("rma", np.array([2000.0]), np.array([h]))[0] == pytest.approx(want)
    d3 = _d3(800.0)
    fs = 20 * math.log10(40 * math.pi * 2.0 / 3)
    los = max(23.9 - 1.8 * math.log10(H), 20) * math.log10(d3) + fs
    nlos = max(los, -12 + (35 - 5.3 * math.log10(H)) * math.log10(d3) + fs)
    assert path_loss_db("rma", True, np.array([d3]), np.array([H]), 2.0)[0] == pytest.approx(los)
    assert path_loss_db("rma", False, np.array([d3]), np.array([H]), 2.0)[0] == pytest.approx(nlos)
    assert shadow_sigma_db("rma", True, np.array([H]))[0] == pytest.approx(
        4.2 * math.exp(-0.0046 * H)
    )


def test_noise_floor_defaults() -> None:
    assert noise_dbm(10.0, 7.0) == pytest.approx(-97.0, abs=1e-9)


def test_3gpp_snr_is_power_minus_loss_minus_noise(scenario: Scenario) -> None:
    s = scenario.with_changes("link", model="3gpp-rma-av", shadowing=False)
    m = model_for(s)
    assert isinstance(m, Aerial3gpp)
    st = s.stations[1]
    pos = np.array([[st.x_m + 600.0, st.y_m, H]])
    snr = m.sample(pos, np.random.default_rng(1)).snr_db[0, 1]
    d3 = math.dist((st.x_m + 600.0, st.y_m, H), (st.x_m, st.y_m, st.height_m))
    pl = path_loss_db("rma", True, np.array([d3]), np.array([H]), s.link.carrier_ghz)[0]
    assert snr == pytest.approx(46.0 - pl + 97.0, abs=1e-9)


def test_sector_pattern() -> None:
    st = (Station(x_m=0.0, y_m=0.0, height_m=0.0, azimuth_deg=90.0),)  # boresight east
    east = np.array([[1000.0, 0.0, 0.0]])
    west = np.array([[-1000.0, 0.0, 0.0]])
    above = np.array([[1000.0, 0.0, 1000.0]])  # 45 deg up, on the azimuth
    assert sector_gain_db(east, st, 0.0)[0, 0] == pytest.approx(8.0)
    assert sector_gain_db(west, st, 0.0)[0, 0] == pytest.approx(8.0 - 30.0)
    # 45 deg elevation + 10 deg downtilt = 55 deg off the beam: 12 (55/65)^2 dB down
    assert sector_gain_db(above, st, 10.0)[0, 0] == pytest.approx(8.0 - 12.0 * (55 / 65) ** 2)
    # 30 deg off in azimuth at the horizon with no tilt
    off = np.array(
        [[1000.0 * math.cos(math.radians(30)), 1000.0 * math.sin(math.radians(30)), 0.0]]
    )
    assert sector_gain_db(off, st, 0.0)[0, 0] == pytest.approx(8.0 - 12.0 * (30 / 65) ** 2)


def _line(n: int, step_m: float) -> np.ndarray:
    return np.column_stack([np.arange(n) * step_m, np.full(n, 2500.0), np.full(n, H)])


@pytest.mark.parametrize("model", ["3gpp-rma-av", "3gpp-uma-av"])
def test_3gpp_fields_are_seeded_by_the_field_seed(scenario: Scenario, model: str) -> None:
    """The world is ``[link] field_seed``'s: the run's random stream draws nothing."""
    sc = scenario.with_changes("link", model=model)
    pos = _line(400, 2.5)
    a = model_for(sc).sampler(np.random.default_rng(5))(pos).snr_db
    b = model_for(sc).sampler(np.random.default_rng(6))(pos).snr_db
    c = model_for(sc.with_changes("link", field_seed=1)).sampler(np.random.default_rng(5))(pos)
    assert np.array_equal(a, b)
    assert not np.array_equal(a, c.snr_db)


def test_uma_los_fraction_matches_probability() -> None:
    """On a circle at 1 km P_LoS is constant: over 40 worlds (field seeds) the LoS fraction is
    P_LoS. One world's circle is not enough (its field has structure on the circle's scale:
    the circle's mean of a field correlated over 50 m has a spread of ~0.13, ~0.04 in LoS
    fraction); over 40 the spread is ~0.007, the tolerance over four times it."""
    st = (Station(x_m=0.0, y_m=0.0, height_m=25.0),)
    a = np.linspace(0, 2 * np.pi, 4000, endpoint=False)
    pos = np.column_stack([1000 * np.cos(a), 1000 * np.sin(a), np.full(len(a), H)])
    fractions = []
    for seed in range(40):
        link = Link(ref_snr_db=80.0, min_snr_db=26.02, model="3gpp-uma-av", field_seed=seed)
        m = Aerial3gpp("uma", st, link, "3gpp-uma-av", link.min_snr_db)
        fractions.append(m.sample(pos, np.random.default_rng(3)).los[:, 0].mean())
    assert np.mean(fractions) == pytest.approx(
        los_probability("uma", np.array([1000.0]), np.array([H]))[0], abs=0.03
    )


def test_per_station_power_and_tilt_override_the_link(scenario: Scenario) -> None:
    import dataclasses

    s = scenario.with_changes("link", model="3gpp-rma-av", shadowing=False, antenna="sector")
    loud = dataclasses.replace(s.stations[1], tx_power_dbm=s.link.tx_power_dbm + 10.0)
    tilted = dataclasses.replace(s.stations[2], downtilt_deg=-20.0)
    s2 = dataclasses.replace(s, stations=(s.stations[0], loud, tilted))
    pos = np.array([[1500.0 + 400.0, 600.0, H], [2500.0 + 400.0, 750.0, H]])
    a = model_for(s).sampler(np.random.default_rng(0))(pos).snr_db
    b = model_for(s2).sampler(np.random.default_rng(0))(pos).snr_db
    assert b[:, 0] == pytest.approx(a[:, 0])  # untouched station
    assert b[:, 1] == pytest.approx(a[:, 1] + 10.0)  # 10 dB more power
    # an uptilt of 20 deg points the beam at the UAV (about 11 deg up): more gain
    assert b[1, 2] > a[1, 2]
    st2 = (s2.stations[2],)
    g = sector_gain_db(pos[1:], st2, s.link.downtilt_deg)[0, 0]
    elev = math.degrees(math.atan2(H - st2[0].height_m, 400.0))
    # 90 deg off the north-pointing boresight, ~11 deg up against a beam tilted 20 deg up
    want = 8.0 - min(12.0 * ((elev - 20.0) / 65.0) ** 2 + 12.0 * (90.0 / 65.0) ** 2, 30.0)
    assert g == pytest.approx(want, abs=1e-9)


@pytest.mark.parametrize("model", ["3gpp-rma-av", "3gpp-uma-av"])
def test_the_normal_cdf_kernel_is_handed_one_array_type(
    scenario: Scenario, model: str, monkeypatch: pytest.MonkeyPatch
) -> None:
    """The sampler's LoS draw, the SNR at given fields and the coverage probability all hand
    :func:`telemetry._kernels.std_normal_cdf` a C-contiguous float64 ``(N, K)`` array, so
    numba compiles it once (a field's columns picked per station come F-ordered)."""
    import numba

    from telemetry import _kernels

    seen = set()
    kernel = _kernels.std_normal_cdf

    def record(z: np.ndarray) -> np.ndarray:
        seen.add(numba.typeof(z))
        return kernel(z)

    monkeypatch.setattr(_kernels, "std_normal_cdf", record)
    m = model_for(scenario.with_changes("link", model=model))
    assert isinstance(m, Aerial3gpp)
    pos = _line(40, 25.0)
    assert len(scenario.stations) > 1  # (N, K) with N, K > 1: C and F differ
    m.sampler(np.random.default_rng(5))(pos)
    m.coverage_probability(pos)
    assert seen == {numba.typeof(np.zeros((2, 2)))}
