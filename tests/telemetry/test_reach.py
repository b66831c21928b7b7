"""Coverage probability and the planning radius at a quantile (``telemetry.channel.reach_m``)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from scenarios.coverage import coverage_disks
from scenarios.model import Scenario, from_mapping
from telemetry.channel import Aerial3gpp, FreeSpace, model_for, reach_m


def _one_station(
    model: str = "3gpp-uma-av",
    tx_dbm: float = 21.46,
    altitude_m: float = 90.0,
    antenna: str = "omni",
    shadowing: bool = True,
) -> Scenario:
    return from_mapping(
        {
            "name": "one",
            "area": {"width_m": 4000.0, "height_m": 4000.0},
            "link": {
                "model": model,
                "ref_snr_db": 80.0,
                "min_snr_db": 26.02,
                "carrier_ghz": 2.0,
                "tx_power_dbm": tx_dbm,
                "bandwidth_mhz": 10.0,
                "noise_figure_db": 7.0,
                "shadowing": shadowing,
                "antenna": antenna,
                "downtilt_deg": 10.0,
            },
            "uav": {"altitude_m": altitude_m, "speed_mps": 50.0},
            "mission": {
                "start_m": [100.0, 100.0],
                "finish_m": [3900.0, 100.0],
                "max_disconnect_s": 5.0,
            },
            "stations": [{"x_m": 0.0, "y_m": 0.0, "height_m": 12.5, "azimuth_deg": 90.0}],
        },
        "<test>",
    )


def _phi(x: float) -> float:
    return 0.5 * (1.0 + math.erf(x / math.sqrt(2.0)))


def test_uma_at_500_m_by_hand() -> None:
    """TR 36.777 UMa-AV at h = 90 m, 2 GHz, a 12.5 m mast, d_2D = 500 m (d_3D = 505.97 m):
    d1 = 460 log10 90 - 700 = 198.9 m, p1 = 4300 log10 90 - 3800 = 4603 m, so
    P_LoS = d1/d + exp(-d/p1)(1 - d1/d) = 0.938 (0.844 at 1 km); PL_LoS = 28 + 22 log10 d_3D
    + 20 log10 2 = 93.51 dB; PL_NLoS = -17.5 + (46 - 7 log10 90) log10 d_3D + 20 log10(40 pi
    2 / 3) = 108.36 dB; sigma_LoS = 4.64 exp(-0.0066 * 90) = 2.562 dB, sigma_NLoS = 6 dB.
    With 21.46 dBm and a -97 dBm noise floor the LoS median is 24.95 dB, 1.07 dB below
    S_min = 26.02 dB."""
    sc = _one_station()
    model = model_for(sc)
    assert isinstance(model, Aerial3gpp)
    p_los, pl_los, pl_nlos, sig = 0.938, 93.51, 108.36, 2.562
    noise = -174.0 + 70.0 + 7.0
    s_los, s_nlos = 21.46 - pl_los - noise, 21.46 - pl_nlos - noise
    hand = p_los * _phi((s_los - 26.02) / sig) + (1 - p_los) * _phi((s_nlos - 26.02) / 6.0)
    assert 0.30 < hand < 0.34  # the free-space edge (494 m) is covered a third of the time
    got = model.coverage_probability(np.array([[500.0, 0.0, 90.0]]))[0, 0]
    assert got == pytest.approx(hand, abs=2e-3)
    # ... and the radius at that probability is 500 m: coverage falls with distance there
    assert reach_m(model, 90.0, hand)[0] == pytest.approx(500.0, abs=2.0)
    # at 1 km only LoS with a 7.7 dB fade would do: P_LoS 0.844 times Phi(-7.7 / 2.562)
    far = model.coverage_probability(np.array([[1000.0, 0.0, 90.0]]))[0, 0]
    pl_1k = 28.0 + 22.0 * math.log10(math.hypot(1000.0, 77.5)) + 20.0 * math.log10(2.0)
    assert far == pytest.approx(0.844 * _phi((21.46 - pl_1k - noise - 26.02) / sig), abs=1e-3)


def test_the_probability_is_what_the_sampler_draws() -> None:
    """The mixture against the model's own SNR with independent unit draws of both
    processes (the sampler's marginal at one point): 40000 draws, within 4 sigma."""
    for model_name, d in (("3gpp-uma-av", 300.0), ("3gpp-uma-av", 700.0), ("3gpp-rma-av", 420.0)):
        model = model_for(_one_station(model_name))
        assert isinstance(model, Aerial3gpp)
        n = 40_000
        pos = np.tile([d, 0.0, 90.0], (n, 1))
        rng = np.random.default_rng(7)
        snr = model.snr_db(pos, rng.standard_normal((n, 1)), rng.standard_normal((n, 1))).snr_db
        drawn = float(np.mean(snr[:, 0] >= 26.02))
        p = float(model.coverage_probability(pos[:1])[0, 0])
        assert 0.02 < p < 0.98
        assert drawn == pytest.approx(p, abs=4.0 * math.sqrt(p * (1 - p) / n))


def test_free_space_gives_the_free_space_radius() -> None:
    sc = _one_station("free-space")
    model = model_for(sc)
    assert isinstance(model, FreeSpace)
    for q in (0.05, 0.5, 0.95):
        assert reach_m(model, 90.0, q)[0] == pytest.approx(coverage_disks(sc)[0, 2], abs=0.02)


def test_a_sector_reaches_farthest_on_its_boresight() -> None:
    """The sector's radius is measured along its azimuth (east here): its coverage there is
    the quantile, 60 degrees off the beam it is far less."""
    model = model_for(_one_station(antenna="sector", tx_dbm=16.0))
    assert isinstance(model, Aerial3gpp)
    r = reach_m(model, 90.0, 0.9)[0]
    assert 200.0 < r < 500.0
    on = model.coverage_probability(np.array([[r, 0.0, 90.0]]))[0, 0]
    off = model.coverage_probability(
        np.array([[r * math.cos(math.radians(60)), r * math.sin(math.radians(60)), 90.0]])
    )[0, 0]
    assert on == pytest.approx(0.9, abs=1e-3) and off < 0.1


@settings(max_examples=25, deadline=None)
@given(
    model_name=st.sampled_from(["3gpp-uma-av", "3gpp-rma-av"]),
    tx=st.floats(10.0, 46.0),
    altitude=st.floats(30.0, 250.0),
    q=st.lists(st.floats(0.05, 0.99), min_size=2, max_size=2, unique=True),
    shadowing=st.booleans(),
)
def test_a_higher_quantile_gives_a_smaller_radius(
    model_name: str, tx: float, altitude: float, q: list[float], shadowing: bool
) -> None:
    model = model_for(_one_station(model_name, tx, altitude, shadowing=shadowing))
    assert isinstance(model, Aerial3gpp)
    lo, hi = sorted(q)
    r_lo, r_hi = reach_m(model, altitude, lo)[0], reach_m(model, altitude, hi)[0]
    assert r_hi <= r_lo + 0.02
    # at the radius the quantile holds, a step beyond it does not
    for quant, r in ((lo, r_lo), (hi, r_hi)):
        if 0.0 < r < 5000.0:
            p = model.coverage_probability(np.array([[r, 0.0, altitude], [r + 0.05, 0, altitude]]))
            assert p[0, 0] >= quant > p[1, 0]


def test_bad_quantile() -> None:
    model = model_for(_one_station())
    assert isinstance(model, Aerial3gpp)
    with pytest.raises(ValueError, match="quantile"):
        reach_m(model, 90.0, 1.0)
